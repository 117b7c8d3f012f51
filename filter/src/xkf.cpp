#include "proprio/filter/xkf.hpp"

#include <cmath>
#include <string>

#include "proprio/core/error.hpp"

namespace proprio::filter {

namespace {
void require(bool ok, const std::string& message) {
  if (!ok) throw InputError(ErrorKind::kBadOption, "filter.xkf", 0, 0, message);
}
}  // namespace

void XkfOptions::validate() const {
  require(std::isfinite(gyro_noise_density) && gyro_noise_density > 0.0, "gyro_noise_density must be > 0");
  require(std::isfinite(gyro_bias_rw_density) && gyro_bias_rw_density > 0.0, "gyro_bias_rw_density must be > 0");
  require(std::isfinite(specific_force_noise_density) && specific_force_noise_density > 0.0,
          "specific_force_noise_density must be > 0");
  require(std::isfinite(specific_force_gate) && specific_force_gate >= 0.0, "specific_force_gate must be >= 0");
  require(std::isfinite(initial_attitude_sigma) && initial_attitude_sigma > 0.0, "initial_attitude_sigma must be > 0");
  require(std::isfinite(initial_bias_sigma) && initial_bias_sigma > 0.0, "initial_bias_sigma must be > 0");
}

AttitudeXkf::AttitudeXkf(const XkfOptions& options, const Vec3& up_w, double g) : o_(options), g_(g) {
  o_.validate();
  require(up_w.allFinite() && up_w.norm() > 0.0, "the up direction must be a non-zero vector");
  require(std::isfinite(g) && g > 0.0, "gravity must be > 0");
  up_w_ = up_w.normalized();
  reset(Mat3::Identity(), Vec3::Zero());
}

void AttitudeXkf::reset(const Mat3& R_w_b, const Vec3& bias_b) {
  R_ = R_w_b;
  b_ = bias_b;
  P_.setZero();
  P_.topLeftCorner<3, 3>() = Mat3::Identity() * (o_.initial_attitude_sigma * o_.initial_attitude_sigma);
  P_.bottomRightCorner<3, 3>() = Mat3::Identity() * (o_.initial_bias_sigma * o_.initial_bias_sigma);
}

bool AttitudeXkf::update(const Vec3& omega_m_b, const Vec3& f_b, double dt, const Mat3& R_nlo, const Vec3& b_nlo) {
  // Propagation: the nonlinear model for the estimate, the Jacobians at the NLO's estimate.
  R_ = R_ * expSO3((omega_m_b - b_) * dt);
  const Vec3 w_dt = (omega_m_b - b_nlo) * dt;
  Mat6 Phi = Mat6::Identity();
  Phi.topLeftCorner<3, 3>() = expSO3(-w_dt);
  Phi.topRightCorner<3, 3>() = -rightJacobianSO3(w_dt) * dt;
  P_ = Phi * P_ * Phi.transpose();
  P_.topLeftCorner<3, 3>().diagonal().array() += o_.gyro_noise_density * o_.gyro_noise_density * dt;
  P_.bottomRightCorner<3, 3>().diagonal().array() += o_.gyro_bias_rw_density * o_.gyro_bias_rw_density * dt;

  const double nf = f_b.norm();
  const bool gated = o_.specific_force_gate > 0.0 && std::abs(nf - g_) > o_.specific_force_gate;
  if (nf <= 0.0 || gated) {
    ++rejected_;
    return false;
  }
  // Update about the NLO's estimate.
  const Vec3 z = f_b / nf;
  const Vec3 h = R_nlo.transpose() * up_w_;
  Vec6 delta;
  delta.head<3>() = logSO3(R_nlo.transpose() * R_);
  delta.tail<3>() = b_ - b_nlo;
  Eigen::Matrix<double, 3, 6> H = Eigen::Matrix<double, 3, 6>::Zero();
  H.leftCols<3>() = skew(h);
  const double s_z = o_.specific_force_noise_density / (g_ * std::sqrt(dt));
  const Vec3 nu = z - h - H * delta;
  const Eigen::Matrix<double, 6, 3> PHt = P_ * H.transpose();
  const Mat3 S = H * PHt + Mat3::Identity() * (s_z * s_z);
  const Eigen::Matrix<double, 6, 3> K = PHt * S.llt().solve(Mat3::Identity());
  delta += K * nu;
  const Mat6 IKH = Mat6::Identity() - K * H;
  P_ = IKH * P_ * IKH.transpose() + K * (s_z * s_z) * K.transpose();
  P_ = 0.5 * (P_ + P_.transpose());
  R_ = R_nlo * expSO3(delta.head<3>());
  b_ = b_nlo + delta.tail<3>();
  return true;
}

}  // namespace proprio::filter
