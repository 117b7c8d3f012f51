// The factor-graph smoothers (proprio::smoother::FactorGraphSmoother) as `proprio run`
// estimators: "smoother" (fixed-lag, causal: its rows are written while it runs) and "batch" (the
// whole log in one problem: its rows come when it has solved the whole log), each also
// terrain-aware ("smoother_terrain", "batch_terrain", docs/terrain.md). Each reads its own YAML
// section (the same keys, smoother/options.hpp).
#include <yaml-cpp/yaml.h>

#include "estimators.hpp"
#include "proprio/smoother/smoother.hpp"

namespace proprio::cli {

namespace {

using smoother::Mode;

smoother::SmootherOptions defaultsFor(Mode mode, bool terrain) {
  if (terrain) return smoother::SmootherOptions::terrainAware(mode);
  smoother::SmootherOptions o;
  o.mode = mode;
  return o;
}

std::unique_ptr<legged::Estimator> makeSmoother(Mode mode, bool terrain, const data::DatasetHead& ds,
                                                const YAML::Node& section, const std::string& file,
                                                nlohmann::json& used_config) {
  const smoother::SmootherOptions options =
      smoother::smootherOptionsFromYaml(section, file, defaultsFor(mode, terrain));
  used_config = yamlToJson(YAML::Load(smoother::smootherOptionsToYaml(options)));
  ImuExtrinsics mount;
  mount.R_b_imu = ds.meta.R_b_imu;
  mount.p_b_imu = ds.meta.p_b_imu;
  return std::make_unique<smoother::FactorGraphSmoother>(ds.robot, mount, options);
}

std::string defaultsOf(Mode mode, bool terrain) { return smoother::smootherOptionsToYaml(defaultsFor(mode, terrain)); }

#define PROPRIO_SMOOTHER(NAME, DESCRIPTION, ORDER, MODE, TERRAIN)                                              \
  PROPRIO_ESTIMATOR({NAME, DESCRIPTION, ORDER, [] { return defaultsOf(MODE, TERRAIN); },                      \
                     [](const data::DatasetHead& ds, const YAML::Node& section, const std::string& file,     \
                        nlohmann::json& used) { return makeSmoother(MODE, TERRAIN, ds, section, file, used); }})

PROPRIO_SMOOTHER("smoother",
                 "Fixed-lag factor-graph smoother (Ceres): IMU preintegration + soft-contact leg-odometry factors, "
                 "marginalization",
                 20, Mode::kFixedLag, false);
PROPRIO_SMOOTHER("batch", "Batch factor-graph smoother (Ceres, SuiteSparse): the whole log in one problem", 30,
                 Mode::kBatch, false);
PROPRIO_SMOOTHER("smoother_terrain",
                 "Terrain-aware fixed-lag smoother: footholds, compliance law, terrain height continuity "
                 "(docs/terrain.md)",
                 25, Mode::kFixedLag, true);
PROPRIO_SMOOTHER("batch_terrain", "Terrain-aware batch smoother: the whole log, footholds linked across it", 35,
                 Mode::kBatch, true);

}  // namespace

}  // namespace proprio::cli
