// Dataset format v1 (datasets/FORMAT.md): a folder with meta.yaml, imu.csv, joints.csv and the
// optional groundtruth.csv and contacts.csv. This header holds the in-memory form; io.hpp
// (readDataset, writeDataset) moves it to and from disk, stream.hpp reads it front to back in
// bounded memory.
//
// Every stream keeps its own time stamps t [s] (strictly increasing); streams may have different
// rates and start times. Joint vectors are in the robot model's joint order
// (RobotModel::jointNames()), whatever the column order in the file.
#pragma once

#include <Eigen/Core>
#include <cstdint>
#include <filesystem>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "proprio/core/robot_model.hpp"
#include "proprio/core/so3.hpp"

namespace proprio::data {

inline constexpr int kFormatVersion = 1;

/// Names of the optional numeric ground parameters a segment may carry (FORMAT.md, meta.yaml;
/// written by the simulators). Units in the names; `stiffness` and `damping` take the units of
/// the segment's `law` (N/m^exponent and N s/m, or N s/m^(exponent+1) for Hunt-Crossley).
inline constexpr const char* kTerrainParamKeys[] = {
    "stiffness",         "damping",          "exponent",           "slow_stiffness_npm",   "slow_damping_nspm",
    "recovery_tau_s",    "secant_stiffness_npm", "mean_stance_load_n", "mean_sinkage_m", "friction"};

/// A time interval of one terrain kind, [t_begin, t_end) in seconds.
struct TerrainSegment {
  double t_begin = 0.0;
  double t_end = 0.0;
  std::string label;  ///< "rigid" or "soft"
  /// Optional (empty / none when absent): the ground's name (e.g. "foam_slow"), its contact law
  /// and numeric parameters (keys of kTerrainParamKeys, in file order).
  std::string name = {};
  std::string law = {};
  std::vector<std::pair<std::string, double>> params = {};
  /// The parameter `key`, or `fallback` when the segment does not give it.
  double param(const std::string& key, double fallback) const {
    for (const auto& [k, v] : params)
      if (k == key) return v;
    return fallback;
  }
};

struct DatasetMeta {
  int format_version = kFormatVersion;
  /// Robot: a shipped robot name (e.g. "hyq"), or, when robot_config is set, a robot.yaml path
  /// relative to the dataset folder (which names its URDF relative to itself).
  std::string robot = "hyq";
  std::string robot_config;
  /// IMU extrinsics: the IMU frame in the base frame.
  std::string imu_name;  ///< informational, e.g. "kvh1775"
  Mat3 R_b_imu = Mat3::Identity();
  /// The quaternion meta.yaml gave for R_b_imu (R_b_imu = rotationFromQuaternion of it), kept so
  /// that rewriting a dataset that was read gives byte-identical files. R_b_imu is what counts:
  /// the writer uses this quaternion only while rotationFromQuaternion(q) still equals R_b_imu
  /// exactly, else quaternionFromRotation(R_b_imu).
  Quat q_b_imu_as_read = Quat::Identity();
  Vec3 p_b_imu = Vec3::Zero();  ///< [m]
  std::string terrain = "rigid";  ///< label of the whole log: "rigid", "soft" or "mixed"
  std::vector<TerrainSegment> segments;  ///< optional; empty = the whole log is `terrain`
  /// Optional: per foot (leg name), the terrain under that foot over time (same fields as
  /// `segments`; each foot's list in time order, not overlapping). Empty when not given.
  std::vector<std::pair<std::string, std::vector<TerrainSegment>>> foot_segments;
  std::string description;
  /// Free-form provenance (simulator arguments, seed, ...), written under `source:` as strings.
  std::vector<std::pair<std::string, std::string>> source;
};

/// imu.csv: t, gyro [rad/s], specific force [m/s^2], both in the IMU frame.
struct ImuStream {
  std::vector<double> t;
  std::vector<Vec3> gyro;
  std::vector<Vec3> acc;
  std::size_t size() const { return t.size(); }
};

/// joints.csv: t, then q [rad], qd [rad/s], tau [N m] per joint. Column k of each matrix is
/// sample k; row j is joint j in model order.
struct JointStream {
  std::vector<double> t;
  Eigen::MatrixXd q;
  Eigen::MatrixXd qd;
  Eigen::MatrixXd tau;  ///< zeros when the file has no .tau columns (has_tau false)
  /// joints.csv had .tau columns (every joint) or none (a robot without torque sensing).
  bool has_tau = true;
  std::size_t size() const { return t.size(); }
};

/// feet.csv (optional): the foot sensors per leg, model order. `<leg>.force`: the foot force
/// sensor's raw reading (sensor units, or N when calibrated; contact.foot_force calibrates it);
/// `<leg>.contact`: a contact flag, 0 or 1. Either set of columns, or both, each for every leg.
/// Column k of each matrix is sample k; row l is leg l.
struct FeetStream {
  std::vector<double> t;
  bool has_force = false;
  bool has_contact = false;
  Eigen::MatrixXd force;    ///< legs x N (0 x 0 without .force columns)
  Eigen::MatrixXd contact;  ///< legs x N, 0 or 1 (0 x 0 without .contact columns)
  std::size_t size() const { return t.size(); }
};

/// groundtruth.csv: base pose (and optionally velocity) in the world frame, z up.
struct GroundTruthStream {
  std::vector<double> t;
  std::vector<Vec3> p_w_b;   ///< [m]
  std::vector<Quat> q_w_b;   ///< unit quaternion, R_w_b
  std::vector<Vec3> v_w_b;   ///< [m/s]; empty when the file has no velocity columns
  bool hasVelocity() const { return !v_w_b.empty(); }
  std::size_t size() const { return t.size(); }
};

/// contacts.csv (evaluation only): per foot, the true contact flag and the force the ground
/// exerts on the foot in the world frame [N]. Row f of `contact`, rows 3f..3f+2 of `force_w`.
struct ContactStream {
  std::vector<std::string> feet;  ///< leg names in model order
  std::vector<double> t;
  Eigen::Matrix<std::uint8_t, Eigen::Dynamic, Eigen::Dynamic> contact;
  Eigen::MatrixXd force_w;
  std::size_t size() const { return t.size(); }
};

struct Dataset {
  std::filesystem::path dir;  ///< where it was read from (empty for one built in memory)
  DatasetMeta meta;
  std::shared_ptr<const RobotModel> robot;
  ImuStream imu;
  JointStream joints;
  std::optional<GroundTruthStream> groundtruth;
  std::optional<ContactStream> contacts;
  std::optional<FeetStream> feet;
};

/// The robot a meta names, loaded from the shipped robots or from a robot.yaml next to the
/// dataset. Throws InputError.
std::shared_ptr<const RobotModel> loadRobotForMeta(const DatasetMeta& meta, const std::filesystem::path& dataset_dir);

/// Terrain label at time t (from the segments, else meta.terrain).
std::string terrainAt(const DatasetMeta& meta, double t);

}  // namespace proprio::data
