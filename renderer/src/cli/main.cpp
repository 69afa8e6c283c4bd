// relief — when does faked relief hold up, and when do you need true displacement?
// Exit status: 0 success, 2 bad input or usage, 1 an output that cannot be written or an
// internal failure, 130 interrupted.
#include <cstdio>
#include <map>

#include "cli/commands.h"
#include "core/error.h"
#include "core/stop.h"

int main(int argc, char** argv) {
  // Before anything long can start: Ctrl-C and SIGTERM stop every phase at its next poll.
  relief::installStopHandlers();
  CLI::App app{"relief: bump mapping, normal mapping and true displacement, compared"};
  app.set_version_flag("--version", std::string("relief ") + RELIEF_VERSION);
  app.require_subcommand(1);
  std::map<CLI::App*, relief::cli::Command> commands;
  auto add = [&](relief::cli::Command (*make)(CLI::App&)) {
    const size_t before = app.get_subcommands({}).size();
    relief::cli::Command cmd = make(app);
    commands[app.get_subcommands({})[before]] = cmd;
  };
  add(relief::cli::addRender);
  add(relief::cli::addCompare);
  add(relief::cli::addStudy);
  add(relief::cli::addBench);
  add(relief::cli::addNormalmap);
  add(relief::cli::addPlugins);
  add(relief::cli::addRegress);
  add(relief::cli::addBake);
  add(relief::cli::addMerge);
  // Name an unknown subcommand plainly (CLI11 would only say one is required).
  if (argc > 1 && argv[1][0] != '-') {
    bool known = false;
    for (auto* sub : app.get_subcommands({})) known = known || sub->get_name() == argv[1];
    if (!known) {
      std::fprintf(stderr, "relief: error: unknown command '%s' (try relief --help)\n", argv[1]);
      return 2;
    }
  }
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    const int code = app.exit(e);
    return code == 0 ? 0 : 2;
  }
  try {
    for (auto& [sub, run] : commands)
      if (sub->parsed()) return run();
    return 2;
  } catch (const relief::Interrupted& e) {
    std::fprintf(stderr, "relief: %s; stopped (exit 130)\n", e.what());
    return 130;
  } catch (const relief::InputError& e) {
    std::fprintf(stderr, "relief: error: %s\n", e.what());
    return 2;
  } catch (const relief::WriteError& e) {
    std::fprintf(stderr, "relief: error: %s\n", e.what());
    return 1;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "relief: internal error: %s\n", e.what());
    return 1;
  }
}
