// Batch least squares on the shared datasets (docs/BATCH.md "Benchmarks"):
//   BM_Evaluate    one residual + Jacobian evaluation of the whole problem, analytic vs
//                  autodiff (the cost-function speed alone);
//   BM_Solve       the full solve from the file's values, analytic/autodiff ×
//                  SuiteSparse/Eigen, with chi², iterations and peak memory as counters;
//   BM_Covariance  all marginal covariances at the optimum, ceres::Covariance vs CHOLMOD.
// With --smap_table=FILE (or - for stdout) it instead writes the markdown tables quoted in
// bench/RESULTS.md: per dataset initial/final chi², iterations, convergence, times, the
// best start (file / odometry / rotation-first / chordal) and the covariance times; with
// --smap_policy=FILE the time to the optimum of each solver policy (LM, dogleg, GN,
// tolerances, Ceres' trust-region options), --smap_policies=NAME,NAME to run only those,
// --smap_start=file|odometry|rotation-first to start every policy there instead of at --init
// auto's start.
//
// Datasets: --smap_datasets=small (default: a short run), 2d, 3d, all, or a comma list of
// paths under datasets/data (e.g. 2d/intel_943.g2o,2d/M3500b.graph).
#include <benchmark/benchmark.h>
#include <ceres/crs_matrix.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <functional>
#include <iostream>
#include <map>
#include <memory>
#include <optional>
#include <sstream>
#include <stdexcept>
#include <string>
#include <vector>

#include "smap/batch_ls/covariance.h"
#include "smap/batch_ls/linear_algebra.h"
#include "smap/batch_ls/problem.h"
#include "smap/batch_ls/solve.h"
#include "smap/compare/resources.h"
#include "smap/datasets/io.h"
#include "smap/datasets/objective.h"

