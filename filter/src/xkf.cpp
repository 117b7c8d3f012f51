#include "proprio/filter/xkf.hpp"

#include <Eigen/LU>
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
  require(std::isfinite(reset_tilt_residual) && reset_tilt_residual > 0.0, "reset_tilt_residual must be > 0 [rad]");
  require(std::isfinite(reset_time_constant_s) && reset_time_constant_s > 0.0, "reset_time_constant_s must be > 0 [s]");
}

AttitudeXkf::AttitudeXkf(const XkfOptions& options, const Vec3& up_w, double g) : o_(options), g_(g) {
  o_.validate();
  require(up_w.allFinite() && up_w.norm() > 0.0, "the up direction must be a non-zero vector");
  require(std::isfinite(g) && g > 0.0, "gravity must be > 0");
  up_w_ = up_w.normalized();
  reset(Mat3::Identity(), Vec3::Zero());
}

void AttitudeXkf::reset(const Mat3& R_w_b, const Vec3& bias_b) {
  resetState(R_w_b, bias_b);
  residual_init_ = false;
  converged_ = false;
}

void AttitudeXkf::resetState(const Mat3& R_w_b, const Vec3& bias_b) {
  R_ = R_w_b;
  b_ = bias_b;
  P_.setZero();
  P_.topLeftCorner<3, 3>() = Mat3::Identity() * (o_.initial_attitude_sigma * o_.initial_attitude_sigma);
  yaw_var_ = o_.initial_attitude_sigma * o_.initial_attitude_sigma;
  removeTwist(R_w_b.transpose() * up_w_);
  P_.bottomRightCorner<3, 3>() = Mat3::Identity() * (o_.initial_bias_sigma * o_.initial_bias_sigma);
}

void AttitudeXkf::removeTwist(const Vec3& h_unit) {
  // Pi X Pi and Pi X with Pi = I - h h^T, as rank-one corrections (X h, h^T X).
  const Mat3 Paa = P_.topLeftCorner<3, 3>();
  const Mat3 Pab = P_.topRightCorner<3, 3>();
  const Vec3 Paa_h = Paa * h_unit;
  const double hPh = h_unit.dot(Paa_h);
  P_.topLeftCorner<3, 3>() = Paa - Paa_h * h_unit.transpose() - h_unit * Paa_h.transpose() +
                             (hPh * h_unit) * h_unit.transpose();
  const Mat3 Pab_new = Pab - h_unit * (h_unit.transpose() * Pab);
  P_.topRightCorner<3, 3>() = Pab_new;
  P_.bottomLeftCorner<3, 3>() = Pab_new.transpose();
  h_ = h_unit;
}

void AttitudeXkf::hold(double dt, double attitude_walk) {
  // q (I - h h^T) into the tilt block (which excludes the twist about up), q into the yaw walk.
  const double q = attitude_walk * attitude_walk * dt;
  P_.topLeftCorner<3, 3>() += q * (Mat3::Identity() - h_ * h_.transpose());
  yaw_var_ += q;
}

Mat3 AttitudeXkf::attitudeCovariance() const {
  return P_.topLeftCorner<3, 3>() + yaw_var_ * h_ * h_.transpose();
}

