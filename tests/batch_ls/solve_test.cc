#include "smap/batch_ls/solve.h"

#include <gtest/gtest.h>

#include <Eigen/Dense>
#include <cmath>
#include <string>
#include <vector>

#include "smap/batch_ls/initialization.h"
#include "smap/datasets/io.h"
#include "smap/datasets/objective.h"
#include "smap/geometry/angle.h"
#include "smap/geometry/point2.h"
#include "smap/geometry/pose2.h"
#include "smap/geometry/pose3.h"
#include "test_graphs.h"

namespace smap::batch_ls {
namespace {

namespace g = smap::geometry;
using datasets::Graph;

double max_difference(const Graph& graph, const datasets::Estimate& a,
                      const datasets::Estimate& b) {
  double d = 0;
  for (std::size_t i = 0; i < graph.num_nodes(); ++i) {
    datasets::NodeValue diff = a[i] - b[i];
    if (graph.nodes()[i].kind == datasets::NodeKind::kPose2) diff(2) = g::wrap_angle(diff(2));
    d = std::max(d, diff.cwiseAbs().maxCoeff());
  }
  return d;
}

// For tests that compare iterates, not only chi²: a relative cost decrease says little
// about the parameters near the optimum (a step that moves them by ε gains O(ε²)), so
// stop on the gradient alone.
BatchOptions tight() {
  BatchOptions options;
  options.function_tolerance = 0.0;
  options.tail_tolerance = 0.0;
  options.gradient_tolerance = 1e-13;
  options.parameter_tolerance = 1e-15;
  return options;
}

testing::SimulatedGraph loopy_graph(unsigned seed = 1) {
  testing::Simulation s;
  s.poses = 60;
  s.loops = 25;
  s.landmarks = 10;
  s.start_noise = 0.1;
  s.seed = seed;
  return testing::simulate(s);
}

TEST(Solve, LinearProblemOptimumIsTheDenseNormalEquationsSolution) {
  // Poses fixed, points free: every residual (observations R(φ_i)ᵀ(l − t_i) − z, point
  // priors l − z) is linear in the points, so the optimum solves
  //   Σ AᵀΩA l = Σ AᵀΩ c   with r = A l − c,
  // assembled here densely and independently of the solver.
  testing::Simulation s;
  s.poses = 12;
  s.loops = 0;
  s.landmarks = 7;
  s.noise = 0.1;
  testing::SimulatedGraph sim = testing::simulate(s);
  Graph& graph = sim.graph;
  for (std::size_t i = 0; i < graph.num_nodes(); ++i) {
    if (graph.nodes()[i].kind == datasets::NodeKind::kPose2) graph.mutable_node(i).fixed = true;
  }
  std::vector<int> column(graph.num_nodes(), -1);
  int n = 0;
  for (std::size_t i = 0; i < graph.num_nodes(); ++i) {
    if (graph.nodes()[i].kind == datasets::NodeKind::kPoint2) {
      column[i] = n;
      n += 2;
    }
  }
  Eigen::MatrixXd N = Eigen::MatrixXd::Zero(n, n);
  Eigen::VectorXd b = Eigen::VectorXd::Zero(n);
  for (const datasets::Edge& e : graph.edges()) {
    if (e.kind == datasets::EdgeKind::kRelativePose2) continue;  // both ends fixed
    Eigen::Matrix2d A = Eigen::Matrix2d::Identity();
    Eigen::Vector2d c = e.z.head<2>();
    std::size_t point = graph.index_of(e.nodes[0]);
    if (e.kind == datasets::EdgeKind::kPosePoint2) {
      const datasets::NodeValue& pose = graph.node(e.nodes[0]).value;
      A = g::rotation2(pose(2)).transpose();
      c += A * pose.head<2>();
      point = graph.index_of(e.nodes[1]);
    }
    const int k = column[point];
    N.block<2, 2>(k, k) += A.transpose() * e.information * A;
    b.segment<2>(k) += A.transpose() * e.information * c;
  }
  const Eigen::VectorXd l = N.ldlt().solve(b);

  for (const Algorithm algorithm :
       {Algorithm::kLevenbergMarquardt, Algorithm::kGaussNewton, Algorithm::kDogleg}) {
    BatchOptions options = tight();
    options.algorithm = algorithm;
    const BatchResult result = solve(graph, options);
    EXPECT_TRUE(result.converged) << to_string(algorithm) << ": " << result.message;
    double worst = 0;
    for (std::size_t i = 0; i < graph.num_nodes(); ++i) {
      if (column[i] < 0) continue;
      worst = std::max(worst, (result.estimate[i] - l.segment<2>(column[i])).cwiseAbs().maxCoeff());
    }
    // LM's steps are damped, and it stops once a step no longer changes the cost in double
    // precision (|Δcost| = 0 ≤ ftol = 0): 4e-9 from the closed form here with one Ceres
    // thread, against 3e-15 for the undamped steps of Gauss–Newton and dogleg.
    const double bound = algorithm == Algorithm::kLevenbergMarquardt ? 1e-8 : 1e-12;
    EXPECT_LT(worst, bound) << to_string(algorithm) << ": " << result.message;
  }
}

TEST(Solve, WithoutLoopClosuresTheOptimumIsComposedOdometryAtZeroObjective) {
  testing::Simulation s;
  s.poses = 50;
  s.loops = 0;
  s.start_noise = 0.5;
  const testing::SimulatedGraph sim = testing::simulate(s);
  ASSERT_GT(datasets::chi2(sim.graph), 100.0);
  const datasets::Estimate odometry = odometry_guess(sim.graph);
  for (const Algorithm algorithm :
       {Algorithm::kLevenbergMarquardt, Algorithm::kGaussNewton, Algorithm::kDogleg}) {
    BatchOptions options;
    options.algorithm = algorithm;
    const BatchResult result = solve(sim.graph, options);
    EXPECT_TRUE(result.converged) << to_string(algorithm) << ": " << result.message;
    EXPECT_LT(result.final_chi2, 1e-12) << to_string(algorithm);
    EXPECT_LT(max_difference(sim.graph, result.estimate, odometry), 1e-7) << to_string(algorithm);
  }
}

TEST(Solve, In3dWithoutLoopClosuresTheOptimumIsComposedOdometry) {
  testing::Simulation s;
  s.poses = 40;
  s.loops = 0;
  const testing::SimulatedGraph sim = testing::simulate3d(s);
  // A start away from the chain: every pose but the first moved.
  datasets::Estimate start = sim.truth;
  for (std::size_t i = 1; i < start.size(); ++i) {
    g::Pose3d x = g::from_vector(g::Vec7<double>(start[i]));
    x.t += g::Vec3<double>(0.3, -0.2, 0.1);
    x.q = x.q * g::so3_exp(g::Vec3<double>(0.2, 0.1, -0.3));
    start[i] = g::to_vector(x);
  }
  BatchOptions options = tight();
  options.initial_guess = InitialGuess::kGiven;
  options.initial_estimate = start;
  const BatchResult result = solve(sim.graph, options);
  EXPECT_TRUE(result.converged) << result.message;
  EXPECT_GT(result.initial_chi2, 1e3);
  EXPECT_LT(result.final_chi2, 1e-12);
  const datasets::Estimate odometry = odometry_guess(sim.graph);
  for (std::size_t i = 0; i < sim.graph.num_nodes(); ++i) {
    const g::Pose3d a = g::from_vector(g::Vec7<double>(result.estimate[i]));
    const g::Pose3d b = g::from_vector(g::Vec7<double>(odometry[i]));
    EXPECT_LT(g::minus(a, b).norm(), 1e-7) << "pose " << i;
  }
}

TEST(Solve, In3dBothCostFamiliesReachTheSameOptimum) {
  testing::Simulation s;
  s.poses = 50;
  s.loops = 20;
  s.landmarks = 8;
  const testing::SimulatedGraph sim = testing::simulate3d(s);
  BatchOptions options = tight();
  const BatchResult analytic = solve(sim.graph, options);
  options.problem.cost.family = CostFamily::kAutodiff;
  const BatchResult autodiff = solve(sim.graph, options);
  ASSERT_TRUE(analytic.converged) << analytic.message;
  ASSERT_TRUE(autodiff.converged) << autodiff.message;
  EXPECT_LT(analytic.final_chi2, analytic.initial_chi2);
  EXPECT_NEAR(autodiff.final_chi2, analytic.final_chi2, 1e-9 * analytic.final_chi2);
  for (std::size_t i = 0; i < sim.graph.num_nodes(); ++i) {
    const datasets::NodeValue& a = analytic.estimate[i];
    const datasets::NodeValue& b = autodiff.estimate[i];
    if (a.size() == 7) {
      EXPECT_LT(
          g::minus(g::from_vector(g::Vec7<double>(a)), g::from_vector(g::Vec7<double>(b))).norm(),
          1e-8);
    } else {
      EXPECT_LT((a - b).norm(), 1e-8);
    }
  }
}

TEST(Solve, ConvergesAndBothCostFamiliesReachTheSameOptimum) {
  const testing::SimulatedGraph sim = loopy_graph();
  BatchOptions options = tight();
  const BatchResult analytic = solve(sim.graph, options);
  options.problem.cost.family = CostFamily::kAutodiff;
  const BatchResult autodiff = solve(sim.graph, options);
  options.problem.cost.family = CostFamily::kAnalytic;
  options.sparse_library = SparseLibrary::kEigen;
  const BatchResult eigen = solve(sim.graph, options);
  options.sparse_library = SparseLibrary::kSuiteSparse;
  options.problem.pose2_manifold = false;
  const BatchResult plain = solve(sim.graph, options);
  for (const BatchResult* r : {&analytic, &autodiff, &eigen, &plain}) {
    EXPECT_TRUE(r->converged) << r->message;
    EXPECT_EQ(r->termination, "CONVERGENCE");
    EXPECT_LT(r->final_chi2, r->initial_chi2);
    EXPECT_NEAR(r->final_chi2, analytic.final_chi2, 1e-9 * analytic.final_chi2);
    EXPECT_LT(max_difference(sim.graph, r->estimate, analytic.estimate), 1e-8);
    EXPECT_GT(r->residual_jacobian_seconds, 0.0);
  }
  // The optimum is a stationary point of chi²: a finite-difference gradient vanishes.
  const double h = 1e-6;
  for (std::size_t i = 1; i < sim.graph.num_nodes(); i += 7) {
    datasets::Estimate plus = analytic.estimate;
    datasets::Estimate minus = analytic.estimate;
    plus[i](0) += h;
    minus[i](0) -= h;
    EXPECT_LT(
        std::abs(datasets::chi2(sim.graph, plus) - datasets::chi2(sim.graph, minus)) / (2 * h),
        1e-5)
        << "node " << i;
  }
}

TEST(Solve, TraceStartsAtTheInitialChiSquareAndEndsAtTheFinalOne) {
  const testing::SimulatedGraph sim = loopy_graph(2);
  BatchOptions options;
  std::size_t calls = 0;
  options.progress = [&calls](const IterationRecord&) { ++calls; };
  const BatchResult r = solve(sim.graph, options);
  ASSERT_GE(r.trace.size(), 2u);
  EXPECT_EQ(calls, r.trace.size());
  EXPECT_EQ(r.trace.front().iteration, 0);
  EXPECT_NEAR(r.trace.front().chi2, r.initial_chi2, 1e-9 * r.initial_chi2);
  EXPECT_NEAR(r.trace.back().chi2, r.final_chi2, 1e-9 * r.final_chi2);
  EXPECT_EQ(static_cast<int>(r.trace.size()), r.iterations + 1);
  double accepted = r.trace.front().chi2;
  for (const IterationRecord& it : r.trace) {
    EXPECT_NEAR(it.objective, it.chi2, 1e-9 * it.chi2);  // no robust loss, no exact edge
    if (it.iteration > 0 && it.step_accepted) {
      EXPECT_LE(it.chi2, accepted * (1 + 1e-12));
      accepted = it.chi2;
    }
  }
}

TEST(Solve, StoppingAtTheIterationCapIsReportedAsNotConverged) {
  testing::Simulation s;
  s.poses = 80;
  s.loops = 30;
  s.start_noise = 0.3;
  const testing::SimulatedGraph sim = testing::simulate(s);
  BatchOptions options;
  options.max_iterations = 2;
  const BatchResult r = solve(sim.graph, options);
  EXPECT_FALSE(r.converged);
  EXPECT_EQ(r.termination, "NO_CONVERGENCE");
  EXPECT_EQ(r.iterations, 2);
  EXPECT_GT(r.gradient_max_norm, 0.0);
}

TEST(Solve, CancelStopsCeresAfterTheIterationItReturnsTrueIn) {
  testing::Simulation s;
  s.poses = 80;
  s.loops = 30;
  s.start_noise = 0.3;
  const testing::SimulatedGraph sim = testing::simulate(s);
  BatchOptions options;
  int polls = 0;
  options.cancel = [&polls] { return ++polls == 3; };  // after iterations 0, 1, 2
  try {
    solve(sim.graph, options);
    FAIL() << "no exception";
  } catch (const Cancelled& e) {
    EXPECT_EQ(e.iterations(), 2);
    EXPECT_NE(std::string(e.what()).find("cancelled after 2 iterations"), std::string::npos)
        << e.what();
  }
  EXPECT_EQ(polls, 3);
}

TEST(Solve, EveryStartReachesTheSameOptimumOnAnEasyGraph) {
  const testing::SimulatedGraph sim = loopy_graph(3);
  const BatchResult file = solve(sim.graph, tight());
  for (const InitialGuess start :
       {InitialGuess::kOdometry, InitialGuess::kRotationFirst, InitialGuess::kGiven}) {
    BatchOptions options = tight();
    options.initial_guess = start;
    options.initial_estimate = file.estimate;  // used by kGiven only
    const BatchResult r = solve(sim.graph, options);
    EXPECT_TRUE(r.converged) << to_string(start);
    EXPECT_NEAR(r.final_chi2, file.final_chi2, 1e-8 * file.final_chi2) << to_string(start);
    // Both runs end at round-off (|Δcost| = 0, steps of 1e-19); the iterates still differ by
    // ~1e-8, as far as a cost flat to machine precision pins the weakest direction.
    EXPECT_LT(max_difference(sim.graph, r.estimate, file.estimate), 1e-7) << to_string(start);
    if (start == InitialGuess::kGiven) {
      EXPECT_NEAR(r.initial_chi2, file.final_chi2, 1e-12 * file.final_chi2);  // the start used
    }
  }
  BatchOptions bad;
  bad.initial_guess = InitialGuess::kGiven;
  bad.initial_estimate = datasets::Estimate(3);
  EXPECT_THROW(solve(sim.graph, bad), std::invalid_argument);
}

TEST(Solve, HuberDownweightsAnOutlierLoopClosure) {
  testing::Simulation s;
  s.poses = 40;
  s.loops = 10;
  s.noise = 0.02;
  s.sigma = 0.02;
  testing::SimulatedGraph sim = testing::simulate(s);
  // A false loop closure, 3 m and 1 rad off.
  datasets::Edge outlier;
  outlier.nodes = {5, 30};
  outlier.z = g::tail_to_tail(g::Pose2d(sim.truth[5]), g::Pose2d(sim.truth[30])) +
              g::Pose2d(3.0, -2.0, 1.0);
  outlier.information = Eigen::Matrix3d::Identity() / (0.02 * 0.02);
  sim.graph.add_edge(outlier);
  const BatchResult plain = solve(sim.graph);
  BatchOptions options;
  options.problem.robust_loss[datasets::EdgeKind::kRelativePose2] = {LossKind::kHuber, 1.0};
  const BatchResult huber = solve(sim.graph, options);
  ASSERT_TRUE(plain.converged);
  ASSERT_TRUE(huber.converged);
  // Plain least squares minimises chi², so the robust solution cannot score better …
  EXPECT_GE(huber.final_chi2, plain.final_chi2);
  // … but it lies closer to the truth, and its traced objective is the robust one.
  EXPECT_LT(max_difference(sim.graph, huber.estimate, sim.truth),
            0.5 * max_difference(sim.graph, plain.estimate, sim.truth));
  EXPECT_LT(huber.trace.back().objective, huber.trace.back().chi2);
}

TEST(Solve, ExactRectangleIsEnforcedByItsPenalty) {
  testing::Simulation s;
  s.poses = 30;
  s.loops = 5;
  s.landmarks = 6;
  s.rectangle = true;
  s.noise = 0.1;
  s.sigma = 0.1;
  testing::SimulatedGraph sim = testing::simulate(s);
  const std::size_t shape = sim.graph.num_edges() - 1;
  ASSERT_EQ(sim.graph.edges()[shape].kind, datasets::EdgeKind::kShape);
  const BatchResult loose = solve(sim.graph);
  sim.graph.mutable_edge(shape).exact = true;
  const BatchResult exact = solve(sim.graph);
  ASSERT_TRUE(exact.converged) << exact.message;
  const double loose_violation =
      datasets::edge_error(sim.graph, loose.estimate, shape).cwiseAbs().maxCoeff();
  EXPECT_GT(loose_violation, 1e-4);
  EXPECT_LT(exact.max_exact_violation, 1e-6);
  EXPECT_LT(exact.max_exact_violation, 1e-3 * loose_violation);
}

// From the file's own values, on shared datasets whose start is good enough: Ceres
// reports convergence and the gradient at the end is small against the start's.
class SolveOnDataset : public ::testing::TestWithParam<const char*> {};

TEST_P(SolveOnDataset, ConvergesFromTheFileValues) {
  if (!testing::have_dataset(GetParam())) GTEST_SKIP() << GetParam() << " not in " << SMAP_DATA_DIR;
  const Graph& graph = testing::dataset(GetParam());
  const BatchResult r = solve(graph);
  EXPECT_TRUE(r.converged) << r.message;
  EXPECT_LT(r.final_chi2, r.initial_chi2);
  ASSERT_FALSE(r.trace.empty());
  EXPECT_LT(r.gradient_max_norm, 1e-3 * r.trace.front().gradient_max_norm) << r.message;
  EXPECT_NEAR(r.final_chi2, datasets::chi2(graph, r.estimate), 1e-12 * r.final_chi2);
}

INSTANTIATE_TEST_SUITE_P(SharedDatasets, SolveOnDataset,
                         ::testing::Values("2d/intel_943.g2o", "2d/FR079_P_toro.graph",
                                           "2d/input_M3500_g2o.g2o", "2d/killian.g2o",
                                           "3d/smallGrid3D.g2o", "3d/sphere2500.g2o"),
                         [](const auto& info) { return testing::test_name(info.param); });

TEST(Solve, TheSameGraphInItsG2oAndToroEncodingsReachesTheSameOptimum) {
  // input_M3500b_g2o.g2o and M3500b.graph carry the same numbers; the TORO information
  // is converted on read to the g2o error's (docs/ARCHITECTURE.md).
  for (const char* name : {"2d/input_M3500b_g2o.g2o", "2d/M3500b.graph"}) {
    if (!testing::have_dataset(name)) GTEST_SKIP() << name << " not in " << SMAP_DATA_DIR;
  }
  const Graph& g2o = testing::dataset("2d/input_M3500b_g2o.g2o");
  const Graph& toro = testing::dataset("2d/M3500b.graph");
  ASSERT_EQ(g2o.num_nodes(), toro.num_nodes());
  EXPECT_NEAR(datasets::chi2(g2o), datasets::chi2(toro), 1e-9 * datasets::chi2(g2o));
  BatchOptions options;
  options.initial_guess = InitialGuess::kRotationFirst;
  const BatchResult a = solve(g2o, options);
  const BatchResult b = solve(toro, options);
  ASSERT_TRUE(a.converged) << a.message;
  ASSERT_TRUE(b.converged) << b.message;
  EXPECT_NEAR(a.final_chi2, b.final_chi2, 1e-8 * a.final_chi2);
  EXPECT_LT(max_difference(g2o, a.estimate, b.estimate), 1e-5);
}

TEST(Solve, RotationFirstEscapesTheLocalMinimumOfTheFileStartOnMitb) {
  // MITb's stored values are far from the optimum (initial chi² ~4e9): from them Gauss–
  // Newton ends in a far worse local minimum (chi² 771 against 41), after 27 iterations with
  // the line search and about two hundred without it (more than a 100 cap; LM 382); from the
  // rotation-first start it converges in a few.
  const char* name = "2d/input_MITb_g2o.g2o";
  if (!testing::have_dataset(name)) GTEST_SKIP() << name << " not in " << SMAP_DATA_DIR;
  const Graph& graph = testing::dataset(name);
  BatchOptions options;
  options.max_iterations = 100;
  options.line_search = LineSearch::kOff;
  const BatchResult capped = solve(graph, options);
  EXPECT_FALSE(capped.converged);
  EXPECT_EQ(capped.termination, "NO_CONVERGENCE");
  options.line_search = LineSearch::kBisection;
  const BatchResult file = solve(graph, options);
  options.initial_guess = InitialGuess::kRotationFirst;
  const BatchResult rotation_first = solve(graph, options);
  EXPECT_TRUE(file.converged) << file.message;
  EXPECT_TRUE(rotation_first.converged) << rotation_first.message;
  EXPECT_LT(10 * rotation_first.final_chi2, file.final_chi2);
  EXPECT_LT(rotation_first.iterations, 10);
}

// The isotropic twin of a pose graph (SE-Sync's reading of it, Rosen, Carlone, Bandeira &
// Leonard, IJRR 2019, §2 and its g2o reader): every edge keeps its measurement and gets
//   τ = d / tr(Ω_tt⁻¹),  κ = Ω_θθ (2-D) or 3 / (2 tr(Ω_RR⁻¹)) (3-D),
// the weights of SE-Sync's objective
//   F(x) = Σ_ij κ_ij ‖R_j − R_i R̃_ij‖²_F + τ_ij ‖t_j − t_i − R_i t̃_ij‖².
// In g2o's errors (docs/ARCHITECTURE.md) |t_E| = ‖t_j − t_i − R_i t̃_ij‖ exactly, and
// ‖ΔR‖²_F = 8 sin²(α/2) = 8 ‖vec q_E‖² in 3-D, = 8 sin²(Δθ/2) ≈ 2 Δθ² in 2-D, so the twin's
// information Ω' = diag(τ I₃, 8κ I₃) (3-D) or diag(τ, τ, 2κ) (2-D) gives chi² = F, exactly
// in 3-D and to fourth order in the residual angles in 2-D.
struct Twin {
  Graph graph;
  std::vector<double> kappa;
  std::vector<double> tau;
};

Twin isotropic_twin(const Graph& graph) {
  Twin twin{graph, {}, {}};
  for (std::size_t e = 0; e < graph.num_edges(); ++e) {
    datasets::Edge& edge = twin.graph.mutable_edge(e);
    const Eigen::MatrixXd& W = edge.information;
    const int d = edge.kind == datasets::EdgeKind::kRelativePose3 ? 3 : 2;
    const int r = d == 3 ? 3 : 1;
    const double tau = d / W.topLeftCorner(d, d).inverse().trace();
    const double kappa =
        d == 3 ? 3.0 / (2.0 * W.bottomRightCorner(r, r).inverse().trace()) : W(2, 2);
    Eigen::VectorXd diagonal(d + r);
    diagonal.head(d).setConstant(tau);
    diagonal.tail(r).setConstant(d == 3 ? 8.0 * kappa : 2.0 * kappa);
    edge.information = diagonal.asDiagonal();
    twin.kappa.push_back(kappa);
    twin.tau.push_back(tau);
  }
  return twin;
}

// SE-Sync's F at an estimate, from rotation matrices (not from g2o's error).
double sesync_objective(const Twin& twin, const datasets::Estimate& x) {
  const Graph& graph = twin.graph;
  double F = 0;
  for (std::size_t e = 0; e < graph.num_edges(); ++e) {
    const datasets::Edge& edge = graph.edges()[e];
    const auto& xi = x[graph.index_of(edge.nodes[0])];
    const auto& xj = x[graph.index_of(edge.nodes[1])];
    if (edge.kind == datasets::EdgeKind::kRelativePose2) {
      const Eigen::Matrix2d Ri = g::rotation2(xi(2));
      const Eigen::Matrix2d Rj = g::rotation2(xj(2));
      const Eigen::Matrix2d Rz = g::rotation2(edge.z(2));
      F += twin.kappa[e] * (Rj - Ri * Rz).squaredNorm() +
           twin.tau[e] * (xj.head<2>() - xi.head<2>() - Ri * edge.z.head<2>()).squaredNorm();
    } else {
      const g::Pose3d pi = g::from_vector(g::Vec7<double>(xi));
      const g::Pose3d pj = g::from_vector(g::Vec7<double>(xj));
      const g::Pose3d z = g::from_vector(g::Vec7<double>(edge.z));
      F += twin.kappa[e] * (pj.rotation() - pi.rotation() * z.rotation()).squaredNorm() +
           twin.tau[e] * (pj.t - pi.t - pi.rotation() * z.t).squaredNorm();
    }
  }
  return F;
}

struct CertifiedMinimum {
  const char* path;
  double f_star;      ///< SE-Sync's certified global minimum, as printed (4 digits)
  double last_digit;  ///< the unit of the last printed digit
};

// SE-Sync (Rosen et al., IJRR 38(2-3), 2019, Table 1 (2-D) and Table 2 (3-D), the SE-Sync
// objective column, 4 significant digits): the certified global minima F* on the standard
// datasets. The batch optimum of each twin must equal F* to the printed digits: below it is
// impossible (F* is the global minimum), above it a local minimum.
// (manhattan.g2o is left out: Table 1 prints 6.432e3, but F at its twin's optimum is
// 6431.39, below the table's 6431.5 — F* is a minimum of F, so SE-Sync's manhattan or its
// reading of it differs from ours; bench/RESULTS.md "Global optimality".)
class CertifiedOptimum : public ::testing::TestWithParam<CertifiedMinimum> {};

TEST_P(CertifiedOptimum, TheIsotropicTwinsOptimumIsSeSyncsCertifiedMinimum) {
  const CertifiedMinimum m = GetParam();
  if (!testing::have_dataset(m.path)) GTEST_SKIP() << m.path << " not in " << SMAP_DATA_DIR;
  datasets::ReadOptions read;
  read.repair_information = true;  // cubicle: SE-Sync reads only the two diagonal blocks too
  const Twin twin = isotropic_twin(datasets::read_graph(testing::dataset_path(m.path), read));
  BatchOptions options;
  options.initial_guess = default_initial_guess(twin.graph);
  options.trace_chi2 = false;
  const BatchResult r = solve(twin.graph, options);
  ASSERT_TRUE(r.converged) << r.message;
  const double F = sesync_objective(twin, r.estimate);
  EXPECT_NEAR(F, m.f_star, 0.5 * m.last_digit)
      << m.path << ": F at the batch optimum " << F << ", chi2 " << r.final_chi2 << ", from "
      << to_string(options.initial_guess) << " (" << r.iterations << " iterations)";
  if (twin.graph.dimension() == 3) {
    EXPECT_NEAR(r.final_chi2, F, 1e-9 * F);
  } else {
    EXPECT_NEAR(r.final_chi2, F, 1e-4 * F);
  }
}

INSTANTIATE_TEST_SUITE_P(SeSyncTables, CertifiedOptimum,
                         ::testing::Values(CertifiedMinimum{"3d/sphere2500.g2o", 1.687e3, 1.0},
                                           CertifiedMinimum{"3d/parking-garage.g2o", 1.263, 1e-3},
                                           CertifiedMinimum{"3d/cubicle.g2o", 7.171e2, 1e-1},
                                           CertifiedMinimum{"2d/city10000.g2o", 6.386e2, 1e-1},
                                           CertifiedMinimum{"2d/intel.g2o", 5.235e1, 1e-2},
                                           CertifiedMinimum{"2d/ais2klinik.g2o", 1.885e2, 1e-1}),
                         [](const auto& info) { return testing::test_name(info.param.path); });

}  // namespace
}  // namespace smap::batch_ls
