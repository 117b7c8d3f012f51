// A study of `proprio sweep` (docs/sweep.md): the spec file, parsed and validated at the edge,
// and its plan (every row dataset x configuration x estimator with the hash of its run).
//
// Spec (YAML; every key in docs/sweep.md, "Spec"):
//   name: threshold                       # the study's name (tables, figures)
//   datasets:                             # at least one entry
//     - {name: rigid, path: data/rigid}   # a dataset folder (relative to the spec's folder)
//     - {name: logs, glob: "logs/*"}      # every folder matching the glob
//     - {name: foam, simulate: {scenario: foam, engine: home, duration_s: 10, seeds: [1, 2], imu: kvh1775}}
//   estimators: [filter, filter_terrain]  # registered estimators (`proprio config --print-defaults`)
//   grid:                                 # optional: every combination of the values
//     "*.contact.epsilon_fraction": [0.2, 0.35, 0.5]  # "*." = every estimator of the study documenting the key
//   list:                                 # optional: configurations, each a map key: value (crossed with grid)
//     - {filter.kf.acc_noise_density: 0.05}
//   metrics:                              # name: path in <estimator>/metrics.json, or run.<path> in run.json's estimator entry
//     z_drift_m: overall.final_drift_m[2]
//   pareto: [xy_drift_m, z_drift_m]       # optional: two metrics (both minimised)
//   version: binary                       # optional: what "proprio version" means in the run hash (binary | release)
#pragma once

#include <yaml-cpp/yaml.h>

#include <cstdint>
#include <nlohmann/json.hpp>
#include <filesystem>
#include <optional>
#include <string>
#include <utility>
#include <vector>

namespace proprio::sweep {

/// A log `proprio simulate` writes into the study's dataset cache.
struct SimulatedDataset {
  std::string engine = "home";    ///< home | mujoco
  std::string scenario;           ///< a scenario name (`proprio simulate --list-scenarios`)
  double duration_s = 10.0;       ///< [s] log length, > 0
  std::uint64_t seed = 1;         ///< noise seed
  std::string imu = "kvh1775";    ///< kvh1775 | gx5
  /// The `proprio simulate` arguments after the binary (without --out).
  std::vector<std::string> arguments() const;
  /// Folder name inside the cache: <scenario>_<engine>_seed<N>_<hash of the arguments and version>.
  std::string folderName(const std::string& version) const;
};

struct DatasetEntry {
  std::string group;    ///< the spec entry's name (summary rows are per group)
  std::string name;     ///< unique in the study: group, or group/<folder> for globs, group/seed<N>
  std::filesystem::path path;  ///< absolute; for a simulated log its place in the cache
  std::optional<SimulatedDataset> simulate;
};

/// One option override: a key of one estimator's section ("filter.contact.epsilon_fraction") and
/// its value in canonical text (numbers in shortest round-trip form, booleans true/false,
/// sequences "[a, b]").
struct Override {
  std::string key;    ///< as written in the spec (may start with "*.")
  std::string value;  ///< canonical
  std::vector<std::string> applies_to;  ///< the study's estimators whose options have the key
  /// The key without its section ("contact.epsilon_fraction").
  std::string leaf() const;
};

struct Configuration {
  std::vector<Override> overrides;  ///< in the order of StudySpec::parameters
  std::string label() const;        ///< "k=v, k=v" or "defaults"
};

struct Metric {
  std::string name;
  std::string path;  ///< "overall.final_drift_m[2]" or "run.wall_time_s"
  bool from_run_json = false;
  /// The path's steps: a key (index < 0) or an array index.
  std::vector<std::pair<std::string, long>> steps;
};

struct StudySpec {
  std::filesystem::path file;  ///< the spec file (errors name it)
  std::string name;
  std::vector<DatasetEntry> datasets;
  std::vector<std::string> estimators;
  std::vector<std::string> parameters;  ///< override keys, in order of first appearance
  std::vector<Configuration> configurations;
  std::vector<Metric> metrics;
  std::optional<std::pair<std::string, std::string>> pareto;
  std::string version_mode = "binary";
};

/// What a spec is checked against.
struct StudyContext {
  /// Each registered estimator's name mapped to its section of defaults (what `proprio config
  /// --print-defaults` prints): an override key must name a leaf of it, with a value of the same kind.
  YAML::Node defaults;
  std::vector<std::string> scenarios;  ///< the simulator's scenarios (empty: not checked)
  std::filesystem::path cache_dir;     ///< where simulated logs go
  std::string version;                 ///< proprio's version (names simulated logs)
};

/// Reads and validates a spec. Throws InputError with the spec's file:line:column on any error.
StudySpec loadStudy(const std::filesystem::path& file, const StudyContext& context);

/// The YAML `proprio run --config` file of one estimator under one configuration: that
/// estimator's overrides only, keys sorted ("" when it has none).
std::string configYaml(const Configuration& c, const std::string& estimator);

/// The value of `metric` in a run: metrics.json of the estimator, or its run.json entry.
std::optional<double> extractMetric(const Metric& metric, const nlohmann::json& metrics, const nlohmann::json& run_entry);

struct PlannedRun {
  std::size_t dataset = 0;        ///< index in StudySpec::datasets
  std::size_t configuration = 0;  ///< index in StudySpec::configurations
  std::string estimator;
  std::string config_yaml;        ///< configYaml(configuration, estimator)
  std::string dataset_hash;       ///< 16 hex digits
  std::string hash;               ///< the run's folder name: runHash(...)
};

/// The run hash: FNV-1a 64 of "proprio-sweep-run 1\n" dataset_hash "\n" estimator "\n" version
/// "\n" config_yaml.
std::string runHash(const std::string& dataset_hash, const std::string& estimator, const std::string& config_yaml,
                    const std::string& version);

/// Every row dataset x configuration x estimator, in that order. Rows whose estimator ignores
/// the configuration's overrides share one run (the same hash).
std::vector<PlannedRun> planRuns(const StudySpec& spec, const std::vector<std::string>& dataset_hashes,
                                 const std::string& version);

}  // namespace proprio::sweep
