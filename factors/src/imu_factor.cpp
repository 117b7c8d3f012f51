#include "proprio/factors/imu_factor.hpp"

#include <Eigen/Cholesky>
#include <cmath>

namespace proprio::factors {

namespace {
const StateManifold kManifold;
}

ImuFactor::ImuFactor(const ImuPreintegration* preintegration) : pre_(preintegration) {
  cache_.resize(15, {kStateSize, kStateSize});
  refresh();
}

void ImuFactor::refresh() {
  cache_.invalidate();
  Mat15 cov = Mat15::Zero();
  cov.topLeftCorner<9, 9>() = pre_->covariance();
  const ImuNoise& n = pre_->options().noise;
  const double dt = pre_->deltaTime();
  cov.block<3, 3>(9, 9) = Mat3::Identity() * n.gyro_bias_random_walk * n.gyro_bias_random_walk * dt;
  cov.block<3, 3>(12, 12) = Mat3::Identity() * n.acc_bias_random_walk * n.acc_bias_random_walk * dt;
  cov = 0.5 * (cov + cov.transpose()).eval();
  const Eigen::LLT<Mat15> llt(cov);
  // Whitening W = L⁻¹ so that Wᵀ W = Σ⁻¹.
  sqrt_info_ = llt.matrixL().solve(Mat15::Identity());
}

void ImuFactor::evaluateTangent(const double* xi, const double* xj, Eigen::Matrix<double, 15, 1>* r, Mat15* Ji,
                                Mat15* Jj) const {
  const Mat3 Ri = rotationOfBlock(xi), Rj = rotationOfBlock(xj);
  const Eigen::Map<const Vec3> pi(xi + kP), vi(xi + kV), bgi(xi + kBg), bai(xi + kBa);
  const Eigen::Map<const Vec3> pj(xj + kP), vj(xj + kV), bgj(xj + kBg), baj(xj + kBa);
  const Vec3& g = pre_->options().g_w;
  const double dt = pre_->deltaTime();

  CorrectedDeltasJacobians cj;
  const CorrectedDeltas c = pre_->corrected(bgi, bai, Ji != nullptr ? &cj : nullptr);
  const Mat3& dR = c.dR;

  const Mat3 RiT = Ri.transpose();
  const Vec3 v_term = RiT * (vj - vi - g * dt);
  const Vec3 p_term = RiT * (pj - pi - vi * dt - 0.5 * g * dt * dt);
  const Mat3 E = dR.transpose() * RiT * Rj;
  const Vec3 rR = logSO3(E);

  r->segment<3>(0) = rR;
  r->segment<3>(3) = v_term - c.dv;
  r->segment<3>(6) = p_term - c.dp;
  r->segment<3>(9) = bgj - bgi;
  r->segment<3>(12) = baj - bai;

  if (Ji == nullptr && Jj == nullptr) return;
  const Mat3 JrInv = rightJacobianInverseSO3(rR);
  if (Ji != nullptr) {
    Ji->setZero();
    // rows r_R
    Ji->block<3, 3>(0, kDTheta) = -JrInv * Rj.transpose() * Ri;
    Ji->block<3, 3>(0, kDBg) = -JrInv * E.transpose() * cj.dR_dbg;
    // rows r_v
    Ji->block<3, 3>(3, kDTheta) = skew(v_term);
    Ji->block<3, 3>(3, kDV) = -RiT;
    Ji->block<3, 3>(3, kDBg) = -cj.dv_dbg;
    Ji->block<3, 3>(3, kDBa) = -cj.dv_dba;
    // rows r_p
    Ji->block<3, 3>(6, kDTheta) = skew(p_term);
    Ji->block<3, 3>(6, kDP) = -RiT;
    Ji->block<3, 3>(6, kDV) = -RiT * dt;
    Ji->block<3, 3>(6, kDBg) = -cj.dp_dbg;
    Ji->block<3, 3>(6, kDBa) = -cj.dp_dba;
    // bias rows
    Ji->block<3, 3>(9, kDBg) = -Mat3::Identity();
    Ji->block<3, 3>(12, kDBa) = -Mat3::Identity();
  }
  if (Jj != nullptr) {
    Jj->setZero();
    Jj->block<3, 3>(0, kDTheta) = JrInv;
    Jj->block<3, 3>(3, kDV) = RiT;
    Jj->block<3, 3>(6, kDP) = RiT;
    Jj->block<3, 3>(9, kDBg) = Mat3::Identity();
    Jj->block<3, 3>(12, kDBa) = Mat3::Identity();
  }
}

bool ImuFactor::Evaluate(double const* const* parameters, double* residuals, double** jacobians) const {
  // Both Jacobians are computed with every evaluation and memoised (evaluation_cache.hpp): Ceres
  // asks for the Jacobian at the point whose cost it has just evaluated.
  if (cache_.lookup(parameters, residuals, jacobians)) return true;
  cache_.invalidate();
  Eigen::Matrix<double, 15, 1> r;
  Mat15 Ji, Jj;
  evaluateTangent(parameters[0], parameters[1], &r, &Ji, &Jj);
  Eigen::Map<Eigen::Matrix<double, 15, 1>>(cache_.residuals()) = sqrt_info_ * r;
  double** J = cache_.jacobians();
  const Eigen::Matrix<double, 15, 15, Eigen::RowMajor> Wi = sqrt_info_ * Ji;
  kManifold.liftJacobian(parameters[0], Wi.data(), 15, J[0]);
  const Eigen::Matrix<double, 15, 15, Eigen::RowMajor> Wj = sqrt_info_ * Jj;
  kManifold.liftJacobian(parameters[1], Wj.data(), 15, J[1]);
  if (!r.allFinite()) return false;
  cache_.store(parameters, residuals, jacobians);
  return true;
}

BiasRandomWalkFactor::BiasRandomWalkFactor(const ImuNoise& noise, double dt)
    : w_g_(1.0 / (noise.gyro_bias_random_walk * std::sqrt(dt))), w_a_(1.0 / (noise.acc_bias_random_walk * std::sqrt(dt))) {}

bool BiasRandomWalkFactor::Evaluate(double const* const* parameters, double* residuals, double** jacobians) const {
  const double* xi = parameters[0];
  const double* xj = parameters[1];
  for (int k = 0; k < 3; ++k) {
    residuals[k] = w_g_ * (xj[kBg + k] - xi[kBg + k]);
    residuals[3 + k] = w_a_ * (xj[kBa + k] - xi[kBa + k]);
  }
  if (jacobians == nullptr) return true;
  for (int b = 0; b < 2; ++b) {
    if (jacobians[b] == nullptr) continue;
    Eigen::Map<Eigen::Matrix<double, 6, kStateSize, Eigen::RowMajor>> J(jacobians[b]);
    J.setZero();
    const double s = b == 0 ? -1.0 : 1.0;
    J.block<3, 3>(0, kBg) = s * w_g_ * Mat3::Identity();
    J.block<3, 3>(3, kBa) = s * w_a_ * Mat3::Identity();
  }
  return true;
}

}  // namespace proprio::factors
