// The Ceres solver settings of a batch solve, in one place: solve() and every re-solve of
// the incremental solver (incremental.h) use them, so that a re-solve stops where a batch
// solve of the same problem would (docs/BATCH.md "Solver policy").
#pragma once

#include <ceres/iteration_callback.h>
#include <ceres/solver.h>

#include <string>

#include "smap/batch_ls/solve.h"

namespace smap::batch_ls {

/// Trust region with SPARSE_NORMAL_CHOLESKY on options.sparse_library, options' threads,
/// iteration and time caps, tolerances, trust region, Jacobi scaling, non-monotonic steps
/// and invalid-step limit; LM, dogleg, or Gauss-Newton as LM with an unbounded region
/// (options.algorithm); silent. No callbacks: the caller adds its own.
ceres::Solver::Options ceres_solver_options(const BatchOptions& options);

/// Turns on the line search of BatchOptions::line_search for `problem`. Ceres 2.1's
/// trust-region minimiser scales each step by an Armijo line search only when the problem
/// has bounds (TrustRegionMinimizer::DoLineSearch, "a projected line search to enforce the
/// bounds constraints"), and it counts a coordinate as bounded when its upper bound lies
/// below std::numeric_limits<double>::max(). So this gives the first coordinate of the
/// first parameter block that is not held constant the upper bound kNeverReached, which no
/// coordinate reaches: the projection onto the bounds changes nothing, and the search runs.
/// Returns false (and changes nothing) when every block is constant. The search itself is
/// set by ceres_solver_options(): BatchOptions::line_search's interpolation, Ceres'
/// sufficient decrease 1e-4 and at most 20 trials; a search that fails leaves the full
/// step to the trust region.
bool enable_line_search(ceres::Problem& problem);
inline constexpr double kNeverReached = 1e308;  ///< below max(), beyond any coordinate

/// A step is practically undamped when the trust-region radius after it is at least this:
/// LM's damping is then at most 1e-12 of the (Jacobi-scaled, hence unit) diagonal of JᵀJ.
/// That damping must lie below the smallest eigenvalues of the scaled JᵀJ, which a long pose
/// graph makes small: on killian.g2o LM with radii 1e8–1e10 still converges linearly (ratios of
/// successive decreases 0.07–0.2), where Gauss–Newton's ratios fall to 1e-5.
inline constexpr double kUndampedRadius = 1e12;

/// The cost decrease still to come after two steps that decreased the cost by
/// previous_decrease, then decrease: the geometric series at ratio ρ = decrease /
/// previous_decrease, decrease·ρ/(1 − ρ). Infinite when ρ ≥ 1 (no contraction yet) or either
/// decrease is not positive. Where Gauss–Newton converges superlinearly the ratios shrink and
/// the true remainder is smaller still; where it converges linearly at a constant rate the
/// series is exact.
double predicted_remaining_decrease(double previous_decrease, double decrease);

/// The tail test of BatchOptions::tail_tolerance, as a Ceres callback: after two consecutive
/// accepted, practically undamped steps (kUndampedRadius) whose predicted remaining decrease
/// is at most tolerance × the cost, it ends the solve (SOLVER_TERMINATE_SUCCESSFULLY), and
/// reached() says so; the caller reports that as convergence. A rejected or damped step
/// restarts the count, so a small step after the trust region shrank never stops the solve.
/// tolerance 0 never stops it.
class TailConvergence final : public ceres::IterationCallback {
 public:
  explicit TailConvergence(double tolerance) : tolerance_(tolerance) {}
  ceres::CallbackReturnType operator()(const ceres::IterationSummary& summary) override;
  bool reached() const { return reached_; }
  /// What was met, in the words of Ceres' own messages; empty until reached().
  const std::string& message() const { return message_; }
  /// How the solve ended, this test counted as the convergence test it is (Ceres calls a
  /// callback's stop USER_SUCCESS), and Ceres' message or this test's.
  ceres::TerminationType termination(const ceres::Solver::Summary& summary) const {
    return reached_ ? ceres::CONVERGENCE : summary.termination_type;
  }
  const std::string& message(const ceres::Solver::Summary& summary) const {
    return reached_ ? message_ : summary.message;
  }

 private:
  double tolerance_;
  double previous_decrease_ = 0;  ///< of the last step, if accepted and undamped; else 0
  bool reached_ = false;
  std::string message_;
};

}  // namespace smap::batch_ls
