#include "smap/compare/online.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <stdexcept>
#include <utility>

#include "smap/compare/resources.h"
#include "smap/datasets/describe.h"
#include "smap/datasets/objective.h"

namespace smap::compare {

namespace {

using Clock = std::chrono::steady_clock;

class FilterEstimator final : public OnlineEstimator {
 public:
  FilterEstimator(const datasets::Graph& graph, std::string name,
                  stochastic_map::DriverOptions options)
      : graph_(graph), name_(std::move(name)), options_(std::move(options)) {}

  const std::string& name() const override { return name_; }

  void advance_to(std::size_t steps) override {
    // Allocated at the first step, so that the covariance's allocation is its cost.
    if (!run_) run_ = std::make_unique<stochastic_map::FilterRun>(graph_, options_);
    while (run_->steps_done() < steps && run_->step()) {
    }
  }

  SolverRun current(const datasets::Prefix& prefix) const override {
    SolverRun run;
    run.name = name_;
    const std::size_t n = prefix.nodes.size();
    run.estimate.reserve(n);
    run.kept.assign(n, false);
    run.covariances.assign(n, Covariance());
    for (std::size_t k = 0; k < n; ++k) {
      const std::size_t i = prefix.nodes[k];
      if (run_ && run_->in_map(i)) {
        run.estimate.push_back(run_->estimate(i));
        run.kept[k] = true;
        run.covariances[k] = run_->map().covariance(graph_.nodes()[i].id);
      } else {
        run.estimate.push_back(run_ ? run_->estimate(i) : graph_.nodes()[i].value);
      }
    }
    return run;
  }

 private:
  const datasets::Graph& graph_;
  std::string name_;
  stochastic_map::DriverOptions options_;
  std::unique_ptr<stochastic_map::FilterRun> run_;
};

class IncrementalEstimator final : public OnlineEstimator {
 public:
  IncrementalEstimator(const datasets::Graph& graph, std::string name,
                       batch_ls::IncrementalOptions options, bool resolve_at_checkpoints)
      : graph_(graph),
        name_(std::move(name)),
        options_(std::move(options)),
        resolve_at_checkpoints_(resolve_at_checkpoints) {}

  const std::string& name() const override { return name_; }

  void advance_to(std::size_t steps) override {
    if (!solver_) solver_ = std::make_unique<batch_ls::IncrementalSolver>(graph_, options_);
    while (solver_->steps_done() < steps && solver_->step()) {
    }
    if (resolve_at_checkpoints_ && !solver_->at_optimum()) solver_->resolve();
  }

  SolverRun current(const datasets::Prefix& prefix) const override {
    SolverRun run;
    run.name = name_;
    run.estimate = solver_ ? datasets::restrict_to(prefix, solver_->estimate())
                           : datasets::restrict_to(prefix, graph_.values());
    return run;
  }

  std::optional<bool> at_optimum() const override { return solver_ ? solver_->at_optimum() : true; }

 private:
  const datasets::Graph& graph_;
  std::string name_;
  batch_ls::IncrementalOptions options_;
  bool resolve_at_checkpoints_;
  std::unique_ptr<batch_ls::IncrementalSolver> solver_;
};

class FixedLagEstimator final : public OnlineEstimator {
 public:
  FixedLagEstimator(const datasets::Graph& graph, std::string name,
                    batch_ls::FixedLagOptions options)
      : graph_(graph), name_(std::move(name)), options_(std::move(options)) {}

  const std::string& name() const override { return name_; }

  void advance_to(std::size_t steps) override {
    // Made at the first step, so that setting up its problem is part of its cost.
    if (!smoother_) smoother_ = std::make_unique<batch_ls::FixedLagSmoother>(graph_, options_);
    smoother_->advance(std::min(steps, smoother_->num_steps()));
  }

  SolverRun current(const datasets::Prefix& prefix) const override {
    SolverRun run;
    run.name = name_;
    if (!smoother_) {
      run.estimate = datasets::restrict_to(prefix, graph_.values());
      return run;
    }
    run.estimate = datasets::restrict_to(prefix, smoother_->estimate());
    if (options_.covariances) {
      const std::vector<Eigen::MatrixXd> all = smoother_->covariances();
      run.covariances.assign(prefix.nodes.size(), Covariance());
      for (std::size_t k = 0; k < prefix.nodes.size(); ++k) {
        run.covariances[k] = all[prefix.nodes[k]];
      }
    }
    return run;
  }

