// The batch least-squares optimum of a graph in one call (docs/BATCH.md): build the
// problem (problem.h) from the chosen start (initialization.h), minimise with Ceres, and
// report the shared objective (datasets/objective.h) honestly — Ceres' termination, the
// gradient norm, a per-iteration trace. The library never prints: progress goes to a
// callback that the command line turns into a line on stderr.
#pragma once

#include <cstddef>
#include <cstdint>
#include <functional>
#include <stdexcept>
#include <string>
#include <vector>

#include "smap/batch_ls/covariance.h"
#include "smap/batch_ls/problem.h"
#include "smap/datasets/describe.h"
#include "smap/datasets/graph.h"

namespace smap::batch_ls {

enum class Algorithm : std::uint8_t {
  kLevenbergMarquardt,  ///< Ceres' trust-region LM (first radius initial_trust_region_radius)
  kDogleg,              ///< Powell's dogleg (traditional)
  /// Gauss–Newton: LM with a trust region so large (1e16) that the damping is negligible
  /// and every accepted step is the Gauss–Newton step, or a fraction of it where the line
  /// search (BatchOptions::line_search, on by default) shortened it; a step that still
  /// raises the cost is rejected and the damping grows, i.e. a safeguarded Gauss–Newton.
  /// The default:
  /// from the default starts it reaches the optimum in 1–4 iterations on 16 of the 24
  /// graphs measured, where LM (first radius 1e4) takes 5–41 (bench/RESULTS.md "Solver
  /// policy").
  kGaussNewton,
};
const char* to_string(Algorithm algorithm);

/// How a step is shortened before the trust region judges it (BatchOptions::line_search).
enum class LineSearch : std::uint8_t {
  kOff,        ///< not at all: Ceres' trust region alone
  kBisection,  ///< α = 1, ½, ¼, … until Armijo's condition holds (the default)
  kCubic,      ///< α from Ceres' default cubic fit to the trials so far
};

/// The sparse Cholesky behind SPARSE_NORMAL_CHOLESKY.
enum class SparseLibrary : std::uint8_t { kSuiteSparse, kEigen };
const char* to_string(SparseLibrary library);

enum class InitialGuess : std::uint8_t {
  kFile,           ///< the graph's node values
  kOdometry,       ///< odometry_guess(): composed odometry along the arrival spanning tree
  kRotationFirst,  ///< rotation_first_guess() (2-D only)
  kChordal,        ///< chordal_guess() (3-D only)
  kGiven,          ///< BatchOptions::initial_estimate (e.g. the filter's estimate)
};
const char* to_string(InitialGuess guess);

/// The start `--init auto` takes: chordal for a 2-D or 3-D graph with relative-pose edges,
/// the file's values otherwise (e.g. a graph of points and priors). In 2-D the chordal
/// relaxation of the headings reaches the rotation-first start's optimum on every shared
/// graph but two, and far lower ones on those: input_M3500b 2054.7 against 3906.1 (in 5
/// iterations against 28) and M3500c 4071.2 against 5006.9 (bench/RESULTS.md "2-D chordal
/// start"), where the breadth-first tree unwraps loop closures' angles wrongly.
/// The file's values of the standard 3-D sets are not an odometry start: from them LM can
/// stop in a local minimum the chordal start avoids (docs/BATCH.md "Initial guesses").
InitialGuess default_initial_guess(const datasets::Graph& graph);

/// One row of the trace, recorded after every iteration (including iteration 0, the
/// start) by a ceres::IterationCallback.
struct IterationRecord {
  int iteration = 0;
  double chi2 = 0;                 ///< shared objective Σ rᵀΩr at the iterate (trace_chi2)
  double objective = 0;            ///< 2 × Ceres' cost (robust losses, exact penalties)
  double objective_change = 0;     ///< 2 × Ceres' cost_change (positive = decrease)
  double gradient_max_norm = 0;    ///< ‖∇cost‖∞ at the iterate
  double step_norm = 0;            ///< ‖Δx‖₂ of the step tried (tangent space)
  double trust_region_radius = 0;  ///< radius for the next step
  bool step_accepted = false;
  double iteration_seconds = 0;
  double cumulative_seconds = 0;
};

struct BatchOptions {
  ProblemOptions problem;  ///< cost family, robust losses, gauge, exact-constraint weight
  Algorithm algorithm = Algorithm::kGaussNewton;
  SparseLibrary sparse_library = SparseLibrary::kSuiteSparse;
  /// Ceres' threads for the evaluation and JᵀJ (the factorisation is CHOLMOD's, on one
  /// BLAS thread). One was faster than two on a 2-core machine on 10 of 14 shared graphs
  /// and as fast on the other four (input_INTEL 161 → 129 ms, input_MITb 37 → 33 ms,
  /// ais2klinik 363 → 335 ms; tinyGrid3D and the three spheres within noise; bench/
  /// RESULTS.md "Ceres' threads"): the second thread's hand-offs cost more than it
  /// computes on pose graphs.
  int num_threads = 1;
  /// Iteration cap; hitting it is reported (converged = false), never silent.
  int max_iterations = 1000;
  double max_seconds = 1e9;
  /// Ceres' convergence tests: |Δcost|/cost < function_tolerance,
  /// ‖x − Π(x − ∇)‖∞ < gradient_tolerance, ‖Δx‖ < parameter_tolerance·(‖x‖ + tol).
  double function_tolerance = 1e-9;
  double gradient_tolerance = 1e-10;
  double parameter_tolerance = 1e-10;
  /// The tail test (solver_options.h, TailConvergence): stop, converged, once the cost
  /// decrease still to come, extrapolated from the last two practically undamped steps, is
  /// at most tail_tolerance × cost. Ceres' function test waits for the last decrease itself
  /// to vanish; this one stops one step into Gauss–Newton's fast phase (docs/BATCH.md
  /// "Solver"). 0 turns it off (the tests that compare with round-off do).
  double tail_tolerance = 1e-7;
  /// Ceres' trust-region knobs (bench/RESULTS.md "Solver policy" measures them): the first
  /// radius (for LM the inverse of the first damping μ), scaling the columns of J by their
  /// norms, accepting steps that raise the cost while the best cost of the last few still
  /// falls, and how many failed linear solves in a row end the solve.
  double initial_trust_region_radius = 1e4;
  /// Scale each step by a backtracking (Armijo) line search along it before the trust
  /// region judges it: α = 1, ½, ¼, … (kBisection) until the cost falls by at least
  /// 1e-4·α·|∇ᵀδ| (enable_line_search in solver_options.h). Where the full Gauss–Newton
  /// step overshoots, a rejected step would shrink the trust region and damp every later
  /// step; a shortened step keeps the Gauss–Newton direction: input_INTEL 82 → 4
  /// iterations, M3500c 293 → 52 (to a chi² 2.8 % lower), victoria_park 249 → 36 (47 %
  /// lower), parking-garage 11 → 4, and the same steps wherever the full step is accepted
  /// (bench/RESULTS.md "Line search"). Ceres' cubic fit (kCubic) ends victoria_park where
  /// the solve without a search ends, 89 % higher.
  LineSearch line_search = LineSearch::kBisection;
  bool jacobi_scaling = true;
  bool nonmonotonic_steps = false;
  int max_consecutive_invalid_steps = 5;
  InitialGuess initial_guess = InitialGuess::kFile;
  datasets::Estimate initial_estimate;  ///< for kGiven, aligned with graph.nodes()
  /// Score every iterate with the shared chi² for the trace (one pass over the edges per
  /// iteration); false: IterationRecord::chi2 is left 0.
  bool trace_chi2 = true;
  /// Called after every iteration with its record (from the solving thread).
  std::function<void(const IterationRecord&)> progress;
  /// Polled after every iteration (a ceres::IterationCallback); when it returns true
  /// Ceres stops (SOLVER_ABORT) and solve() throws Cancelled.
  std::function<bool()> cancel;
};

/// Thrown by solve() when BatchOptions::cancel asked it to stop.
class Cancelled : public std::runtime_error {
 public:
  Cancelled(int iterations, const std::string& what)
      : std::runtime_error(what), iterations_(iterations) {}
  int iterations() const { return iterations_; }

