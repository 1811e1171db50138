// The online comparison (compare/online.h) against independent references: the composition
// on tree graphs, the exact recursive solution on a linear-Gaussian graph (the EKF is the
// Kalman filter there, so it equals x*_t and its covariance the prefix marginals), a fresh
// batch solve of every G_t for the incremental solver, and the offline report at the last step.
#include "smap/compare/online.h"

#include <gtest/gtest.h>

#include <cmath>
#include <fstream>
#include <memory>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "smap/batch_ls/covariance.h"
#include "smap/compare/report.h"
#include "smap/compare/runner.h"
#include "smap/datasets/io.h"
#include "smap/datasets/objective.h"
#include "smap/datasets/simulator.h"
#include "smap/geometry/point2.h"
#include "smap/geometry/pose2.h"
#include "smap/geometry/pose3.h"

namespace smap::compare {
namespace {

using datasets::Edge;
using datasets::EdgeKind;
using datasets::Graph;
using datasets::Node;
using datasets::NodeKind;
using datasets::NodeValue;

NodeValue v3(double a, double b, double c) {
  NodeValue x(3);
  x << a, b, c;
  return x;
}
NodeValue v2(double a, double b) {
  NodeValue x(2);
  x << a, b;
  return x;
}

Edge edge(EdgeKind kind, datasets::NodeId a, datasets::NodeId b, const NodeValue& z,
          const Eigen::MatrixXd& omega) {
  Edge e;
  e.kind = kind;
  e.nodes = {a, b};
  e.z = z;
  e.information = omega;
  return e;
}

Eigen::MatrixXd diag(std::initializer_list<double> d) {
  Eigen::VectorXd v(static_cast<Eigen::Index>(d.size()));
  Eigen::Index k = 0;
  for (const double x : d) v(k++) = x;
  return v.asDiagonal();
}

std::vector<std::unique_ptr<OnlineEstimator>> every_estimator(const Graph& graph) {
  std::vector<std::unique_ptr<OnlineEstimator>> out;
  for (const auto& [name, solver] : {std::pair{"ekf", stochastic_map::Solver::kEkf},
                                     std::pair{"iekf", stochastic_map::Solver::kIekf},
                                     std::pair{"fej", stochastic_map::Solver::kFej}}) {
    stochastic_map::DriverOptions filter;
    filter.solver = solver;
    out.push_back(make_filter_estimator(graph, name, filter));
  }
  // The fixed-lag smoother as the online comparison runs it (make_online_estimator): a
  // window that marginalises and one that never does.
  for (const SolverName s :
       {SolverName::fixed_lag(3), SolverName::fixed_lag(batch_ls::kUnlimitedLag)}) {
    out.push_back(make_online_estimator(graph, s, RunOptions{}));
  }
  batch_ls::IncrementalOptions every_step;
  out.push_back(make_incremental_estimator(graph, "incremental-k1", every_step));
  batch_ls::IncrementalOptions loops;
  loops.schedule = batch_ls::ResolveSchedule::kLoopClosures;
  out.push_back(make_incremental_estimator(graph, "incremental-lc", loops));
  return out;
}

std::vector<std::size_t> all_steps(const Graph& graph) {
  return datasets::checkpoints_every(datasets::arrival_steps(graph).size(), 1);
}

// A 2-D tree: a pose chain 0..5 with a branch 3→6 and two landmarks seen once each; its
// values in the file are all zero, so nothing but the composition can place a node.
Graph tree2d() {
  Graph g("tree2d");
  for (int i = 0; i <= 6; ++i) g.add_node(Node{i, NodeKind::kPose2, v3(0, 0, 0)});
  g.add_node(Node{7, NodeKind::kPoint2, v2(0, 0)});
  g.add_node(Node{8, NodeKind::kPoint2, v2(0, 0)});
  const Eigen::MatrixXd omega = diag({20, 40, 300});
  for (int i = 0; i < 5; ++i) {
    g.add_edge(
        edge(EdgeKind::kRelativePose2, i, i + 1, v3(1.0 + 0.1 * i, 0.2 * i, 0.3 - 0.2 * i), omega));
  }
  g.add_edge(edge(EdgeKind::kRelativePose2, 3, 6, v3(-0.5, 2.0, 1.9), omega));
  g.add_edge(edge(EdgeKind::kPosePoint2, 2, 7, v2(0.7, -1.2), diag({5, 9})));
  g.add_edge(edge(EdgeKind::kPosePoint2, 6, 8, v2(2.5, 0.4), diag({3, 3})));
  return g;
}

// The composition of tree2d [paper §3.2.1], written out from geometry/ alone.
std::vector<NodeValue> tree2d_composition(const Graph& g) {
  const auto pose = [](const NodeValue& v) { return geometry::Pose2d(v(0), v(1), v(2)); };
  std::vector<geometry::Pose2d> x(7);
  x[0] = geometry::Pose2d(0, 0, 0);
  for (int i = 0; i < 5; ++i) x[i + 1] = geometry::compose(x[i], pose(g.edges()[i].z));
  x[6] = geometry::compose(x[3], pose(g.edges()[5].z));
  std::vector<NodeValue> out;
  for (const geometry::Pose2d& p : x) out.push_back(v3(p(0), p(1), p(2)));
  const geometry::Point2d l7 =
      geometry::transform_from(x[2], geometry::Point2d(g.edges()[6].z.head<2>()));
  const geometry::Point2d l8 =
      geometry::transform_from(x[6], geometry::Point2d(g.edges()[7].z.head<2>()));
  out.push_back(v2(l7.x(), l7.y()));
  out.push_back(v2(l8.x(), l8.y()));
  return out;
}

TEST(Online, OnATreeEveryEstimatorIsTheCompositionAtEveryStep) {
  const Graph g = tree2d();
  const std::vector<NodeValue> composed = tree2d_composition(g);
  const auto estimators = every_estimator(g);
  OnlineOptions options;
  options.checkpoints = all_steps(g);
  std::size_t views = 0;
  options.observer = [&](const CheckpointView& view) {
    ++views;
    for (const SolverRun& run : view.runs) {
      ASSERT_EQ(run.estimate.size(), view.prefix.nodes.size());
      for (std::size_t k = 0; k < view.prefix.nodes.size(); ++k) {
        const NodeValue& want = composed[view.prefix.nodes[k]];
        const NodeValue& got = run.estimate[k];
        for (Eigen::Index c = 0; c < want.size(); ++c) {
          EXPECT_NEAR(got(c), want(c), 1e-12)
              << run.name << ", step " << view.prefix.steps << ", node " << view.prefix.nodes[k];
        }
      }
    }
    // The reference solves from its own (chordal) start and lands on the same tree.
    for (std::size_t k = 0; k < view.prefix.nodes.size(); ++k) {
      const NodeValue& want = composed[view.prefix.nodes[k]];
      EXPECT_LT((view.optimum.estimate[k] - want).lpNorm<Eigen::Infinity>(), 1e-6);
    }
  };
  const OnlineResult result = run_online(g, estimators, options);
  EXPECT_EQ(views, datasets::arrival_steps(g).size());
  ASSERT_EQ(result.rows.size(), views * estimators.size());
  for (const OnlineRow& row : result.rows) {
    // chi²(x*_t) is zero to round-off on a tree: the ratio is exact, written as null.
    EXPECT_TRUE(std::isnan(row.objective_ratio)) << row.solver << " at step " << row.step;
    EXPECT_TRUE(objective_is_exact(row.objective, row.objective_edges)) << row.objective;
  }
}

// A 3-D chain: the same property with quaternion compounding.
TEST(Online, OnA3dChainEveryEstimatorIsTheCompositionAtEveryStep) {
  Graph g("chain3d");
  geometry::Pose3d x;
  std::vector<geometry::Pose3d> truth{x};
  NodeValue zero(7);
  zero << 0, 0, 0, 0, 0, 0, 1;
  g.add_node(Node{0, NodeKind::kPose3, zero});
  for (int i = 1; i <= 6; ++i) {
    g.add_node(Node{i, NodeKind::kPose3, zero});
    const Eigen::Quaterniond q(
        Eigen::AngleAxisd(0.3 * i, Eigen::Vector3d(1, 2, 3 - i).normalized()));
    const geometry::Pose3d z{Eigen::Vector3d(1.0, 0.1 * i, -0.2), q};
    x = geometry::compose(x, z);
    truth.push_back(x);
    Edge e;
    e.kind = EdgeKind::kRelativePose3;
    e.nodes = {i - 1, i};
    e.z = geometry::to_vector(z);
    e.information = Eigen::MatrixXd::Identity(6, 6) * 50.0;
    g.add_edge(e);
  }
  const auto estimators = every_estimator(g);
  OnlineOptions options;
  options.checkpoints = all_steps(g);
  options.observer = [&](const CheckpointView& view) {
    for (const SolverRun& run : view.runs) {
      for (std::size_t k = 0; k < view.prefix.nodes.size(); ++k) {
        const NodeValue want = geometry::to_vector(truth[view.prefix.nodes[k]]);
        const auto d = node_difference(NodeKind::kPose3, run.estimate[k], want);
        EXPECT_LT(d.lpNorm<Eigen::Infinity>(), 1e-12) << run.name << ", node " << k;
      }
    }
  };
  run_online(g, estimators, options);
}

// Linear-Gaussian: every pose is held (g2o FIX, and a root of the filter: zero covariance),
// points are observed from them and have priors. r = R(φ)ᵀ(l − t) − z is then linear in the
// unknowns, the EKF is the Kalman filter, i.e. the exact recursive least-squares solution.
Graph linear_graph() {
  Graph g("linear");
  const auto pose = [&](datasets::NodeId id, double x, double y, double phi) {
    Node n{id, NodeKind::kPose2, v3(x, y, phi)};
    n.fixed = true;
    g.add_node(n);
  };
  pose(0, 0, 0, 0.3);
  g.add_node(Node{1, NodeKind::kPoint2, v2(0, 0)});
  g.add_node(Node{2, NodeKind::kPoint2, v2(0, 0)});
  pose(3, 4, 1, 2.0);
  g.add_node(Node{4, NodeKind::kPoint2, v2(0, 0)});
  pose(5, -2, 3, -1.1);
  Eigen::MatrixXd correlated(2, 2);
  correlated << 4, 1.5, 1.5, 3;
  g.add_edge(edge(EdgeKind::kPosePoint2, 0, 1, v2(2, 1), correlated));
  g.add_edge(edge(EdgeKind::kPosePoint2, 0, 2, v2(1, -3), diag({2, 7})));
  g.add_edge(edge(EdgeKind::kPosePoint2, 3, 1, v2(-1.3, 2.2), diag({5, 1})));
  g.add_edge(edge(EdgeKind::kPosePoint2, 3, 2, v2(0.4, 4.1), correlated));
  g.add_edge(edge(EdgeKind::kPosePoint2, 3, 4, v2(2.0, 0.5), diag({3, 3})));
  Edge prior;
  prior.kind = EdgeKind::kPrior;
  prior.nodes = {2};
  prior.z = v2(2.5, -1.0);
  prior.information = diag({0.5, 2});
  g.add_edge(prior);
  g.add_edge(edge(EdgeKind::kPosePoint2, 5, 1, v2(3.1, -0.4), diag({1, 6})));
  g.add_edge(edge(EdgeKind::kPosePoint2, 5, 4, v2(0.2, -5.3), correlated));
  g.add_edge(edge(EdgeKind::kPosePoint2, 5, 2, v2(1.7, 2.9), diag({2, 2})));
  return g;
}

TEST(Online, OnALinearGaussianGraphTheEkfIsThePrefixOptimumWithItsMarginals) {
  const Graph g = linear_graph();
  std::vector<std::unique_ptr<OnlineEstimator>> estimators;
  estimators.push_back(make_filter_estimator(g, "ekf", {}));
  // The fixed-lag smoother with a window of every pose (3 here, and "all"): nothing is
  // marginalised and its window is x*_t with the prefix marginals. (With L = 1 a point seen
  // only from a pose that left is marginalised with it and its later edges skipped: below.
  // The exactness of marginalisation itself is batch_ls' FixedLag test on this graph kind.)
  RunOptions converged;
  converged.fixed_lag.iterations_per_step = 100;
  converged.fixed_lag.function_tolerance = 1e-16;
  converged.fixed_lag.gradient_tolerance = 1e-16;
  converged.fixed_lag.parameter_tolerance = 1e-16;
  for (const std::size_t lag : {std::size_t{3}, batch_ls::kUnlimitedLag}) {
    estimators.push_back(make_online_estimator(g, SolverName::fixed_lag(lag), converged));
  }
  const std::size_t exact_estimators = estimators.size();
  estimators.push_back(make_online_estimator(g, SolverName::fixed_lag(1), converged));
  OnlineOptions options;
  options.checkpoints = all_steps(g);
  // Gauss–Newton: on a linear problem one step is the exact minimiser.
  options.reference.algorithm = batch_ls::Algorithm::kGaussNewton;
  options.reference.function_tolerance = 1e-16;
  options.reference.tail_tolerance = 0;
  options.reference.gradient_tolerance = 1e-16;
  options.reference.parameter_tolerance = 1e-16;
  std::size_t checked = 0;
  options.observer = [&](const CheckpointView& view) {
    const Graph& gt = view.prefix.graph;
    if (gt.num_edges() == 0) return;
    const batch_ls::MarginalCovariances marginals =
        batch_ls::marginal_covariances(gt, view.optimum.estimate, options.reference);
    for (std::size_t j = 0; j < exact_estimators; ++j) {
      const SolverRun& ekf = view.runs[j];
      // The EKF is the closed form; the smoother is a Ceres solve stopped when its cost stops
      // changing in double precision, which leaves ~√ε·|x| in the values (not in H⁻¹).
      const double value_tolerance = j == 0 ? 1e-9 : 1e-8;
      for (std::size_t k = 0; k < marginals.nodes.size(); ++k) {
        const std::size_t i = gt.index_of(marginals.nodes[k]);
        const NodeValue& a = ekf.estimate[i];
        const NodeValue& b = view.optimum.estimate[i];
        EXPECT_LT((a - b).lpNorm<Eigen::Infinity>(), value_tolerance * (1.0 + b.norm()))
            << ekf.name << ", step " << view.prefix.steps << ", node " << marginals.nodes[k];
        const Covariance* cov = ekf.covariance(i);
        ASSERT_NE(cov, nullptr);
        EXPECT_LT((*cov - marginals.blocks[k]).norm(), 1e-9 * (1.0 + marginals.blocks[k].norm()))
            << ekf.name << ", step " << view.prefix.steps << ", node " << marginals.nodes[k]
            << "\nestimator\n"
            << *cov << "\nmarginal\n"
            << marginals.blocks[k];
        ++checked;
      }
    }
  };
  const OnlineResult result = run_online(g, estimators, options);
  EXPECT_GT(checked, 3 * 20u);
  // And the report says so: at every step with a loop the ratio is 1; the smoother with
  // L = 1, which skips what reaches a marginalised point, is never below the optimum.
  for (const OnlineRow& row : result.rows) {
    if (std::isnan(row.objective_ratio)) continue;
    if (row.solver == "fixed-lag:1") {
      EXPECT_GE(row.objective_ratio, 1.0 - 1e-9) << "step " << row.step;
    } else {
      EXPECT_NEAR(row.objective_ratio, 1.0, 1e-9) << row.solver << ", step " << row.step;
    }
  }
}

// Gauss–Newton to the limit of double precision, for both: the incremental solver and the
// fresh solve then stop at the minimiser itself rather than anywhere the default
// tolerances accept, and can be compared to 1e-7 in position.
batch_ls::BatchOptions tight() {
  batch_ls::BatchOptions b;
  b.algorithm = batch_ls::Algorithm::kGaussNewton;
  b.function_tolerance = 1e-16;
  b.tail_tolerance = 0;
  b.gradient_tolerance = 1e-16;
  b.parameter_tolerance = 1e-16;
  return b;
}

// The incremental solver at each re-solve against batch_ls::solve of G_t from scratch.
void expect_incremental_is_the_prefix_optimum(const Graph& g, std::size_t checkpoints) {
  std::vector<std::unique_ptr<OnlineEstimator>> estimators;
  batch_ls::IncrementalOptions incremental;
  incremental.batch = tight();
  incremental.schedule = batch_ls::ResolveSchedule::kNever;
  estimators.push_back(make_incremental_estimator(g, "incremental", incremental, true));
  OnlineOptions options;
  options.reference = tight();
  const std::size_t steps = datasets::arrival_steps(g).size();
  options.checkpoints = datasets::checkpoints_evenly(steps, checkpoints);
  std::size_t compared = 0;
  options.observer = [&](const CheckpointView& view) {
    const SolverRun& run = view.runs.front();
    const double chi2 = datasets::chi2(view.prefix.graph, run.estimate);
    const double chi2_star = datasets::chi2(view.prefix.graph, view.optimum.estimate);
    const std::size_t edges = view.prefix.graph.num_edges();
    if (objective_is_exact(chi2_star, edges)) {
      EXPECT_TRUE(objective_is_exact(chi2, edges)) << chi2 << " at step " << view.prefix.steps;
    } else {
      EXPECT_NEAR(chi2, chi2_star, 1e-9 * chi2_star) << "step " << view.prefix.steps;
    }
    const FilterVsOptimum vs = compare_to_optimum(view.prefix.graph, run, view.optimum);
    EXPECT_LT(vs.position_max, 1e-7) << "step " << view.prefix.steps;
    EXPECT_LT(vs.rotation_max_rad, 1e-7) << "step " << view.prefix.steps;
    ++compared;
  };
  const OnlineResult result = run_online(g, estimators, options);
  EXPECT_EQ(compared, options.checkpoints.size());
  for (const OnlineRow& row : result.rows) EXPECT_EQ(row.minimum, "same") << row.step;
}

std::string data(const std::string& relative) {
  return std::string(SMAP_DATA_DIR) + "/" + relative;
}
bool have(const std::string& relative) { return std::ifstream(data(relative)).good(); }

TEST(Online, IncrementalIsAFreshBatchSolveOfEveryPrefixOnIntel943) {
  if (!have("2d/intel_943.g2o")) GTEST_SKIP() << "datasets/data/2d/intel_943.g2o is absent";
  expect_incremental_is_the_prefix_optimum(datasets::read_graph(data("2d/intel_943.g2o")), 8);
}

TEST(Online, IncrementalIsAFreshBatchSolveOfEveryPrefixOnTinyGrid3D) {
  if (!have("3d/tinyGrid3D.g2o")) GTEST_SKIP() << "datasets/data/3d/tinyGrid3D.g2o is absent";
  expect_incremental_is_the_prefix_optimum(datasets::read_graph(data("3d/tinyGrid3D.g2o")), 8);
}

TEST(Online, IncrementalIsAFreshBatchSolveAtEveryStepOfASimulatedWorld) {
  datasets::SimulationOptions sim = datasets::default_options(datasets::World::kManhattan);
  sim.poses = 60;
  const Graph g = datasets::simulate(sim).graph;
  expect_incremental_is_the_prefix_optimum(g, datasets::arrival_steps(g).size());
}

// The last checkpoint is the last step: the figures of the offline report (runner + metrics).
TEST(Online, TheLastCheckpointIsTheOfflineReport) {
  datasets::SimulationOptions sim = datasets::default_options(datasets::World::kLandmarks);
  sim.poses = 80;
  const Graph g = datasets::simulate(sim).graph;
  RunOptions offline;
  offline.batch.initial_guess = batch_ls::InitialGuess::kChordal;  // as a 2-D prefix's reference
  const SolverRun batch = run_solver(g, SolverName::kBatch, offline);
  const auto estimators = every_estimator(g);
  OnlineOptions options;
  const std::size_t steps = datasets::arrival_steps(g).size();
  options.checkpoints = datasets::checkpoints_evenly(steps, 4);
  const OnlineResult result = run_online(g, estimators, options);
  ASSERT_EQ(result.rows.size(), 4 * estimators.size());
  // The filters and the fixed-lag smoothers (every_estimator's first five) run offline too.
  for (std::size_t j = 0; j < 5; ++j) {
    const SolverName name = parse_solver(estimators[j]->name());
    const SolverRun filter = run_solver(g, name, offline);
    const FilterVsOptimum vs = compare_to_optimum(g, filter, batch);
    const OnlineRow& row = result.rows[3 * estimators.size() + j];
    EXPECT_EQ(row.step, steps);
    EXPECT_EQ(row.edges, g.num_edges());
    EXPECT_EQ(row.solver, estimators[j]->name());
    EXPECT_DOUBLE_EQ(row.objective, score_run(g, filter).objective) << row.solver;
    EXPECT_DOUBLE_EQ(row.objective_ratio, vs.objective_ratio) << row.solver;
    EXPECT_DOUBLE_EQ(row.position_rmse, vs.position_rmse) << row.solver;
    EXPECT_DOUBLE_EQ(row.rotation_rmse_rad, vs.rotation_rmse_rad) << row.solver;
    EXPECT_DOUBLE_EQ(row.nees_mean, vs.nees_mean) << row.solver;
    EXPECT_DOUBLE_EQ(row.optimum_objective, datasets::chi2(g, batch.estimate));
  }
  // Costs only grow.
  for (std::size_t j = 0; j < estimators.size(); ++j) {
    for (std::size_t k = 1; k < 4; ++k) {
      EXPECT_GE(result.rows[k * estimators.size() + j].cumulative_cpu_s,
                result.rows[(k - 1) * estimators.size() + j].cumulative_cpu_s);
    }
  }
}

TEST(Online, SlamModeIsScoredOnTheNodesAndEdgesItKeeps) {
  datasets::SimulationOptions sim = datasets::default_options(datasets::World::kLandmarks);
  sim.poses = 40;
  const Graph g = datasets::simulate(sim).graph;
  std::vector<std::unique_ptr<OnlineEstimator>> estimators;
  stochastic_map::DriverOptions slam;
  slam.mode = stochastic_map::Mode::kSlam;
  estimators.push_back(make_filter_estimator(g, "ekf", slam));
  OnlineOptions options;
  options.checkpoints = datasets::checkpoints_evenly(datasets::arrival_steps(g).size(), 3);
  const OnlineResult result = run_online(g, estimators, options);
  const OnlineRow& last = result.rows.back();
  const SolverRun offline = run_solver(g, SolverName::kEkf, [] {
    RunOptions o;
    o.filter.mode = stochastic_map::Mode::kSlam;
    return o;
  }());
  const RunScore score = score_run(g, offline);
  EXPECT_LT(last.objective_edges, g.num_edges());
  EXPECT_EQ(last.objective_edges, score.objective_edges);
  EXPECT_DOUBLE_EQ(last.objective, score.objective);
}

TEST(Online, BadCheckpointsAreRefused) {
  const Graph g = tree2d();
  const auto estimators = every_estimator(g);
  OnlineOptions options;
  options.checkpoints = {3, 3};
  EXPECT_THROW(run_online(g, estimators, options), std::invalid_argument);
  options.checkpoints = {0};
  EXPECT_THROW(run_online(g, estimators, options), std::invalid_argument);
  options.checkpoints = {datasets::arrival_steps(g).size() + 1};
  EXPECT_THROW(run_online(g, estimators, options), std::invalid_argument);
}

TEST(Online, CancelStopsBetweenCheckpoints) {
  const Graph g = tree2d();
  const auto estimators = every_estimator(g);
  OnlineOptions options;
  options.checkpoints = all_steps(g);
  int polls = 0;
  options.cancel = [&] { return ++polls > 3; };
  EXPECT_THROW(run_online(g, estimators, options), OnlineCancelled);
}

TEST(Online, ProgressCountsCheckpointsAndEstimatesTheTimeLeft) {
  const Graph g = tree2d();
  const auto estimators = every_estimator(g);
  OnlineOptions options;
  options.checkpoints = {2, 5, 9};
  std::vector<OnlineProgress> seen;
  options.progress = [&](const OnlineProgress& p) { seen.push_back(p); };
  run_online(g, estimators, options);
  ASSERT_EQ(seen.size(), 3u);
  EXPECT_EQ(seen[1].checkpoint, 2u);
  EXPECT_EQ(seen[1].step, 5u);
  EXPECT_EQ(seen[1].steps, datasets::arrival_steps(g).size());
  EXPECT_TRUE(std::isnan(seen[0].remaining_s));
  EXPECT_GE(seen[1].remaining_s, 0.0);
  EXPECT_EQ(seen[2].remaining_s, 0.0);
}

TEST(OnlineReport, MinimumIsClassifiedAgainstThePrefixOptimum) {
  EXPECT_EQ(classify_minimum(10.0, 10.0 + 1e-6, 5, 1e-6), "same");
  EXPECT_EQ(classify_minimum(10.1, 10.0, 5, 1e-6), "higher");
  EXPECT_EQ(classify_minimum(9.9, 10.0, 5, 1e-6), "lower");
  EXPECT_EQ(classify_minimum(1e-20, 1e-15, 5, 1e-6), "same");  // both zero to round-off
}

TEST(OnlineReport, JsonAndCsvCarryEveryFieldWithNullForTheExactRatio) {
  OnlineRow row;
  row.step = 7;
  row.edges = 6;
  row.solver = "ekf";
  row.objective = 1e-22;
  row.objective_edges = 6;
  row.optimum_objective = 0.0;
  row.position_rmse = 0.5;
  row.cumulative_wall_s = 0.25;
  row.cumulative_cpu_s = 0.5;
  const nlohmann::ordered_json j = online_to_json({row});
  ASSERT_EQ(j.size(), 1u);
  for (const char* key :
       {"step", "edges", "solver", "objective", "objective_ratio", "position_rmse",
        "rotation_rmse_rad", "nees_mean", "cumulative_wall_s", "cumulative_cpu_s"}) {
    EXPECT_TRUE(j[0].contains(key)) << key;
  }
  EXPECT_TRUE(j[0]["objective_ratio"].is_null());
  EXPECT_TRUE(j[0]["minimum"].is_null());
  EXPECT_EQ(j[0]["step"], 7);
  const std::string csv = format_online_csv({row});
  EXPECT_EQ(csv.substr(0, csv.find('\n')),
            "step,edges,solver,objective,objective_ratio,position_rmse,rotation_rmse_rad,"
            "nees_mean,cumulative_wall_s,cumulative_cpu_s,optimum_objective,objective_edges,"
            "minimum");
  EXPECT_NE(csv.find("\n7,6,ekf,1e-22,,0.5,,,0.25,0.5,0,6,\n"), std::string::npos) << csv;
  ComparisonReport report;
  report.online = {row};
  EXPECT_EQ(to_json(report)["online"], j);
  EXPECT_FALSE(to_json(ComparisonReport{}).contains("online"));
}

}  // namespace
}  // namespace smap::compare
