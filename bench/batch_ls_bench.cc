// Batch least squares on the shared datasets (docs/BATCH.md "Benchmarks"):
//   BM_Evaluate    one residual + Jacobian evaluation of the whole problem, analytic vs
//                  autodiff (the cost-function speed alone);
//   BM_Solve       the full solve from the file's values, analytic/autodiff ×
//                  SuiteSparse/Eigen, with chi², iterations and peak memory as counters;
//   BM_Covariance  all marginal covariances at the optimum, ceres::Covariance vs CHOLMOD.
// With --smap_table=FILE (or - for stdout) it instead writes the markdown tables quoted in
// bench/RESULTS.md: per dataset initial/final chi², iterations, convergence, times, the
// best start (file / odometry / rotation-first) and the covariance times.
//
// Datasets: --smap_datasets=small (default: a short run), 2d, 3d, all, or a comma list of
// paths under datasets/data (e.g. 2d/intel_943.g2o,2d/M3500b.graph).
#include <benchmark/benchmark.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <iostream>
#include <map>
#include <memory>
#include <sstream>
#include <string>
#include <vector>

#include "batch_ls/covariance.h"
#include "batch_ls/problem.h"
#include "batch_ls/solve.h"
#include "compare/resources.h"
#include "datasets/io.h"
#include "datasets/objective.h"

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

struct Run {
  bl::BatchResult result;
  double peak_mib = 0;
};

Run timed_solve(const ds::Graph& graph, const bl::BatchOptions& options) {
  Run run;
  const std::size_t baseline = smap::compare::current_rss_bytes();
  smap::compare::reset_peak_rss();
  run.result = bl::solve(graph, options);
  const std::size_t peak = smap::compare::peak_rss_bytes();
  run.peak_mib = mib(peak > baseline ? peak - baseline : 0);
  return run;
}

std::string outcome(const bl::BatchResult& r) {
  return r.converged ? "yes" : "no (" + r.termination + ")";
}

