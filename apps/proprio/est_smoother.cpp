// The factor-graph smoothers (proprio::smoother::FactorGraphSmoother) as `proprio run`
// estimators: "smoother" (fixed-lag, causal: its rows are written while it runs) and "batch" (the
// whole log in one problem: its rows come when it has solved the whole log). Each reads its own
// YAML section (the same keys, smoother/options.hpp).
#include <yaml-cpp/yaml.h>

#include "estimators.hpp"
#include "proprio/smoother/smoother.hpp"

namespace proprio::cli {

namespace {

using smoother::Mode;

std::unique_ptr<legged::Estimator> makeSmoother(Mode mode, const data::DatasetHead& ds, const YAML::Node& section,
                                                const std::string& file, nlohmann::json& used_config) {
  const smoother::SmootherOptions options = smoother::smootherOptionsFromYaml(section, file, mode);
  used_config = yamlToJson(YAML::Load(smoother::smootherOptionsToYaml(options)));
  ImuExtrinsics mount;
  mount.R_b_imu = ds.meta.R_b_imu;
  mount.p_b_imu = ds.meta.p_b_imu;
  return std::make_unique<smoother::FactorGraphSmoother>(ds.robot, mount, options);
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
                   [](const data::DatasetHead& ds, const YAML::Node& section, const std::string& file, nlohmann::json& used) {
                     return makeSmoother(Mode::kFixedLag, ds, section, file, used);
                   }});

PROPRIO_ESTIMATOR({"batch", "Batch factor-graph smoother (Ceres, SuiteSparse): the whole log in one problem", 30,
                   [] { return defaultsOf(Mode::kBatch); },
                   [](const data::DatasetHead& ds, const YAML::Node& section, const std::string& file, nlohmann::json& used) {
                     return makeSmoother(Mode::kBatch, ds, section, file, used);
                   }});

}  // namespace

}  // namespace proprio::cli
