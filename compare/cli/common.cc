#include "smap/compare/cli/common.h"

#include <signal.h>

#include <cmath>
#include <csignal>
#include <cstdio>
#include <fstream>
#include <iostream>
#include <sstream>
#include <stdexcept>
#include <string>
#include <vector>

#include "smap/datasets/objective.h"
#include "smap/datasets/tum.h"

namespace smap::cli {

namespace {

volatile std::sig_atomic_t g_signal = 0;

extern "C" void on_interrupt(int signal) { g_signal = signal; }

}  // namespace

void install_interrupt_handler() {
  struct sigaction action {};
  action.sa_handler = &on_interrupt;
  sigemptyset(&action.sa_mask);
  // SA_RESTART: reads and writes in progress go on; SA_RESETHAND: a second signal is
  // not caught, and ends the process at once as the user expects.
  action.sa_flags = SA_RESTART | SA_RESETHAND;
  for (const int signal : {SIGINT, SIGTERM}) ::sigaction(signal, &action, nullptr);
}

int interrupt_signal() { return g_signal; }

void throw_if_interrupted() {
  if (g_signal != 0) throw Interrupted();
}

void GraphInput::add_to(CLI::App& app) {
  app.add_option("--format", format, "Input format: auto, g2o, toro or isam")
      ->capture_default_str();
  app.add_flag("--skip-unknown-tags", skip_unknown_tags,
               "Count and skip lines with unknown tags instead of failing");
  app.add_flag("--repair-information", repair_information,
               "Replace non-positive-definite information matrices by their block diagonal "
               "(and say how many)");
}

datasets::Graph GraphInput::read(const std::string& path, datasets::ReadReport* report) const {
  datasets::ReadOptions options;
  options.format = datasets::parse_format(format);
  options.skip_unknown_tags = skip_unknown_tags;
  options.repair_information = repair_information;
  datasets::ReadReport local;
  datasets::ReadReport& r = report != nullptr ? *report : local;
  datasets::Graph graph = datasets::read_graph(path, options, &r);
  if (r.repaired_information > 0) {
    std::cerr << "smap: " << path << ": repaired " << r.repaired_information
              << " non-positive-definite information matrices (block diagonal kept)\n";
  }
  std::size_t skipped = 0;
  for (const auto& [tag, count] : r.skipped_tags) skipped += count;
  if (skipped > 0) std::cerr << "smap: " << path << ": skipped " << skipped << " lines\n";
  return graph;
}

namespace {

// A start named on the command line (--check-starts).
batch_ls::InitialGuess parse_start(const std::string& name) {
  if (name == "file") return batch_ls::InitialGuess::kFile;
  if (name == "odometry") return batch_ls::InitialGuess::kOdometry;
  if (name == "rotation-first") return batch_ls::InitialGuess::kRotationFirst;
  if (name == "chordal") return batch_ls::InitialGuess::kChordal;
  throw std::invalid_argument("--check-starts: unknown start '" + name +
                              "' (file, odometry, rotation-first or chordal)");
}

}  // namespace

void SolverFlags::add_to(CLI::App& app) {
  app.add_option("--mode", mode,
                 "Filter mode: full (keep every pose: delayed-state pose SLAM) or slam (keep "
                 "the current pose and the landmarks: EKF-SLAM)")
      ->capture_default_str();
  app.add_option("--gate", gate_probability,
                 "Filter: reject Case II updates whose NIS exceeds the chi-square quantile "
                 "at this probability (0 = no gate)")
      ->capture_default_str();
  app.add_flag("--joseph", joseph, "Filter: Joseph-form covariance update");
  app.add_option("--iekf-iterations", iekf_max_iterations, "IEKF: iteration cap")
      ->capture_default_str();
  app.add_option("--init", init,
                 "Batch start: auto (chordal for 2-D and 3-D pose graphs), file, odometry, "
                 "rotation-first (2-D), chordal or ekf (the filter's estimate)")
      ->capture_default_str();
  app.add_option("--max-iterations", max_iterations, "Batch: iteration cap (reported if hit)")
      ->capture_default_str();
  app.add_flag("--autodiff", autodiff, "Batch: autodiff cost functions instead of analytic");
  app.add_option("--robust", robust, "Batch: robust loss on every edge: none, huber or cauchy")
      ->capture_default_str();
  app.add_option("--robust-scale", robust_scale, "Batch: robust loss scale (whitened units)")
      ->capture_default_str();
  app.add_option("--memory-limit-gb", memory_limit_gb,
                 "Filter: refuse a covariance larger than this (0 = available memory)")
      ->capture_default_str();
  app.add_option("--check-starts", check_starts,
                 "Batch: solve again from these starts (comma list of file, odometry, "
                 "rotation-first, chordal) and warn when one reaches another optimum");
  app.add_flag("-q,--quiet", quiet, "No progress lines on stderr");
}

compare::RunOptions SolverFlags::run_options() const {
  compare::RunOptions o;
  if (mode == "full") {
    o.filter.mode = stochastic_map::Mode::kFull;
  } else if (mode == "slam") {
    o.filter.mode = stochastic_map::Mode::kSlam;
  } else {
    throw std::invalid_argument("--mode must be full or slam, not '" + mode + "'");
  }
  if (!(gate_probability >= 0.0 && gate_probability < 1.0)) {
    throw std::invalid_argument("--gate must be a probability in [0, 1)");
  }
  o.filter.gate_probability = gate_probability;
  o.filter.joseph = joseph;
  if (iekf_max_iterations < 1) throw std::invalid_argument("--iekf-iterations must be >= 1");
  o.filter.iekf_max_iterations = iekf_max_iterations;
  if (!(memory_limit_gb >= 0.0) || !std::isfinite(memory_limit_gb)) {
    throw std::invalid_argument("--memory-limit-gb must be >= 0");
  }
  o.filter.memory_limit_bytes = static_cast<std::size_t>(memory_limit_gb * 1e9);
  o.filter.cancel = [] { return interrupt_signal() != 0; };
  o.batch.cancel = [] { return interrupt_signal() != 0; };

  if (init == "auto") {
    // The chordal start reaches the lowest chi² on every shared dataset, and the same
    // optimum as the file's start where that one is good (bench/RESULTS.md); resolved per
    // graph by resolve_initial_guess().
    o.batch.initial_guess = batch_ls::InitialGuess::kChordal;
  } else if (init == "file") {
    o.batch.initial_guess = batch_ls::InitialGuess::kFile;
  } else if (init == "odometry") {
    o.batch.initial_guess = batch_ls::InitialGuess::kOdometry;
  } else if (init == "rotation-first") {
    o.batch.initial_guess = batch_ls::InitialGuess::kRotationFirst;
  } else if (init == "chordal") {
    o.batch.initial_guess = batch_ls::InitialGuess::kChordal;
  } else if (init == "ekf") {
    o.batch.initial_guess = batch_ls::InitialGuess::kGiven;  // filled by the caller
  } else {
    throw std::invalid_argument(
        "--init must be auto, file, odometry, rotation-first, chordal or ekf");
  }
  if (max_iterations < 1) throw std::invalid_argument("--max-iterations must be >= 1");
  std::stringstream starts(check_starts);
  for (std::string start; std::getline(starts, start, ',');) parse_start(start);
  o.batch.max_iterations = max_iterations;
  o.batch.problem.cost.family =
      autodiff ? batch_ls::CostFamily::kAutodiff : batch_ls::CostFamily::kAnalytic;
  batch_ls::RobustLoss loss;
  loss.scale = robust_scale;
  if (robust == "huber") {
    loss.kind = batch_ls::LossKind::kHuber;
  } else if (robust == "cauchy") {
    loss.kind = batch_ls::LossKind::kCauchy;
  } else if (robust != "none") {
    throw std::invalid_argument("--robust must be none, huber or cauchy");
  }
  if (loss.kind != batch_ls::LossKind::kNone) {
    if (!(robust_scale > 0.0)) throw std::invalid_argument("--robust-scale must be > 0");
    for (const datasets::EdgeKind k :
         {datasets::EdgeKind::kRelativePose2, datasets::EdgeKind::kPosePoint2,
          datasets::EdgeKind::kRelativePose3, datasets::EdgeKind::kPosePoint3}) {
      o.batch.problem.robust_loss[k] = loss;
    }
  }
  return o;
}

void warn_unfinished(const compare::SolverRun& run) {
  const nlohmann::ordered_json& d = run.details;
  if (d.contains("iekf_unconverged") && d["iekf_unconverged"].get<std::size_t>() > 0) {
    std::cerr << "smap: warning: " << run.name << ": " << d["iekf_unconverged"].get<std::size_t>()
              << " updates stopped at the iteration cap (--iekf-iterations "
              << d["iekf_max_iterations"].get<int>() << ") without converging; the worst: edge "
              << d["iekf_worst_edge"].get<std::size_t>();
    if (d["iekf_worst_line"].get<std::size_t>() != 0) {
      std::cerr << " at line " << d["iekf_worst_line"].get<std::size_t>();
    }
    std::cerr << ", step " << d["iekf_worst_step"].get<std::size_t>() << ", last step "
              << d["iekf_worst_last_step"].get<double>() << " posterior sigma (converged: at most "
              << d["iekf_tolerance"].get<double>() << ")\n";
  }
  if (d.contains("converged") && !d["converged"].get<bool>()) {
    std::cerr << "smap: warning: " << run.name << ": no convergence after "
              << d["iterations"].get<int>() << " iterations ("
              << d["termination"].get<std::string>() << "), final chi2 "
              << d["final_chi2"].get<double>()
              << ": raise --max-iterations or try --init rotation-first\n";
  }
}

std::string memory_advice(const stochastic_map::InsufficientMemory& e) {
  using stochastic_map::MemoryLimitKind;
  std::string advice;
  if (e.slam_needed_bytes() != 0 && e.slam_needed_bytes() <= e.available_bytes()) {
    advice = "--mode slam (the current pose and the landmarks) needs " +
             std::to_string(e.slam_needed_bytes()) + " bytes; or ";
  } else if (e.slam_needed_bytes() != 0) {
    advice = "--mode slam would need " + std::to_string(e.slam_needed_bytes()) + " bytes; ";
  }
  switch (e.limit_kind()) {
    case MemoryLimitKind::kAvailable:
      return advice + "--memory-limit-gb allows more than MemAvailable (with swap)";
    case MemoryLimitKind::kOption:
      return advice + "a larger --memory-limit-gb";
    case MemoryLimitKind::kAddressSpace:
      return advice + "raise the address-space limit (ulimit -v; --memory-limit-gb cannot)";
    case MemoryLimitKind::kCgroup:
      return advice +
             "run with more memory (the job's or container's memory limit; --memory-limit-gb "
             "cannot go past it)";
  }
  return advice;
}

void ProgressPrinter::operator()(const std::string& line) {
  if (quiet_) return;
  const Clock::time_point now = Clock::now();
  if (now - start_ < std::chrono::seconds(1) || now - last_ < std::chrono::seconds(1)) return;
  last_ = now;
  std::cerr << "smap: " << line << '\n';
}

std::function<void(const std::string&)> ProgressPrinter::callback() {
  return [this](const std::string& line) { (*this)(line); };
}

}  // namespace smap::cli

