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

struct LeggedSample {
  double t = 0.0;            ///< [s]
  Vec3 gyro = Vec3::Zero();  ///< angular rate, IMU frame [rad/s]
  Vec3 acc = Vec3::Zero();   ///< specific force, IMU frame [m/s^2]
  Eigen::VectorXd q;         ///< joint angles [rad]
  Eigen::VectorXd qd;        ///< joint velocities [rad/s]
  Eigen::VectorXd tau;       ///< joint torques [N m]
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
  /// True when every value is finite and the joint vectors have num_joints entries.
  bool valid(int num_joints) const {
    return std::isfinite(t) && gyro.allFinite() && acc.allFinite() && q.size() == num_joints &&
           qd.size() == num_joints && tau.size() == num_joints && q.allFinite() && qd.allFinite() && tau.allFinite() &&
           (!has_mag || mag.allFinite());
  }
};

}  // namespace proprio::legged
