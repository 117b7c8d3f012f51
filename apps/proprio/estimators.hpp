// Estimators known to `proprio run`, `proprio config` and the demo. Each estimator's adapter
// (apps/proprio/est_<name>.cpp) registers itself with PROPRIO_ESTIMATOR: how to read its section
// of the configuration YAML, how to print its defaults, and how to make the estimator (a
// legged::Estimator) for a dataset. `proprio run` streams the dataset through it
// (legged::runEstimator) into its files and metrics.
//
// Configuration file layout (one YAML for every estimator; absent keys keep their defaults):
//   filter:   {...}   # FilterOptions
//   smoother: {...}   # fixed-lag smoother options
//   batch:    {...}   # batch smoother options
#pragma once

#include <yaml-cpp/yaml.h>

#include <functional>
#include <memory>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "commands.hpp"
#include "proprio/datasets/stream.hpp"
#include "proprio/legged/estimator.hpp"

namespace proprio::cli {

struct Estimator {
  std::string name;  ///< sub-folder of OUT and the --estimator value
  std::string description;
  int order = 100;  ///< order in `--estimator all`
  /// YAML text of the defaults of this estimator's section (without the section key).
  std::function<std::string()> default_config_yaml;
  /// The estimator for a dataset (its meta and robot), with the options of `section` (this
  /// estimator's YAML section; may be undefined). `file` names the config file for errors
  /// (InputError with its line and column); `used_config` receives the full options used.
  std::function<std::unique_ptr<legged::Estimator>(const data::DatasetHead& dataset, const YAML::Node& section,
                                                   const std::string& file, nlohmann::json& used_config)>
      make;
};

/// An estimator's statistics() for run.json: counters as integers, everything else as numbers.
nlohmann::json statisticsJson(const legged::Estimator& estimator);

/// A YAML tree as JSON (for run.json's "config"): maps and sequences kept, scalars as bool, number
/// or string.
nlohmann::json yamlToJson(const YAML::Node& node);

bool registerEstimator(Estimator estimator);
/// All registered estimators, sorted by order.
std::vector<Estimator> registeredEstimators();

}  // namespace proprio::cli

#define PROPRIO_ESTIMATOR(...) \
  [[maybe_unused]] static const bool PROPRIO_CONCAT(proprio_est_, __LINE__) = ::proprio::cli::registerEstimator(__VA_ARGS__)
