// How the `smap` subcommands plug into the CLI: each file under compare/cli/ defines one
// register_* function that adds its CLI11 subcommand and the action to run when chosen.
#pragma once

#include <CLI/CLI.hpp>
#include <functional>

namespace smap::cli {

/// The action of the chosen subcommand; returns the process exit code.
using Action = std::function<int()>;

/// Exit codes shared by every subcommand.
inline constexpr int kExitOk = 0;
inline constexpr int kExitFailure = 1;   ///< the computation failed (e.g. did not converge)
inline constexpr int kExitBadInput = 2;  ///< bad input file or arguments

void register_info(CLI::App& app, Action& action);
void register_solve(CLI::App& app, Action& action);
void register_compare(CLI::App& app, Action& action);
void register_montecarlo(CLI::App& app, Action& action);
void register_simulate(CLI::App& app, Action& action);
void register_paper_claims(CLI::App& app, Action& action);
void register_paper_figures(CLI::App& app, Action& action);
void register_check_jacobians(CLI::App& app, Action& action);
void register_bench(CLI::App& app, Action& action);

}  // namespace smap::cli
