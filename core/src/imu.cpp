#include "proprio/core/imu.hpp"

namespace proprio {

ImuReading idealImuReading(const ImuExtrinsics& mount, const Mat3& R_w_b, const Vec3& omega_b,
                           const Vec3& domega_b, const Vec3& a_w_b, const Vec3& g_w) {
  const Vec3& p = mount.p_b_imu;
  const Vec3 f_b = R_w_b.transpose() * (a_w_b - g_w) + domega_b.cross(p) + omega_b.cross(omega_b.cross(p));
  ImuReading r;
  r.gyro = mount.R_b_imu.transpose() * omega_b;
  r.acc = mount.R_b_imu.transpose() * f_b;
  return r;
}

Vec3 baseAngularVelocity(const ImuExtrinsics& mount, const Vec3& gyro) { return mount.R_b_imu * gyro; }

Vec3 baseSpecificForce(const ImuExtrinsics& mount, const Vec3& acc, const Vec3& omega_b, const Vec3& domega_b) {
  const Vec3& p = mount.p_b_imu;
  return mount.R_b_imu * acc - domega_b.cross(p) - omega_b.cross(omega_b.cross(p));
}

NavState integrateStrapdown(const NavState& x, const Vec3& omega_b, const Vec3& f_b, double dt, const Vec3& g_w) {
  NavState y;
  const Vec3 a_w = x.R_w_b * f_b + g_w;
  y.R_w_b = x.R_w_b * expSO3(omega_b * dt);
  y.v_w_b = x.v_w_b + a_w * dt;
  y.p_w_b = x.p_w_b + x.v_w_b * dt + 0.5 * a_w * dt * dt;
  return y;
}

}  // namespace proprio
