// The state an estimator starts from at its first sample, shared by the filter and the smoothers.
#pragma once

#include "proprio/core/so3.hpp"

namespace proprio::legged {

/// How the first sample initialises the attitude.
enum class InitialAttitude {
  kAccelerometer,  ///< tilt from the first specific force (smallest rotation to "up"), yaw 0
  kRollPitchYaw,   ///< InitialStateOptions::rpy
};

struct InitialStateOptions {
  InitialAttitude attitude = InitialAttitude::kAccelerometer;
  Vec3 rpy = Vec3::Zero();        ///< [rad] roll, pitch, yaw (Z-Y-X) used with kRollPitchYaw
  Vec3 gyro_bias = Vec3::Zero();  ///< initial gyro bias, IMU frame [rad/s]
  Vec3 position = Vec3::Zero();   ///< p_w_b [m]
  Vec3 velocity = Vec3::Zero();   ///< v_w_b [m/s]
  /// Throws InputError(kBadOption) for a non-finite value.
  void validate() const;
};

/// R_w_b at the first sample: from rpy, or tiltFromSpecificForce(f_b, up_w) (imu_front_end.hpp).
Mat3 initialAttitude(const InitialStateOptions& options, const Vec3& f_b, const Vec3& up_w);

/// An explicitly given initial state (e.g. from ground truth in tests), overriding the options.
struct InitialState {
  Mat3 R_w_b = Mat3::Identity();
  Vec3 p_w_b = Vec3::Zero();          ///< [m]
  Vec3 v_w_b = Vec3::Zero();          ///< [m/s]
  Vec3 gyro_bias_imu = Vec3::Zero();  ///< [rad/s]
};

}  // namespace proprio::legged
