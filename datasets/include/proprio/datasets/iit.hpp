// The IIT DLS layout of HyQ logs ("DLS Quadruped Proprioceptive Sensor Dataset", Fink & Semini,
// CLAWAR 2020; its columns as the project reference shared/reference/hyq.md reconstructs them): one folder per
// sequence with `sensors.csv` (1 kHz: time, joint positions `<LEG>_<JNT>_q`, filtered velocities
// `_qd_f`, measured force/torque `_forceMeasured`, two IMUs, encoders) and an optional `vicon.csv`
// (250 Hz, no header, no time column: Euler angles in degrees, sequence yxz, then the position in
// mm, Vicon frame y up). `proprio import iit` / `proprio export iit` drive it; the column mapping,
// every assumption and what neither direction can carry are in datasets/IIT.md.
//
// Joint torques: the layout's `_forceMeasured` is the joint torque for HAA [N m] but the hydraulic
// cylinder force for HFE and KFE [N], whose lever arm depends on the joint angle and is not known
// here. proprio's joints.csv needs a torque for every joint, so readIit takes HFE/KFE torques only
// from `<LEG>_<JNT>_tau` columns [N m] (proprio's extension of the layout, written by writeIit)
// and refuses a file without them; it never makes a torque up.
#pragma once

#include <filesystem>
#include <string>
#include <vector>

#include "proprio/datasets/dataset.hpp"