void write_tables(std::ostream& out, const std::vector<std::string>& names) {
  out << "### Solve from the file's initial values (LM, SPARSE_NORMAL_CHOLESKY, 2 threads)\n\n"
      << "chi² = Σ rᵀΩr (g2o's convention; Ceres' cost × 2). Times in seconds (Ceres' total); "
         "eval = residual + Jacobian evaluation time from Ceres' summary; peak = growth of "
         "the resident set during the solve.\n\n"
      << "| dataset | nodes | edges | initial chi² | final chi² | iterations | converged | "
         "‖g‖∞ | time analytic | time autodiff | eval analytic | eval autodiff | eval ratio "
         "(autodiff/analytic) | time Eigen sparse | peak MiB |\n"
      << "|---|---:|---:|---:|---:|---:|---|---:|---:|---:|---:|---:|---:|---:|---:|\n";
  for (const std::string& name : names) {
    const ds::Graph& graph = graph_of(name);
    const Run analytic =
        timed_solve(graph, options_for(bl::CostFamily::kAnalytic, bl::SparseLibrary::kSuiteSparse));
    const Run autodiff =
        timed_solve(graph, options_for(bl::CostFamily::kAutodiff, bl::SparseLibrary::kSuiteSparse));
    const Run eigen =
        timed_solve(graph, options_for(bl::CostFamily::kAnalytic, bl::SparseLibrary::kEigen));
    const bl::BatchResult& a = analytic.result;
    out << "| " << name << " | " << graph.num_nodes() << " | " << graph.num_edges() << " | "
        << general(a.initial_chi2) << " | " << general(a.final_chi2) << " | " << a.iterations
        << " | " << outcome(a) << " | " << general(a.gradient_max_norm) << " | "
        << fixed(a.seconds, 3) << " | " << fixed(autodiff.result.seconds, 3) << " | "
        << fixed(a.residual_jacobian_seconds, 3) << " | "
        << fixed(autodiff.result.residual_jacobian_seconds, 3) << " | "
        << fixed(autodiff.result.residual_jacobian_seconds / a.residual_jacobian_seconds, 2)
        << " | " << fixed(eigen.result.seconds, 3) << " | " << fixed(analytic.peak_mib, 1) << " |\n"
        << std::flush;
  }

  out << "\n### Which start reaches the lowest chi² (analytic, LM, cap 200 iterations)\n\n"
      << "| dataset | file: final chi² (iters) | odometry: final chi² (iters) | "
         "rotation-first: final chi² (iters) | best |\n"
      << "|---|---:|---:|---:|---|\n";
  for (const std::string& name : names) {
    const ds::Graph& graph = graph_of(name);
    std::string row = "| " + name;
    double best = INFINITY;
    std::string best_name;
    for (const bl::InitialGuess start :
         {bl::InitialGuess::kFile, bl::InitialGuess::kOdometry, bl::InitialGuess::kRotationFirst}) {
      if (start == bl::InitialGuess::kRotationFirst && graph.dimension() != 2) {
        row += " | n/a (3-D)";
        continue;
      }
      bl::BatchOptions options =
          options_for(bl::CostFamily::kAnalytic, bl::SparseLibrary::kSuiteSparse);
      options.initial_guess = start;
      const bl::BatchResult r = bl::solve(graph, options);
      row += " | " + general(r.final_chi2) + " (" + std::to_string(r.iterations) +
             (r.converged ? "" : ", not converged") + ")";
      if (r.final_chi2 < best * (1 - 1e-9)) {
        best = r.final_chi2;
        best_name = bl::to_string(start);
      } else if (std::abs(r.final_chi2 - best) <= 1e-9 * best) {
        best_name += " = " + std::string(bl::to_string(start));
      }
    }
    out << row << " | " << best_name << " |\n" << std::flush;
  }

  out << "\n### Marginal covariances of every node at the optimum\n\n"
      << "Seconds, including the Jacobian evaluation; CHOLMOD: factor JᵀJ once, then the "
         "selected inverse (Takahashi) on the factor's pattern.\n\n"
      << "| dataset | nodes | nnz(L) | CHOLMOD factor | CHOLMOD selected inverse | CHOLMOD "
         "total | ceres::Covariance (SPARSE_QR) | max |Δ| / max |Σ| |\n"
      << "|---|---:|---:|---:|---:|---:|---:|---:|\n";
  for (const std::string& name : names) {
    const ds::Graph& graph = graph_of(name);
    const bl::BatchResult& optimum = optimum_of(name);
    bl::BatchProblem problem(graph, optimum.estimate);
    bl::CovarianceOptions options;
    options.strategy = bl::InverseStrategy::kSelectedInverse;
    const bl::MarginalCovariances cholmod = bl::marginal_covariances(problem, options);
    options.method = bl::CovarianceMethod::kCeres;
    std::string ceres_time = "failed";
    std::string difference = "–";
    try {
      const bl::MarginalCovariances ceres = bl::marginal_covariances(problem, options);
      ceres_time = fixed(ceres.seconds, 3);
      double diff = 0;
      double scale = 0;
      for (std::size_t k = 0; k < cholmod.blocks.size(); ++k) {
        diff = std::max(diff, (cholmod.blocks[k] - ceres.blocks[k]).cwiseAbs().maxCoeff());
        scale = std::max(scale, cholmod.blocks[k].cwiseAbs().maxCoeff());
      }
      difference = general(diff / scale);
    } catch (const std::exception& e) {
      ceres_time = std::string("failed: ") + e.what();
    }
    out << "| " << name << " | " << cholmod.nodes.size() << " | " << cholmod.factor_nonzeros
        << " | " << fixed(cholmod.factor_seconds, 3) << " | " << fixed(cholmod.inverse_seconds, 3)
        << " | " << fixed(cholmod.seconds, 3) << " | " << ceres_time << " | " << difference
        << " |\n"
        << std::flush;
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
  std::string spec = "small";
  std::string table;
  std::vector<char*> rest;
  for (int i = 0; i < argc; ++i) {
    const std::string arg = argv[i];
    if (arg.rfind("--smap_datasets=", 0) == 0) {
      spec = arg.substr(std::strlen("--smap_datasets="));
    } else if (arg.rfind("--smap_table=", 0) == 0) {
      table = arg.substr(std::strlen("--smap_table="));
    } else {
      rest.push_back(argv[i]);
    }
  }
  const std::vector<std::string> names = select(spec);
  try {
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
