#include "smap/batch_ls/solver_options.h"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <vector>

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

}  // namespace
}  // namespace smap::batch_ls