namespace {

namespace bl = smap::batch_ls;
namespace ds = smap::datasets;

const std::vector<std::string> kSmall = {"2d/intel_943.g2o", "2d/input_MITb_g2o.g2o",
                                         "2d/FR079_P_toro.graph"};
const std::vector<std::string> k2d = {"2d/intel.g2o",
                                      "2d/input_INTEL_g2o.g2o",
                                      "2d/intel_943.g2o",
                                      "2d/input_MITb_g2o.g2o",
                                      "2d/killian.g2o",
                                      "2d/input_M3500_g2o.g2o",
                                      "2d/input_M3500b_g2o.g2o",
                                      "2d/M3500a.graph",
                                      "2d/M3500b.graph",
                                      "2d/M3500c.graph",
                                      "2d/manhattanOlson3500.g2o",
                                      "2d/manhattan.g2o",
                                      "2d/FR079_P_toro.graph",
                                      "2d/FRH_P_toro.graph",
                                      "2d/city10000.g2o",
                                      "2d/ais2klinik.g2o",
                                      "landmark/victoria_park.g2o"};
const std::vector<std::string> k3d = {"3d/tinyGrid3D.g2o",
                                      "3d/smallGrid3D.g2o",
                                      "3d/sphere2500.g2o",
                                      "3d/sphere2500a.g2o",
                                      "3d/sphere_bignoise_vertex3.g2o",
                                      "3d/parking-garage.g2o",
                                      "3d/cubicle.g2o"};

std::string data_path(const std::string& name) { return std::string(SMAP_DATA_DIR) + "/" + name; }

bool exists(const std::string& name) { return std::ifstream(data_path(name)).good(); }

// Graphs are read once per process. cubicle.g2o needs its information repaired
// (MANIFEST: 5021 indefinite matrices); every other file is read as it is.
const ds::Graph& graph_of(const std::string& name) {
  static std::map<std::string, std::unique_ptr<ds::Graph>> cache;
  auto& slot = cache[name];
  if (!slot) {
    ds::ReadOptions options;
    options.repair_information = name.find("cubicle") != std::string::npos;
    slot = std::make_unique<ds::Graph>(ds::read_graph(data_path(name), options));
  }
  return *slot;
}

bl::BatchOptions options_for(bl::CostFamily family, bl::SparseLibrary library) {
  bl::BatchOptions options;
  options.problem.cost.family = family;
  options.sparse_library = library;
  options.trace_chi2 = false;  // keep the timed loop to Ceres' own work
  return options;
}

// The optimum (analytic, SuiteSparse, from the file), computed once per dataset.
const bl::BatchResult& optimum_of(const std::string& name) {
  static std::map<std::string, bl::BatchResult> cache;
  auto it = cache.find(name);
  if (it == cache.end()) {
    it = cache
             .emplace(name, bl::solve(graph_of(name), options_for(bl::CostFamily::kAnalytic,
                                                                  bl::SparseLibrary::kSuiteSparse)))
             .first;
  }
  return it->second;
}

double mib(std::size_t bytes) { return static_cast<double>(bytes) / (1024.0 * 1024.0); }

void BM_Evaluate(benchmark::State& state, std::string name, bl::CostFamily family) {
  const ds::Graph& graph = graph_of(name);
  bl::ProblemOptions options;
  options.cost.family = family;
  bl::BatchProblem problem(graph, graph.values(), options);
  ceres::Problem::EvaluateOptions evaluate;
  evaluate.num_threads = 1;
  ceres::CRSMatrix jacobian;
  std::vector<double> residuals;
  double cost = 0;
  for (auto _ : state) {
    problem.problem().Evaluate(evaluate, &cost, &residuals, nullptr, &jacobian);
    benchmark::DoNotOptimize(cost);
  }
  state.counters["residual_blocks"] = static_cast<double>(graph.num_edges());
}

void BM_Solve(benchmark::State& state, std::string name, bl::CostFamily family,
              bl::SparseLibrary library) {
  const ds::Graph& graph = graph_of(name);
  const bl::BatchOptions options = options_for(family, library);
  bl::BatchResult result;
  std::size_t peak = 0;
  for (auto _ : state) {
    const std::size_t baseline = smap::compare::current_rss_bytes();
    smap::compare::reset_peak_rss();
    result = bl::solve(graph, options);
    peak = std::max(peak, smap::compare::peak_rss_bytes() -
                              std::min(baseline, smap::compare::peak_rss_bytes()));
  }
  state.counters["initial_chi2"] = result.initial_chi2;
  state.counters["final_chi2"] = result.final_chi2;
  state.counters["iterations"] = result.iterations;
  state.counters["converged"] = result.converged ? 1 : 0;
  state.counters["eval_s"] = result.residual_jacobian_seconds;
  state.counters["linear_s"] = result.linear_solver_seconds;
  state.counters["peak_MiB"] = mib(peak);
}

void BM_Covariance(benchmark::State& state, std::string name, bl::CovarianceMethod method,
                   bl::InverseStrategy strategy) {
  const ds::Graph& graph = graph_of(name);
  const bl::BatchResult& optimum = optimum_of(name);
  bl::BatchProblem problem(graph, optimum.estimate);
  bl::CovarianceOptions options;
  options.method = method;
  options.strategy = strategy;
  bl::MarginalCovariances covariances;
  for (auto _ : state) {
    covariances = bl::marginal_covariances(problem, options);
    benchmark::DoNotOptimize(covariances.blocks.data());
  }
  state.counters["nodes"] = static_cast<double>(covariances.nodes.size());
  state.counters["factor_nnz"] = static_cast<double>(covariances.factor_nonzeros);
  state.SetLabel(covariances.method);
}

// ---------------------------------------------------------------------------------------
// The tables for bench/RESULTS.md.
// ---------------------------------------------------------------------------------------

std::string fixed(double v, int digits) {
  char buffer[64];
  std::snprintf(buffer, sizeof buffer, "%.*f", digits, v);
  return buffer;
}

std::string general(double v) {
  char buffer[64];
  std::snprintf(buffer, sizeof buffer, "%.6g", v);
  return buffer;
}

// One measurement, run in a child process of its own so that its peak resident set is its
// own: a process that had solved before keeps the freed heap and would hide the growth.
struct Measured {
  std::map<std::string, double> numbers;
  std::string text;   ///< e.g. the convergence outcome
  std::string error;  ///< non-empty when the child failed
  double operator[](const std::string& key) const {
    const auto it = numbers.find(key);
    return it == numbers.end() ? NAN : it->second;
  }
};

template <typename Work>
Measured in_child(const Work& work) {
  int fd[2];
  if (pipe(fd) != 0) throw std::runtime_error("pipe failed");
  const pid_t pid = fork();
  if (pid < 0) throw std::runtime_error("fork failed");
  if (pid == 0) {
    close(fd[0]);
    std::string out;
    try {
      Measured m;
      work(m);
      char line[128];
      for (const auto& [key, value] : m.numbers) {
        std::snprintf(line, sizeof line, "%s %.17g\n", key.c_str(), value);
        out += line;
      }
      out += "text " + m.text + "\n";
    } catch (const std::exception& e) {
      out = std::string("error ") + e.what() + "\n";
    }
    std::size_t done = 0;
    while (done < out.size()) {
      const ssize_t n = write(fd[1], out.data() + done, out.size() - done);
      if (n <= 0) break;
      done += static_cast<std::size_t>(n);
    }
    _exit(0);
  }
  close(fd[1]);
  std::string text;
  char buffer[4096];
  for (ssize_t n; (n = read(fd[0], buffer, sizeof buffer)) > 0;)
    text.append(buffer, static_cast<std::size_t>(n));
  close(fd[0]);
  int status = 0;
  waitpid(pid, &status, 0);
  Measured m;
  std::stringstream lines(text);
  std::string line;
  while (std::getline(lines, line)) {
    const std::size_t space = line.find(' ');
    const std::string key = line.substr(0, space);
    const std::string value = space == std::string::npos ? "" : line.substr(space + 1);
    if (key == "text") {
      m.text = value;
    } else if (key == "error") {
      m.error = value;
    } else if (!key.empty()) {
      m.numbers[key] = std::strtod(value.c_str(), nullptr);
    }
  }
  if (text.empty())
    m.error = "the measurement process died (status " + std::to_string(status) + ")";
  return m;
}

ds::Graph read(const std::string& name) {
  ds::ReadOptions options;
  options.repair_information = name.find("cubicle") != std::string::npos;
  return ds::read_graph(data_path(name), options);
}

Measured measure_solve(const std::string& name, const bl::BatchOptions& options) {
  return in_child([&](Measured& m) {
    const ds::Graph graph = read(name);
    const std::size_t baseline = smap::compare::current_rss_bytes();
    smap::compare::reset_peak_rss();
    const bl::BatchResult r = bl::solve(graph, options);
    const std::size_t peak = smap::compare::peak_rss_bytes();
    m.numbers["nodes"] = static_cast<double>(graph.num_nodes());
    m.numbers["edges"] = static_cast<double>(graph.num_edges());
    m.numbers["dimension"] = graph.dimension();
    m.numbers["initial_chi2"] = r.initial_chi2;
    m.numbers["final_chi2"] = r.final_chi2;
    m.numbers["iterations"] = r.iterations;
    m.numbers["converged"] = r.converged ? 1 : 0;
    m.numbers["gradient"] = r.gradient_max_norm;
    m.numbers["seconds"] = r.seconds;
    m.numbers["eval_seconds"] = r.residual_jacobian_seconds;
    m.numbers["init_seconds"] = r.initialization_seconds;
    m.numbers["peak_mib"] = mib(peak > baseline ? peak - baseline : 0);
    m.text = r.converged ? "yes" : "no (" + r.termination + ")";
  });
}

std::string cell(const Measured& m, const std::string& key, int digits = -1) {
  if (!m.error.empty()) return "failed: " + m.error;
  return digits < 0 ? general(m[key]) : fixed(m[key], digits);
}

void write_tables(std::ostream& out, const std::vector<std::string>& names) {
  out << "### Solve from the file's initial values (LM, SPARSE_NORMAL_CHOLESKY, 2 threads, "
         "cap 1000 iterations)\n\n"
      << "chi² = Σ rᵀΩr (g2o's convention; Ceres' cost × 2). Times in seconds (Ceres' total); "
         "eval = residual + Jacobian evaluation time from Ceres' summary; peak = growth of "
         "the resident set during the solve (each run in a fresh process); plain = 2-D poses "
         "as plain blocks instead of Pose2Manifold.\n\n"
      << "| dataset | nodes | edges | initial chi² | final chi² | iterations | converged | "
         "‖g‖∞ | time analytic | time autodiff | eval analytic | eval autodiff | eval "
         "autodiff/analytic | time Eigen sparse | time plain | peak MiB SuiteSparse | peak "
         "MiB Eigen |\n"
      << "|---|---:|---:|---:|---:|---:|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|\n";
  for (const std::string& name : names) {
    bl::BatchOptions options =
        options_for(bl::CostFamily::kAnalytic, bl::SparseLibrary::kSuiteSparse);
    const Measured a = measure_solve(name, options);
    const Measured autodiff = measure_solve(
        name, options_for(bl::CostFamily::kAutodiff, bl::SparseLibrary::kSuiteSparse));
    const Measured eigen =
        measure_solve(name, options_for(bl::CostFamily::kAnalytic, bl::SparseLibrary::kEigen));
    std::string plain_time = "n/a";
    if (a["dimension"] == 2) {
      options.problem.pose2_manifold = false;
      plain_time = cell(measure_solve(name, options), "seconds", 3);
    }
    if (!a.error.empty()) {
      out << "| " << name << " | failed: " << a.error << " |\n" << std::flush;
      continue;
    }
    out << "| " << name << " | " << a["nodes"] << " | " << a["edges"] << " | "
        << general(a["initial_chi2"]) << " | " << general(a["final_chi2"]) << " | "
        << a["iterations"] << " | " << a.text << " | " << general(a["gradient"]) << " | "
        << fixed(a["seconds"], 3) << " | " << cell(autodiff, "seconds", 3) << " | "
        << fixed(a["eval_seconds"], 3) << " | " << cell(autodiff, "eval_seconds", 3) << " | "
        << fixed(autodiff["eval_seconds"] / a["eval_seconds"], 2) << " | "
        << cell(eigen, "seconds", 3) << " | " << plain_time << " | " << fixed(a["peak_mib"], 1)
        << " | " << cell(eigen, "peak_mib", 1) << " |\n"
        << std::flush;
  }

  out << "\n### Which start reaches the lowest chi² (analytic, LM, cap 1000 iterations)\n\n"
      << "final chi² (iterations; * = stopped at the cap); the start's own time in seconds "
         "(odometry, rotation-first) is included in the solve time.\n\n"
      << "| dataset | file | odometry | rotation-first | chordal | best |\n"
      << "|---|---:|---:|---:|---:|---|\n";
  std::map<std::string, bl::InitialGuess> best_start;
  for (const std::string& name : names) {
    std::string row = "| " + name;
    double best = INFINITY;
    std::string best_name;
    for (const bl::InitialGuess start :
         {bl::InitialGuess::kFile, bl::InitialGuess::kOdometry, bl::InitialGuess::kRotationFirst,
          bl::InitialGuess::kChordal}) {
      bl::BatchOptions options =
          options_for(bl::CostFamily::kAnalytic, bl::SparseLibrary::kSuiteSparse);
      options.initial_guess = start;
      const Measured r = measure_solve(name, options);
      if (!r.error.empty()) {
        row += " | " + r.error;
        continue;
      }
      row += " | " + general(r["final_chi2"]) + " (" + general(r["iterations"]) +
             (r["converged"] == 1 ? "" : "*") + ", " + fixed(r["seconds"], 2) + " s)";
      const double chi2 = r["final_chi2"];
      if (chi2 < best * (1 - 1e-6)) {
        best = chi2;
        best_name = bl::to_string(start);
        best_start[name] = start;
      } else if (std::abs(chi2 - best) <= 1e-6 * best) {
        best_name += " = " + std::string(bl::to_string(start));
      }
    }
    out << row << " | " << best_name << " |\n" << std::flush;
  }

  out << "\n### Marginal covariances of every node at the optimum\n\n"
      << "At the optimum from the best start above. Seconds; CHOLMOD: J evaluated, JᵀJ "
         "factored once, then the selected inverse (Takahashi) on the factor's pattern; "
         "ceres::Covariance: SPARSE_QR on SuiteSparse. Δ = max |Σ_cholmod − Σ_ceres| over all "
         "blocks relative to max |Σ|.\n\n"
      << "| dataset | nodes | nnz(L) | CHOLMOD J | CHOLMOD factor | CHOLMOD selected inverse | "
         "CHOLMOD total | ceres::Covariance | Δ |\n"
      << "|---|---:|---:|---:|---:|---:|---:|---:|---:|\n";
  for (const std::string& name : names) {
    const auto start = best_start.find(name);
    const bl::InitialGuess guess =
        start == best_start.end() ? bl::InitialGuess::kFile : start->second;
    const Measured m = in_child([&](Measured& m) {
      const ds::Graph graph = read(name);
      bl::BatchOptions options =
          options_for(bl::CostFamily::kAnalytic, bl::SparseLibrary::kSuiteSparse);
      options.initial_guess = guess;
      const bl::BatchResult optimum = bl::solve(graph, options);
      bl::BatchProblem problem(graph, optimum.estimate);
      bl::CovarianceOptions covariance;
      covariance.strategy = bl::InverseStrategy::kSelectedInverse;
      const bl::MarginalCovariances cholmod = bl::marginal_covariances(problem, covariance);
      m.numbers["nodes"] = static_cast<double>(cholmod.nodes.size());
      m.numbers["nnz"] = static_cast<double>(cholmod.factor_nonzeros);
      m.numbers["jacobian"] = cholmod.jacobian_seconds;
      m.numbers["factor"] = cholmod.factor_seconds;
      m.numbers["inverse"] = cholmod.inverse_seconds;
      m.numbers["total"] = cholmod.seconds;
      covariance.method = bl::CovarianceMethod::kCeres;
      try {
        const bl::MarginalCovariances ceres = bl::marginal_covariances(problem, covariance);
        double diff = 0;
        double scale = 0;
        for (std::size_t k = 0; k < cholmod.blocks.size(); ++k) {
          diff = std::max(diff, (cholmod.blocks[k] - ceres.blocks[k]).cwiseAbs().maxCoeff());
          scale = std::max(scale, cholmod.blocks[k].cwiseAbs().maxCoeff());
        }
        m.numbers["ceres"] = ceres.seconds;
        m.numbers["difference"] = diff / scale;
      } catch (const std::exception& e) {
        m.text = std::string("failed: ") + e.what();
      }
    });
    if (!m.error.empty()) {
      out << "| " << name << " | failed: " << m.error << " |\n" << std::flush;
      continue;
    }
    out << "| " << name << " | " << m["nodes"] << " | " << general(m["nnz"]) << " | "
        << fixed(m["jacobian"], 3) << " | " << fixed(m["factor"], 3) << " | "
        << fixed(m["inverse"], 3) << " | " << fixed(m["total"], 3) << " | "
        << (m.text.empty() ? fixed(m["ceres"], 3) : m.text) << " | "
        << (m.text.empty() ? general(m["difference"]) : "–") << " |\n"
        << std::flush;
  }
}

// --smap_start: the start of every policy in the policy table (default: --init auto's).
std::optional<bl::InitialGuess> g_policy_start;

// One solver policy of the sweep: a name and what it changes in the default options.
struct Policy {
  std::string name;
  std::function<void(bl::BatchOptions&)> apply;
};

std::vector<Policy> policies() {
  const auto with = [](bl::Algorithm algorithm, double function_tolerance) {
    return [=](bl::BatchOptions& o) {
      o.algorithm = algorithm;
      o.function_tolerance = function_tolerance;
      o.gradient_tolerance = 1e-10;
      o.parameter_tolerance = 1e-10;
      o.tail_tolerance = 0;
      o.line_search = bl::LineSearch::kOff;  // the policies before it, as they were measured
    };
  };
  const auto tail = [=](bl::Algorithm algorithm, double radius, double tail_tolerance) {
    return [=](bl::BatchOptions& o) {
      with(algorithm, 1e-9)(o);
      o.initial_trust_region_radius = radius;
      o.tail_tolerance = tail_tolerance;
    };
  };
  using A = bl::Algorithm;
  std::vector<Policy> list = {
      {"LM ftol 1e-9 (old)", with(A::kLevenbergMarquardt, 1e-9)},
      {"LM ftol 1e-6", with(A::kLevenbergMarquardt, 1e-6)},
      {"LM ftol 1e-6 r0 1e8",
       [=](bl::BatchOptions& o) {
         with(A::kLevenbergMarquardt, 1e-6)(o);
         o.initial_trust_region_radius = 1e8;
       }},
      {"LM ftol 1e-6 nonmono",
       [=](bl::BatchOptions& o) {
         with(A::kLevenbergMarquardt, 1e-6)(o);
         o.nonmonotonic_steps = true;
       }},
      {"LM ftol 1e-6 no Jacobi",
       [=](bl::BatchOptions& o) {
         with(A::kLevenbergMarquardt, 1e-6)(o);
         o.jacobi_scaling = false;
       }},
      {"dogleg ftol 1e-6", with(A::kDogleg, 1e-6)},
      {"GN ftol 1e-6", with(A::kGaussNewton, 1e-6)},
      {"GN ftol 1e-4", with(A::kGaussNewton, 1e-4)},
      {"LM ftol 1e-4 r0 1e8",
       [=](bl::BatchOptions& o) {
         with(A::kLevenbergMarquardt, 1e-4)(o);
         o.initial_trust_region_radius = 1e8;
       }},
      {"LM tail 1e-7", tail(A::kLevenbergMarquardt, 1e4, 1e-7)},
      {"LM r0 1e8 tail 1e-7", tail(A::kLevenbergMarquardt, 1e8, 1e-7)},
      {"LM r0 1e8 tail 1e-9", tail(A::kLevenbergMarquardt, 1e8, 1e-9)},
      {"GN tail 1e-7", tail(A::kGaussNewton, 1e16, 1e-7)},
      {"GN tail 1e-7 line search cubic",
       [=](bl::BatchOptions& o) {
         tail(A::kGaussNewton, 1e16, 1e-7)(o);
         o.line_search = bl::LineSearch::kCubic;
       }},
      {"LM tail 1e-7 line search",
       [=](bl::BatchOptions& o) {
         tail(A::kLevenbergMarquardt, 1e4, 1e-7)(o);
         o.line_search = bl::LineSearch::kBisection;
       }},
      {"default (this build)", [](bl::BatchOptions&) {}},
  };
  return list;
}

// Time to the optimum per solver policy (bench/RESULTS.md "Solver policy"): every policy
// from the default start (batch_ls::default_initial_guess), each run in a fresh process;
// time = the start + Ceres' total. Δ = chi²/best − 1 against the lowest chi² any policy or
// the old start (file, 3-D) reached on that dataset; ✗ marks Δ > 1e-5.
void write_policy_table(std::ostream& out, const std::vector<std::string>& names,
                        const std::string& only) {
  std::vector<Policy> list;
  for (const Policy& p : policies()) {
    if (only.empty() || ("," + only + ",").find("," + p.name + ",") != std::string::npos) {
      list.push_back(p);
    }
  }
  if (list.empty()) throw std::invalid_argument("--smap_policies: no policy named " + only);
  out << "| dataset | start |";
  for (const Policy& p : list) out << ' ' << p.name << " |";
  out << " old main (LM 1e-9, old start) |\n|---|---|";
  for (std::size_t k = 0; k <= list.size(); ++k) out << "---:|";
  out << '\n';
  for (const std::string& name : names) {
    const bl::InitialGuess start =
        g_policy_start.value_or(bl::default_initial_guess(graph_of(name)));
    std::vector<Measured> runs;
    for (const Policy& p : list) {
      bl::BatchOptions options =
          options_for(bl::CostFamily::kAnalytic, bl::SparseLibrary::kSuiteSparse);
      options.initial_guess = start;
      p.apply(options);
      runs.push_back(measure_solve(name, options));
    }
    bl::BatchOptions old = options_for(bl::CostFamily::kAnalytic, bl::SparseLibrary::kSuiteSparse);
    policies().front().apply(old);
    old.initial_guess = graph_of(name).dimension() == 2 ? bl::InitialGuess::kRotationFirst
                                                        : bl::InitialGuess::kFile;
    runs.push_back(measure_solve(name, old));
    double best = INFINITY;
    for (const Measured& m : runs) {
      if (m.error.empty()) best = std::min(best, m["final_chi2"]);
    }
    out << "| " << name << " | " << bl::to_string(start) << " |";
    for (const Measured& m : runs) {
      if (!m.error.empty()) {
        out << " failed: " << m.error << " |";
        continue;
      }
      const double delta = m["final_chi2"] / best - 1.0;
      char text[128];
      std::snprintf(text, sizeof text, " %.3f s, %d it, Δ %.1e%s%s |",
                    m["seconds"] + m["init_seconds"], static_cast<int>(m["iterations"]), delta,
                    delta > 1e-5 ? " ✗" : "", m["converged"] == 1 ? "" : " (cap)");
      out << text;
    }
    out << '\n' << std::flush;
  }
}

std::vector<std::string> select(const std::string& spec) {
  std::vector<std::string> names;
  const auto add = [&](const std::vector<std::string>& list) {
    names.insert(names.end(), list.begin(), list.end());
  };
  if (spec == "small") {
    add(kSmall);
  } else if (spec == "2d") {
    add(k2d);
  } else if (spec == "3d") {
    add(k3d);
  } else if (spec == "all") {
    add(k2d);
    add(k3d);
  } else {
    std::stringstream list(spec);
    std::string item;
    while (std::getline(list, item, ',')) names.push_back(item);
  }
  std::vector<std::string> present;
  for (const std::string& n : names) {
    if (exists(n)) {
      present.push_back(n);
    } else {
      std::cerr << "bench_batch_ls: skipping " << n << " (not in " << SMAP_DATA_DIR << ")\n";
    }
  }
  return present;
}

}  // namespace

