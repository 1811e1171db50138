#include "smap/batch_ls/solve.h"

#include <ceres/iteration_callback.h>
#include <ceres/solver.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <limits>
#include <optional>
#include <stdexcept>
#include <string>

#include "smap/batch_ls/initialization.h"
#include "smap/batch_ls/solver_options.h"
#include "smap/datasets/describe.h"
#include "smap/datasets/objective.h"

namespace smap::batch_ls {

namespace {

// Records every iteration (Ceres calls it after each one, and once for the start) and
// forwards it to the progress callback. Needs update_state_every_iteration so that the
// parameter blocks hold the iterate when it is scored.
class TraceCallback final : public ceres::IterationCallback {
 public:
  TraceCallback(BatchProblem& problem, const BatchOptions& options,
                std::vector<IterationRecord>* trace)
      : problem_(problem), options_(options), trace_(trace) {}

  ceres::CallbackReturnType operator()(const ceres::IterationSummary& summary) override {
    IterationRecord record;
    record.iteration = summary.iteration;
    record.objective = 2.0 * summary.cost;
    record.objective_change = 2.0 * summary.cost_change;
    record.gradient_max_norm = summary.gradient_max_norm;
    record.step_norm = summary.step_norm;
    record.trust_region_radius = summary.trust_region_radius;
    record.step_accepted = summary.step_is_successful;
    record.iteration_seconds = summary.iteration_time_in_seconds;
    record.cumulative_seconds = summary.cumulative_time_in_seconds;
    if (options_.trace_chi2) record.chi2 = datasets::chi2(problem_.graph(), problem_.estimate());
    trace_->push_back(record);
    if (options_.progress) options_.progress(record);
    if (options_.cancel && options_.cancel()) {
      cancelled_ = true;
      return ceres::SOLVER_ABORT;
    }
    return ceres::SOLVER_CONTINUE;
  }

  bool cancelled() const { return cancelled_; }

