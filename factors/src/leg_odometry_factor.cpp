#include "proprio/factors/leg_odometry_factor.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <limits>

#include "proprio/core/error.hpp"

namespace proprio::factors {

namespace {
using Mat13 = Eigen::Matrix<double, 13, 13>;

/// Pivoted Cholesky of a symmetric positive semi-definite G (13 x 13): R (13 x 13) with
/// Rᵀ R = G, computed with symmetric pivoting on the largest remaining diagonal and stopped when
/// it falls to 13 ε max diag(G) or below (the remaining Schur complement, whose entries are then
/// bounded by that tolerance, i.e. at the level of G's own rounding errors, is left out; its rows
/// of R are zero). LAPACK's dpstrf does the same.
Mat13 pivotedCholesky(const Mat13& G) {
  constexpr int n = 13;
  Mat13 S = G;
  Mat13 U = Mat13::Zero();  // U in the pivoted order: Uᵀ U = Πᵀ G Π
  std::array<int, n> perm;
  for (int k = 0; k < n; ++k) perm[static_cast<std::size_t>(k)] = k;
  const double tol = n * std::numeric_limits<double>::epsilon() * std::max(G.diagonal().maxCoeff(), 0.0);
  for (int k = 0; k < n; ++k) {
    int p = k;
    for (int j = k + 1; j < n; ++j)
      if (S(j, j) > S(p, p)) p = j;
    if (!(S(p, p) > tol)) break;
    if (p != k) {
      S.row(k).swap(S.row(p));
      S.col(k).swap(S.col(p));
      U.col(k).swap(U.col(p));
      std::swap(perm[static_cast<std::size_t>(k)], perm[static_cast<std::size_t>(p)]);
    }
    const double d = std::sqrt(S(k, k));
    U(k, k) = d;
    const int m = n - k - 1;
    if (m == 0) break;
    U.row(k).tail(m) = S.row(k).tail(m) / d;
    S.bottomRightCorner(m, m).noalias() -= U.row(k).tail(m).transpose() * U.row(k).tail(m);
  }
  Mat13 R;
  for (int j = 0; j < n; ++j) R.col(perm[static_cast<std::size_t>(j)]) = U.col(j);
  return R;
}
}  // namespace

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
  set_num_residuals(kCompressedResiduals);
  cache_.resize(kCompressedResiduals, {kStateSize});
  isotropic_ = inv_sigma_[0] == inv_sigma_[1] && inv_sigma_[0] == inv_sigma_[2];
}

void LegVelocityFactor::addSample(double tau, const PreintegratedDeltas& d, const Vec3& v_b, double weight,
                                  double base_weight) {
  samples_.push_back(Sample{tau, d.dR, d.dv, d.JRg, d.Jvg, d.Jva, v_b, weight, base_weight < 0.0 ? weight : base_weight});
  cache_.invalidate();
}

Vec3 LegVelocityFactor::predictedVelocity(const double* x_i, std::size_t k) const {
  const Sample& s = samples_[k];
  const Mat3 Ri = rotationOfBlock(x_i);
  const Eigen::Map<const Vec3> vi(x_i + kV), bg(x_i + kBg), ba(x_i + kBa);
  const CorrectedDeltas c = correctRotationVelocity(s.dR, s.dv, s.JRg, s.Jvg, s.Jva, bg - bg_lin_, ba - ba_lin_);
  return c.dR.transpose() * (Ri.transpose() * (vi + g_w_ * s.tau) + c.dv);
}

