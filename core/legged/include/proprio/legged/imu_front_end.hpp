// The IMU front end shared by every estimator: the IMU's readings turned into base quantities.
//
// Frames (docs/conventions.md): imu = the IMU sensor frame with its mount (R_b_imu, p_b_imu) in
// the base frame b; w = world, z up.
//   measured base rate      omega_m_b = R_b_imu gyro                                   [rad/s]
//   bias-free base rate     omega_b   = omega_m_b - b_b,   b_b = R_b_imu b_g (b_g IMU frame)
//   angular acceleration    domega_b: the gyro difference low-passed at f_c,
//                           domega_b <- domega_b + a (Delta omega_m_b / dt - domega_b),
//                           a = 1 - exp(-2 pi f_c dt)   (first-order low-pass, exact for a step)
//                           (a constant gyro bias cancels in the difference)
//   specific force at the base origin (core baseSpecificForce, lever arm removed):
//                           f_b = R_b_imu acc - domega_b x p_b_imu - omega_b x (omega_b x p_b_imu)
//   initial tilt            the smallest rotation taking f_b / |f_b| to "up" = -g_w / |g_w|,
//                           yaw 0 (the accelerometer at rest reads the reaction to gravity).
// No heap allocation.
#pragma once

#include "proprio/core/imu.hpp"

namespace proprio::legged {

struct ImuFrontEndOptions {
  bool lever_arm = true;           ///< remove the IMU lever arm from the accelerometer
  double domega_cutoff_hz = 30.0;  ///< f_c [Hz], > 0: low-pass of the gyro difference giving domega_b
  /// Throws InputError(kBadOption) naming the field.
  void validate() const;
};

/// Gain a = 1 - exp(-2 pi f_c dt) of a first-order low-pass with cut-off f_c [Hz] over dt [s].
double lowPassGain(double cutoff_hz, double dt);

class ImuFrontEnd {
 public:
  ImuFrontEnd(const ImuExtrinsics& mount, const ImuFrontEndOptions& options);

  /// First sample: angular acceleration zero.
  void reset(const Vec3& gyro);
  /// A sample dt [s] after the previous one: updates domega_b from the gyro difference.
  void update(const Vec3& gyro, double dt);

  /// omega_m_b = R_b_imu gyro [rad/s].
  Vec3 measuredRate(const Vec3& gyro) const { return mount_.R_b_imu * gyro; }
  /// omega_m_b of the last reset()/update().
  const Vec3& lastMeasuredRate() const { return omega_m_prev_; }
  /// domega_b of the last update() [rad/s^2] (zero after reset()).
  const Vec3& angularAcceleration() const { return domega_b_; }
  /// f_b for an accelerometer reading (bias already removed by the caller, if any) with the
  /// base rate omega_b and the current domega_b; R_b_imu acc when lever_arm is off [m/s^2].
  Vec3 specificForce(const Vec3& acc, const Vec3& omega_b) const;

  const ImuExtrinsics& mount() const { return mount_; }
  const ImuFrontEndOptions& options() const { return options_; }

 private:
  ImuExtrinsics mount_;
  ImuFrontEndOptions options_;
  Vec3 omega_m_prev_ = Vec3::Zero();
  Vec3 domega_b_ = Vec3::Zero();
};

/// R_w_b with the measured tilt and yaw 0: the smallest rotation taking f_b / |f_b| to the unit up_w
/// (identity for f_b = 0).
Mat3 tiltFromSpecificForce(const Vec3& f_b, const Vec3& up_w);

}  // namespace proprio::legged
