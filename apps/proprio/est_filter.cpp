// The paper's causal estimator (proprio::filter::ProprioFilter) as a `proprio run` estimator:
// reads the `filter:` section of the configuration and makes the filter for the dataset's robot
// and IMU mount.
#include <yaml-cpp/yaml.h>

#include "estimators.hpp"
#include "proprio/filter/options_yaml.hpp"
#include "proprio/filter/proprio_filter.hpp"

namespace proprio::cli {

namespace {

filter::FilterOptions defaultsFor(bool terrain) {
  return terrain ? filter::FilterOptions::terrainAware() : filter::FilterOptions{};
}

std::unique_ptr<legged::Estimator> makeFilter(bool terrain, const data::DatasetHead& ds, const YAML::Node& section,
                                              const std::string& file, nlohmann::json& used_config) {
  const filter::FilterOptions options = filter::filterOptionsFromYaml(section, file, defaultsFor(terrain));
  used_config = yamlToJson(YAML::Load(filter::filterOptionsToYaml(options)));
  ImuExtrinsics mount;
  mount.R_b_imu = ds.meta.R_b_imu;
  mount.p_b_imu = ds.meta.p_b_imu;
  return std::make_unique<filter::ProprioFilter>(ds.robot, mount, options);
}

PROPRIO_ESTIMATOR({"filter", "The paper's causal estimator: GRF contact, leg odometry, NLO + XKF attitude, LTV KF", 10,
                   [] { return filter::filterOptionsToYaml(defaultsFor(false)); },
                   [](const data::DatasetHead& ds, const YAML::Node& section, const std::string& file,
                      nlohmann::json& used) { return makeFilter(false, ds, section, file, used); }});

PROPRIO_ESTIMATOR({"filter_terrain",
                   "The paper's filter, terrain-aware: footholds and compliance in the KF, terrain height continuity "
                   "(docs/terrain.md)",
                   15, [] { return filter::filterOptionsToYaml(defaultsFor(true)); },
                   [](const data::DatasetHead& ds, const YAML::Node& section, const std::string& file,
                      nlohmann::json& used) { return makeFilter(true, ds, section, file, used); }});

}  // namespace

}  // namespace proprio::cli
