#include "proprio/filter/ltv_kf.hpp"

#include <Eigen/Cholesky>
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
  // x+ = F x + B u with F = [I dt I; 0 I].
  x_.head<3>() += dt * x_.tail<3>() + (0.5 * dt * dt) * u_w;
  x_.tail<3>() += dt * u_w;
  // P+ = F P F^T + Q_d, written blockwise (F is block-sparse).
  const Mat3 Ppp = P_.topLeftCorner<3, 3>();
  const Mat3 Ppv = P_.topRightCorner<3, 3>();
  const Mat3 Pvv = P_.bottomRightCorner<3, 3>();
  const Mat3 Ppv_new = Ppv + dt * Pvv;
  const Mat3 Ppp_new = Ppp + dt * (Ppv + Ppv.transpose()) + (dt * dt) * Pvv;
  const double q = o_.acc_noise_density * o_.acc_noise_density;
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
  const Eigen::LLT<Mat3> llt(S);
  nis_ = nu.dot(llt.solve(nu));
  if (o_.legodom_gate_chi2 > 0.0 && nis_ > o_.legodom_gate_chi2) {
    ++rejected_;
    return false;
  }
  const Eigen::Matrix<double, 6, 3> PHt = P_.rightCols<3>();
  // S^-1 (P H^T)^T column by column: a 3 x 6 right-hand side would go through Eigen's blocked
  // (GEMM-based) triangular solver, several times slower for this size.
  Eigen::Matrix<double, 3, 6> SiHP;
  for (int j = 0; j < 6; ++j) SiHP.col(j) = llt.solve(Vec3(PHt.row(j).transpose()));
  const Eigen::Matrix<double, 6, 3> K = SiHP.transpose();
  x_ += K * nu;
  // Joseph form: P = (I - K H) P (I - K H)^T + K R K^T, with K H = [0 K] (H = [0 I]) written
  // out: A = (I - K H) P = P - K P_v (P_v the bottom rows of P), A (I - K H)^T = A - A_v K^T
  // (A_v the right columns of A).
  const Mat6 A = P_ - K * P_.bottomRows<3>();
  const Eigen::Matrix<double, 6, 3> KR = K * R_z;
  P_ = A - A.rightCols<3>() * K.transpose() + KR * K.transpose();
  P_ = 0.5 * (P_ + P_.transpose());
  return true;
}

}  // namespace proprio::filter
