// The fixed-lag smoother against independent references: the batch optimum and marginals of
// the same prefix graph (solve.h, covariance.h), closed-form composition on trees, and an
// explicit model of which edges a window of L poses can still apply.
#include "smap/batch_ls/fixed_lag.h"

#include <gtest/gtest.h>

#include <Eigen/Eigenvalues>
#include <cmath>
#include <deque>
#include <map>
#include <random>
#include <set>
#include <string>
#include <vector>

#include "smap/batch_ls/solve.h"
#include "smap/datasets/objective.h"
#include "smap/geometry/point2.h"
#include "smap/geometry/pose2.h"
#include "smap/geometry/pose3.h"
#include "test_graphs.h"

namespace smap::batch_ls {
namespace {

namespace g = smap::geometry;
using datasets::Edge;
using datasets::EdgeKind;
using datasets::Graph;
using datasets::Node;
using datasets::NodeKind;

double max_abs(const Eigen::MatrixXd& m) { return m.size() == 0 ? 0.0 : m.cwiseAbs().maxCoeff(); }

// --- A graph written in arrival order --------------------------------------------------
//
// Poses 0..n−1, each created by odometry from the previous one, loop closures to poses 2..6
// back, and a landmark after every third pose, created by that pose and seen again by the
// next two. Every node is followed by the edges that arrive with it, its creator first, so
// the driver's steps are: the root, then one step per edge in file order.
struct WindowGraph {
  Graph graph;
  std::vector<bool> is_landmark_edge;
};

// quadratic: every pose and landmark at the origin with measured translation 0 and an
// isotropic translation information without cross terms. Then J of the translation rows is
// R(z_φ)ᵀR(φ_i)ᵀ[−I I] (∂/∂φ vanishes at t_i = t_j) and JᵀΩJ does not depend on the headings:
// the objective on the iterates is an exact quadratic — a linear-Gaussian problem in which
// marginalisation is exact — while the headings carry noise. Otherwise: a random walk with
// correlated information and noise-free measurements, so every linearisation point is the
// truth, the optimum of every prefix.
WindowGraph window_graph(int poses, unsigned seed, bool quadratic) {
  std::mt19937 rng(seed);
  std::normal_distribution<double> noise(0.0, 1.0);
  std::uniform_real_distribution<double> turn(-0.5, 0.5);
  std::uniform_real_distribution<double> weight(50.0, 400.0);
  WindowGraph out;
  Graph& graph = out.graph;
  std::vector<g::Pose2d> truth;
  std::vector<g::Point2d> landmark_truth;
  std::vector<datasets::NodeId> landmark_id;
  std::vector<int> landmark_pose;
  const auto information = [&](int rows) {
    if (!quadratic) return testing::random_information(rows, 0.1, true, rng);
    Eigen::MatrixXd W = Eigen::MatrixXd::Zero(rows, rows);
    const double s = weight(rng);
    W(0, 0) = W(1, 1) = s;
    if (rows == 3) W(2, 2) = weight(rng);
    return W;
  };
  const auto add_pose_edge = [&](int i, int j) {
    Edge e;
    e.kind = EdgeKind::kRelativePose2;
    e.nodes = {i, j};
    g::Pose2d z = g::tail_to_tail(truth[i], truth[j]);
    if (quadratic) z = g::Pose2d(0.0, 0.0, g::wrap_angle(z(2) + 0.05 * noise(rng)));
    e.z = z;
    e.information = information(3);
    graph.add_edge(e);
    out.is_landmark_edge.push_back(false);
  };
  const auto add_point_edge = [&](int i, std::size_t l) {
    Edge e;
    e.kind = EdgeKind::kPosePoint2;
    e.nodes = {i, landmark_id[l]};
    e.z = quadratic ? g::Point2d(0.0, 0.0) : g::transform_to(truth[i], landmark_truth[l]);
    e.information = information(2);
    graph.add_edge(e);
    out.is_landmark_edge.push_back(true);
  };
  std::uniform_real_distribution<double> u(0.0, 1.0);
  datasets::NodeId next_landmark = 1000;
  for (int j = 0; j < poses; ++j) {
    if (j == 0) {
      truth.emplace_back(0.0, 0.0, quadratic ? 0.1 : 0.4);
    } else {
      const g::Pose2d step = quadratic ? g::Pose2d(0.0, 0.0, 0.2 * turn(rng))
                                       : g::Pose2d(1.0, 0.2 * turn(rng), turn(rng));
      truth.push_back(g::compose(truth.back(), step));
    }
    Node n;
    n.id = j;
    n.kind = NodeKind::kPose2;
    n.value = truth[j] + g::Pose2d(0.3, -0.2, 0.1);  // the smoother places it by composition
    graph.add_node(n);
    if (j == 0) continue;
    add_pose_edge(j - 1, j);
    for (int back = 2; back <= 6 && back <= j; ++back) {
      if (u(rng) < 0.3) add_pose_edge(j - back, j);
    }
    for (std::size_t l = 0; l < landmark_id.size(); ++l) {
      if (j - landmark_pose[l] == 1 || j - landmark_pose[l] == 2) add_point_edge(j, l);
    }
    if (j % 3 == 0) {
      landmark_truth.push_back(quadratic ? g::Point2d(0.0, 0.0)
                                         : g::transform_from(truth[j], g::Point2d(1.5, 2.0)));
      landmark_id.push_back(next_landmark++);
      landmark_pose.push_back(j);
      Node l;
      l.id = landmark_id.back();
      l.kind = NodeKind::kPoint2;
      l.value = landmark_truth.back() + g::Point2d(0.5, 0.5);
      graph.add_node(l);
      add_point_edge(j, landmark_id.size() - 1);
    }
  }
  return out;
}

// Which edges a window of the last `lag` poses applies (the rule of fixed_lag.h, written out
// on its own): a pose's creation pushes it and drops the oldest pose beyond the lag; a
// landmark goes with the last window pose that applied an observation of it; an edge on a
// node gone is skipped. Edges in file order, which is the arrival order of window_graph.
std::vector<bool> applied_edges(const Graph& graph, std::size_t lag) {
  std::vector<bool> applied(graph.num_edges(), false);
  std::deque<datasets::NodeId> window;
  std::set<datasets::NodeId> gone;
  std::set<datasets::NodeId> created{graph.nodes()[0].id};
  std::map<datasets::NodeId, std::set<datasets::NodeId>> observers;  // landmark → poses
  for (std::size_t e = 0; e < graph.num_edges(); ++e) {
    const Edge& edge = graph.edges()[e];
    const datasets::NodeId a = edge.nodes[0];
    const datasets::NodeId b = edge.nodes[1];
    if (window.empty()) window.push_back(graph.nodes()[0].id);
    const bool creates = created.insert(b).second;
    bool ok = gone.count(a) == 0 && gone.count(b) == 0;
    applied[e] = ok;
    if (ok && edge.kind == EdgeKind::kPosePoint2) observers[b].insert(a);
    if (creates && edge.kind == EdgeKind::kRelativePose2) {
      window.push_back(b);
      if (window.size() > lag) {
        const datasets::NodeId leaving = window.front();
        window.pop_front();
        gone.insert(leaving);
        for (auto& [l, poses] : observers) {
          if (gone.count(l) != 0) continue;
          bool seen = false;
          for (const datasets::NodeId p : poses) seen = seen || gone.count(p) == 0;
          if (!seen) gone.insert(l);
        }
      }
    }
  }
  return applied;
}

// The graph after `edges` edges (the first nodes up to the last one those edges touch),
// keeping only the edges in `keep`.
Graph prefix_graph(const Graph& graph, std::size_t edges, const std::vector<bool>& keep) {
  std::size_t last = 0;
  for (std::size_t e = 0; e < edges; ++e) {
    for (const datasets::NodeId id : graph.edges()[e].nodes)
      last = std::max(last, graph.index_of(id));
  }
  Graph out;
  for (std::size_t i = 0; i <= last; ++i) out.add_node(graph.nodes()[i]);
  for (std::size_t e = 0; e < edges; ++e) {
    if (keep[e]) out.add_edge(graph.edges()[e]);
  }
  return out;
}

BatchOptions tight_batch() {
  BatchOptions o;
  o.initial_guess = InitialGuess::kOdometry;
  o.function_tolerance = 1e-16;
  o.tail_tolerance = 0;
  o.gradient_tolerance = 1e-16;
  o.parameter_tolerance = 1e-16;
  o.max_iterations = 200;
  o.trace_chi2 = false;
  return o;
}

FixedLagOptions tight_smoother(std::size_t lag) {
  FixedLagOptions o;
  o.lag = lag;
  o.iterations_per_step = 100;
  o.function_tolerance = 1e-16;
  o.gradient_tolerance = 1e-16;
  o.parameter_tolerance = 1e-16;
  return o;
}

// After every step, every window node's estimate and marginal covariance equal the batch
// optimum and marginal of the prefix graph of the edges the window applied.
void expect_window_is_prefix_marginal(const WindowGraph& w, std::size_t lag, double tolerance) {
  const Graph& graph = w.graph;
  const std::vector<bool> applied = applied_edges(graph, lag);
  FixedLagSmoother smoother(graph, tight_smoother(lag));
  ASSERT_EQ(smoother.num_steps(), graph.num_edges() + 1);  // the root, then one per edge
  std::size_t skipped = 0;
  for (std::size_t t = 1; t <= smoother.num_steps(); ++t) {
    smoother.advance(t);
    const std::size_t edges = t - 1;
    if (edges > 0 && !applied[edges - 1]) ++skipped;
    ASSERT_EQ(smoother.stats().skipped_edges, skipped) << "step " << t;
    if (edges == 0) continue;
    const Graph prefix = prefix_graph(graph, edges, applied);
    const BatchResult batch = solve(prefix, tight_batch());
    CovarianceOptions c;
    std::vector<std::size_t> window;
    for (std::size_t i = 0; i < prefix.num_nodes(); ++i) {
      if (smoother.in_window(i) && !prefix.incidence()[i].empty()) {
        window.push_back(i);
        c.nodes.push_back(prefix.nodes()[i].id);
      }
    }
    const MarginalCovariances reference =
        marginal_covariances(prefix, batch.estimate, tight_batch(), c);
    const datasets::Estimate x = smoother.estimate();
    for (std::size_t k = 0; k < window.size(); ++k) {
      const std::size_t i = window[k];
      const datasets::NodeValue d = x[i] - batch.estimate[i];
      EXPECT_LE(d.cwiseAbs().maxCoeff(), 1e-7) << "lag " << lag << " step " << t << " node " << i;
      const std::optional<Eigen::MatrixXd> cov = smoother.covariance(i);
      ASSERT_TRUE(cov.has_value()) << "node " << i;
      EXPECT_LE(max_abs(*cov - reference.blocks[k]), tolerance)
          << "lag " << lag << " step " << t << " node " << i << "\n"
          << *cov << "\nbatch\n"
          << reference.blocks[k];
    }
  }
}

TEST(FixedLag, OnALinearGaussianGraphTheWindowMarginalIsTheBatchMarginalOfThePrefix) {
  const WindowGraph w = window_graph(18, 3, /*quadratic=*/true);
  for (const std::size_t lag :
       {std::size_t{1}, std::size_t{2}, std::size_t{3}, std::size_t{5}, kUnlimitedLag}) {
    SCOPED_TRACE("lag " + std::to_string(lag));
    expect_window_is_prefix_marginal(w, lag, 1e-9);
  }
}

TEST(FixedLag, OnALinearGaussianGraphMarginalisingAwayFromTheOptimumIsStillExact) {
  // One iteration per step leaves each window short of its optimum when its oldest pose
  // leaves; the quadratic's Schur complement (gradient included) is exact at any point, so
  // solving the final window to convergence gives the batch optimum of the applied edges.
  const WindowGraph w = window_graph(18, 9, /*quadratic=*/true);
  for (const std::size_t lag : {std::size_t{2}, std::size_t{3}}) {
    FixedLagOptions o = tight_smoother(lag);
    o.iterations_per_step = 1;
    FixedLagSmoother smoother(w.graph, o);
    smoother.advance(smoother.num_steps());
    EXPECT_GT(smoother.stats().unconverged_solves, 0u) << "every window converged: no test";
    smoother.solve(100);
    const Graph applied = prefix_graph(w.graph, w.graph.num_edges(), applied_edges(w.graph, lag));
    const BatchResult batch = solve(applied, tight_batch());
    const datasets::Estimate x = smoother.estimate();
    for (std::size_t i = 0; i < w.graph.num_nodes(); ++i) {
      if (!smoother.in_window(i)) continue;
      EXPECT_LE((x[i] - batch.estimate[i]).cwiseAbs().maxCoeff(), 1e-7)
          << "lag " << lag << " node " << i;
    }
  }
}

TEST(FixedLag, AtAZeroResidualGraphTheWindowMarginalIsTheBatchMarginalOfThePrefix) {
  // Correlated information and a nonlinear model, but every linearisation point (the
  // smoother's, frozen in its priors, and the batch's) is the truth.
  const WindowGraph w = window_graph(15, 5, /*quadratic=*/false);
  for (const std::size_t lag : {std::size_t{1}, std::size_t{2}, std::size_t{4}, kUnlimitedLag}) {
    SCOPED_TRACE("lag " + std::to_string(lag));
    expect_window_is_prefix_marginal(w, lag, 1e-9);
  }
}

TEST(FixedLag, ALagOfAtLeastEveryPoseIsTheBatchOptimum) {
  testing::Simulation s;
  s.poses = 25;
  s.loops = 8;
  s.landmarks = 6;
  s.noise = 0.05;
  const testing::SimulatedGraph sim = testing::simulate(s);
  BatchOptions batch = tight_batch();
  batch.function_tolerance = 1e-12;
  batch.gradient_tolerance = 1e-12;
  batch.parameter_tolerance = 1e-12;
  const BatchResult optimum = solve(sim.graph, batch);
  ASSERT_TRUE(optimum.converged);
  for (const std::size_t lag : {std::size_t{25}, kUnlimitedLag}) {
    const FixedLagResult r = run_fixed_lag(sim.graph, tight_smoother(lag));
    EXPECT_EQ(r.stats.skipped_edges, 0u);
    EXPECT_EQ(r.stats.marginalised_poses, 0u);
    const double chi2 = datasets::chi2(sim.graph, r.estimate);
    EXPECT_NEAR(chi2, optimum.final_chi2, 1e-9 * optimum.final_chi2) << "lag " << lag;
    for (std::size_t i = 0; i < sim.graph.num_nodes(); ++i) {
      EXPECT_LE((r.estimate[i] - optimum.estimate[i]).cwiseAbs().maxCoeff(), 1e-6) << "node " << i;
    }
    // Its covariances are the batch marginals at the optimum.
    const MarginalCovariances m = marginal_covariances(sim.graph, optimum.estimate, batch);
    for (std::size_t k = 0; k < m.nodes.size(); ++k) {
      const std::size_t i = sim.graph.index_of(m.nodes[k]);
      EXPECT_LE(max_abs(r.covariances[i] - m.blocks[k]), 1e-6 * (1.0 + max_abs(m.blocks[k])))
          << "node " << i;
    }
  }
}

TEST(FixedLag, OnATreeEveryLagGivesTheComposedEstimate) {
  // Odometry and one sighting per landmark: composition zeroes every residual.
  Graph graph;
  std::mt19937 rng(4);
  std::uniform_real_distribution<double> u(-0.8, 0.8);
  std::vector<g::Pose2d> composed{g::Pose2d(1.0, 2.0, 3.0)};
  std::vector<g::Point2d> points;
  graph.add_node(Node{0, NodeKind::kPose2, composed[0], false, 0});
  for (int j = 1; j < 12; ++j) {
    const g::Pose2d z(1.0 + 0.2 * u(rng), 0.3 * u(rng), u(rng));
    composed.push_back(g::compose(composed.back(), z));
    graph.add_node(Node{j, NodeKind::kPose2, g::Pose2d(0.0, 0.0, 0.0), false, 0});
    graph.add_edge(Edge{EdgeKind::kRelativePose2, {j - 1, j}, z, Eigen::Matrix3d::Identity() * 50});
    if (j % 2 == 0) {
      const g::Point2d zl(2.0 * u(rng), 2.0 * u(rng));
      points.push_back(g::transform_from(composed.back(), zl));
      graph.add_node(Node{100 + j, NodeKind::kPoint2, g::Point2d(0.0, 0.0), false, 0});
      graph.add_edge(
          Edge{EdgeKind::kPosePoint2, {j, 100 + j}, zl, Eigen::Matrix2d::Identity() * 20});
    }
  }
  for (const std::size_t lag :
       {std::size_t{1}, std::size_t{2}, std::size_t{5}, std::size_t{12}, kUnlimitedLag}) {
    const FixedLagResult r = run_fixed_lag(graph, tight_smoother(lag));
    EXPECT_EQ(r.stats.skipped_edges, 0u);
    EXPECT_LE(datasets::chi2(graph, r.estimate), 1e-18) << "lag " << lag;
    std::size_t p = 0;
    for (int j = 0; j < 12; ++j) {
      const datasets::NodeValue& x = r.estimate[graph.index_of(j)];
      EXPECT_LE((x.head<2>() - composed[j].head<2>()).cwiseAbs().maxCoeff(), 1e-12);
      EXPECT_NEAR(g::wrap_angle(x(2) - composed[j](2)), 0.0, 1e-12);
      if (j % 2 == 0 && j > 0) {
        EXPECT_LE((r.estimate[graph.index_of(100 + j)] - points[p++]).cwiseAbs().maxCoeff(), 1e-12);
      }
    }
  }
}

TEST(FixedLag, OnA3dTreeEveryLagGivesTheComposedEstimate) {
  Graph graph;
  std::mt19937 rng(8);
  std::uniform_real_distribution<double> u(-0.6, 0.6);
  g::Pose3d start;
  start.t = g::Vec3<double>(1.0, 2.0, 3.0);
  std::vector<g::Pose3d> composed{start};
  graph.add_node(Node{0, NodeKind::kPose3, g::to_vector(start), false, 0});
  for (int j = 1; j < 10; ++j) {
    g::Pose3d z;
    z.q = g::so3_exp(g::Vec3<double>(u(rng), u(rng), u(rng)));
    z.t = g::Vec3<double>(1.0, u(rng), u(rng));
    composed.push_back(g::compose(composed.back(), z));
    graph.add_node(Node{j, NodeKind::kPose3, g::to_vector(start), false, 0});
    Eigen::MatrixXd W = testing::random_information(6, 0.1, true, rng);
    graph.add_edge(Edge{EdgeKind::kRelativePose3, {j - 1, j}, g::to_vector(z), W});
  }
  for (const std::size_t lag : {std::size_t{1}, std::size_t{3}, kUnlimitedLag}) {
    const FixedLagResult r = run_fixed_lag(graph, tight_smoother(lag));
    EXPECT_LE(datasets::chi2(graph, r.estimate), 1e-18) << "lag " << lag;
    for (int j = 0; j < 10; ++j) {
      const g::Pose3d x = g::from_vector(g::Vec7<double>(r.estimate[graph.index_of(j)]));
      EXPECT_LE((x.t - composed[j].t).cwiseAbs().maxCoeff(), 1e-10) << "lag " << lag;
      EXPECT_LE((x.rotation() - composed[j].rotation()).cwiseAbs().maxCoeff(), 1e-10)
          << "lag " << lag;
    }
  }
}

// A chain of 10 poses with one loop closure from the last pose back to the first.
Graph chain_with_loop() {
  Graph graph;
  std::vector<g::Pose2d> truth{g::Pose2d(0.0, 0.0, 0.0)};
  graph.add_node(Node{0, NodeKind::kPose2, truth[0], false, 0});
  for (int j = 1; j < 10; ++j) {
    const g::Pose2d z(1.0, 0.1, 0.6);
    truth.push_back(g::compose(truth.back(), z));
    graph.add_node(Node{j, NodeKind::kPose2, truth[j], false, 0});
    graph.add_edge(Edge{EdgeKind::kRelativePose2, {j - 1, j}, z, Eigen::Matrix3d::Identity() * 10});
  }
  const g::Pose2d loop = g::tail_to_tail(truth[9], truth[0]) + g::Pose2d(0.2, -0.1, 0.05);
  graph.add_edge(Edge{EdgeKind::kRelativePose2, {9, 0}, loop, Eigen::Matrix3d::Identity() * 10});
  return graph;
}

TEST(FixedLag, ALoopClosureOntoAMarginalisedPoseIsSkippedAndCounted) {
  const Graph graph = chain_with_loop();
  const FixedLagResult short_window = run_fixed_lag(graph, tight_smoother(3));
  EXPECT_EQ(short_window.stats.skipped_edges, 1u);
  EXPECT_EQ(short_window.stats.marginalised_poses, 7u);
  // Not applied: the estimate is the composed odometry, all of the loop's error left in it.
  EXPECT_DOUBLE_EQ(datasets::chi2(graph, short_window.estimate),
                   datasets::edge_chi2(graph, graph.values(), graph.num_edges() - 1));
  const FixedLagResult full_window = run_fixed_lag(graph, tight_smoother(10));
  EXPECT_EQ(full_window.stats.skipped_edges, 0u);
  EXPECT_LT(datasets::chi2(graph, full_window.estimate),
            0.5 * datasets::chi2(graph, short_window.estimate));
}

TEST(FixedLag, AnEigenvalueFloorRaisesAndReportsEveryEigenvalueBelowIt) {
  std::mt19937 rng(2);
  const Eigen::MatrixXd A = testing::random_information(4, 1.0, true, rng);
  const Eigen::MatrixXd V = Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd>(A).eigenvectors();
  const Eigen::Vector4d lambda(-0.5, 1e-20, 2.0, 5.0);
  const Eigen::MatrixXd H = V * lambda.asDiagonal() * V.transpose();
  const EigenvalueFloor f = floor_eigenvalues(H, 1e-3);
  EXPECT_EQ(f.raised, 2u);
  EXPECT_NEAR(f.min_ratio, -0.1, 1e-12);
  const Eigen::Vector4d expected(5e-3, 5e-3, 2.0, 5.0);
  Eigen::VectorXd got = Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd>(f.information).eigenvalues();
  EXPECT_LE((got - expected).cwiseAbs().maxCoeff(), 1e-12);
  // The eigenvectors are kept, and the square roots are consistent.
  EXPECT_LE(max_abs(f.information * V.col(3) - 5.0 * V.col(3)), 1e-12);
  EXPECT_LE(max_abs(f.sqrt_information.transpose() * f.sqrt_information - f.information), 1e-12);
  EXPECT_LE(
      max_abs(f.sqrt_information.transpose() * f.inverse_sqrt - Eigen::MatrixXd::Identity(4, 4)),
      1e-12);
  // A positive-definite matrix above the floor is left as it is.
  const EigenvalueFloor none = floor_eigenvalues(A, 1e-6);
  EXPECT_EQ(none.raised, 0u);
  EXPECT_LE(max_abs(none.information - A), 1e-9 * max_abs(A));
  EXPECT_THROW(floor_eigenvalues(-A, 1e-6), std::invalid_argument);
}

TEST(FixedLag, APriorBelowTheEigenvalueFloorIsRepairedAndReported) {
  // Information 1e6 on headings, 1 on translations: the marginal priors span six orders of
  // magnitude, below a floor of 1e-3·λ_max, and each is raised to it and counted.
  WindowGraph w = window_graph(12, 7, /*quadratic=*/false);
  for (std::size_t e = 0; e < w.graph.num_edges(); ++e) {
    Edge& edge = w.graph.mutable_edge(e);
    if (edge.kind == EdgeKind::kRelativePose2)
      edge.information = Eigen::Vector3d(1, 1, 1e6).asDiagonal();
  }
  FixedLagOptions o = tight_smoother(2);
  FixedLagSmoother plain(w.graph, o);
  plain.advance(plain.num_steps());
  EXPECT_EQ(plain.stats().repaired_priors, 0u);
  EXPECT_LT(plain.stats().min_prior_eigenvalue_ratio, 1e-3);
  o.prior_eigenvalue_floor = 1e-3;
  FixedLagSmoother floored(w.graph, o);
  floored.advance(floored.num_steps());
  EXPECT_GT(floored.stats().repaired_priors, 0u);
  EXPECT_GE(floored.stats().raised_eigenvalues, floored.stats().repaired_priors);
  for (const MarginalPrior& p : floored.priors()) {
    const Eigen::VectorXd lambda =
        Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd>(p.information).eigenvalues();
    EXPECT_GE(lambda.minCoeff(), (1e-3 - 1e-9) * lambda.maxCoeff());
  }
}

TEST(FixedLag, RefusesALagOfZeroAndAStepBeyondTheEnd) {
  const Graph graph = chain_with_loop();
  FixedLagOptions o;
  o.lag = 0;
  try {
    FixedLagSmoother s(graph, o);
    FAIL() << "lag 0 accepted";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("lag must be at least 1"), std::string::npos) << e.what();
  }
  o.lag = 2;
  FixedLagSmoother s(graph, o);
  EXPECT_THROW(s.advance(s.num_steps() + 1), std::invalid_argument);
}

TEST(FixedLag, CancelStopsBeforeTheNextStep) {
  const Graph graph = chain_with_loop();
  FixedLagOptions o;
  int polls = 0;
  o.cancel = [&polls] { return ++polls > 4; };
  FixedLagSmoother s(graph, o);
  EXPECT_THROW(s.advance(s.num_steps()), Cancelled);
  EXPECT_EQ(s.steps_done(), 4u);
}

// Every shared 2-D and 3-D dataset, the first steps of a run with a short window: no failure,
// a finite estimate, every edge either applied, skipped or still to come.
class FixedLagOnDataset : public ::testing::TestWithParam<const char*> {};

TEST_P(FixedLagOnDataset, RunsItsFirstStepsWithoutAFailure) {
  if (!testing::have_dataset(GetParam())) GTEST_SKIP() << GetParam() << " not in " << SMAP_DATA_DIR;
  const Graph& graph = testing::dataset(GetParam());
  FixedLagOptions o;
  o.lag = 10;
  o.iterations_per_step = 3;
  FixedLagSmoother s(graph, o);
  const std::size_t steps = std::min<std::size_t>(s.num_steps(), 1500);
  s.advance(steps);
  EXPECT_EQ(s.steps_done(), steps);
  for (const datasets::NodeValue& v : s.estimate()) ASSERT_TRUE(v.allFinite());
  EXPECT_LE(s.stats().skipped_edges, steps);
  EXPECT_EQ(s.stats().singular_marginalisations, 0u);
}

INSTANTIATE_TEST_SUITE_P(
    SharedDatasets, FixedLagOnDataset,
    ::testing::Values("2d/intel.g2o", "2d/input_INTEL_g2o.g2o", "2d/intel_943.g2o",
                      "2d/input_MITb_g2o.g2o", "2d/killian.g2o", "2d/input_M3500_g2o.g2o",
                      "2d/input_M3500b_g2o.g2o", "2d/M3500a.graph", "2d/M3500b.graph",
                      "2d/M3500c.graph", "2d/manhattanOlson3500.g2o", "2d/manhattan.g2o",
                      "2d/FR079_P_toro.graph", "2d/FRH_P_toro.graph", "2d/city10000.g2o",
                      "2d/ais2klinik.g2o", "3d/tinyGrid3D.g2o", "3d/smallGrid3D.g2o",
                      "3d/sphere2500.g2o", "3d/sphere2500a.g2o", "3d/sphere_bignoise_vertex3.g2o",
                      "3d/parking-garage.g2o"),
    [](const auto& info) { return testing::test_name(info.param); });

}  // namespace
}  // namespace smap::batch_ls
