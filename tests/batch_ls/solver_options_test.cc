#include "smap/batch_ls/solver_options.h"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <vector>

#include "smap/batch_ls/problem.h"
#include "smap/batch_ls/solve.h"
#include "smap/datasets/objective.h"
#include "test_graphs.h"

namespace smap::batch_ls {
namespace {

constexpr double kInfinity = std::numeric_limits<double>::infinity();

TEST(PredictedRemainingDecrease, IsTheTailOfTheGeometricSeries) {
  // Decreases d, dρ, dρ², …: after the first two, the rest sums to dρ²/(1 − ρ).
  for (const double ratio : {0.5, 0.1, 1e-3, 0.9}) {
    const double d = 3.0;
    double rest = 0;
    for (int k = 2; k < 2000; ++k) rest += d * std::pow(ratio, k);
    EXPECT_NEAR(predicted_remaining_decrease(d, d * ratio), rest, 1e-12 * d) << ratio;
  }
}

TEST(PredictedRemainingDecrease, IsInfiniteWithoutContraction) {
  EXPECT_EQ(predicted_remaining_decrease(1.0, 1.0), kInfinity);
  EXPECT_EQ(predicted_remaining_decrease(1.0, 2.0), kInfinity);
  EXPECT_EQ(predicted_remaining_decrease(0.0, 1e-9), kInfinity);
  EXPECT_EQ(predicted_remaining_decrease(1.0, 0.0), kInfinity);
  EXPECT_EQ(predicted_remaining_decrease(1.0, -1e-3), kInfinity);
  EXPECT_EQ(predicted_remaining_decrease(std::nan(""), 1e-3), kInfinity);
}

// One iteration as Ceres reports it to a callback.
ceres::IterationSummary step(int iteration, double cost, double decrease, double radius,
                             bool accepted = true) {
  ceres::IterationSummary s;
  s.iteration = iteration;
  s.cost = cost;
  s.cost_change = decrease;
  s.trust_region_radius = radius;
  s.step_is_successful = accepted;
  return s;
}

TEST(TailConvergence, StopsWhenTwoUndampedStepsPredictALittleLeft) {
  TailConvergence tail(1e-7);
  EXPECT_EQ(tail(step(0, 100.0, 0.0, 1e16)), ceres::SOLVER_CONTINUE);
  EXPECT_EQ(tail(step(1, 10.0, 90.0, 1e16)), ceres::SOLVER_CONTINUE);  // one decrease only
  // 1e-3 then: ratio 1.1e-5, remaining ≈ 1.1e-8 ≤ 1e-7 × 10.
  EXPECT_EQ(tail(step(2, 9.999, 1e-3, 1e16)), ceres::SOLVER_TERMINATE_SUCCESSFULLY);
  EXPECT_TRUE(tail.reached());
  EXPECT_NE(tail.message().find("Tail tolerance reached"), std::string::npos) << tail.message();
}

TEST(TailConvergence, ALinearRateKeepsItGoing) {
  // Decreases halving: the rest equals the last decrease, far above 1e-7 of the cost.
  TailConvergence tail(1e-7);
  double cost = 100.0;
  double decrease = 1.0;
  for (int k = 1; k <= 10; ++k) {  // the last decrease 2e-3, 2e-5 of the cost
    cost -= decrease;
    EXPECT_EQ(tail(step(k, cost, decrease, 1e16)), ceres::SOLVER_CONTINUE) << k;
    decrease /= 2;
  }
  EXPECT_FALSE(tail.reached());
  EXPECT_TRUE(tail.message().empty());
}

TEST(TailConvergence, ADampedOrRejectedStepIsNotEvidence) {
  // The same fast-shrinking decreases as above, but each pair broken by a damped step
  // (radius below kUndampedRadius) or a rejected one: never stops.
  TailConvergence tail(1e-7);
  EXPECT_EQ(tail(step(1, 10.0, 90.0, 1e16)), ceres::SOLVER_CONTINUE);
  EXPECT_EQ(tail(step(2, 9.999, 1e-3, kUndampedRadius / 10)), ceres::SOLVER_CONTINUE);
  EXPECT_EQ(tail(step(3, 9.999, 1e-9, 1e16)), ceres::SOLVER_CONTINUE);  // its pair was damped
  EXPECT_EQ(tail(step(4, 9.999, 0.0, 1e16, false)), ceres::SOLVER_CONTINUE);
  EXPECT_EQ(tail(step(5, 9.999, 1e-12, 1e16)), ceres::SOLVER_CONTINUE);  // after a rejection
  EXPECT_FALSE(tail.reached());
  // Two undamped accepted steps in a row: now it may stop.
  EXPECT_EQ(tail(step(6, 9.999, 1e-16, 1e16)), ceres::SOLVER_TERMINATE_SUCCESSFULLY);
}

TEST(TailConvergence, ToleranceZeroNeverStops) {
  TailConvergence tail(0.0);
  EXPECT_EQ(tail(step(1, 10.0, 90.0, 1e16)), ceres::SOLVER_CONTINUE);
  EXPECT_EQ(tail(step(2, 10.0, 1e-30, 1e16)), ceres::SOLVER_CONTINUE);
  EXPECT_FALSE(tail.reached());
}

// The default policy (Gauss–Newton with the tail test) on shared datasets against a solve
// run to round-off (LM, no tail test, ftol 1e-14 and the gradient): the same optimum to
// 1e-6, reported as converged, in fewer iterations.
class DefaultPolicyOnDataset : public ::testing::TestWithParam<const char*> {};

TEST_P(DefaultPolicyOnDataset, ReachesTheOptimumOfASolveToRoundOff) {
  if (!testing::have_dataset(GetParam())) GTEST_SKIP() << GetParam() << " not in " << SMAP_DATA_DIR;
  const datasets::Graph& graph = testing::dataset(GetParam());
  BatchOptions options;
  options.initial_guess = default_initial_guess(graph);
  const BatchResult fast = solve(graph, options);
  BatchOptions full = options;
  full.algorithm = Algorithm::kLevenbergMarquardt;
  full.tail_tolerance = 0;
  full.function_tolerance = 1e-14;
  full.gradient_tolerance = 1e-12;
  const BatchResult reference = solve(graph, full);
  ASSERT_TRUE(reference.converged) << reference.message;
  EXPECT_TRUE(fast.converged) << fast.message;
  EXPECT_EQ(fast.termination, "CONVERGENCE");
  EXPECT_LE(fast.final_chi2, reference.final_chi2 * (1 + 1e-6))
      << fast.final_chi2 << " against " << reference.final_chi2 << " (" << fast.message << ")";
  EXPECT_LT(fast.iterations, reference.iterations) << fast.message;
  EXPECT_NEAR(fast.final_chi2, datasets::chi2(graph, fast.estimate), 1e-12 * fast.final_chi2);
}

INSTANTIATE_TEST_SUITE_P(SharedDatasets, DefaultPolicyOnDataset,
                         ::testing::Values("2d/intel.g2o", "2d/killian.g2o",
                                           "2d/input_INTEL_g2o.g2o", "2d/manhattan.g2o",
                                           "3d/smallGrid3D.g2o", "3d/parking-garage.g2o"),
                         [](const auto& info) { return testing::test_name(info.param); });

TEST(LineSearch, BoundsOneCoordinateOfAFreeBlockOutOfReach) {
  testing::Simulation s;
  s.poses = 8;
  s.loops = 2;
  const testing::SimulatedGraph sim = testing::simulate(s);
  BatchProblem problem(sim.graph, sim.graph.values());
  ceres::Problem& p = problem.problem();
  ASSERT_TRUE(enable_line_search(p));
  std::vector<double*> blocks;
  p.GetParameterBlocks(&blocks);
  int bounded = 0;
  for (double* block : blocks) {
    for (int k = 0; k < p.ParameterBlockSize(block); ++k) {
      EXPECT_EQ(p.GetParameterLowerBound(block, k), -std::numeric_limits<double>::max());
      const double upper = p.GetParameterUpperBound(block, k);
      if (upper == std::numeric_limits<double>::max()) continue;
      ++bounded;
      EXPECT_FALSE(p.IsParameterBlockConstant(block));
      EXPECT_EQ(upper, kNeverReached);
    }
  }
  EXPECT_EQ(bounded, 1);  // Ceres counts the problem as bounded, and no value is held back
  EXPECT_LT(kNeverReached, std::numeric_limits<double>::max());

  BatchProblem held(sim.graph, sim.graph.values());
  std::vector<double*> held_blocks;
  held.problem().GetParameterBlocks(&held_blocks);
  for (double* block : held_blocks) held.problem().SetParameterBlockConstant(block);
  EXPECT_FALSE(enable_line_search(held.problem()));  // nothing free: nothing to bound
}

// A 60-pose loop graph whose start is `start_noise` off the true values.
testing::SimulatedGraph loop_graph(double start_noise, unsigned seed) {
  testing::Simulation s;
  s.poses = 60;
  s.loops = 25;
  s.start_noise = start_noise;
  s.seed = seed;
  return testing::simulate(s);
}

// Gauss–Newton without and with the line search (no tail test), from the graph's values.
struct WithoutAndWith {
  BatchResult without;
  BatchResult with;
};
WithoutAndWith solve_without_and_with(const datasets::Graph& graph) {
  BatchOptions off;
  off.tail_tolerance = 0;
  off.line_search = LineSearch::kOff;
  BatchOptions on = off;
  on.line_search = LineSearch::kBisection;
  return {solve(graph, off), solve(graph, on)};
}

// Gauss–Newton from a start close enough that every full step lowers the cost enough: the
// line search accepts α = 1 each time, so the iterates are those without it, bit for bit.
// (Run on into round-off, ftol 1e-14, Armijo's condition can fail on a last step whose
// decrease is lost in rounding, and the search halves it: not a step that matters.)
TEST(LineSearch, WhereEveryFullStepIsAcceptedItChangesNothing) {
  const testing::SimulatedGraph sim = loop_graph(0.02, 1);
  const auto [a, b] = solve_without_and_with(sim.graph);
  ASSERT_EQ(a.iterations, a.successful_iterations) << "a full step was rejected";
  EXPECT_EQ(b.line_search_steps, 0);
  EXPECT_EQ(a.line_search_steps, 0);
  EXPECT_EQ(a.iterations, b.iterations);
  EXPECT_EQ(a.final_chi2, b.final_chi2);
  for (std::size_t i = 0; i < sim.graph.num_nodes(); ++i) {
    EXPECT_EQ(a.estimate[i], b.estimate[i]) << i;
  }
}

// The optimum of a solve to round-off (LM, ftol 1e-14, no tail test) from the true values.
double optimum_from_truth(const testing::SimulatedGraph& sim) {
  BatchOptions full;
  full.algorithm = Algorithm::kLevenbergMarquardt;
  full.line_search = LineSearch::kOff;
  full.tail_tolerance = 0;
  full.function_tolerance = 1e-14;
  full.gradient_tolerance = 1e-12;
  full.initial_guess = InitialGuess::kGiven;
  full.initial_estimate = sim.truth;
  const BatchResult reference = solve(sim.graph, full);
  EXPECT_TRUE(reference.converged) << reference.message;
  return reference.final_chi2;
}

// From a start far off (headings ±0.6 rad wrong), a full Gauss–Newton step raises the cost.
// Without the line search the trust region rejects it and damps what follows; with it, the
// step is halved and Gauss–Newton goes on undamped: fewer iterations, to the optimum.
TEST(LineSearch, HalvesAnOvershootingStepAndReachesTheOptimumSooner) {
  const testing::SimulatedGraph sim = loop_graph(0.6, 2);
  const auto [a, b] = solve_without_and_with(sim.graph);
  const double optimum = optimum_from_truth(sim);
  ASSERT_GT(a.iterations, a.successful_iterations) << "no full step overshot: pick another start";
  EXPECT_GT(b.line_search_steps, 0);
  EXPECT_TRUE(b.converged) << b.message;
  EXPECT_EQ(b.iterations, b.successful_iterations);  // nothing rejected, nothing damped
  EXPECT_LT(b.iterations, a.iterations);
  EXPECT_NEAR(b.final_chi2, optimum, 1e-9 * optimum);
}

// From headings up to ±1 rad wrong: the shortened steps still reach the optimum a solve
// from the true values reaches (the damped solve without them stops in a minimum ~70 times
// higher on this graph).
TEST(LineSearch, FromAFarStartReachesTheOptimumOfTheTrueValues) {
  const testing::SimulatedGraph sim = loop_graph(1.0, 3);
  const BatchResult b = solve_without_and_with(sim.graph).with;
  const double optimum = optimum_from_truth(sim);
  EXPECT_TRUE(b.converged) << b.message;
  EXPECT_GT(b.line_search_steps, 0);
  EXPECT_NEAR(b.final_chi2, optimum, 1e-9 * optimum);
}

// The shared datasets on which a full Gauss–Newton step overshoots from the default start
// (bench/RESULTS.md "Line search"): the default (with the line search) against the same
// solve without it, both with the tail test.
class LineSearchOnDataset : public ::testing::TestWithParam<const char*> {};

TEST_P(LineSearchOnDataset, TakesFewerIterationsToAnOptimumNoHigher) {
  if (!testing::have_dataset(GetParam())) GTEST_SKIP() << GetParam() << " not in " << SMAP_DATA_DIR;
  const datasets::Graph& graph = testing::dataset(GetParam());
  BatchOptions on;
  on.initial_guess = default_initial_guess(graph);
  BatchOptions off = on;
  off.line_search = LineSearch::kOff;
  const BatchResult a = solve(graph, off);
  const BatchResult b = solve(graph, on);
  EXPECT_TRUE(b.converged) << b.message;
  EXPECT_GT(b.line_search_steps, 0);
  EXPECT_LT(2 * b.iterations, a.iterations) << b.iterations << " against " << a.iterations;
  // No higher than the solve without it, up to the tail test's own 1e-7.
  EXPECT_LE(b.final_chi2, a.final_chi2 * (1 + 1e-7)) << b.final_chi2 << " against " << a.final_chi2;
}

INSTANTIATE_TEST_SUITE_P(SharedDatasets, LineSearchOnDataset,
                         ::testing::Values("2d/input_INTEL_g2o.g2o", "2d/input_MITb_g2o.g2o",
                                           "3d/parking-garage.g2o"),
                         [](const auto& info) { return testing::test_name(info.param); });

}  // namespace
}  // namespace smap::batch_ls
