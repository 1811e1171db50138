// The online comparison (docs/REPORT.md "Online"; docs/ARCHITECTURE.md "The online
// comparison"): at checkpoints t of the arrival steps (datasets/prefix.h), each estimator's
// current estimate of G_t — the graph after step t — scored against the prefix optimum
// x*_t = argmin chi²(G_t), solved from scratch by the batch solver with its own start so that
// the reference depends on no estimator, with the functions of the offline report
// (compare/metrics.h); and what each estimator has cost up to t. At the last step G_t is the
// graph and x*_t its optimum: the last rows are the offline comparison.
#pragma once

#include <cstddef>
#include <functional>
#include <memory>
#include <optional>
#include <stdexcept>
#include <string>
#include <vector>

#include "smap/batch_ls/fixed_lag.h"
#include "smap/batch_ls/incremental.h"
#include "smap/batch_ls/solve.h"
#include "smap/compare/metrics.h"
#include "smap/compare/online_report.h"
#include "smap/compare/runner.h"
#include "smap/datasets/graph.h"
#include "smap/datasets/prefix.h"
#include "smap/stochastic_map/driver.h"

namespace smap::compare {

/// An estimator that takes a graph's arrival steps one by one (a filter, the incremental
/// solver, a fixed-lag smoother). run_online() times advance_to() and nothing else.
class OnlineEstimator {
 public:
  virtual ~OnlineEstimator() = default;
  virtual const std::string& name() const = 0;
  /// Takes its steps until `steps` of them are done (steps only grows).
  virtual void advance_to(std::size_t steps) = 0;
  /// Its current estimate of G_t's nodes as a run on prefix.graph (prefix.steps steps done):
  /// the estimate, the nodes it keeps (empty: all), its marginal covariances where it has
  /// them (tangents of compare/metrics.h).
  virtual SolverRun current(const datasets::Prefix& prefix) const = 0;
  /// true when the current estimate is a minimiser of chi²(G_t) it reached itself (the
  /// incremental solver right after a re-solve); the report then says whether it is the
  /// minimum x*_t is. nullopt for estimators that hold no minimiser.
  virtual std::optional<bool> at_optimum() const { return std::nullopt; }
};

/// The stochastic map's filter (ekf, iekf, fej as options.solver says) run step by step
/// (stochastic_map::FilterRun), in options.mode; the covariance is allocated at its first step.
std::unique_ptr<OnlineEstimator> make_filter_estimator(const datasets::Graph& graph,
                                                       std::string name,
                                                       stochastic_map::DriverOptions options);
/// The incremental batch solver (batch_ls/incremental.h) on options.schedule; with
/// resolve_at_checkpoints it also re-solves whenever advance_to() arrives (at every
/// checkpoint). No covariance.
std::unique_ptr<OnlineEstimator> make_incremental_estimator(const datasets::Graph& graph,
                                                            std::string name,
                                                            batch_ls::IncrementalOptions options,
                                                            bool resolve_at_checkpoints = false);

/// The fixed-lag smoother (batch_ls/fixed_lag.h) step by step, on options.lag. Its
/// estimate of G_t: each pose that left the window at its exit value, the window at its
/// current one; with options.covariances, each node's covariance (the window's marginal now,
/// a departed node's at its exit), computed in current(), outside the timed advance_to().
/// Edges on marginalised poses are skipped by the smoother, and still scored: chi²(G_t) is
/// over every edge of G_t, so the ratio shows what skipping them costs.
std::unique_ptr<OnlineEstimator> make_fixed_lag_estimator(const datasets::Graph& graph,
                                                          std::string name,
                                                          batch_ls::FixedLagOptions options);

/// The online estimator of `solver`, run as run_solver() runs it offline
/// (filter_options(), fixed_lag_options()): a filter or the fixed-lag smoother, named
/// to_string(solver). Throws std::invalid_argument for batch: the batch solver's online
/// forms are x*_t itself and make_incremental_estimator().
std::unique_ptr<OnlineEstimator> make_online_estimator(const datasets::Graph& graph,
                                                       SolverName solver,
                                                       const RunOptions& options);

struct OnlineProgress {
  std::size_t checkpoint = 0;  ///< checkpoints done
  std::size_t checkpoints = 0;
  std::size_t step = 0;  ///< its step
  std::size_t steps = 0;
  double elapsed_s = 0.0;
  double remaining_s = kNotAvailable;  ///< estimated; NaN before two checkpoints
};

/// What run_online() shows an observer at each checkpoint (tests check every estimator
/// against the reference here).
struct CheckpointView {
  const datasets::Prefix& prefix;
  const SolverRun& optimum;            ///< x*_t, named "batch"
  const std::vector<SolverRun>& runs;  ///< the estimators' current runs, in their order
};

struct OnlineOptions {
  /// Step numbers in 1..steps, increasing (datasets::checkpoints_evenly / _every).
  std::vector<std::size_t> checkpoints;
  /// The from-scratch solve of every G_t (its own start: options.initial_guess; kGiven is
  /// refused). With auto_initial_guess the start is chosen per prefix as `smap solve
  /// --init auto` does in 2-D: chordal for a 2-D G_t, the file's values otherwise.
  batch_ls::BatchOptions reference;
  bool auto_initial_guess = true;
  /// Relative chi² difference within which a re-solved estimator is at "the same" minimum.
  double same_minimum_tolerance = 1e-6;
  /// Called after each checkpoint (the library never prints).
  std::function<void(const OnlineProgress&)> progress;
  /// Polled between checkpoints and estimators; true stops the run with Cancelled.
  std::function<bool()> cancel;
  std::function<void(const CheckpointView&)> observer;
};

/// Thrown by run_online() when OnlineOptions::cancel asked it to stop.
class OnlineCancelled : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

struct OnlineResult {
  std::size_t steps = 0;         ///< arrival steps of the graph
  std::vector<OnlineRow> rows;   ///< checkpoint by checkpoint, estimators in their order
  double reference_cpu_s = 0.0;  ///< the prefix solves, CPU seconds (no estimator's cost)
};

/// Runs every estimator through the checkpoints. Throws std::invalid_argument on bad
/// checkpoints or a kGiven reference start, what an estimator or the reference solve
/// throws, OnlineCancelled.
OnlineResult run_online(const datasets::Graph& graph,
                        const std::vector<std::unique_ptr<OnlineEstimator>>& estimators,
                        const OnlineOptions& options);

/// Where a row's estimate lies relative to x*_t ("same", "higher", "lower") given both
/// objectives over G_t: within `tolerance` relative, or both zero to round-off, is "same".
std::string classify_minimum(double chi2, double chi2_optimum, std::size_t weighted_edges,
                             double tolerance);

}  // namespace smap::compare