template <typename Sink>
void LegVelocityFactor::forEachSample(const double* xi, bool with_jacobian, Sink&& sink) const {
  const Mat3 Ri = rotationOfBlock(xi);
  const Mat3 RiT = Ri.transpose();
  const Eigen::Map<const Vec3> vi(xi + kV), bg(xi + kBg), ba(xi + kBa);
  const Vec3 dbg = bg - bg_lin_, dba = ba - ba_lin_;
  const Vec3 RiT_vi = RiT * vi, RiT_g = RiT * g_w_;
  Vec3 r;
  // Jacobian of r_k w.r.t. y = [δθ δv δb_g δb_a] (the δp columns are zero).
  Eigen::Matrix<double, 3, 12, Eigen::RowMajor> Jy;
  for (std::size_t k = 0; k < samples_.size(); ++k) {
    const Sample& s = samples_[k];
    CorrectedDeltasJacobians cj;
    const CorrectedDeltas cd =
        correctRotationVelocity(s.dR, s.dv, s.JRg, s.Jvg, s.Jva, dbg, dba, with_jacobian ? &cj : nullptr);
    const Mat3 dRT = cd.dR.transpose();
    const Vec3 a = RiT_vi + RiT_g * s.tau;  // R_iᵀ (v_i + g τ)
    const Vec3 u = a + cd.dv;
    const Vec3 pred = dRT * u;
    const Vec3 c = std::sqrt(std::max(s.weight, 0.0)) * inv_sigma_;
    r = c.asDiagonal() * (pred - s.v_b);
    if (with_jacobian) {
      Jy.block<3, 3>(0, 0) = dRT * skew(a);
      Jy.block<3, 3>(0, 3) = dRT * RiT;
      Jy.block<3, 3>(0, 6) = dRT * cj.dv_dbg + skew(pred) * cj.dR_dbg;
      Jy.block<3, 3>(0, 9) = dRT * cj.dv_dba;
      Jy = c.asDiagonal() * Jy;
      applyRobustCorrection(loss_.get(), r, &Jy);
      sink(k, r, &Jy);
    } else {
      Eigen::Matrix<double, 3, 12, Eigen::RowMajor>* none = nullptr;
      applyRobustCorrection(loss_.get(), r, none);
      sink(k, r, none);
    }
  }
}

void LegVelocityFactor::evaluateSamples(const double* x_i, double* e, double* J_tangent) const {
  const int rows = 3 * static_cast<int>(samples_.size());
  Eigen::Map<RowMajorMatrix> J(J_tangent, J_tangent != nullptr ? rows : 0, kTangentSize);
  forEachSample(x_i, J_tangent != nullptr, [&](std::size_t k, const Vec3& r, const auto* Jy) {
    const int row = 3 * static_cast<int>(k);
    Eigen::Map<Vec3>(e + row) = r;
    if (Jy == nullptr) return;
    J.block<3, 3>(row, kDTheta) = Jy->template block<3, 3>(0, 0);
    J.block<3, 3>(row, kDP).setZero();
    J.block<3, 9>(row, kDV) = Jy->template block<3, 9>(0, 3);
  });
}

void LegVelocityFactor::gramGeneric(const double* x_i, double* G_out) const {
  Eigen::Map<Mat13> G(G_out);
  G.setZero();
  Eigen::Matrix<double, 3, 13, Eigen::RowMajor> B;
  forEachSample(x_i, true, [&](std::size_t, const Vec3& r, const auto* Jy) {
    B.leftCols<12>() = *Jy;
    B.col(12) = r;
    G.noalias() += B.transpose().lazyProduct(B);  // coefficient-based (Eigen's GEMM is slow at this size)
  });
}

