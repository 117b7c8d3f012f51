#include <algorithm>
#include "proprio/factors/terrain_factors.hpp"

#include <cmath>
#include <cstring>
#include <stdexcept>
#include <string>

#include "proprio/core/error.hpp"

namespace proprio::factors {

bool StanceSinkage::add(double force_z, double dt) {
  if (force_.empty() && open_n_ == 0) {
    // The touchdown sample is a bin of its own.
    force_.push_back(force_z);
    dt_.push_back(0.0);
    return true;
  }
  open_sum_ += force_z;
  open_dt_ += dt;
  ++open_n_;
  if (open_dt_ < step_s_ - 1e-9) return false;
  force_.push_back(open_sum_ / open_n_);
  dt_.push_back(open_dt_);
  open_sum_ = open_dt_ = 0.0;
  open_n_ = 0;
  return true;
}

const legged::SinkageState& StanceSinkage::at(std::size_t n, const legged::ComplianceParams& theta) const {
  if (n >= force_.size()) throw std::out_of_range("StanceSinkage::at past the force history");
  if (theta.log_k != theta_.log_k || theta.log_c != theta_.log_c) {
    theta_ = theta;
    valid_ = 0;
  }
  if (d_.size() < force_.size()) d_.resize(force_.size());
  for (std::size_t i = valid_; i <= n; ++i) {
    // Touchdown: the static sinkage under the first force (the detector fires once the load is
    // already there); then the law's dynamics.
    d_[i] = i == 0 ? legged::staticSinkage(force_[0], theta, options_)
                   : legged::sinkageStep(d_[i - 1], force_[i], dt_[i], theta, options_);
  }
  valid_ = std::max(valid_, n + 1);
  return d_[n];
}

void FootholdFactorOptions::validate() const {
  if (!(std::isfinite(sigma_m) && sigma_m > 0.0))
    throw InputError(ErrorKind::kBadOption, "terrain.foothold", 0, 0, "sigma_m must be > 0 [m]");
  if (!(std::isfinite(loss_scale) && loss_scale > 0.0))
    throw InputError(ErrorKind::kBadOption, "terrain.foothold", 0, 0, "loss_scale must be > 0");
}

FootholdFactor::FootholdFactor(const FootholdFactorOptions& options, std::shared_ptr<const StanceSinkage> sinkage,
                               const Vec3& g_w, const Vec3& b_g_lin, const Vec3& b_a_lin)
    : options_(options), sinkage_(std::move(sinkage)), g_w_(g_w), bg_lin_(b_g_lin), ba_lin_(b_a_lin),
      loss_(makeLoss(options.loss, options.loss_scale)) {
  mutable_parameter_block_sizes()->push_back(kStateSize);
  mutable_parameter_block_sizes()->push_back(kStanceSize);
  set_num_residuals(0);
}

void FootholdFactor::addSample(double tau, const PreintegratedDeltas& d, const Vec3& p_b_foot, const Vec3& rolling,
                               std::size_t force_index, double sigma_xy_scale) {
  samples_.push_back(
      Sample{tau, d.dR, d.dp, d.JRg, d.Jpg, d.Jpa, p_b_foot, rolling, force_index, std::max(1.0, sigma_xy_scale)});
}

void FootholdFactor::finalize() { set_num_residuals(3 * static_cast<int>(samples_.size())); }

void FootholdFactor::evaluateTangent(const double* xi, const double* s, double* e_out, double* J_i,
                                     double* J_s) const {
  const Mat3 Ri = rotationOfBlock(xi);
  const Eigen::Map<const Vec3> pi(xi + kP), vi(xi + kV), bg(xi + kBg), ba(xi + kBa);
  const Eigen::Map<const Vec3> f(s + kStanceF);
  legged::ComplianceParams theta;
  theta.log_k = s[kStanceLogK];
  theta.log_c = s[kStanceLogC];
  const Vec3 dbg = bg - bg_lin_, dba = ba - ba_lin_;
  const auto rows = static_cast<Eigen::Index>(3 * samples_.size());
  Eigen::Map<RowMajorMatrix> Ji(J_i, J_i ? rows : 0, kTangentSize);
  Eigen::Map<RowMajorMatrix> Js(J_s, J_s ? rows : 0, kStanceSize);
  for (std::size_t k = 0; k < samples_.size(); ++k) {
    const Sample& sm = samples_[k];
    const auto row = static_cast<Eigen::Index>(3 * k);
    const Vec3 phi = sm.JRg * dbg;
    const Mat3 dR = sm.dR * expSO3(phi);
    const Vec3 dp = sm.dp + sm.Jpg * dbg + sm.Jpa * dba;
    const Vec3 u = dp + dR * sm.p_b_foot;
    const legged::SinkageState& d = sinkage_->at(sm.n, theta);
    const Vec3 c = pi + vi * sm.tau + 0.5 * g_w_ * sm.tau * sm.tau + Ri * u;
    Eigen::Map<Vec3>(e_out + row) = c - f + Vec3(0.0, 0.0, d.d) - sm.rolling;
    if (J_i) {
      Ji.block<3, 3>(row, kDTheta) = -Ri * skew(u);
      Ji.block<3, 3>(row, kDP) = Mat3::Identity();
      Ji.block<3, 3>(row, kDV) = sm.tau * Mat3::Identity();
      Ji.block<3, 3>(row, kDBg) = Ri * (sm.Jpg - dR * skew(sm.p_b_foot) * rightJacobianSO3(phi) * sm.JRg);
      Ji.block<3, 3>(row, kDBa) = Ri * sm.Jpa;
    }
    if (J_s) {
      Js.block<3, 3>(row, kStanceF) = -Mat3::Identity();
      Js.block<3, 2>(row, kStanceLogK).setZero();
      Js(row + 2, kStanceLogK) = d.dd_dlogk;
      Js(row + 2, kStanceLogC) = d.dd_dlogc;
    }
  }
}

bool FootholdFactor::Evaluate(double const* const* parameters, double* residuals, double** jacobians) const {
  const int n = static_cast<int>(samples_.size());
  const int rows = 3 * n;
  const bool want_i = jacobians && jacobians[0], want_s = jacobians && jacobians[1];
  RowMajorMatrix Ji, Js;
  if (jacobians) {
    Ji.resize(rows, kTangentSize);
    Js.resize(rows, kStanceSize);
  }
  evaluateTangent(parameters[0], parameters[1], residuals, jacobians ? Ji.data() : nullptr,
                  jacobians ? Js.data() : nullptr);
  for (int k = 0; k < n; ++k) {
    // Whitening: 1 / sigma on z, 1 / (sigma * scale_k) on x and y.
    const double wz = 1.0 / options_.sigma_m, wxy = wz / samples_[static_cast<std::size_t>(k)].sigma_xy_scale;
    const Vec3 w(wxy, wxy, wz);
    Eigen::Map<Vec3> r(residuals + 3 * k);
    r = r.cwiseProduct(w);
    if (jacobians) {
      Eigen::Matrix<double, 3, kTangentSize + kStanceSize, Eigen::RowMajor> J;
      J.leftCols<kTangentSize>() = w.asDiagonal() * Ji.middleRows<3>(3 * k);
      J.rightCols<kStanceSize>() = w.asDiagonal() * Js.middleRows<3>(3 * k);
      applyRobustCorrection(loss_.get(), r, &J);
      Ji.middleRows<3>(3 * k) = J.leftCols<kTangentSize>();
      Js.middleRows<3>(3 * k) = J.rightCols<kStanceSize>();
    } else {
      Eigen::Matrix<double, 3, kTangentSize + kStanceSize, Eigen::RowMajor>* none = nullptr;
      applyRobustCorrection(loss_.get(), r, none);
    }
  }
  if (!Eigen::Map<const Eigen::VectorXd>(residuals, rows).allFinite()) return false;
  if (want_i) {
    static const StateManifold manifold;
    manifold.liftJacobian(parameters[0], Ji.data(), rows, jacobians[0]);
  }
  if (want_s) std::memcpy(jacobians[1], Js.data(), sizeof(double) * static_cast<std::size_t>(rows * kStanceSize));
  return true;
}

StanceWalkFactor::StanceWalkFactor(double sigma_log_k, double sigma_log_c, RobustLoss loss, double loss_scale)
    : w_k_(1.0 / sigma_log_k), w_c_(1.0 / sigma_log_c), loss_(makeLoss(loss, loss_scale)) {
  mutable_parameter_block_sizes()->push_back(kStanceSize);
  mutable_parameter_block_sizes()->push_back(kStanceSize);
  set_num_residuals(2);
}

bool StanceWalkFactor::Evaluate(double const* const* parameters, double* residuals, double** jacobians) const {
  const double* a = parameters[0];
  const double* b = parameters[1];
  Eigen::Map<Eigen::Vector2d> r(residuals);
  r << w_k_ * (b[kStanceLogK] - a[kStanceLogK]), w_c_ * (b[kStanceLogC] - a[kStanceLogC]);
  Eigen::Matrix<double, 2, 2 * kStanceSize, Eigen::RowMajor> J = Eigen::Matrix<double, 2, 2 * kStanceSize, Eigen::RowMajor>::Zero();
  J(0, kStanceLogK) = -w_k_;
  J(0, kStanceSize + kStanceLogK) = w_k_;
  J(1, kStanceLogC) = -w_c_;
  J(1, kStanceSize + kStanceLogC) = w_c_;
  applyRobustCorrection(loss_.get(), r, &J);
  if (jacobians) {
    for (int b2 = 0; b2 < 2; ++b2)
      if (jacobians[b2]) {
        Eigen::Map<Eigen::Matrix<double, 2, kStanceSize, Eigen::RowMajor>> Jb(jacobians[b2]);
        Jb = J.middleCols<kStanceSize>(b2 * kStanceSize);
      }
  }
  return true;
}

TerrainHeightFactor::TerrainHeightFactor(double sigma_h, RobustLoss loss, double loss_scale)
    : w_(1.0 / sigma_h), loss_(makeLoss(loss, loss_scale)) {
  mutable_parameter_block_sizes()->push_back(kStanceSize);
  mutable_parameter_block_sizes()->push_back(kStanceSize);
  set_num_residuals(1);
}

bool TerrainHeightFactor::Evaluate(double const* const* parameters, double* residuals, double** jacobians) const {
  Eigen::Matrix<double, 1, 1> r;
  r(0) = w_ * (parameters[1][kStanceF + 2] - parameters[0][kStanceF + 2]);
  Eigen::Matrix<double, 1, 2 * kStanceSize> J = Eigen::Matrix<double, 1, 2 * kStanceSize>::Zero();
  J(0, kStanceF + 2) = -w_;
  J(0, kStanceSize + kStanceF + 2) = w_;
  applyRobustCorrection(loss_.get(), r, &J);
  residuals[0] = r(0);
  if (jacobians) {
    for (int b = 0; b < 2; ++b)
      if (jacobians[b])
        for (int c = 0; c < kStanceSize; ++c) jacobians[b][c] = J(0, b * kStanceSize + c);
  }
  return true;
}

StanceValuePrior::StanceValuePrior(const std::array<double, kStanceSize>& mean,
                                   const std::array<double, kStanceSize>& sigma, RobustLoss loss, double loss_scale)
    : loss_(makeLoss(loss, loss_scale)) {
  for (int j = 0; j < kStanceSize; ++j) {
    const auto u = static_cast<std::size_t>(j);
    if (!(sigma[u] > 0.0 && std::isfinite(sigma[u]))) continue;
    index_.push_back(j);
    mean_.push_back(mean[u]);
    w_.push_back(1.0 / sigma[u]);
  }
  if (index_.empty()) throw InputError(ErrorKind::kBadOption, "terrain", 0, 0, "a stance prior needs one sigma > 0");
  mutable_parameter_block_sizes()->push_back(kStanceSize);
  set_num_residuals(static_cast<int>(index_.size()));
}

bool StanceValuePrior::Evaluate(double const* const* parameters, double* residuals, double** jacobians) const {
  const auto m = static_cast<Eigen::Index>(index_.size());
  Eigen::Map<Eigen::VectorXd> r(residuals, m);
  RowMajorMatrix J = RowMajorMatrix::Zero(m, kStanceSize);
  for (Eigen::Index i = 0; i < m; ++i) {
    const auto u = static_cast<std::size_t>(i);
    r(i) = w_[u] * (parameters[0][index_[u]] - mean_[u]);
    J(i, index_[u]) = w_[u];
  }
  applyRobustCorrection(loss_.get(), r, &J);
  if (jacobians && jacobians[0]) Eigen::Map<RowMajorMatrix>(jacobians[0], m, kStanceSize) = J;
  return true;
}

}  // namespace proprio::factors
