// Estimators known to `proprio run`, `proprio config` and the demo. Each estimator's adapter
// (apps/proprio/est_<name>.cpp) registers itself with PROPRIO_ESTIMATOR: how to read its section
// of the configuration YAML, how to print its defaults, and how to run it over a dataset through
// the library's streaming (or batch) API.
//
// Configuration file layout (one YAML for every estimator; absent keys keep their defaults):
//   filter:   {...}   # FilterOptions
//   smoother: {...}   # fixed-lag smoother options
//   batch:    {...}   # batch smoother options
#pragma once

#include <yaml-cpp/yaml.h>

#include <functional>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <vector>

#include "commands.hpp"
#include "proprio/datasets/dataset.hpp"
#include "proprio/datasets/outputs.hpp"
#include "proprio/legged/estimator.hpp"

namespace proprio::cli {

struct EstimatorOutput {
  data::Trajectory trajectory;
  std::optional<data::ContactEstimates> contacts;
  std::optional<data::LegOdometryLog> legodom;
  /// Counters and facts for the run summary and run.json (e.g. rejected measurements).
  nlohmann::json stats = nlohmann::json::object();
};

/// Where an estimator may put its rows while it runs, so that `proprio run` writes them out
/// meanwhile (apps/proprio/cmd_run.cpp, StreamedOutputs). Protocol: size every block of
/// storage() once, for the most samples to come (resize; never resize again: other threads read
/// the published rows), write the rows in order, publish(rows) from time to time with the number
/// of rows final so far, and publish(rows, true) once at the end with the number written (the
/// blocks are trimmed to it afterwards). An estimator that uses the channel returns no rows.
class OutputChannel {
 public:
  virtual ~OutputChannel() = default;
  virtual EstimatorOutput& storage() = 0;
  virtual void publish(std::size_t rows, bool last = false) = 0;
};

/// Keeps the first n rows of every block of an output (those of the trajectory, contacts and
/// leg odometry that are not empty).
void truncateRows(EstimatorOutput& out, std::size_t n);

struct Estimator {
  std::string name;  ///< sub-folder of OUT and the --estimator value
  std::string description;
  int order = 100;  ///< order in `--estimator all`
  /// YAML text of the defaults of this estimator's section (without the section key).
  std::function<std::string()> default_config_yaml;
  /// Runs over the dataset's sensor streams (meta, robot, imu, joints): `proprio run` reads
  /// groundtruth and contacts meanwhile, so they may still be empty here and must not be used.
  /// `section` is this estimator's YAML section (may be undefined);
  /// `file` names the config file for errors. `used_config` receives the full options used.
  /// `progress(fraction)` may be called often. `channel`, when not null, may take the rows as
  /// they are computed (OutputChannel); an estimator may also ignore it and return every row.
  std::function<EstimatorOutput(const data::Dataset& dataset, const YAML::Node& section, const std::string& file,
                                nlohmann::json& used_config, const std::function<void(double)>& progress,
                                OutputChannel* channel)>
      run;
};

/// Runs a streaming estimator over the dataset's sensor streams (SensorPlayback, one
/// legged::LeggedSample per IMU sample) and collects its estimates as rows: into `channel`'s
/// storage, published as they come, or returned when `channel` is null. The rows are the ones the
/// estimator hands to its sink (legged::runEstimator): every accepted sample's causal estimate, or
/// the batch smoother's smoothed trajectory at finish(). Fills `stats` from statistics().
/// `progress(fraction)` is called about 200 times.
EstimatorOutput runOverDataset(legged::Estimator& estimator, const data::Dataset& dataset,
                               const std::function<void(double)>& progress, OutputChannel* channel);

/// A YAML tree as JSON (for run.json's "config"): maps and sequences kept, scalars as bool, number
/// or string.
nlohmann::json yamlToJson(const YAML::Node& node);

bool registerEstimator(Estimator estimator);
/// All registered estimators, sorted by order.
std::vector<Estimator> registeredEstimators();

}  // namespace proprio::cli

#define PROPRIO_ESTIMATOR(...) \
  [[maybe_unused]] static const bool PROPRIO_CONCAT(proprio_est_, __LINE__) = ::proprio::cli::registerEstimator(__VA_ARGS__)
