#include <unistd.h>

#include <algorithm>
#include <cstdio>
#include <iostream>

#include "commands.hpp"
#include "proprio/core/error.hpp"

namespace proprio::cli {

namespace {
std::vector<Command>& registry() {
  static std::vector<Command> commands;
  return commands;
}
}  // namespace

bool registerCommand(Command command) {
  registry().push_back(std::move(command));
  return true;
}

const std::vector<Command>& registeredCommands() { return registry(); }

bool progressEnabled() { return ::isatty(STDERR_FILENO) != 0; }

}  // namespace proprio::cli

int main(int argc, char** argv) {
  CLI::App app{"proprio: proprioceptive state estimation for legged robots (filter and smoothers)"};
  app.set_version_flag("--version", std::string("proprio ") + PROPRIO_VERSION);
  app.require_subcommand(1);
  auto commands = proprio::cli::registeredCommands();
  std::stable_sort(commands.begin(), commands.end(), [](const auto& a, const auto& b) { return a.order < b.order; });
  for (const auto& c : commands) {
    CLI::App* sub = app.add_subcommand(c.name, c.description);
    c.setup(*sub);
  }
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    const int code = app.exit(e);
    return code == 0 ? 0 : 2;
  } catch (const proprio::InputError& e) {
    std::cerr << e.what() << "\n";
    return 2;
  } catch (const std::exception& e) {
    std::cerr << "proprio: error: " << e.what() << "\n";
    return 1;
  }
  return 0;
}
