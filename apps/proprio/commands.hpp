// Subcommand registry of the proprio CLI. Each apps/proprio/cmd_*.cpp registers itself with
// PROPRIO_COMMAND; main.cpp adds them to the CLI11 app in `order`.
//
// Exit codes: 0 success, 2 bad input (InputError: file:line:column printed, nothing written),
// 1 any other failure.
#pragma once

#include <CLI/CLI.hpp>
#include <functional>
#include <string>
#include <vector>

namespace proprio::cli {

struct Command {
  std::string name;
  std::string description;
  int order = 100;
  /// Adds the subcommand's options and its callback (which may throw InputError).
  std::function<void(CLI::App&)> setup;
};

bool registerCommand(Command command);
const std::vector<Command>& registeredCommands();

/// True when stderr is a terminal and progress bars should be drawn.
bool progressEnabled();

}  // namespace proprio::cli

#define PROPRIO_CONCAT_INNER(a, b) a##b
#define PROPRIO_CONCAT(a, b) PROPRIO_CONCAT_INNER(a, b)
#define PROPRIO_COMMAND(...) \
  [[maybe_unused]] static const bool PROPRIO_CONCAT(proprio_cmd_, __LINE__) = ::proprio::cli::registerCommand(__VA_ARGS__)