bool AttitudeXkf::update(const Vec3& omega_m_b, const Vec3& f_b, double dt, const Mat3& R_nlo, const Vec3& b_nlo) {
  // Propagation: the nonlinear model for the estimate, the Jacobians at the NLO's estimate.
  R_ = R_ * expSO3((omega_m_b - b_) * dt);
  const Vec3 w_dt = (omega_m_b - b_nlo) * dt;
  // P <- Phi P Phi^T + Q_d with Phi = [A B; 0 I], written blockwise.
  const Mat3 A = expSO3(-w_dt);
  const Mat3 B = -rightJacobianSO3(w_dt) * dt;
  const Mat3 Paa = P_.topLeftCorner<3, 3>();
  const Mat3 Pab = P_.topRightCorner<3, 3>();
  const Mat3 Pbb = P_.bottomRightCorner<3, 3>();
  const Mat3 APab = A * Pab;
  const Mat3 BPbb = B * Pbb;
  const Mat3 APab_B = APab * B.transpose();
  Mat3 Paa_new = A * Paa * A.transpose() + APab_B + APab_B.transpose() + BPbb * B.transpose();
  Paa_new.diagonal().array() += o_.gyro_noise_density * o_.gyro_noise_density * dt;
  yaw_var_ += o_.gyro_noise_density * o_.gyro_noise_density * dt;
  const Mat3 Pab_new = APab + BPbb;
  P_.topLeftCorner<3, 3>() = Paa_new;
  P_.topRightCorner<3, 3>() = Pab_new;
  P_.bottomLeftCorner<3, 3>() = Pab_new.transpose();
  P_.bottomRightCorner<3, 3>().diagonal().array() += o_.gyro_bias_rw_density * o_.gyro_bias_rw_density * dt;

  const double nf = f_b.norm();
  const bool gated = o_.specific_force_gate > 0.0 && std::abs(nf - g_) > o_.specific_force_gate;
  if (nf <= 0.0 || gated) {
    ++rejected_;
    return false;
  }
  // Update about the NLO's estimate.
  const Vec3 z = f_b * (1.0 / nf);
  const Vec3 h = R_nlo.transpose() * up_w_;
  // Start-up / recovery: restart from the NLO while its residual says it has not converged.
  const double residual = std::atan2(z.cross(h).norm(), z.dot(h));
  if (!residual_init_) {
    residual_lp_ = residual;
    residual_init_ = true;
  }
  residual_lp_ += (1.0 - std::exp(-dt / o_.reset_time_constant_s)) * (residual - residual_lp_);
  if (residual_lp_ > o_.reset_tilt_residual) {
    if (converged_) ++resets_;
    converged_ = false;
    resetState(R_nlo, b_nlo);
    return true;
  }
  converged_ = true;
  Vec6 delta;
  delta.head<3>() = logSO3(R_nlo.transpose() * R_);
  delta.tail<3>() = b_ - b_nlo;
  // H = [S(h) 0]: H P = S(h) [Paa Pab] (column by column h x P_j), P H^T = (H P)^T.
  Eigen::Matrix<double, 3, 6> HP;
  for (int j = 0; j < 6; ++j) HP.col(j) = h.cross(Vec3(P_.col(j).head<3>()));
  const double s_z = o_.specific_force_noise_density / (g_ * std::sqrt(dt));
  const Vec3 nu = z - h - h.cross(Vec3(delta.head<3>()));
  // S = H P H^T + R_z = HP_a S(h)^T + s_z^2 I (HP_a the left 3 x 3 of H P): row i of HP_a S(h)^T
  // is (h x r_i)^T, r_i the i-th row of HP_a.
  Mat3 S;
  for (int i = 0; i < 3; ++i) S.row(i) = h.cross(Vec3(HP.row(i).head<3>().transpose())).transpose();
  S.diagonal().array() += s_z * s_z;
  // S is 3 x 3 and positive definite: one closed-form inverse (cofactors over det S) instead of
  // six triangular solves (each a chain of divisions). K = P H^T S^-1 = (S^-1 H P)^T.
  const Mat3 S_inv = S.inverse();
  const Eigen::Matrix<double, 3, 6> SiHP = S_inv * HP;
  delta += SiHP.transpose() * nu;
  // The twist about "up" (yaw) is unobservable for both observers: the XKF keeps the NLO's, so
  // that delta stays small and the linearisation about the NLO stays valid (a large unobservable
  // offset would otherwise make the bias-to-attitude coupling, Jr^-1(dtheta), far from the model's).
  delta.head<3>() -= h * h.dot(delta.head<3>());
  removeTwist(h);
  // P <- P - K H P = P - (H P)^T S^-1 H P, symmetric: the three distinct blocks (P_ba = P_ab^T
  // after removeTwist), the diagonal ones symmetrised.
  const Mat3 HP_a = HP.leftCols<3>();
  const Mat3 HP_b = HP.rightCols<3>();
  const Mat3 K_a = SiHP.leftCols<3>().transpose();
  const Mat3 K_b = SiHP.rightCols<3>().transpose();
  const Mat3 KHP_aa = K_a * HP_a;
  const Mat3 KHP_ab = K_a * HP_b;
  const Mat3 KHP_bb = K_b * HP_b;
  const Mat3 Paa_upd = P_.topLeftCorner<3, 3>() - KHP_aa;
  const Mat3 Pbb_upd = P_.bottomRightCorner<3, 3>() - KHP_bb;
  const Mat3 Pab_upd = P_.topRightCorner<3, 3>() - KHP_ab;
  P_.topLeftCorner<3, 3>() = 0.5 * (Paa_upd + Paa_upd.transpose());
  P_.bottomRightCorner<3, 3>() = 0.5 * (Pbb_upd + Pbb_upd.transpose());
  P_.topRightCorner<3, 3>() = Pab_upd;
  P_.bottomLeftCorner<3, 3>() = Pab_upd.transpose();
  R_ = R_nlo * expSO3(delta.head<3>());
  b_ = b_nlo + delta.tail<3>();
  return true;
}

}  // namespace proprio::filter
