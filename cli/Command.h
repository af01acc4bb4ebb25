// The flamectl command table: each cli/commands/*.cpp registers one subcommand here.
#pragma once

#include <functional>
#include <string>
#include <vector>

#include <CLI/CLI.hpp>

namespace flame::cli {

/// Exit codes of flamectl.
/// kGoalsMissed: `evaluate --strict` ran, but the realism report misses a goal.
enum ExitCode : int { kOk = 0, kRuntimeError = 1, kUsageError = 2, kGoalsMissed = 3 };

/// Options every subcommand sees.
struct GlobalOptions {
  bool quiet = false;
};

/// A subcommand: `setup` declares its options on `app` and returns the function that runs it.
struct Command {
  std::string name;
  std::string summary;
  int order = 100;  ///< position in --help
  std::function<std::function<int()>(CLI::App& app, const GlobalOptions& global)> setup;
};

/// Adds a command to the table; call from a static initialiser in the command's file:
///   static const bool registered = registerCommand({...});
bool registerCommand(Command command);
const std::vector<Command>& commands();

}  // namespace flame::cli
