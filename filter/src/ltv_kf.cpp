#include "proprio/filter/ltv_kf.hpp"

#include <Eigen/LU>
#include <cmath>
#include <string>

#include "proprio/core/error.hpp"

namespace proprio::filter {

namespace {
void require(bool ok, const std::string& message) {
  if (!ok) throw InputError(ErrorKind::kBadOption, "filter.kf", 0, 0, message);
}
}  // namespace

void LtvKfOptions::validate() const {
  require(std::isfinite(acc_noise_density) && acc_noise_density > 0.0, "acc_noise_density must be > 0");
  require(std::isfinite(legodom_noise_density) && legodom_noise_density > 0.0, "legodom_noise_density must be > 0");
  require(std::isfinite(initial_position_sigma) && initial_position_sigma > 0.0, "initial_position_sigma must be > 0");
  require(std::isfinite(initial_velocity_sigma) && initial_velocity_sigma > 0.0, "initial_velocity_sigma must be > 0");
  require(std::isfinite(legodom_gate_chi2) && legodom_gate_chi2 >= 0.0, "legodom_gate_chi2 must be >= 0");
}

LtvKalmanFilter::LtvKalmanFilter(const LtvKfOptions& options) : o_(options) {
  o_.validate();
  reset(Vec3::Zero(), Vec3::Zero());
}

void LtvKalmanFilter::reset(const Vec3& p_w_b, const Vec3& v_w_b) {
  x_.head<3>() = p_w_b;
  x_.tail<3>() = v_w_b;
  P_.setZero();
  P_.topLeftCorner<3, 3>().diagonal().setConstant(o_.initial_position_sigma * o_.initial_position_sigma);
  P_.bottomRightCorner<3, 3>().diagonal().setConstant(o_.initial_velocity_sigma * o_.initial_velocity_sigma);
}

void LtvKalmanFilter::predict(const Vec3& u_w, double dt) {
  propagate(u_w, dt, o_.acc_noise_density * o_.acc_noise_density);
}

void LtvKalmanFilter::hold(double dt, double velocity_walk) {
  propagate(Vec3::Zero(), dt, velocity_walk * velocity_walk);
}

void LtvKalmanFilter::propagate(const Vec3& u_w, double dt, double q) {
  // x+ = F x + B u with F = [I dt I; 0 I].
  x_.head<3>() += dt * x_.tail<3>() + (0.5 * dt * dt) * u_w;
  x_.tail<3>() += dt * u_w;
  // P+ = F P F^T + Q_d, written blockwise (F is block-sparse).
  const Mat3 Ppp = P_.topLeftCorner<3, 3>();
  const Mat3 Ppv = P_.topRightCorner<3, 3>();
  const Mat3 Pvv = P_.bottomRightCorner<3, 3>();
  const Mat3 Ppv_new = Ppv + dt * Pvv;
  const Mat3 Ppp_new = Ppp + dt * (Ppv + Ppv.transpose()) + (dt * dt) * Pvv;
  P_.topLeftCorner<3, 3>() = Ppp_new;
  P_.topLeftCorner<3, 3>().diagonal().array() += q * dt * dt * dt / 3.0;
  P_.topRightCorner<3, 3>() = Ppv_new;
  P_.topRightCorner<3, 3>().diagonal().array() += q * dt * dt / 2.0;
  P_.bottomLeftCorner<3, 3>() = P_.topRightCorner<3, 3>().transpose();
  P_.bottomRightCorner<3, 3>().diagonal().array() += q * dt;
}

Mat3 LtvKalmanFilter::legOdometryCovariance(double dt) const {
  return Mat3::Identity() * (o_.legodom_noise_density * o_.legodom_noise_density / dt);
}

bool LtvKalmanFilter::updateVelocity(const Vec3& z_w, const Mat3& R_z) {
  // H = [0 I]: innovation nu = z - v, S = Pvv + R_z, K = P H^T S^-1 = [Ppv; Pvv] S^-1.
  const Vec3 nu = z_w - x_.tail<3>();
  const Mat3 S = P_.bottomRightCorner<3, 3>() + R_z;
  // S is 3 x 3 and positive definite: one closed-form inverse (cofactors over det S) serves the
  // gate and the gain, instead of seven triangular solves (each a chain of divisions).
  const Mat3 S_inv = S.inverse();
  nis_ = nu.dot(S_inv * nu);
  if (o_.legodom_gate_chi2 > 0.0 && nis_ > o_.legodom_gate_chi2) {
    ++rejected_;
    return false;
  }
  const Mat3 Ppp = P_.topLeftCorner<3, 3>();
  const Mat3 Ppv = P_.topRightCorner<3, 3>();
  const Mat3 Pvv = P_.bottomRightCorner<3, 3>();
  const Mat3 K_p = Ppv * S_inv;
  const Mat3 K_v = Pvv * S_inv;
  x_.head<3>() += K_p * nu;
  x_.tail<3>() += K_v * nu;
  // Joseph form P = (I - K H) P (I - K H)^T + K R K^T, written out for H = [0 I], K = [K_p; K_v]:
  // with A_p = Ppv - K_p Pvv, A_v = Pvv - K_v Pvv (the right columns of (I - K H) P) and
  // D_p = K_p R - A_p, D_v = K_v R - A_v:
  //   P_pp = Ppp - K_p Pvp + D_p K_p^T,  P_pv = A_p + D_p K_v^T,  P_vv = A_v + D_v K_v^T.
  const Mat3 A_p = Ppv - K_p * Pvv;
  const Mat3 A_v = Pvv - K_v * Pvv;
  const Mat3 D_p = K_p * R_z - A_p;
  const Mat3 D_v = K_v * R_z - A_v;
  const Mat3 P_pp = Ppp - K_p * Ppv.transpose() + D_p * K_p.transpose();
  const Mat3 P_pv = A_p + D_p * K_v.transpose();
  const Mat3 P_vv = A_v + D_v * K_v.transpose();
  // Symmetric by construction up to rounding; stored exactly symmetric.
  P_.topLeftCorner<3, 3>() = 0.5 * (P_pp + P_pp.transpose());
  P_.topRightCorner<3, 3>() = P_pv;
  P_.bottomLeftCorner<3, 3>() = P_pv.transpose();
  P_.bottomRightCorner<3, 3>() = 0.5 * (P_vv + P_vv.transpose());
  return true;
}

}  // namespace proprio::filter
