// proprio config --print-defaults: the YAML of every registered estimator's defaults, one section
// per estimator (filter:, smoother:, ...), each key with its unit and meaning. The output is a
// valid --config file for `proprio run`.
#include <cstdio>
#include <memory>
#include <sstream>

#include "commands.hpp"
#include "estimators.hpp"

namespace {

void printDefaults() {
  std::printf("# proprio %s: default configuration of every estimator (`proprio run --config FILE`).\n",
              PROPRIO_VERSION);
  std::printf("# Absent keys keep these defaults; unknown keys are errors.\n");
  for (const auto& e : proprio::cli::registeredEstimators()) {
    std::printf("\n# %s\n%s:\n", e.description.c_str(), e.name.c_str());
    std::istringstream in(e.default_config_yaml());
    std::string line;
    while (std::getline(in, line)) std::printf("  %s\n", line.c_str());
  }
}

PROPRIO_COMMAND({"config", "Print the default configuration of every estimator", 45, [](CLI::App& sub) {
                   auto print = std::make_shared<bool>(false);
                   sub.add_flag("--print-defaults", *print, "Print the YAML of every estimator's defaults");
                   sub.callback([print] {
                     if (!*print) throw CLI::CallForHelp();
                     printDefaults();
                   });
                 }});

}  // namespace
