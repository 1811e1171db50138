// The `smap` command line: one subcommand per task, errors as one stderr line.
#include <glog/logging.h>
#include <CLI/CLI.hpp>

#include <ceres/version.h>

#include <csignal>
#include <exception>
#include <functional>
#include <iostream>
#include <new>
#include <string>

#include "smap/batch_ls/linear_algebra.h"
#include "smap/compare/cli/blas_threads.h"
#include "smap/compare/cli/command.h"
#include "smap/compare/cli/common.h"
#include "smap/compare/cli/heap.h"
#include "smap/datasets/parse_error.h"

int main(int argc, char** argv) {
  // Before anything large is allocated (compare/cli/heap.h).
  smap::cli::reserve_heap();
  CLI::App app{
      "smap: the stochastic map of Smith, Self & Cheeseman against the full batch optimum"};
  app.require_subcommand(1);
  // The linear algebra a run uses sets the batch solver's speed (batch_ls/linear_algebra.h).
  app.set_version_flag(
      "--version", std::function<std::string()>([] {
        return "smap 0.1.0\nCeres " CERES_VERSION_STRING "\n" +
               smap::batch_ls::describe(smap::batch_ls::linear_algebra_libraries()) + "\nheap " +
               smap::cli::describe(smap::cli::heap_reservation());
      }));
  // Linked statically, OpenBLAS already runs one thread (compare/cli/blas_threads.h).
  if (!smap::cli::restore_blas_environment()) smap::batch_ls::use_default_blas_threads();
  smap::batch_ls::use_default_openmp_threads();  // CHOLMOD's team of four (linear_algebra.h)
  smap::cli::Action action;
  smap::cli::register_info(app, action);
  smap::cli::register_solve(app, action);
  smap::cli::register_compare(app, action);
  smap::cli::register_montecarlo(app, action);
  smap::cli::register_simulate(app, action);
  smap::cli::register_paper_claims(app, action);
  smap::cli::register_paper_figures(app, action);
  smap::cli::register_check_jacobians(app, action);
  smap::cli::register_bench(app, action);
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    const int code = app.exit(e);
    return code == 0 ? smap::cli::kExitOk : smap::cli::kExitBadInput;
  }
  if (!action) return smap::cli::kExitBadInput;
  // Ceres logs through glog (a failed residual evaluation prints a page on stderr);
  // what failed reaches the user as the solver's one-line error instead.
  FLAGS_minloglevel = google::GLOG_FATAL;
  smap::cli::install_interrupt_handler();
  // An interrupted run ends in whatever the solver threw when it saw the flag (or in
  // Interrupted before an output): the signal decides the message and the exit code.
  const auto interrupted = [] {
    const int signal = smap::cli::interrupt_signal();
    std::cerr << (signal == SIGTERM ? "smap: terminated\n" : "smap: interrupted\n");
    return 128 + signal;
  };
  std::exception_ptr error;
  try {
    const int code = action();
    return smap::cli::interrupt_signal() != 0 ? interrupted() : code;
  } catch (...) {
    error = std::current_exception();
  }
  if (smap::cli::interrupt_signal() != 0) return interrupted();
  try {
    std::rethrow_exception(error);
  } catch (const smap::datasets::ParseError& e) {
    std::cerr << e.what() << '\n';
    return smap::cli::kExitBadInput;
  } catch (const std::invalid_argument& e) {
    std::cerr << "smap: " << e.what() << '\n';
    return smap::cli::kExitBadInput;
  } catch (const smap::stochastic_map::InsufficientMemory& e) {
    std::cerr << "smap: " << e.what() << "; " << smap::cli::memory_advice(e) << '\n';
    return smap::cli::kExitFailure;
  } catch (const std::bad_alloc&) {
    std::cerr << "smap: out of memory\n";
    return smap::cli::kExitFailure;
  } catch (const std::exception& e) {
    std::cerr << "smap: " << e.what() << '\n';
    return smap::cli::kExitFailure;
  }
}
