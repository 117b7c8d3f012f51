#include "proprio/datasets/dataset.hpp"

#include "proprio/core/robot_loader.hpp"

namespace proprio::data {

std::shared_ptr<const RobotModel> loadRobotForMeta(const DatasetMeta& meta, const std::filesystem::path& dataset_dir) {
  if (!meta.robot_config.empty()) return std::make_shared<const RobotModel>(loadRobot(dataset_dir / meta.robot_config));
  return std::make_shared<const RobotModel>(loadShippedRobot(meta.robot));
}

std::string terrainAt(const DatasetMeta& meta, double t) {
  for (const auto& s : meta.segments)
    if (t >= s.t_begin && t < s.t_end) return s.label;
  return meta.terrain;
}

}  // namespace proprio::data
