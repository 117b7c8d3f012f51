// One synchronised sample of a legged robot's proprioceptive sensors: what every estimator takes
// per call (filter, smoothers) and what a dataset playback or a robot's controller fills.
//
// Frames and units (docs/conventions.md): gyro [rad/s] and acc (specific force) [m/s^2] in the
// IMU frame; q [rad], qd [rad/s], tau [N m] in the robot model's joint order
// (RobotModel::jointNames()). The vectors are owned: size them once (resize) and overwrite them
// every sample, so that filling a sample never allocates.
#pragma once

#include <Eigen/Core>
#include <cmath>

#include "proprio/core/so3.hpp"

namespace proprio::legged {

/// Bounds no sensor of a legged robot reaches (a sample beyond them is a corrupt reading, not a
/// fast motion: MEMS gyros saturate at 35-70 rad/s, accelerometers at 16-200 g).
struct SampleLimits {
  static constexpr double kGyro = 100.0;     ///< [rad/s] per axis
  static constexpr double kAcc = 2000.0;     ///< [m/s^2] per axis
  static constexpr double kJointQ = 1.0e4;   ///< [rad]
  static constexpr double kJointQd = 1.0e4;  ///< [rad/s]
  static constexpr double kJointTau = 1.0e5; ///< [N m]
};

struct LeggedSample {
  double t = 0.0;            ///< [s]
  Vec3 gyro = Vec3::Zero();  ///< angular rate, IMU frame [rad/s]
  Vec3 acc = Vec3::Zero();   ///< specific force, IMU frame [m/s^2]
  Eigen::VectorXd q;         ///< joint angles [rad]
  Eigen::VectorXd qd;        ///< joint velocities [rad/s]
  Eigen::VectorXd tau;       ///< joint torques [N m]
  /// [s] spacing of the joint readings q, qd, tau were interpolated between (0: read at t). A
  /// playback of logs sets it; beyond the estimator's gap.max_dt_s the joints are not used
  /// (a hole in the joint stream: no contact, leg odometry or footholds from this sample).
  double joints_dt = 0.0;
  /// Foot sensors (feet.csv, optional): per leg in model order, the raw foot-force reading
  /// (sensor units; calibrated by ContactOptions::foot) and the given contact flag (0 or 1).
  /// Each is empty when the log has no such columns; a playback holds the latest feet row at or
  /// before t (zero-order hold), feet_dt is how old it is [s].
  Eigen::VectorXd foot_force;
  Eigen::VectorXd foot_contact;
  double feet_dt = 0.0;
  bool has_mag = false;      ///< mag holds a magnetometer reading
  Vec3 mag = Vec3::Zero();   ///< magnetic field, IMU frame (any unit)

  LeggedSample() = default;
  explicit LeggedSample(int num_joints) { resize(num_joints); }
  /// Sizes (and zeroes) the joint vectors.
  void resize(int num_joints) {
    q.setZero(num_joints);
    qd.setZero(num_joints);
    tau.setZero(num_joints);
  }
  /// True when every value is finite and within SampleLimits, and the joint vectors have
  /// num_joints entries. (The negated comparisons also refuse NaN.)
  bool valid(int num_joints) const {
    using L = SampleLimits;
    const auto within = [](const auto& x, double bound) { return x.allFinite() && x.cwiseAbs().maxCoeff() <= bound; };
    return std::isfinite(t) && std::isfinite(joints_dt) && within(gyro, L::kGyro) && within(acc, L::kAcc) &&
           q.size() == num_joints && qd.size() == num_joints && tau.size() == num_joints &&
           (num_joints == 0 || (within(q, L::kJointQ) && within(qd, L::kJointQd) && within(tau, L::kJointTau))) &&
           foot_force.allFinite() && foot_contact.allFinite() && std::isfinite(feet_dt) &&
           (!has_mag || mag.allFinite());
  }
};

}  // namespace proprio::legged
