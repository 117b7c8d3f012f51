// The factor-graph smoothers (proprio::smoother::FactorGraphSmoother) as `proprio run`
// estimators: "smoother" (fixed-lag, causal) and "batch" (the whole log in one problem). Each
// reads its own YAML section (the same keys, smoother/options.hpp) and streams the dataset
// through the smoother (runOverDataset): the fixed-lag smoother's rows go to the output channel
// while it runs, the batch smoother's when it has solved the whole log.
#include <yaml-cpp/yaml.h>

#include "estimators.hpp"
#include "proprio/smoother/smoother.hpp"

namespace proprio::cli {

namespace {

using smoother::Mode;

EstimatorOutput runSmoother(Mode mode, const data::Dataset& ds, const YAML::Node& section, const std::string& file,
                            nlohmann::json& used_config, const std::function<void(double)>& progress,
                            OutputChannel* channel) {
  const smoother::SmootherOptions options = smoother::smootherOptionsFromYaml(section, file, mode);
  used_config = yamlToJson(YAML::Load(smoother::smootherOptionsToYaml(options)));
  ImuExtrinsics mount;
  mount.R_b_imu = ds.meta.R_b_imu;
  mount.p_b_imu = ds.meta.p_b_imu;
  smoother::FactorGraphSmoother s(ds.robot, mount, options);
  return runOverDataset(s, ds, progress, channel);
}

std::string defaultsOf(Mode mode) {
  smoother::SmootherOptions o;
  o.mode = mode;
  return smoother::smootherOptionsToYaml(o);
}

PROPRIO_ESTIMATOR({"smoother",
                   "Fixed-lag factor-graph smoother (Ceres): IMU preintegration + soft-contact leg-odometry factors, "
                   "marginalization",
                   20, [] { return defaultsOf(Mode::kFixedLag); },
                   [](const data::Dataset& ds, const YAML::Node& section, const std::string& file, nlohmann::json& used,
                      const std::function<void(double)>& progress, OutputChannel* channel) {
                     return runSmoother(Mode::kFixedLag, ds, section, file, used, progress, channel);
                   }});

PROPRIO_ESTIMATOR({"batch", "Batch factor-graph smoother (Ceres, SuiteSparse): the whole log in one problem", 30,
                   [] { return defaultsOf(Mode::kBatch); },
                   [](const data::Dataset& ds, const YAML::Node& section, const std::string& file, nlohmann::json& used,
                      const std::function<void(double)>& progress, OutputChannel* channel) {
                     return runSmoother(Mode::kBatch, ds, section, file, used, progress, channel);
                   }});

}  // namespace

}  // namespace proprio::cli