 private:
  bool cancelled_ = false;
  BatchProblem& problem_;
  const BatchOptions& options_;
  std::vector<IterationRecord>* trace_;
};

void check_start(const datasets::Graph& graph, const datasets::Estimate& start,
                 const BatchOptions& options) {
  for (std::size_t i = 0; i < start.size() && i < graph.num_nodes(); ++i) {
    if (const auto bad = datasets::first_non_finite(start[i])) {
      throw std::invalid_argument(datasets::with_source(
          graph, datasets::describe_node(graph, i) + ": the start (" +
                     to_string(options.initial_guess) + ") is not finite (" + *bad + ")"));
    }
  }
}

datasets::Estimate start_of(const datasets::Graph& graph, const BatchOptions& options) {
  switch (options.initial_guess) {
    case InitialGuess::kFile:
      return graph.values();
    case InitialGuess::kOdometry:
      return odometry_guess(graph);
    case InitialGuess::kRotationFirst:
      return rotation_first_guess(graph);
    case InitialGuess::kChordal:
      return chordal_guess(graph);
    case InitialGuess::kGiven:
      return options.initial_estimate;
  }
  throw std::logic_error("unknown initial guess");
}

}  // namespace

const char* to_string(Algorithm algorithm) {
  switch (algorithm) {
    case Algorithm::kLevenbergMarquardt:
      return "levenberg-marquardt";
    case Algorithm::kDogleg:
      return "dogleg";
    case Algorithm::kGaussNewton:
      return "gauss-newton";
  }
  return "?";
}

const char* to_string(SparseLibrary library) {
  return library == SparseLibrary::kSuiteSparse ? "suitesparse" : "eigen";
}

const char* to_string(InitialGuess guess) {
  switch (guess) {
    case InitialGuess::kFile:
      return "file";
    case InitialGuess::kOdometry:
      return "odometry";
    case InitialGuess::kRotationFirst:
      return "rotation-first";
    case InitialGuess::kChordal:
      return "chordal";
    case InitialGuess::kGiven:
      return "given";
  }
  return "?";
}

void check_determined(const datasets::Graph& graph, const Gauge& gauge) {
  const auto incidence = graph.incidence();
  std::vector<bool> held(graph.num_nodes(), false);
  for (const std::size_t i : gauge.anchors) held[i] = true;
  for (const std::size_t i : gauge.fixed) held[i] = true;
  for (std::size_t i = 0; i < graph.num_nodes(); ++i) {
    if (held[i] || incidence[i].empty()) continue;
    int rows = 0;
    for (const std::size_t e : incidence[i]) rows += datasets::error_size(graph.edges()[e]);
    const int unknowns = datasets::tangent_size(graph.nodes()[i].kind);
    if (rows >= unknowns) continue;
    std::string edges;
    for (const std::size_t e : incidence[i]) {
      edges += (edges.empty() ? "" : ", ") + datasets::describe_edge(graph, e);
    }
    throw std::invalid_argument(datasets::with_source(
        graph, "rank-deficient problem: " + datasets::describe_node(graph, i) + " has " +
                   std::to_string(unknowns) + " unknowns but its edges (" + edges + ") give " +
                   std::to_string(rows) +
                   " measurement rows: it is not determined (add an edge that constrains it, "
                   "or fix it)"));
  }
}

InitialGuess default_initial_guess(const datasets::Graph& graph) {
  const int dimension = graph.dimension();
  const datasets::EdgeKind relative =
      dimension == 2 ? datasets::EdgeKind::kRelativePose2 : datasets::EdgeKind::kRelativePose3;
  if (dimension != 2 && dimension != 3) return InitialGuess::kFile;
  for (const datasets::Edge& edge : graph.edges()) {
    if (edge.kind == relative) {
      return InitialGuess::kChordal;
    }
  }
  return InitialGuess::kFile;
}

ceres::Solver::Options ceres_solver_options(const BatchOptions& options) {
  ceres::Solver::Options solver;
  solver.minimizer_type = ceres::TRUST_REGION;
  solver.linear_solver_type = ceres::SPARSE_NORMAL_CHOLESKY;
  solver.sparse_linear_algebra_library_type = options.sparse_library == SparseLibrary::kSuiteSparse
                                                  ? ceres::SUITE_SPARSE
                                                  : ceres::EIGEN_SPARSE;
  solver.num_threads = options.num_threads;
  solver.max_num_iterations = options.max_iterations;
  solver.max_solver_time_in_seconds = options.max_seconds;
  solver.function_tolerance = options.function_tolerance;
  solver.gradient_tolerance = options.gradient_tolerance;
  solver.parameter_tolerance = options.parameter_tolerance;
  solver.initial_trust_region_radius = options.initial_trust_region_radius;
  solver.jacobi_scaling = options.jacobi_scaling;
  solver.use_nonmonotonic_steps = options.nonmonotonic_steps;
  solver.max_num_consecutive_invalid_steps = options.max_consecutive_invalid_steps;
  solver.logging_type = ceres::SILENT;
  solver.minimizer_progress_to_stdout = false;
  switch (options.algorithm) {
    case Algorithm::kLevenbergMarquardt:
      solver.trust_region_strategy_type = ceres::LEVENBERG_MARQUARDT;
      break;
    case Algorithm::kDogleg:
      solver.trust_region_strategy_type = ceres::DOGLEG;
      solver.dogleg_type = ceres::TRADITIONAL_DOGLEG;
      break;
    case Algorithm::kGaussNewton:
      solver.trust_region_strategy_type = ceres::LEVENBERG_MARQUARDT;
      solver.initial_trust_region_radius = 1e16;
      solver.max_trust_region_radius = 1e16;
      break;
  }
  // Halving by default, not Ceres' cubic fit: from the cubic fit's steps victoria_park ends
  // in the minimum of the solve without a search, 89 % higher (bench/RESULTS.md "Line search").
  solver.line_search_interpolation_type =
      options.line_search == LineSearch::kCubic ? ceres::CUBIC : ceres::BISECTION;
  return solver;
}

bool enable_line_search(ceres::Problem& problem) {
  std::vector<double*> blocks;
  problem.GetParameterBlocks(&blocks);
  for (double* block : blocks) {
    if (problem.IsParameterBlockConstant(block)) continue;
    problem.SetParameterUpperBound(block, 0, kNeverReached);
    return true;
  }
  return false;
}

double predicted_remaining_decrease(double previous_decrease, double decrease) {
  if (!(previous_decrease > 0) || !(decrease > 0) || decrease >= previous_decrease) {
    return std::numeric_limits<double>::infinity();
  }
  const double ratio = decrease / previous_decrease;
  return decrease * ratio / (1.0 - ratio);
}

ceres::CallbackReturnType TailConvergence::operator()(const ceres::IterationSummary& summary) {
  const bool counts = summary.iteration > 0 && summary.step_is_successful &&
                      summary.trust_region_radius >= kUndampedRadius && summary.cost_change > 0;
  if (!counts) {
    previous_decrease_ = 0;
    return ceres::SOLVER_CONTINUE;
  }
  const double remaining = predicted_remaining_decrease(previous_decrease_, summary.cost_change);
  previous_decrease_ = summary.cost_change;
  if (tolerance_ > 0 && remaining <= tolerance_ * summary.cost) {
    reached_ = true;
    char text[160];
    std::snprintf(text, sizeof text,
                  "Tail tolerance reached. predicted remaining |cost_change|/cost: %e <= %e",
                  remaining / summary.cost, tolerance_);
    message_ = text;
    return ceres::SOLVER_TERMINATE_SUCCESSFULLY;
  }
  return ceres::SOLVER_CONTINUE;
}

BatchResult solve(const datasets::Graph& graph, const BatchOptions& options) {
  check_finite(graph);
  check_determined(graph, choose_gauge(graph, options.problem.anchor_every_component));
  BatchResult result;
  const auto start = std::chrono::steady_clock::now();
  const datasets::Estimate initial = start_of(graph, options);
  check_start(graph, initial, options);
  result.initialization_seconds =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();

  BatchProblem problem(graph, initial, options.problem);
  result.initial = problem.estimate();
  result.initial_chi2 = datasets::chi2(graph, result.initial);
  result.gauge = problem.gauge();
  result.parameter_blocks = static_cast<std::size_t>(problem.problem().NumParameterBlocks());
  result.residual_blocks = static_cast<std::size_t>(problem.problem().NumResidualBlocks());

  ceres::Solver::Options solver = ceres_solver_options(options);
  TraceCallback trace(problem, options, &result.trace);
  TailConvergence tail(options.tail_tolerance);
  solver.update_state_every_iteration = true;
  solver.callbacks.push_back(&trace);  // not owned; outlive Solve; the trace sees every step
  solver.callbacks.push_back(&tail);
  std::string error;
  if (!solver.IsValid(&error)) throw std::invalid_argument("solver options: " + error);
  if (options.line_search != LineSearch::kOff) enable_line_search(problem.problem());

  ceres::Solver::Summary summary;
  ceres::Solve(solver, &problem.problem(), &summary);
  const int iterations =
      summary.iterations.empty() ? 0 : static_cast<int>(summary.iterations.size()) - 1;
  if (trace.cancelled()) {
    throw Cancelled(iterations,
                    datasets::with_source(graph, "batch solve cancelled after " +
                                                     std::to_string(iterations) + " iterations"));
  }

  result.estimate = problem.estimate();
  if (summary.termination_type == ceres::FAILURE ||
      summary.termination_type == ceres::USER_FAILURE) {
    // Name what failed: the first edge whose cost is not finite at the last iterate.
    std::string where;
    for (std::size_t e = 0; e < graph.num_edges() && where.empty(); ++e) {
      if (!std::isfinite(datasets::edge_chi2(graph, result.estimate, e))) {
        where = "; the cost of " + datasets::describe_edge(graph, e) + " is not finite there";
      }
    }
    throw std::domain_error(datasets::with_source(
        graph, "batch solve failed at iteration " + std::to_string(iterations) + " (" +
                   ceres::TerminationTypeToString(summary.termination_type) +
                   "): " + summary.message + where));
  }
  for (std::size_t i = 0; i < result.estimate.size(); ++i) {
    if (const auto bad = datasets::first_non_finite(result.estimate[i])) {
      throw std::domain_error(datasets::with_source(
          graph, "batch solve diverged: after " + std::to_string(iterations) +
                     " iterations the estimate of " + datasets::describe_node(graph, i) +
                     " is not finite (" + *bad + ")"));
    }
  }
  const datasets::ObjectiveSummary objective = datasets::evaluate_objective(graph, result.estimate);
  result.final_chi2 = objective.chi2;
  result.max_exact_violation = objective.max_exact_violation;
  // summary.iterations holds iteration 0 (the start) and then one entry per iteration.
  result.iterations =
      summary.iterations.empty() ? 0 : static_cast<int>(summary.iterations.size()) - 1;
  for (std::size_t k = 1; k < summary.iterations.size(); ++k) {
    if (summary.iterations[k].step_is_successful) ++result.successful_iterations;
  }
  result.line_search_steps = std::max(0, summary.num_line_search_steps);  // -1: no search
  const ceres::TerminationType termination = tail.termination(summary);
  result.converged = termination == ceres::CONVERGENCE;
  result.termination = ceres::TerminationTypeToString(termination);
  result.message = tail.message(summary);
  result.gradient_max_norm =
      summary.iterations.empty() ? 0.0 : summary.iterations.back().gradient_max_norm;
  result.seconds = summary.total_time_in_seconds;
  result.residual_seconds = summary.residual_evaluation_time_in_seconds;
  result.jacobian_seconds = summary.jacobian_evaluation_time_in_seconds;
  result.residual_jacobian_seconds = result.residual_seconds + result.jacobian_seconds;
  result.linear_solver_seconds = summary.linear_solver_time_in_seconds;
  return result;
}

bool same_optimum(const BatchResult& a, const BatchResult& b, double relative) {
  return std::abs(a.final_chi2 - b.final_chi2) <=
         relative * std::max(std::abs(a.final_chi2), std::abs(b.final_chi2));
}

MarginalCovariances marginal_covariances(const datasets::Graph& graph,
                                         const datasets::Estimate& estimate,
                                         const BatchOptions& options,
                                         const CovarianceOptions& covariance) {
  BatchProblem problem(graph, estimate, options.problem);
  return marginal_covariances(problem, covariance);
}

}  // namespace smap::batch_ls