 private:
  const datasets::Graph& graph_;
  std::string name_;
  batch_ls::FixedLagOptions options_;
  std::unique_ptr<batch_ls::FixedLagSmoother> smoother_;
};

// x*_t: the batch optimum of G_t from its own start. A G_t without edges (the first root)
// is its own optimum, chi² = 0.
SolverRun prefix_optimum(const datasets::Prefix& prefix, const OnlineOptions& options) {
  SolverRun run;
  run.name = "batch";
  if (prefix.graph.num_edges() == 0) {
    run.estimate = prefix.graph.values();
    return run;
  }
  batch_ls::BatchOptions batch = options.reference;
  if (options.auto_initial_guess) {
    batch.initial_guess = prefix.graph.dimension() == 2 ? batch_ls::InitialGuess::kChordal
                                                        : batch_ls::InitialGuess::kFile;
  }
  run.estimate = batch_ls::solve(prefix.graph, batch).estimate;
  return run;
}

}  // namespace

std::unique_ptr<OnlineEstimator> make_filter_estimator(const datasets::Graph& graph,
                                                       std::string name,
                                                       stochastic_map::DriverOptions options) {
  return std::make_unique<FilterEstimator>(graph, std::move(name), std::move(options));
}

std::unique_ptr<OnlineEstimator> make_incremental_estimator(const datasets::Graph& graph,
                                                            std::string name,
                                                            batch_ls::IncrementalOptions options,
                                                            bool resolve_at_checkpoints) {
  return std::make_unique<IncrementalEstimator>(graph, std::move(name), std::move(options),
                                                resolve_at_checkpoints);
}

std::unique_ptr<OnlineEstimator> make_fixed_lag_estimator(const datasets::Graph& graph,
                                                          std::string name,
                                                          batch_ls::FixedLagOptions options) {
  return std::make_unique<FixedLagEstimator>(graph, std::move(name), std::move(options));
}

std::unique_ptr<OnlineEstimator> make_online_estimator(const datasets::Graph& graph,
                                                       SolverName solver,
                                                       const RunOptions& options) {
  if (solver.is_filter()) {
    return make_filter_estimator(graph, to_string(solver), filter_options(options, solver));
  }
  if (solver.kind == SolverName::Kind::kFixedLag) {
    return make_fixed_lag_estimator(graph, to_string(solver), fixed_lag_options(options, solver));
  }
  throw std::invalid_argument("online comparison: '" + to_string(solver) +
                              "' has no online form (x*_t is the batch solve of each prefix; "
                              "the incremental solver holds it online)");
}

std::string classify_minimum(double chi2, double chi2_optimum, std::size_t weighted_edges,
                             double tolerance) {
  if (objective_is_exact(chi2_optimum, weighted_edges) &&
      objective_is_exact(chi2, weighted_edges)) {
    return "same";
  }
  if (std::abs(chi2 - chi2_optimum) <= tolerance * std::abs(chi2_optimum)) return "same";
  return chi2 > chi2_optimum ? "higher" : "lower";
}

OnlineResult run_online(const datasets::Graph& graph,
                        const std::vector<std::unique_ptr<OnlineEstimator>>& estimators,
                        const OnlineOptions& options) {
  if (options.reference.initial_guess == batch_ls::InitialGuess::kGiven &&
      !options.auto_initial_guess) {
    throw std::invalid_argument(
        "online comparison: the prefix optimum needs its own start (file, odometry, "
        "rotation-first or chordal), not a given estimate");
  }
  const std::vector<datasets::ArrivalStep> steps = datasets::arrival_steps(graph);
  OnlineResult result;
  result.steps = steps.size();
  for (std::size_t k = 0; k < options.checkpoints.size(); ++k) {
    const std::size_t t = options.checkpoints[k];
    if (t < 1 || t > steps.size() || (k > 0 && t <= options.checkpoints[k - 1])) {
      throw std::invalid_argument("online comparison: checkpoint " + std::to_string(t) +
                                  " is not an increasing step number in 1.." +
                                  std::to_string(steps.size()));
    }
  }
  const auto check_cancel = [&](std::size_t t) {
    if (options.cancel && options.cancel()) {
      throw OnlineCancelled(datasets::with_source(graph, "online comparison cancelled at step " +
                                                             std::to_string(t) + " of " +
                                                             std::to_string(steps.size())));
    }
  };

  std::vector<double> wall(estimators.size(), 0.0);
  std::vector<double> cpu(estimators.size(), 0.0);
  const Clock::time_point start = Clock::now();
  std::vector<std::pair<std::size_t, double>> elapsed_at;  // (step, seconds) per checkpoint
  for (std::size_t k = 0; k < options.checkpoints.size(); ++k) {
    const std::size_t t = options.checkpoints[k];
    check_cancel(t);
    const datasets::Prefix prefix = datasets::prefix_graph(graph, steps, t);
    const double reference_cpu0 = process_cpu_seconds();
    const SolverRun optimum = prefix_optimum(prefix, options);
    result.reference_cpu_s += process_cpu_seconds() - reference_cpu0;
    const datasets::ObjectiveSummary optimum_objective =
        datasets::evaluate_objective(prefix.graph, optimum.estimate);

    std::vector<SolverRun> runs;
    runs.reserve(estimators.size());
    for (std::size_t j = 0; j < estimators.size(); ++j) {
      check_cancel(t);
      OnlineEstimator& estimator = *estimators[j];
      const double cpu0 = process_cpu_seconds();
      const Clock::time_point wall0 = Clock::now();
      estimator.advance_to(t);
      wall[j] += std::chrono::duration<double>(Clock::now() - wall0).count();
      cpu[j] += process_cpu_seconds() - cpu0;

      runs.push_back(estimator.current(prefix));
      const SolverRun& run = runs.back();
      const FilterVsOptimum vs = compare_to_optimum(prefix.graph, run, optimum);
      const RunScore score = score_run(prefix.graph, run);
      OnlineRow row;
      row.step = t;
      row.edges = prefix.graph.num_edges();
      row.solver = estimator.name();
      row.objective = score.objective;
      row.objective_edges = score.objective_edges;
      row.optimum_objective = optimum_objective.chi2;
      // On the edges both keep, null where chi²(x*_t) is exact: the offline report's rule.
      row.objective_ratio = vs.objective_ratio;
      row.position_rmse = vs.position_rmse;
      row.rotation_rmse_rad = vs.rotation_rmse_rad;
      row.nees_mean = vs.nees_mean;
      row.cumulative_wall_s = wall[j];
      row.cumulative_cpu_s = cpu[j];
      if (const std::optional<bool> at = estimator.at_optimum(); at && *at) {
        row.minimum =
            classify_minimum(score.objective, optimum_objective.chi2,
                             optimum_objective.weighted_edges, options.same_minimum_tolerance);
      }
      result.rows.push_back(row);
    }
    if (options.observer) options.observer(CheckpointView{prefix, optimum, runs});

    const double elapsed = std::chrono::duration<double>(Clock::now() - start).count();
    elapsed_at.emplace_back(t, elapsed);
    if (options.progress) {
      OnlineProgress p;
      p.checkpoint = k + 1;
      p.checkpoints = options.checkpoints.size();
      p.step = t;
      p.steps = steps.size();
      p.elapsed_s = elapsed;
      // Time to step t grows like t^p: the filters' updates and the prefix solves grow
      // with the state, so a linear extrapolation would promise too early an end. p is
      // fitted on the last two checkpoints and kept in [1, 3] (O(n²) updates, n ∝ t).
      if (elapsed_at.size() >= 2) {
        const auto [t1, e1] = elapsed_at[elapsed_at.size() - 2];
        double power = 1.0;
        if (e1 > 0.0 && elapsed > e1) {
          power = std::log(elapsed / e1) / std::log(static_cast<double>(t) / t1);
        }
        power = std::clamp(power, 1.0, 3.0);
        const double last = static_cast<double>(options.checkpoints.back());
        p.remaining_s = elapsed * (std::pow(last / static_cast<double>(t), power) - 1.0);
      }
      options.progress(p);
    }
  }
  return result;
}

}  // namespace smap::compare