bool LegVelocityFactor::gramIsotropic(const double* xi, double* G_out) const {
  // Per sample, with Q = ΔR̃ᵀ (ΔR̃ = ΔR Exp(J^R_g δb_g)), isotropic weight γ = sqrt(W)/σ and the
  // robust scale sqrt(ρ') (α = 0):
  //   [J_y | r] = sqrt(w) Q [S(a) | R_iᵀ | N_g | J^v_a | n],   w = γ² ρ',
  //   N_g = J^v_g + S(u) ΔR̃ Jr(J^R_g δb_g) J^R_g,   n = u - ΔR̃ v_b,
  // (S(Q u) = Q S(u) Qᵀ), so G = Σ w [..]ᵀ[..]: Q cancels, S(a)ᵀS(a) = |a|² I - a aᵀ and the blocks
  // with the constant R_iᵀ are R_i times weighted sums.
  const Mat3 Ri = rotationOfBlock(xi);
  const Mat3 RiT = Ri.transpose();
  const Eigen::Map<const Vec3> vi(xi + kV), bg(xi + kBg), ba(xi + kBa);
  const Vec3 dbg = bg - bg_lin_, dba = ba - ba_lin_;
  const Vec3 RiT_vi = RiT * vi, RiT_g = RiT * g_w_;
  const double inv_sigma2 = inv_sigma_[0] * inv_sigma_[0];
  double Sw = 0.0, Sa2 = 0.0, Snn = 0.0;
  Vec3 Sa = Vec3::Zero(), Sn = Vec3::Zero(), San = Vec3::Zero(), Sgn = Vec3::Zero(), Sxn = Vec3::Zero();
  Mat3 Saa = Mat3::Zero(), SNg = Mat3::Zero(), SNa = Mat3::Zero(), Tag = Mat3::Zero(), Taa = Mat3::Zero();
  Mat3 Sgg = Mat3::Zero(), Sga = Mat3::Zero(), Sxx = Mat3::Zero();
  for (const Sample& s : samples_) {
    CorrectedDeltasJacobians cj;
    const CorrectedDeltas cd = correctRotationVelocity(s.dR, s.dv, s.JRg, s.Jvg, s.Jva, dbg, dba, &cj);
    const Mat3& dR = cd.dR;
    const Vec3 a = RiT_vi + RiT_g * s.tau;
    const Vec3 u = a + cd.dv;
    const Vec3 n = u - dR * s.v_b;
    double w = std::max(s.weight, 0.0) * inv_sigma2;
    if (loss_) {
      double rho[3];
      const double sq = w * n.squaredNorm();
      loss_->Evaluate(sq, rho);
      if (sq > 0.0 && rho[2] > 0.0) return false;  // α != 0: not a scalar correction
      w *= rho[1];
    }
    const Mat3 Ng = cj.dv_dbg + skew(u) * (dR * cj.dR_dbg);
    const Mat3& Na = cj.dv_dba;
    const Vec3 wa = w * a, wn = w * n;
    const Mat3 wNg = w * Ng, wNa = w * Na;
    const Mat3 Swa = skew(wa);
    Sw += w;
    Sa += wa;
    Saa.noalias() += wa * a.transpose();
    Sa2 += wa.dot(a);
    Tag.noalias() += Swa * Ng;
    Taa.noalias() += Swa * Na;
    Sxn += wa.cross(n);
    SNg += wNg;
    SNa += wNa;
    Sn += wn;
    Sgg.noalias() += wNg.transpose() * Ng;
    Sga.noalias() += wNg.transpose() * Na;
    Sgn.noalias() += Ng.transpose() * wn;
    Sxx.noalias() += wNa.transpose() * Na;
    San.noalias() += Na.transpose() * wn;
    Snn += wn.dot(n);
  }
  // Upper blocks over [θ v g a | n] (S(a)ᵀ = -S(a)), then mirrored.
  Eigen::Map<Mat13> G(G_out);
  G.block<3, 3>(0, 0) = Sa2 * Mat3::Identity() - Saa;
  G.block<3, 3>(0, 3) = -skew(Sa) * RiT;
  G.block<3, 3>(0, 6) = -Tag;
  G.block<3, 3>(0, 9) = -Taa;
  G.block<3, 1>(0, 12) = -Sxn;
  G.block<3, 3>(3, 3) = Sw * Mat3::Identity();
  G.block<3, 3>(3, 6) = Ri * SNg;
  G.block<3, 3>(3, 9) = Ri * SNa;
  G.block<3, 1>(3, 12) = Ri * Sn;
  G.block<3, 3>(6, 6) = Sgg;
  G.block<3, 3>(6, 9) = Sga;
  G.block<3, 1>(6, 12) = Sgn;
  G.block<3, 3>(9, 9) = Sxx;
  G.block<3, 1>(9, 12) = San;
  G(12, 12) = Snn;
  for (int j = 0; j < 13; ++j)
    for (int i = j + 1; i < 13; ++i) G(i, j) = G(j, i);
  return true;
}

bool LegVelocityFactor::Evaluate(double const* const* parameters, double* residuals, double** jacobians) const {
  if (cache_.lookup(parameters, residuals, jacobians)) return true;
  cache_.invalidate();  // its buffers are overwritten below
  // Gram matrix of [A | e].
  Mat13 G;
  if (!(isotropic_ && gramIsotropic(parameters[0], G.data()))) gramGeneric(parameters[0], G.data());
  if (!G.allFinite()) return false;
  // [J̃ r̃] = R with Rᵀ R = G (see the header).
  const Mat13 R = pivotedCholesky(G);
  Eigen::Map<Eigen::Matrix<double, kCompressedResiduals, 1>>(cache_.residuals()) = R.col(12);
  // Ambient Jacobian 13 x 16: quaternion columns through P⁺ = 4 Mᵀ (state_manifold.hpp), δp zero.
  Eigen::Map<Eigen::Matrix<double, kCompressedResiduals, kStateSize, Eigen::RowMajor>> Ja(cache_.jacobians()[0]);
  const Eigen::Matrix<double, 3, 4> Mpinv = 4.0 * quaternionPlusJacobian(parameters[0]).transpose();
  Ja.block<13, 4>(0, kQ).noalias() = R.leftCols<3>() * Mpinv;
  Ja.block<13, 3>(0, kP).setZero();
  Ja.block<13, 9>(0, kV) = R.middleCols<9>(3);
  cache_.store(parameters, residuals, jacobians);
  return true;
}

}  // namespace proprio::factors
