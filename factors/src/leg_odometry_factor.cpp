#include "proprio/factors/leg_odometry_factor.hpp"

#include <cmath>

#include "proprio/core/error.hpp"

namespace proprio::factors {

void LegOdometryFactorOptions::validate() const {
  if (!(sigma_v.allFinite() && sigma_v.minCoeff() > 0.0))
    throw InputError(ErrorKind::kBadOption, "<options>", 0, 0, "legodom.sigma_v must be finite and > 0 m/s");
  if (!(std::isfinite(loss_scale) && loss_scale > 0.0))
    throw InputError(ErrorKind::kBadOption, "<options>", 0, 0, "legodom.loss_scale must be > 0");
}

LegVelocityFactor::LegVelocityFactor(const LegOdometryFactorOptions& options, const Vec3& g_w, const Vec3& b_g_lin,
                                     const Vec3& b_a_lin)
    : options_(options), g_w_(g_w), bg_lin_(b_g_lin), ba_lin_(b_a_lin), inv_sigma_(options.sigma_v.cwiseInverse()),
      loss_(makeLoss(options.loss, options.loss_scale)) {
  mutable_parameter_block_sizes()->push_back(kStateSize);
  set_num_residuals(0);
}

void LegVelocityFactor::addSample(double tau, const PreintegratedDeltas& d, const Vec3& v_b, double weight,
                                  double base_weight) {
  samples_.push_back(Sample{tau, d.dR, d.dv, d.JRg, d.Jvg, d.Jva, v_b, weight, base_weight < 0.0 ? weight : base_weight});
  set_num_residuals(3 * static_cast<int>(samples_.size()));
}

Vec3 LegVelocityFactor::predictedVelocity(const double* x_i, std::size_t k) const {
  const Sample& s = samples_[k];
  const Mat3 Ri = rotationOfBlock(x_i);
  const Eigen::Map<const Vec3> vi(x_i + kV), bg(x_i + kBg), ba(x_i + kBa);
  const Vec3 dbg = bg - bg_lin_, dba = ba - ba_lin_;
  const Mat3 dR = s.dR * expSO3(s.JRg * dbg);
  const Vec3 u = Ri.transpose() * (vi + g_w_ * s.tau) + s.dv + s.Jvg * dbg + s.Jva * dba;
  return dR.transpose() * u;
}

bool LegVelocityFactor::Evaluate(double const* const* parameters, double* residuals, double** jacobians) const {
  const double* xi = parameters[0];
  const Mat3 Ri = rotationOfBlock(xi);
  const Mat3 RiT = Ri.transpose();
  const Eigen::Map<const Vec3> vi(xi + kV), bg(xi + kBg), ba(xi + kBa);
  const Vec3 dbg = bg - bg_lin_, dba = ba - ba_lin_;
  const bool want_j = jacobians != nullptr && jacobians[0] != nullptr;
  Eigen::Matrix<double, 3, kTangentSize, Eigen::RowMajor> Jt;
  const Eigen::Matrix<double, 3, 4> Mpinv = 4.0 * quaternionPlusJacobian(xi).transpose();

  for (std::size_t k = 0; k < samples_.size(); ++k) {
    const Sample& s = samples_[k];
    const Vec3 corr = s.JRg * dbg;
    const Mat3 dRT = (s.dR * expSO3(corr)).transpose();
    const Vec3 a = RiT * (vi + g_w_ * s.tau);
    const Vec3 u = a + s.dv + s.Jvg * dbg + s.Jva * dba;
    const Vec3 pred = dRT * u;
    const Eigen::Vector3d c = std::sqrt(std::max(s.weight, 0.0)) * inv_sigma_;
    Eigen::Map<Vec3> r(residuals + 3 * k);
    r = c.asDiagonal() * (pred - s.v_b);
    if (want_j) {
      Jt.setZero();
      Jt.block<3, 3>(0, kDTheta) = dRT * skew(a);
      Jt.block<3, 3>(0, kDV) = dRT * RiT;
      Jt.block<3, 3>(0, kDBa) = dRT * s.Jva;
      Jt.block<3, 3>(0, kDBg) = dRT * s.Jvg + skew(pred) * rightJacobianSO3(corr) * s.JRg;
      Jt = c.asDiagonal() * Jt;
      applyRobustCorrection(loss_.get(), r, &Jt);
      // Lift to the ambient block (same as StateManifold::liftJacobian, inlined per sample).
      Eigen::Map<Eigen::Matrix<double, Eigen::Dynamic, kStateSize, Eigen::RowMajor>> Ja(jacobians[0],
                                                                                       3 * static_cast<int>(samples_.size()), kStateSize);
      Ja.block<3, 4>(3 * static_cast<int>(k), 0) = Jt.leftCols<3>() * Mpinv;
      Ja.block<3, 12>(3 * static_cast<int>(k), 4) = Jt.rightCols<12>();
    } else {
      Eigen::Matrix<double, 3, kTangentSize, Eigen::RowMajor>* none = nullptr;
      applyRobustCorrection(loss_.get(), r, none);
    }
  }
  return true;
}

}  // namespace proprio::factors
