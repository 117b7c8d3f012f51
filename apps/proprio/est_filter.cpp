// The paper's causal estimator (proprio::filter::ProprioFilter) as a `proprio run` estimator:
// reads the `filter:` section of the configuration and streams the dataset through the filter
// (runOverDataset), its rows going to `proprio run`'s output channel while it runs.
#include <yaml-cpp/yaml.h>

#include "estimators.hpp"
#include "proprio/filter/options_yaml.hpp"
#include "proprio/filter/proprio_filter.hpp"

namespace proprio::cli {

namespace {

filter::FilterOptions defaultsFor(bool terrain) {
  filter::FilterOptions o;
  o.terrain.enabled = terrain;
  return o;
}

EstimatorOutput runFilter(bool terrain, const data::Dataset& ds, const YAML::Node& section, const std::string& file,
                          nlohmann::json& used_config, const std::function<void(double)>& progress,
                          OutputChannel* channel) {
  const filter::FilterOptions options = filter::filterOptionsFromYaml(section, file, defaultsFor(terrain));
  used_config = yamlToJson(YAML::Load(filter::filterOptionsToYaml(options)));
  ImuExtrinsics mount;
  mount.R_b_imu = ds.meta.R_b_imu;
  mount.p_b_imu = ds.meta.p_b_imu;
  filter::ProprioFilter f(ds.robot, mount, options);
  return runOverDataset(f, ds, progress, channel);
}

PROPRIO_ESTIMATOR({"filter", "The paper's causal estimator: GRF contact, leg odometry, NLO + XKF attitude, LTV KF", 10,
                   [] { return filter::filterOptionsToYaml(defaultsFor(false)); },
                   [](const data::Dataset& ds, const YAML::Node& section, const std::string& file, nlohmann::json& used,
                      const std::function<void(double)>& progress, OutputChannel* channel) {
                     return runFilter(false, ds, section, file, used, progress, channel);
                   }});

PROPRIO_ESTIMATOR({"filter_terrain",
                   "The paper's filter, terrain-aware: footholds and compliance in the KF, terrain height continuity "
                   "(docs/terrain.md)",
                   15, [] { return filter::filterOptionsToYaml(defaultsFor(true)); },
                   [](const data::Dataset& ds, const YAML::Node& section, const std::string& file, nlohmann::json& used,
                      const std::function<void(double)>& progress, OutputChannel* channel) {
                     return runFilter(true, ds, section, file, used, progress, channel);
                   }});

}  // namespace

}  // namespace proprio::cli
