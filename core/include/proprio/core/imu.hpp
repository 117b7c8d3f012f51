// IMU models: what an IMU at a mount reads for a given base motion, how its readings map back to
// the base, and one strapdown integration step. Used by the simulator (forward), the filter and
// the factors (inverse and integration), and the tests.
//
// Frames: w = world (z up, gravity g_w = (0, 0, -g)), b = base, imu = IMU sensor frame with
// R_b_imu, p_b_imu its mount. Specific force f = a - g (proper acceleration).
#pragma once

#include "proprio/core/so3.hpp"

namespace proprio {

/// Standard gravity [m/s^2]; gravity in the world frame is (0, 0, -kStandardGravity) unless an
/// options struct says otherwise.
inline constexpr double kStandardGravity = 9.80665;

struct ImuExtrinsics {
  Mat3 R_b_imu = Mat3::Identity();
  Vec3 p_b_imu = Vec3::Zero();  ///< [m]
};

struct ImuReading {
  Vec3 gyro = Vec3::Zero();  ///< angular rate in the IMU frame [rad/s]
  Vec3 acc = Vec3::Zero();   ///< specific force in the IMU frame [m/s^2]
};

/// Ideal IMU reading for a base moving with
///   R_w_b, angular velocity omega_b and angular acceleration domega_b (base frame),
///   a_w_b the acceleration of the base origin in the world:
///   gyro = R_b_imu^T omega_b,
///   acc  = R_b_imu^T ( R_w_b^T (a_w_b - g_w) + domega_b x p + omega_b x (omega_b x p) ),  p = p_b_imu.
ImuReading idealImuReading(const ImuExtrinsics& mount, const Mat3& R_w_b, const Vec3& omega_b,
                           const Vec3& domega_b, const Vec3& a_w_b, const Vec3& g_w);

/// Base angular velocity from a gyro reading: omega_b = R_b_imu gyro.
Vec3 baseAngularVelocity(const ImuExtrinsics& mount, const Vec3& gyro);

/// Specific force at the base origin from an accelerometer reading, removing the lever arm:
///   f_b = R_b_imu acc - domega_b x p - omega_b x (omega_b x p).
/// domega_b may come from differentiating the gyro; pass zero to drop the tangential term.
Vec3 baseSpecificForce(const ImuExtrinsics& mount, const Vec3& acc, const Vec3& omega_b, const Vec3& domega_b);

/// Navigation state of the base.
struct NavState {
  Mat3 R_w_b = Mat3::Identity();
  Vec3 p_w_b = Vec3::Zero();  ///< [m]
  Vec3 v_w_b = Vec3::Zero();  ///< [m/s]
};

/// One strapdown step with omega_b and f_b held constant over dt (Forster et al. 2017, eq. 20):
///   R' = R Exp(omega dt),  v' = v + g dt + R f dt,  p' = p + v dt + (g dt^2 + R f dt^2) / 2.
NavState integrateStrapdown(const NavState& x, const Vec3& omega_b, const Vec3& f_b, double dt, const Vec3& g_w);

}  // namespace proprio
