// flamectl: the headless front end — dispatches subcommands from the command table.
#include <algorithm>
#include <cstdio>
#include <exception>

#include "capture/QuietLibraries.h"
#include "cli/Command.h"
#include "cli/Output.h"

namespace flame::cli {

namespace {
std::vector<Command>& table() {
  static std::vector<Command> t;
  return t;
}
}  // namespace

bool registerCommand(Command command) {
  table().push_back(std::move(command));
  return true;
}

const std::vector<Command>& commands() { return table(); }

}  // namespace flame::cli

int main(int argc, char** argv) {
  flame::capture::quietLibraries();  // first, before any thread: it sets an environment variable
  using namespace flame::cli;
  CLI::App app{"flamectl — capture, calibrate, curate, fit, learn and synthesize flames (Flame Studio)", "flamectl"};
  app.require_subcommand(1);
  GlobalOptions global;
  app.add_flag("-q,--quiet", global.quiet, "Print only errors and requested output");
  app.set_version_flag("--version", "flamectl 0.1.0");

  std::vector<Command> sorted = commands();
  std::sort(sorted.begin(), sorted.end(), [](const Command& a, const Command& b) { return a.order < b.order; });
  std::function<int()> run;
  std::vector<std::pair<CLI::App*, std::function<int()>>> runners;
  for (const Command& c : sorted) {
    CLI::App* sub = app.add_subcommand(c.name, c.summary);
    sub->fallthrough();
    runners.emplace_back(sub, c.setup(*sub, global));
  }
  if (argc > 1 && argv[1][0] != '-') {
    bool known = false;
    for (const Command& c : sorted) known = known || c.name == argv[1];
    if (!known) {
      std::fprintf(stderr, "flamectl: unknown command '%s' (flamectl --help lists them)\n", argv[1]);
      return kUsageError;
    }
  }
  try {
    app.parse(argc, argv);
  } catch (const CLI::CallForHelp& e) {
    return app.exit(e);
  } catch (const CLI::CallForAllHelp& e) {
    return app.exit(e);
  } catch (const CLI::CallForVersion& e) {
    return app.exit(e);
  } catch (const CLI::ParseError& e) {
    std::fprintf(stderr, "flamectl: %s (see --help)\n", e.what());
    return kUsageError;
  }
  for (auto& [sub, fn] : runners) {
    if (sub->parsed()) {
      try {
        return fn();
      } catch (const std::exception& e) {
        return reportError(std::string("internal error: ") + e.what(), kRuntimeError);
      }
    }
  }
  return kUsageError;
}