namespace smap::cli {

void resolve_initial_guess(const SolverFlags& flags, const datasets::Graph& graph,
                           compare::RunOptions& options) {
  if (flags.init != "auto") return;
  options.batch.initial_guess = batch_ls::default_initial_guess(graph);
}

std::vector<StartCheck> check_starts(const SolverFlags& flags, const datasets::Graph& graph,
                                     const batch_ls::BatchOptions& options, double main_chi2) {
  std::vector<StartCheck> checks;
  std::stringstream list(flags.check_starts);
  std::string name;
  while (std::getline(list, name, ',')) {
    StartCheck check;
    check.start = parse_start(name);
    if (check.start == options.initial_guess) continue;
    batch_ls::BatchOptions o = options;
    o.initial_guess = check.start;
    o.progress = nullptr;
    check.result = batch_ls::solve(graph, o);
    batch_ls::BatchResult main;
    main.final_chi2 = main_chi2;
    check.differs = !batch_ls::same_optimum(check.result, main);
    check.lower = check.differs && check.result.final_chi2 < main_chi2;
    std::printf("check start %s: chi2 %.10g (%d iterations, %.3f s)%s\n", name.c_str(),
                check.result.final_chi2, check.result.iterations, check.result.seconds,
                check.differs ? (check.lower ? " LOWER" : " higher") : " same optimum");
    if (check.differs) {
      std::cerr << "smap: warning: the batch optimum depends on the start: " << name
                << " reaches chi2 " << check.result.final_chi2 << ", "
                << batch_ls::to_string(options.initial_guess) << " reaches " << main_chi2
                << (check.lower ? " (a local minimum)" : "") << '\n';
    }
    checks.push_back(std::move(check));
  }
  std::fflush(stdout);
  return checks;
}

datasets::Estimate read_truth(const datasets::Graph& graph, const std::string& path,
                              const GraphInput& input, const std::string& match) {
  datasets::TumTimestamp timestamp = datasets::TumTimestamp::kNodeId;
  if (match == "index") {
    timestamp = datasets::TumTimestamp::kPoseIndex;
  } else if (match != "id") {
    throw std::invalid_argument("--truth-match must be id or index, not '" + match + "'");
  }
  // A TUM trajectory's first line is eight numbers, a graph file's a tag: a peek at the
  // head tells them apart (the readers then report any later problem by line).
  std::ifstream in(path, std::ios::binary);
  std::string head(4096, '\0');
  in.read(head.data(), static_cast<std::streamsize>(head.size()));
  head.resize(static_cast<std::size_t>(in.gcount()));
  const std::size_t last_newline = head.rfind('\n');
  if (in && last_newline != std::string::npos) head.resize(last_newline);
  if (datasets::looks_like_tum(head)) {
    return compare::align_truth(graph, datasets::read_tum_truth(path, graph, timestamp), path);
  }
  return compare::align_truth(graph, input.read(path), path);
}

std::vector<compare::SolverRun> run_solvers(const datasets::Graph& graph,
                                            const std::vector<compare::SolverName>& solvers,
                                            const SolverFlags& flags, compare::RunOptions options,
                                            std::vector<compare::RunExtras>* extras) {
  resolve_initial_guess(flags, graph, options);
  std::vector<compare::SolverRun> runs;
  for (const compare::SolverName s : solvers) {
    if (!flags.quiet) std::cerr << "smap: running " << compare::to_string(s) << "\n";
    if (s == compare::SolverName::kBatch && flags.init == "ekf") {
      // --init ekf: the batch starts from the EKF's estimate (run here if not listed).
      const compare::SolverRun* ekf = nullptr;
      for (const compare::SolverRun& r : runs) ekf = r.name == "ekf" ? &r : ekf;
      options.batch.initial_estimate =
          ekf != nullptr ? ekf->estimate
                         : compare::run_solver(graph, compare::SolverName::kEkf, options).estimate;
    }
    compare::RunExtras run_extras;
    runs.push_back(compare::run_solver(graph, s, options, extras ? &run_extras : nullptr));
    if (extras) extras->push_back(std::move(run_extras));
    warn_unfinished(runs.back());
    if (s == compare::SolverName::kBatch && !flags.check_starts.empty()) {
      // The comparison is against this optimum; check_starts warns if another start
      // finds a different one (then rerun with that --init).
      check_starts(flags, graph, options.batch, datasets::chi2(graph, runs.back().estimate));
    }
  }
  return runs;
}

}  // namespace smap::cli