namespace proprio::data {

/// Leg and joint names of the layout, in its order (LF, RF, LH, RH; HAA, HFE, KFE). The layout's
/// joint `<LEG>_<JNT>` is the robot joint `<leg>_<jnt>_joint` (lower case), e.g. LF_HAA ->
/// lf_haa_joint; angles, rates and torques are taken as they are (same signs and zeros).
inline constexpr const char* kIitLegs[] = {"LF", "RF", "LH", "RH"};
inline constexpr const char* kIitJoints[] = {"HAA", "HFE", "KFE"};

struct IitImportOptions {
  std::string robot = "hyq";    ///< a shipped robot with HyQ's twelve joints and the IMU below
  /// Which IMU of the log becomes the dataset's IMU: "kvh1775" (IMU-2, columns B2_*) or "gx5"
  /// (the MEMS IMU-1, columns B_*). The mount (meta.yaml imu) is the robot's IMU of that name.
  std::string imu = "kvh1775";
  std::string terrain = "rigid";  ///< meta.yaml terrain label (the files do not say): rigid | soft | mixed
  /// vicon.csv has no time column: row k is taken at t = first sensors.csv time + offset + k / rate.
  double vicon_rate_hz = 250.0;
  double vicon_offset_s = 0.0;
  /// InputError(kBadOption) naming the option: unknown IMU or terrain, a rate that is not finite
  /// and positive, a non-finite offset.
  void validate() const;
};

/// Reads DIR/sensors.csv (and DIR/vicon.csv when present) into a dataset of `options.robot`:
/// imu.csv and joints.csv on the sensors' time column, groundtruth.csv from vicon.csv. Strict, as
/// the dataset reader (file:line:column errors): a header is required (a file whose first line
/// is numbers is refused), every column must be one of the layout's or `<LEG>_<JNT>_tau`, `time`
/// strictly increasing and in seconds, every field a finite number; the accelerometer must
/// average to about gravity (|mean| within 20 % of 9.81 m/s^2: a unit or column check). Nothing
/// is written. The meta's `source` says what was read and assumed.
Dataset readIit(const std::filesystem::path& dir, const IitImportOptions& options = {});

struct IitExportOptions {
  double vicon_rate_hz = 250.0;  ///< the rate vicon.csv is written at (the ground truth must be on it)
  void validate() const;
};

/// Writes `dataset` in the layout to the folder `dir`, atomically (a staging folder renamed when
/// complete; errors name the files at `dir`): sensors.csv with `time`, every joint's `_q`,
/// `_qd_f`, HAA `_forceMeasured` (= tau), HFE/KFE `_tau`, and the dataset's IMU in the columns
/// of that IMU (B2_* for kvh1775, B_* for gx5); vicon.csv from groundtruth.csv when there is one.
/// Refuses (InputError, nothing written) what the layout cannot carry: a robot without HyQ's
/// joints, an IMU that is neither of the log's two at its mount, IMU and joint samples at
/// different times (the layout has one time column), ground truth not sampled at
/// `vicon_rate_hz` from the first sensor time without gaps (vicon.csv has no time column).
/// Returns notes on what was not exported (e.g. contacts.csv, which the layout has no columns
/// for).
std::vector<std::string> writeIit(const Dataset& dataset, const std::filesystem::path& dir,
                                  const IitExportOptions& options = {});

/// The Vicon attitude and position of one vicon.csv row (Euler angles yxz [deg], position [mm],
/// Vicon frame y up) as the base pose in proprio's z-up world: R_w_b = Rx(90°) Ry(a) Rx(b) Rz(c)
/// Rx(-90°), p_w = Rx(90°) p_V / 1000. iitViconRow is its inverse (a, c in (-180, 180], b in [-90, 90]).
void iitViconPose(const double row[6], Vec3& p_w_b, Quat& q_w_b);
void iitViconRow(const Vec3& p_w_b, const Quat& q_w_b, double row[6]);

// --- The IIT DLS state-estimation benchmark layout -------------------------------------------
// The layout the IIT estimators read in iit-DLSLab/state_estimation_benchmark (README "Data
// format", common/src/benchmark/DatasetIO.cpp): `sensor_data.csv`, 35 columns per row
// (timestamp, imu_wx..wz, imu_ax..az, the 12 q, the 12 dq in the order LF_HAA .. RH_KFE, the 4
// contact flags LF, RF, LH, RH), and `groundtruth.csv`, 11 columns (timestamp, px, py, pz, qx, qy,
// qz, qw, vx, vy, vz). A first line with letters is a header and skipped, as their reader does. No
// torques. datasets/IIT.md "The benchmark layout" says what is assumed.

enum class IitLayout { kDls, kBenchmark };
/// The layout of folder `dir` by its files: sensor_data.csv = benchmark, sensors.csv = DLS.
/// InputError(kIo) when it is not a folder, has neither file, or has both.
IitLayout detectIitLayout(const std::filesystem::path& dir);

struct IitBenchmarkImportOptions {
  std::string robot = "hyq";  ///< a shipped robot whose joints include <leg>_<jnt>_joint for the layout's twelve
  /// The IMU mount: empty = the base frame (identity rotation, zero offset: the benchmark's IMU
  /// readings are taken as in the base frame); else the robot's IMU of that name.
  std::string imu;
  std::string terrain = "rigid";
  /// groundtruth.csv's vx, vy, vz: "none" (not imported: their frame is not documented), "world"
  /// or "body" (rotated into the world by the row's orientation).
  std::string gt_velocity = "none";
  void validate() const;
};

/// Reads DIR/sensor_data.csv (and DIR/groundtruth.csv when present): imu.csv, joints.csv (q, qd,
/// no tau), feet.csv (`<leg>.contact`: a flag > 0.5 is contact, as their reader), groundtruth.csv.
/// Strict: file:line:column errors, strictly increasing timestamps in seconds, unit quaternions.
Dataset readIitBenchmark(const std::filesystem::path& dir, const IitBenchmarkImportOptions& options = {});

/// Writes `dataset` in the benchmark layout to `dir`, atomically: sensor_data.csv with a header
/// line, contact flags from feet.csv's .contact, else contacts.csv (truth), else refused;
/// groundtruth.csv (velocity in the world frame) when the ground truth has a velocity. Returns
/// notes on what was left out.
std::vector<std::string> writeIitBenchmark(const Dataset& dataset, const std::filesystem::path& dir);

}  // namespace proprio::data