int main(int argc, char** argv) {
  smap::batch_ls::use_default_openmp_threads();  // as the `smap` command (linear_algebra.h)
  std::string spec = "small";
  std::string table;
  std::string policy_table;
  std::string only_policies;
  std::vector<char*> rest;
  for (int i = 0; i < argc; ++i) {
    const std::string arg = argv[i];
    if (arg.rfind("--smap_datasets=", 0) == 0) {
      spec = arg.substr(std::strlen("--smap_datasets="));
    } else if (arg.rfind("--smap_table=", 0) == 0) {
      table = arg.substr(std::strlen("--smap_table="));
    } else if (arg.rfind("--smap_policy=", 0) == 0) {
      policy_table = arg.substr(std::strlen("--smap_policy="));
    } else if (arg.rfind("--smap_start=", 0) == 0) {
      const std::string start = arg.substr(std::strlen("--smap_start="));
      if (start == "file") {
        g_policy_start = bl::InitialGuess::kFile;
      } else if (start == "odometry") {
        g_policy_start = bl::InitialGuess::kOdometry;
      } else if (start == "rotation-first") {
        g_policy_start = bl::InitialGuess::kRotationFirst;
      } else if (start != "auto") {
        std::cerr << "bench_batch_ls: --smap_start: auto, file, odometry or rotation-first, not "
                  << start << "\n";
        return 2;
      }
    } else if (arg.rfind("--smap_policies=", 0) == 0) {
      only_policies = arg.substr(std::strlen("--smap_policies="));
    } else {
      rest.push_back(argv[i]);
    }
  }
  const std::vector<std::string> names = select(spec);
  try {
    if (!policy_table.empty()) {
      if (policy_table == "-") {
        write_policy_table(std::cout, names, only_policies);
      } else {
        std::ofstream file(policy_table);
        if (!file) {
          std::cerr << "bench_batch_ls: cannot write " << policy_table << "\n";
          return 1;
        }
        write_policy_table(file, names, only_policies);
      }
      return 0;
    }
    if (!table.empty()) {
      if (table == "-") {
        write_tables(std::cout, names);
      } else {
        std::ofstream file(table);
        if (!file) {
          std::cerr << "bench_batch_ls: cannot write " << table << "\n";
          return 1;
        }
        write_tables(file, names);
      }
      return 0;
    }
    for (const std::string& name : names) {
      for (const bl::CostFamily family : {bl::CostFamily::kAnalytic, bl::CostFamily::kAutodiff}) {
        benchmark::RegisterBenchmark(("BM_Evaluate/" + name + "/" + bl::to_string(family)).c_str(),
                                     BM_Evaluate, name, family)
            ->Unit(benchmark::kMillisecond);
        for (const bl::SparseLibrary library :
             {bl::SparseLibrary::kSuiteSparse, bl::SparseLibrary::kEigen}) {
          benchmark::RegisterBenchmark(
              ("BM_Solve/" + name + "/" + bl::to_string(family) + "/" + bl::to_string(library))
                  .c_str(),
              BM_Solve, name, family, library)
              ->Unit(benchmark::kMillisecond)
              ->Iterations(1);
        }
      }
      benchmark::RegisterBenchmark(("BM_Covariance/" + name + "/cholmod-selected-inverse").c_str(),
                                   BM_Covariance, name, bl::CovarianceMethod::kCholmod,
                                   bl::InverseStrategy::kSelectedInverse)
          ->Unit(benchmark::kMillisecond)
          ->Iterations(1);
      benchmark::RegisterBenchmark(("BM_Covariance/" + name + "/ceres").c_str(), BM_Covariance,
                                   name, bl::CovarianceMethod::kCeres, bl::InverseStrategy::kAuto)
          ->Unit(benchmark::kMillisecond)
          ->Iterations(1);
    }
    int count = static_cast<int>(rest.size());
    benchmark::Initialize(&count, rest.data());
    if (benchmark::ReportUnrecognizedArguments(count, rest.data())) return 1;
    benchmark::RunSpecifiedBenchmarks();
    benchmark::Shutdown();
  } catch (const std::exception& e) {
    std::cerr << "bench_batch_ls: " << e.what() << "\n";
    return 1;
  }
  return 0;
}
