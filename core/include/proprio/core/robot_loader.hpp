// Loading robot models from files: a robot config (robot.yaml) that names its URDF, its base
// link, its legs (by foot frame) and its IMU frames. The only place in proprio that reads URDF.
//
//   name: hyq
//   urdf: hyq.urdf            # relative to the robot.yaml
//   base_link: trunk
//   legs:                     # any number, in log order
//     - {name: LF, foot_frame: lf_foot, foot_radius: 0.02}
//   imus:
//     - {name: kvh1775, frame: imu_kvh1775}
//
// base_link may be the URDF root or a link joined to the root by fixed joints only (published
// descriptions hang `trunk` below a massless `base`: either may be named); the model is expressed
// in that link's frame. Links joined by fixed joints are merged into one rigid body, inertias
// combined (RobotModel, robot_model.hpp).
#pragma once

#include <filesystem>
#include <string>
#include <vector>

#include "proprio/core/robot_model.hpp"

namespace proprio {

/// Parses a URDF file into a RobotDescription. Throws InputError(kIo / kBadRobot).
RobotDescription parseUrdfFile(const std::filesystem::path& urdf);
/// The same from a URDF string; `source` names it in errors.
RobotDescription parseUrdfString(const std::string& xml, const std::string& source);

/// Parses a robot config; `urdf_out` receives the URDF path it names (resolved against the
/// config's folder). Throws InputError with line and column.
RobotConfig parseRobotConfig(const std::filesystem::path& robot_yaml, std::filesystem::path* urdf_out);

/// Loads robot.yaml and its URDF into a model.
RobotModel loadRobot(const std::filesystem::path& robot_yaml);

/// Folder of the robots shipped with proprio (datasets/robots), or $PROPRIO_ROBOTS_DIR if set.
std::filesystem::path shippedRobotsDir();
/// Names of the shipped robots (sub-folders holding a robot.yaml).
std::vector<std::string> shippedRobotNames();
/// Path of a shipped robot's robot.yaml; throws InputError(kBadValue) for an unknown name.
std::filesystem::path shippedRobotConfig(const std::string& name);
/// loadRobot(shippedRobotConfig(name)).
RobotModel loadShippedRobot(const std::string& name);

}  // namespace proprio
