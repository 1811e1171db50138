// The `smap` command line: one subcommand per task, errors as one stderr line.
#include <CLI/CLI.hpp>
#include <exception>
#include <iostream>
#include <new>

#include "compare/cli/command.h"
#include "datasets/parse_error.h"

int main(int argc, char** argv) {
  CLI::App app{
      "smap: the stochastic map of Smith, Self & Cheeseman against the full batch optimum"};
  app.require_subcommand(1);
  app.set_version_flag("--version", "smap 0.1.0");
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
  try {
    return action ? action() : smap::cli::kExitBadInput;
  } catch (const smap::datasets::ParseError& e) {
    std::cerr << e.what() << '\n';
    return smap::cli::kExitBadInput;
  } catch (const std::invalid_argument& e) {
    std::cerr << "smap: " << e.what() << '\n';
    return smap::cli::kExitBadInput;
  } catch (const std::bad_alloc&) {
    std::cerr << "smap: out of memory\n";
    return smap::cli::kExitFailure;
  } catch (const std::exception& e) {
    std::cerr << "smap: " << e.what() << '\n';
    return smap::cli::kExitFailure;
  }
}
