#include "smap/compare/runner.h"

#include <charconv>
#include <chrono>
#include <sstream>
#include <stdexcept>
#include <utility>

#include "smap/compare/resources.h"

namespace smap::compare {

namespace {

constexpr const char* kFixedLagPrefix = "fixed-lag:";

using Clock = std::chrono::steady_clock;

double seconds_since(Clock::time_point start) {
  return std::chrono::duration<double>(Clock::now() - start).count();
}

stochastic_map::Solver filter_solver(SolverName solver) {
  switch (solver.kind) {
    case SolverName::Kind::kEkf:
      return stochastic_map::Solver::kEkf;
    case SolverName::Kind::kIekf:
      return stochastic_map::Solver::kIekf;
    case SolverName::Kind::kFej:
      return stochastic_map::Solver::kFej;
    case SolverName::Kind::kBatch:
    case SolverName::Kind::kFixedLag:
      break;
  }
  throw std::invalid_argument("not a filter: " + to_string(solver));
}

void fill_filter(const datasets::Graph& graph, stochastic_map::DriverResult& result,
                 const RunOptions& run_options, const stochastic_map::DriverOptions& filter,
                 SolverRun& run) {
  run.estimate = result.estimate;
  run.kept = result.kept;
  if (run_options.covariances) {
    run.covariances.assign(graph.num_nodes(), Covariance());
    for (std::size_t i = 0; i < graph.num_nodes(); ++i) {
      if (result.kept[i]) run.covariances[i] = result.marginal_covariance(i);
    }
  }
  run.details["mode"] = stochastic_map::to_string(filter.mode);
  run.details["accepted"] = result.accepted;
  run.details["rejected"] = result.rejected;
  run.details["skipped"] = result.skipped;
  run.details["roots"] = result.roots;
  run.details["state_size"] = result.state_size;
  run.details["covariance_bytes"] = result.covariance_bytes;
  if (filter.solver == stochastic_map::Solver::kIekf) {
    // Updates that stopped at the iteration cap without converging: never silent.
    const stochastic_map::UnconvergedUpdates& u = result.unconverged;
    run.details["iekf_max_iterations"] = filter.iekf_max_iterations;
    run.details["iekf_tolerance"] = filter.iekf_tolerance;
    run.details["iekf_unconverged"] = u.count;
    if (u.count > 0) {
      run.details["iekf_worst_edge"] = u.worst_edge;
      run.details["iekf_worst_line"] = u.worst_line;
      run.details["iekf_worst_step"] = u.worst_step;
      run.details["iekf_worst_last_step"] = u.worst_last_step;
    }
  }
  run.steps.reserve(result.steps.size());
  std::size_t step = 0;
  for (const stochastic_map::StepRecord& s : result.steps) {
    StepRecord r;
    r.step = step++;
    r.time_s = s.seconds;
    r.state_size = s.state_size;
    r.accepted = s.accepted;
    if (s.kind == stochastic_map::StepKind::kUpdate) {
      r.nis = s.nis;
      r.nis_dof = s.rows;
    }
    run.steps.push_back(r);
  }
}

void fill_batch(const datasets::Graph& graph, const batch_ls::BatchResult& result,
                const RunOptions& options, SolverRun& run, double* covariance_seconds) {
  run.estimate = result.estimate;
  run.details["initial_guess"] = batch_ls::to_string(options.batch.initial_guess);
  run.details["initial_chi2"] = result.initial_chi2;
  run.details["final_chi2"] = result.final_chi2;
  run.details["iterations"] = result.iterations;
  run.details["line_search_steps"] = result.line_search_steps;
  run.details["converged"] = result.converged;
  run.details["termination"] = result.termination;
  run.details["message"] = result.message;
  run.details["gradient_max_norm"] = result.gradient_max_norm;
  run.details["solve_s"] = result.seconds;
  run.details["residual_jacobian_s"] = result.residual_jacobian_seconds;
  run.details["linear_solver_s"] = result.linear_solver_seconds;
  if (!options.covariances) return;
  const batch_ls::MarginalCovariances marginals =
      batch_ls::marginal_covariances(graph, result.estimate, options.batch);
  run.covariances.assign(graph.num_nodes(), Covariance());
  for (std::size_t k = 0; k < marginals.nodes.size(); ++k) {
    run.covariances[graph.index_of(marginals.nodes[k])] = marginals.blocks[k];
  }
  run.details["covariance_method"] = marginals.method;
  run.details["covariance_s"] = marginals.seconds;
  *covariance_seconds = marginals.seconds;
}

void fill_fixed_lag(const batch_ls::FixedLagResult& result, const batch_ls::FixedLagOptions& o,
                    SolverRun& run) {
  run.estimate = result.estimate;
  for (const Eigen::MatrixXd& c : result.covariances) run.covariances.emplace_back(c);
  const batch_ls::FixedLagStats& s = result.stats;
  run.details["lag"] = o.lag == batch_ls::kUnlimitedLag ? nlohmann::ordered_json("all")
                                                        : nlohmann::ordered_json(o.lag);
  run.details["iterations_per_step"] = o.iterations_per_step;
  run.details["skipped"] = s.skipped_edges;
  run.details["steps"] = s.steps;
  run.details["solves"] = s.solves;
  run.details["iterations"] = s.iterations;
  run.details["unconverged_solves"] = s.unconverged_solves;
  run.details["marginalised_poses"] = s.marginalised_poses;
  run.details["marginalised_points"] = s.marginalised_points;
  run.details["repaired_priors"] = s.repaired_priors;
  run.details["raised_eigenvalues"] = s.raised_eigenvalues;
  run.details["prior_eigenvalue_floor"] = o.prior_eigenvalue_floor;
  run.details["min_prior_eigenvalue_ratio"] = s.min_prior_eigenvalue_ratio;
  run.details["singular_marginalisations"] = s.singular_marginalisations;
  run.details["max_window_poses"] = s.max_window_poses;
  run.details["max_window_dof"] = s.max_window_dof;
  run.details["max_prior_dof"] = s.max_prior_dof;
  run.steps.reserve(result.step_seconds.size());
  for (std::size_t k = 0; k < result.step_seconds.size(); ++k) {
    StepRecord r;
    r.step = k;
    r.time_s = result.step_seconds[k];
    r.state_size = result.step_window_dof[k];
    run.steps.push_back(r);
  }
}

}  // namespace

std::string to_string(SolverName solver) {
  switch (solver.kind) {
    case SolverName::Kind::kEkf:
      return "ekf";
    case SolverName::Kind::kIekf:
      return "iekf";
    case SolverName::Kind::kFej:
      return "fej";
    case SolverName::Kind::kBatch:
      return "batch";
    case SolverName::Kind::kFixedLag:
      return std::string(kFixedLagPrefix) + (solver.lag == batch_ls::kUnlimitedLag
                                                 ? std::string("all")
                                                 : std::to_string(solver.lag));
  }
  return "?";
}

SolverName parse_solver(const std::string& name) {
  for (const SolverName s :
       {SolverName::kEkf, SolverName::kIekf, SolverName::kFej, SolverName::kBatch}) {
    if (name == to_string(s)) return s;
  }
  if (name == "fixed-lag") {
    throw std::invalid_argument(
        "solver 'fixed-lag' needs its lag: fixed-lag:L (L poses, e.g. "
        "fixed-lag:10) or fixed-lag:all");
  }
  if (name.rfind(kFixedLagPrefix, 0) == 0) {
    const std::string lag = name.substr(std::string(kFixedLagPrefix).size());
    if (lag == "all") return SolverName::fixed_lag(batch_ls::kUnlimitedLag);
    std::size_t value = 0;
    const auto [end, error] = std::from_chars(lag.data(), lag.data() + lag.size(), value);
    if (lag.empty() || error != std::errc() || end != lag.data() + lag.size() || value == 0) {
      throw std::invalid_argument("solver '" + name + "': the lag '" + lag +
                                  "' is not a positive whole number of poses (or 'all')");
    }
    return SolverName::fixed_lag(value);
  }
  throw std::invalid_argument("unknown solver '" + name +
                              "' (ekf, iekf, fej, batch or fixed-lag:L)");
}

std::vector<SolverName> parse_solver_list(const std::string& list) {
  std::vector<SolverName> solvers;
  std::stringstream in(list);
  std::string name;
  while (std::getline(in, name, ',')) {
    const SolverName s = parse_solver(name);
    for (const SolverName t : solvers) {
      if (t == s) throw std::invalid_argument("solver '" + name + "' listed twice");
    }
    solvers.push_back(s);
  }
  if (solvers.empty()) throw std::invalid_argument("no solver given");
  return solvers;
}

stochastic_map::DriverOptions filter_options(const RunOptions& options, SolverName solver) {
  if (!solver.is_filter()) {
    throw std::invalid_argument("filter_options: '" + to_string(solver) + "' is not a filter");
  }
  stochastic_map::DriverOptions filter = options.filter;
  filter.solver = filter_solver(solver);
  return filter;
}

batch_ls::FixedLagOptions fixed_lag_options(const RunOptions& options, SolverName solver) {
  if (solver.kind != SolverName::Kind::kFixedLag) {
    throw std::invalid_argument("fixed_lag_options: '" + to_string(solver) +
                                "' is not the fixed-lag smoother");
  }
  batch_ls::FixedLagOptions fixed_lag = options.fixed_lag;
  fixed_lag.lag = solver.lag;
  fixed_lag.problem = options.batch.problem;  // the batch's costs, losses and manifolds
  fixed_lag.covariances = options.covariances;
  if (!fixed_lag.cancel) fixed_lag.cancel = options.batch.cancel;
  return fixed_lag;
}

SolverRun run_solver(const datasets::Graph& graph, SolverName solver, const RunOptions& options,
                     RunExtras* extras) {
  RunExtras local;
  RunExtras& out = extras != nullptr ? *extras : local;
  SolverRun run;
  run.name = to_string(solver);
  reset_peak_rss();
  const double cpu0 = process_cpu_seconds();
  const Clock::time_point start = Clock::now();
  if (solver.kind == SolverName::Kind::kFixedLag) {
    batch_ls::FixedLagOptions fixed_lag = fixed_lag_options(options, solver);
    if (options.progress && !fixed_lag.progress) {
      const auto print = options.progress;
      const std::string name = run.name;
      fixed_lag.progress = [print, name](const batch_ls::FixedLagProgress& p) {
        std::ostringstream line;
        line << name << ": " << p.steps_done << "/" << p.num_steps << " steps, window "
             << p.window_dof << " dof, " << p.skipped_edges << " edges skipped, " << p.seconds
             << " s";
        print(line.str());
      };
    }
    const batch_ls::FixedLagResult result = batch_ls::run_fixed_lag(graph, fixed_lag);
    out.fixed_lag = result.stats;
    fill_fixed_lag(result, fixed_lag, run);
  } else if (solver == SolverName::kBatch) {
    batch_ls::BatchOptions batch = options.batch;
    if (options.progress) {
      const auto print = options.progress;
      batch.progress = [print](const batch_ls::IterationRecord& r) {
        std::ostringstream line;
        line << "batch: iteration " << r.iteration << ", chi2 " << r.chi2 << ", "
             << r.cumulative_seconds << " s";
        print(line.str());
      };
    }
    out.batch = batch_ls::solve(graph, batch);
    fill_batch(graph, out.batch, options, run, &out.covariance_seconds);
  } else {
    stochastic_map::DriverOptions filter = filter_options(options, solver);
    if (options.progress) {
      const auto print = options.progress;
      const std::string name = run.name;
      filter.progress = [print, name](const stochastic_map::Progress& p) {
        std::ostringstream line;
        line << name << ": " << p.steps_done << "/" << p.steps_total << " steps, state "
             << p.state_size << ", " << p.accepted << " accepted, " << p.rejected << " rejected, "
             << p.seconds << " s";
        print(line.str());
      };
    }
    out.filter = stochastic_map::run_filter(graph, filter);
    fill_filter(graph, out.filter, options, filter, run);
  }
  run.wall_time_s = seconds_since(start);
  run.cpu_time_s = process_cpu_seconds() - cpu0;
  run.peak_rss_bytes = peak_rss_bytes();
  return run;
}

}  // namespace smap::compare
