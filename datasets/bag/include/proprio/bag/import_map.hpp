// The map of `proprio import bag`: which bag topic and which message fields fill which stream and
// column of a proprio dataset (datasets/FORMAT.md). Read from YAML by parseImportMap (every key is
// in datasets/bag/README.md, "Import a bag"; commented examples in datasets/bag/maps/).
//
// The map says what the bag's types cannot: the robot, the joint order and names of the robot
// (URDF joint names) against the message's order or names, signs, scales and offsets, and the IMU
// mount. It does not say anything about the bag it is applied to: whether its topics and field
// paths exist is checked by importBag (import.hpp), which reports such errors at the map's line
// and column (kept here as MapPos).
#pragma once

#include <filesystem>
#include <optional>
#include <string>
#include <vector>

#include "proprio/core/so3.hpp"

namespace proprio::bag {

/// A position in the map file, 1-based; 0 when the value was not read from a file.
struct MapPos {
  int line = 0;
  int column = 0;
};

/// Where a sample's time stamp comes from.
enum class TimeSource {
  kHeader,   ///< the message's `header.stamp`
  kReceive,  ///< the bag's receive time of the message
};

/// A vector (3 components) or a quaternion (4 components, w x y z) in a message: one path to a
/// message with fields x, y, z (and w), e.g. `angular_velocity`, or to an array of 3 (4) numbers,
/// e.g. `imu.gyroscope` (a quaternion array in the order w, x, y, z); or one path per component.
/// Empty: the message type's default (where there is one).
struct VectorField {
  std::vector<std::string> paths;
  MapPos pos;
};

/// What every stream has: the topic, an optional time source overriding ImportMap::time, and
/// where the stream's map sits in the file.
struct StreamMap {
  std::string topic;
  MapPos topic_pos;
  std::optional<TimeSource> time;
  MapPos time_pos;
  MapPos pos;  ///< of the stream's section (`imu:`, `joints:`, ...)
};

/// imu.csv: gyro [rad/s] and specific force [m/s^2] in the IMU frame. Defaults for
/// sensor_msgs/Imu: `angular_velocity`, `linear_acceleration`.
struct ImuMap : StreamMap {
  VectorField gyro;
  VectorField acc;
  double gyro_scale = 1.0;  ///< multiplies the gyro (e.g. pi/180 for deg/s)
  double acc_scale = 1.0;   ///< multiplies the specific force (e.g. 9.80665 for g)
  MapPos gyro_scale_pos, acc_scale_pos;
  /// The IMU mount (meta.yaml `imu`): an IMU of the robot config by name, or an explicit pose;
  /// neither: the robot's only IMU.
  std::string mount;
  MapPos mount_pos;
  std::optional<Vec3> position;       ///< p_b_imu [m]
  std::optional<Quat> rotation_wxyz;  ///< q_b_imu (unit, Hamilton)
  std::string name;                   ///< meta.yaml imu.name with an explicit pose
  MapPos position_pos;
};

/// One robot joint and where it comes from. The values written are
///   q = sign * scale * q_src + offset,  qd = sign * scale * qd_src,  tau = sign * tau_scale * tau_src.
struct JointSource {
  std::string joint;  ///< the robot's (URDF) joint name
  MapPos pos;         ///< of the entry
  /// The joint's name in the message's `name` list (sensor_msgs/JointState), or its index in the
  /// message's arrays; neither given: source_name = joint.
  std::string source_name;
  int source_index = -1;
  MapPos source_pos;
  double sign = 1.0;       ///< +1 or -1
  double scale = 1.0;      ///< on q and qd, non-zero (e.g. a gear ratio, or pi/180 for degrees)
  double offset = 0.0;     ///< [rad] added to q
  double tau_scale = 1.0;  ///< on tau, non-zero
};

/// joints.csv: q [rad], qd [rad/s], tau [N m] of every robot joint. The field paths are templates
/// in which `{i}` stands for the joint's index (source_index, or the position of source_name in
/// the message's `name` list). Defaults for sensor_msgs/JointState: `position[{i}]`,
/// `velocity[{i}]`, `effort[{i}]`; other types need all three (joints.csv requires tau).
struct JointsMap : StreamMap {
  std::string q, qd, tau;
  MapPos q_pos, qd_pos, tau_pos;
  std::string names = "name";  ///< the field holding the joint names (for source_name)
  MapPos names_pos;
  /// Every robot joint once, in any order; empty: every robot joint by its own name.
  std::vector<JointSource> mapping;
  MapPos mapping_pos;
};

/// groundtruth.csv: the base pose p_w_b [m], q_w_b, as the message gives it (no extrinsic is
/// applied). Defaults: geometry_msgs/PoseStamped `pose.position`, `pose.orientation`;
/// geometry_msgs/TransformStamped `transform.translation`, `transform.rotation`;
/// nav_msgs/Odometry and geometry_msgs/PoseWithCovarianceStamped `pose.pose.position`,
/// `pose.pose.orientation`.
struct GroundTruthMap : StreamMap {
  VectorField position;
  VectorField orientation;  ///< w x y z
};

/// One foot's force sensor: a path, or `{i}` of FeetMap::force replaced by source_index.
struct FootSource {
  std::string leg;  ///< the robot's leg name
  MapPos pos;
  std::string force;
  int source_index = -1;
  double scale = 1.0;
};

/// feet.csv (optional, not read by the estimators): `t,<leg>.force` per robot leg, the foot
/// sensor's value times scale (units as the sensor gives them times scale; N when calibrated).
struct FeetMap : StreamMap {
  std::string force;  ///< template with `{i}` for legs given by source_index
  MapPos force_pos;
  std::vector<FootSource> legs;  ///< every robot leg once
  MapPos legs_pos;
};

/// The robot: a shipped robot by name or a robot.yaml (relative paths resolved against the map's
/// folder when parsed).
struct RobotRef {
  std::string name;
  std::filesystem::path config;
  MapPos pos;
};

struct ImportMap {
  std::string file;  ///< the map's path, for errors (empty: "import map")
  RobotRef robot;
  TimeSource time = TimeSource::kHeader;
  MapPos time_pos;
  /// Seconds subtracted from every time stamp; nullopt: the earliest imported stamp's whole
  /// second (so t starts within [0, 1) s and keeps nanosecond resolution).
  std::optional<double> t_origin;
  /// A step longer than gap_factor times the stream's median step is reported as a gap.
  double gap_factor = 5.0;
  MapPos gap_factor_pos;
  std::string terrain = "rigid";  ///< meta.yaml terrain: rigid | soft | mixed
  MapPos terrain_pos;
  std::string description;  ///< meta.yaml description; empty: "imported from <bag>"
  ImuMap imu;
  JointsMap joints;
  std::optional<GroundTruthMap> groundtruth;
  std::optional<FeetMap> feet;

  /// The checks that do not need the robot or the bag: topics given, signs +-1, finite non-zero
  /// scales, gap_factor > 1, known terrain label, `{i}` in templates that need it, no joint or leg
  /// twice, a source_name or a source_index (not both). Throws InputError (kBadValue) at the
  /// value's position in `file`.
  void validate() const;
  /// `file`, or "import map" when empty.
  std::string fileName() const { return file.empty() ? "import map" : file; }
};

/// Reads a map file: unknown keys, values of the wrong type, missing required keys (`robot`,
/// `imu.topic`, `joints.topic`, ...) are InputErrors at their line and column; then validate().
ImportMap parseImportMap(const std::filesystem::path& path);
/// The same from text; `file` names it in errors, `base_dir` resolves a relative robot config.
ImportMap parseImportMapString(const std::string& yaml_text, const std::string& file,
                               const std::filesystem::path& base_dir);

}  // namespace proprio::bag