 private:
  int iterations_;
};

struct BatchResult {
  datasets::Estimate initial;      ///< the start actually used
  datasets::Estimate estimate;     ///< the final iterate
  double initial_chi2 = 0;         ///< shared objective at the start
  double final_chi2 = 0;           ///< shared objective at the end
  double max_exact_violation = 0;  ///< max |r|∞ over exact edges at the end
  int iterations = 0;              ///< iterations taken (Ceres' count, the start excluded)
  int successful_iterations = 0;
  /// Halvings (or cubic fits) of the line search over all iterations (BatchOptions::
  /// line_search); 0 where every full step met Armijo's condition.
  int line_search_steps = 0;
  /// Ceres reported CONVERGENCE (a tolerance met). false when it stopped at the
  /// iteration or time cap (NO_CONVERGENCE) or failed.
  bool converged = false;
  std::string termination;               ///< Ceres' termination type, e.g. "CONVERGENCE"
  std::string message;                   ///< Ceres' message, e.g. which tolerance was met
  double gradient_max_norm = 0;          ///< ‖∇cost‖∞ at the final iterate
  double seconds = 0;                    ///< whole solve (Ceres' total time)
  double residual_jacobian_seconds = 0;  ///< residual + Jacobian evaluation (Ceres' summary)
  double residual_seconds = 0;
  double jacobian_seconds = 0;
  double linear_solver_seconds = 0;
  double initialization_seconds = 0;  ///< building the start (odometry / rotation-first)
  Gauge gauge;
  std::size_t parameter_blocks = 0;
  std::size_t residual_blocks = 0;
  std::vector<IterationRecord> trace;
};

/// Throws std::invalid_argument naming the node or edge that holds a NaN or an infinity
/// (datasets/describe.h: the one check the filter runs too).
using datasets::check_finite;

/// Throws std::invalid_argument when a node the problem estimates (neither held for the
/// gauge nor fixed) is touched by fewer measurement rows than it has unknowns — e.g. a
/// pose seen only through one 2-D point observation (2 rows, 3 unknowns): JᵀJ is then
/// singular whatever the values, the minimiser is not unique. A necessary condition
/// only; a rank deficiency it misses is reported by marginal_covariances().
void check_determined(const datasets::Graph& graph, const Gauge& gauge);

/// Minimises the graph's objective from the chosen start. Throws std::invalid_argument
/// on a graph it cannot pose (a non-finite number (check_finite), bad information, an
/// unanchorable component, an under-determined node (check_determined), a wrong-sized
/// or non-finite start), std::runtime_error when Ceres fails to set up, std::domain_error
/// when Ceres fails (e.g. the cost at the start is not finite: naming the first edge
/// whose cost is not, and the iteration), Cancelled when options.cancel stopped it.
/// Hitting the iteration cap is not an error: BatchResult::converged is false.
BatchResult solve(const datasets::Graph& graph, const BatchOptions& options = {});

/// Whether two solves of one graph reached the same optimum: final chi² within
/// `relative` of each other (different local minima of the standard sets differ by
/// percents; the same minimum reached along different paths by ~1e-9).
bool same_optimum(const BatchResult& a, const BatchResult& b, double relative = 1e-6);

/// Marginal covariances at `estimate` (normally BatchResult::estimate), on the problem
/// `options` describes (same gauge, same robust losses).
MarginalCovariances marginal_covariances(const datasets::Graph& graph,
                                         const datasets::Estimate& estimate,
                                         const BatchOptions& options,
                                         const CovarianceOptions& covariance = {});

}  // namespace smap::batch_ls
