// `smap solve GRAPH --solver ekf|iekf|fej|batch|fixed-lag --lag L`: one solver on one graph,
// a summary on stdout, the estimate as g2o (-o) and the trajectory in TUM format (--tum).
#include <CLI/CLI.hpp>
#include <cstdio>
#include <iostream>
#include <memory>
#include <string>

#include "smap/batch_ls/linear_algebra.h"
#include "smap/compare/cli/command.h"
#include "smap/compare/cli/common.h"
#include "smap/compare/runner.h"
#include "smap/datasets/io.h"
#include "smap/datasets/objective.h"
#include "smap/datasets/tum.h"

namespace smap::cli {

namespace {

struct SolveOptions {
  std::string path;
  std::string solver = "ekf";
  std::string lag;  ///< --lag: poses in the fixed-lag window, or "all"
  int iterations_per_step = 10;
  std::string output;
  std::string tum;
  GraphInput input;
  SolverFlags flags;
};

/// The graph restricted to the nodes a run kept (the EKF-SLAM map), at its estimate:
/// same ids, and every edge whose nodes are all kept.
datasets::Graph kept_graph(const datasets::Graph& graph, const compare::SolverRun& run) {
  datasets::Graph out(graph.source());
  out.reserve(graph.num_nodes(), graph.num_edges());
  for (std::size_t i = 0; i < graph.num_nodes(); ++i) {
    if (!run.keeps(i)) continue;
    datasets::Node node = graph.nodes()[i];
    node.value = run.estimate[i];
    out.add_node(std::move(node));
  }
  for (const datasets::Edge& e : graph.edges()) {
    bool all = true;
    for (const datasets::NodeId id : e.nodes) all = all && out.has_node(id);
    if (all) out.add_edge(e);
  }
  return out;
}

/// --solver and --lag: "fixed-lag" takes its lag from --lag (or "fixed-lag:L" directly).
compare::SolverName solver_of(const SolveOptions& o) {
  if (o.solver == "fixed-lag") {
    if (o.lag.empty())
      throw std::invalid_argument("--solver fixed-lag needs --lag L (poses, or all)");
    return compare::parse_solver("fixed-lag:" + o.lag);
  }
  const compare::SolverName solver = compare::parse_solver(o.solver);
  if (!o.lag.empty() && solver.kind != compare::SolverName::Kind::kFixedLag) {
    throw std::invalid_argument("--lag is an option of --solver fixed-lag, not of " + o.solver);
  }
  if (!o.lag.empty() && compare::parse_solver("fixed-lag:" + o.lag) != solver) {
    throw std::invalid_argument("--solver " + o.solver + " and --lag " + o.lag + " disagree");
  }
  return solver;
}

int run_solve(const SolveOptions& o) {
  const compare::SolverName solver = solver_of(o);
  if (o.iterations_per_step < 1) {
    throw std::invalid_argument("--iterations-per-step must be at least 1");
  }
  compare::RunOptions options = o.flags.run_options();
  options.fixed_lag.iterations_per_step = o.iterations_per_step;
  ProgressPrinter printer(o.flags.quiet);
  options.progress = printer.callback();
  options.covariances = false;  // `solve` reports estimates; `compare` asks for marginals
  // Scoring every iterate with the shared chi² only feeds the progress lines: with -q it
  // was 4% of a small solve's instructions (intel.g2o, callgrind; bench/RESULTS.md).
  options.batch.trace_chi2 = !o.flags.quiet;
  // Not const: a run that keeps every node writes the graph itself at its estimate.
  datasets::Graph graph = o.input.read(o.path);
  throw_if_interrupted();
  resolve_initial_guess(o.flags, graph, options);

  if (solver == compare::SolverName::kBatch && o.flags.init == "ekf") {
    const compare::SolverRun ekf = compare::run_solver(graph, compare::SolverName::kEkf, options);
    options.batch.initial_estimate = ekf.estimate;
    std::cout << "start       ekf estimate (" << ekf.wall_time_s << " s)\n";
  }
  compare::RunExtras extras;
  compare::SolverRun run = compare::run_solver(graph, solver, options, &extras);

  std::printf("graph       %s (%zu nodes, %zu edges)\n", o.path.c_str(), graph.num_nodes(),
              graph.num_edges());
  std::printf("solver      %s\n", run.name.c_str());
  if (solver == compare::SolverName::kBatch) {
    const batch_ls::BatchResult& b = extras.batch;
    std::printf("start       %s\n", batch_ls::to_string(options.batch.initial_guess));
    std::printf("chi2        %.10g -> %.10g\n", b.initial_chi2, b.final_chi2);
    std::printf("iterations  %d (%d successful; %d line-search halving%s)\n", b.iterations,
                b.successful_iterations, b.line_search_steps, b.line_search_steps == 1 ? "" : "s");
    std::printf("converged   %s (%s: %s)\n", b.converged ? "yes" : "NO", b.termination.c_str(),
                b.message.c_str());
    std::printf("gradient    %.3g (max norm)\n", b.gradient_max_norm);
    std::printf(
        "time        %.3f s (start %.3f s; residuals + Jacobians %.3f s, linear "
        "solver %.3f s)\n",
        b.seconds, b.initialization_seconds, b.residual_jacobian_seconds, b.linear_solver_seconds);
    std::printf("linalg      %s\n",
                batch_ls::describe(batch_ls::linear_algebra_libraries()).c_str());
  } else if (solver.kind == compare::SolverName::Kind::kFixedLag) {
    const batch_ls::FixedLagStats& f = extras.fixed_lag;
    // Poses that left the window keep their estimate at the exit: the smoother's final
    // word on them, scored by the shared objective like every other estimate.
    std::printf("chi2        %.10g -> %.10g\n", datasets::chi2(graph),
                datasets::evaluate_objective(graph, run.estimate).chi2);
    std::printf("window      %zu poses at most, %zu unknowns, largest prior %zu\n",
                f.max_window_poses, f.max_window_dof, f.max_prior_dof);
    std::printf("steps       %zu (%zu solves, %zu iterations, %zu at the cap of %d)\n", f.steps,
                f.solves, f.iterations, f.unconverged_solves, o.iterations_per_step);
    std::printf("edges       %zu skipped (on a node already marginalised)\n", f.skipped_edges);
    std::printf(
        "marginal    %zu poses, %zu points; %zu priors repaired (%zu eigenvalues "
        "raised to the floor)\n",
        f.marginalised_poses, f.marginalised_points, f.repaired_priors, f.raised_eigenvalues);
    std::printf("time        %.3f s\n", f.seconds);
  } else {
    const stochastic_map::DriverResult& f = extras.filter;
    // Nodes the filter no longer holds (EKF-SLAM's past poses) keep the estimate they had
    // when the robot left them, so the shared objective scores the filtered trajectory.
    const datasets::ObjectiveSummary s = datasets::evaluate_objective(graph, run.estimate);
    std::printf("mode        %s\n", stochastic_map::to_string(options.filter.mode));
    std::printf("chi2        %.10g -> %.10g\n", datasets::chi2(graph), s.chi2);
    std::printf("updates     %zu accepted, %zu rejected by the gate, %zu skipped\n", f.accepted,
                f.rejected, f.skipped);
    std::printf("state       %zu (covariance %.1f MB)\n", f.state_size,
                static_cast<double>(f.covariance_bytes) / 1e6);
    std::printf("time        %.3f s\n", f.seconds);
  }
  std::printf("peak memory %.1f MB\n", static_cast<double>(run.peak_rss_bytes) / 1e6);
  std::fflush(stdout);
  if (solver.is_filter()) warn_unfinished(run);
  if (solver.kind == compare::SolverName::Kind::kFixedLag && extras.fixed_lag.repaired_priors > 0) {
    std::cerr << "smap: warning: " << extras.fixed_lag.repaired_priors
              << " marginal priors were not positive definite and were repaired (eigenvalues "
                 "raised to the floor)\n";
  }
  if (solver == compare::SolverName::kBatch && !extras.batch.converged) {
    // Not the optimum: a failure, and nothing is written that could pass for it.
    std::cerr << "smap: the batch solve did not converge: stopped after " << extras.batch.iterations
              << " iterations (" << extras.batch.termination << "), final chi2 "
              << extras.batch.final_chi2
              << "; no output written (raise --max-iterations or try --init rotation-first)\n";
    return kExitFailure;
  }

  if (solver == compare::SolverName::kBatch && !o.flags.check_starts.empty()) {
    // Write the lowest optimum found; the warning above said which start reached it.
    double best = extras.batch.final_chi2;
    for (StartCheck& check : check_starts(o.flags, graph, options.batch, best)) {
      if (!check.lower || !check.result.converged || check.result.final_chi2 >= best) continue;
      best = check.result.final_chi2;
      run.estimate = std::move(check.result.estimate);
      std::printf("kept        the optimum from %s (chi2 %.10g)\n",
                  batch_ls::to_string(check.start), best);
    }
  }

  throw_if_interrupted();
  if (!o.output.empty()) {
    if (run.kept.empty()) {
      // Every node kept: its values replaced, where a copy of the graph would revalidate
      // every edge (a twentieth of intel.g2o's whole `smap solve -o`; perf).
      graph.set_values(run.estimate);
      datasets::write_graph(graph, o.output, datasets::Format::kG2o);
    } else {
      datasets::write_graph(kept_graph(graph, run), o.output, datasets::Format::kG2o);
    }
    std::printf("wrote       %s\n", o.output.c_str());
  }
  throw_if_interrupted();
  if (!o.tum.empty()) {
    datasets::write_tum(o.tum, graph, run.estimate);
    std::printf("wrote       %s\n", o.tum.c_str());
  }
  return kExitOk;
}

}  // namespace

void register_solve(CLI::App& app, Action& action) {
  auto options = std::make_shared<SolveOptions>();
  CLI::App* cmd = app.add_subcommand(
      "solve",
      "Run one solver on a graph: the stochastic map (ekf, iekf, fej), the batch "
      "optimum (batch) or the fixed-lag smoother (fixed-lag --lag L)");
  cmd->add_option("GRAPH", options->path, "Graph file (g2o, TORO .graph, iSAM .isam.txt)")
      ->required();
  cmd->add_option("--solver", options->solver, "ekf, iekf, fej, batch or fixed-lag (with --lag)")
      ->capture_default_str();
  cmd->add_option("--lag", options->lag,
                  "fixed-lag: poses in the window (a positive integer, or all)");
  cmd->add_option("--iterations-per-step", options->iterations_per_step,
                  "fixed-lag: Ceres iterations after each step that adds a constraint (a cap)")
      ->capture_default_str();
  cmd->add_option("-o,--output", options->output,
                  "Write the final estimate of every kept node (same ids, same edges) as g2o");
  cmd->add_option("--tum", options->tum,
                  "Write the pose trajectory in TUM format (timestamp tx ty tz qx qy qz qw)");
  options->input.add_to(*cmd);
  options->flags.add_to(*cmd);
  cmd->callback([options, &action] { action = [options] { return run_solve(*options); }; });
}

}  // namespace smap::cli
