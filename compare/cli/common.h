// What several `smap` subcommands share: reading the graph with the same options, the
// solver options on the command line, and progress lines on stderr.
#pragma once

#include <CLI/CLI.hpp>
#include <chrono>
#include <stdexcept>
#include <string>
#include <vector>

#include "smap/batch_ls/solve.h"
#include "smap/compare/runner.h"
#include "smap/datasets/graph.h"
#include "smap/datasets/io.h"
#include "smap/stochastic_map/driver.h"

namespace smap::cli {

/// --format, --skip-unknown-tags, --repair-information.
struct GraphInput {
  std::string format = "auto";
  bool skip_unknown_tags = false;
  bool repair_information = false;

  void add_to(CLI::App& app);
  datasets::Graph read(const std::string& path, datasets::ReadReport* report = nullptr) const;
};

/// The solver options every solving subcommand takes (--mode, --gate, --joseph,
/// --iekf-iterations, --init, --max-iterations, --autodiff, --robust, --memory-limit-gb).
struct SolverFlags {
  std::string mode = "full";
  double gate_probability = 0.0;
  bool joseph = false;
  int iekf_max_iterations = 10;
  std::string init = "auto";
  int max_iterations = 1000;
  bool autodiff = false;
  std::string robust = "none";
  double robust_scale = 1.0;
  double memory_limit_gb = 0.0;
  std::string check_starts;
  bool quiet = false;

  void add_to(CLI::App& app);
  /// Options for compare::run_solver, polling interrupt_signal(); throws
  /// std::invalid_argument on a bad value.
  compare::RunOptions run_options() const;
};

/// SIGINT and SIGTERM set a flag and nothing else (async-signal-safe); the solvers poll
/// it (DriverOptions::cancel, BatchOptions::cancel, set by SolverFlags::run_options) and
/// stop, and the command exits 128 + signal ("smap: interrupted", 130 for SIGINT) without
/// writing its outputs. The handler is installed once (SA_RESETHAND: a second signal
/// kills at once, the writers keep it blocked while a file is renamed into place).
void install_interrupt_handler();
/// The signal received since install_interrupt_handler(), 0 if none.
int interrupt_signal();
/// Thrown by throw_if_interrupted() once a signal arrived.
class Interrupted : public std::runtime_error {
 public:
  Interrupted() : std::runtime_error("interrupted") {}
};
/// Before each output a command writes: stop there if a signal arrived.
void throw_if_interrupted();

/// Warning lines on stderr for what a run did not finish: IEKF updates stopped at the
/// iteration cap, a batch solve that did not converge (from SolverRun::details).
void warn_unfinished(const compare::SolverRun& run);

/// What to do about a covariance that does not fit: the SLAM mode's bytes, or the limit
/// to raise (--memory-limit-gb past MemAvailable; the job's or shell's limit otherwise).
std::string memory_advice(const stochastic_map::InsufficientMemory& e);

/// --init auto: batch_ls::default_initial_guess (chordal in 2-D and 3-D).
void resolve_initial_guess(const SolverFlags& flags, const datasets::Graph& graph,
                           compare::RunOptions& options);

/// The batch solve from one more start (--check-starts), against the one already made.
struct StartCheck {
  batch_ls::InitialGuess start = batch_ls::InitialGuess::kFile;
  batch_ls::BatchResult result;
  bool lower = false;    ///< reached a lower optimum than the main solve
  bool differs = false;  ///< reached another optimum (not batch_ls::same_optimum)
};

/// --check-starts LIST: solves `graph` again from every start in the comma list (file,
/// odometry, rotation-first, chordal; the main solve's own start is skipped), prints one
/// line per start on stdout and a warning on stderr for each that reaches an optimum other
/// than `main_chi2`'s. Throws std::invalid_argument on an unknown start name.
std::vector<StartCheck> check_starts(const SolverFlags& flags, const datasets::Graph& graph,
                                     const batch_ls::BatchOptions& options, double main_chi2);

/// The ground truth of `graph` for compare::compare_runs, from a graph file (matched by
/// node id, read with `input`'s options) or a TUM trajectory (datasets/tum.h; detected by
/// its content; `match` "id": the timestamp column holds the pose ids, "index": line k
/// is the k-th pose). Throws datasets::ParseError naming the file, std::invalid_argument
/// for another `match`.
datasets::Estimate read_truth(const datasets::Graph& graph, const std::string& path,
                              const GraphInput& input, const std::string& match = "id");

/// Runs `solvers` in order on `graph` as `smap compare` does (and `smap.compare` in
/// Python): with --init ekf the batch starts from the EKF's estimate (the EKF is run for
/// it when not listed); a line per solver on stderr unless flags.quiet, and
/// warn_unfinished() after each run. `extras`, when given, receives each run's RunExtras.
std::vector<compare::SolverRun> run_solvers(const datasets::Graph& graph,
                                            const std::vector<compare::SolverName>& solvers,
                                            const SolverFlags& flags, compare::RunOptions options,
                                            std::vector<compare::RunExtras>* extras = nullptr);

/// Prints progress lines on stderr for runs longer than a second, at most one a second.
class ProgressPrinter {
 public:
  explicit ProgressPrinter(bool quiet) : quiet_(quiet) {}
  void operator()(const std::string& line);
  /// A callable that forwards to this printer (which must outlive it).
  std::function<void(const std::string&)> callback();

 private:
  using Clock = std::chrono::steady_clock;
  bool quiet_;
  Clock::time_point start_ = Clock::now();
  Clock::time_point last_ = start_;
};

}  // namespace smap::cli
