// IMU factor between two keyframe states i and j (Forster et al. 2017, eq. 45), and the bias
// random-walk factor.
//
// ImuFactor residual (15), in the order [r_R r_v r_p r_bg r_ba]:
//   r_R  = Log( ΔR(b_gi)ᵀ R_iᵀ R_j )
//   r_v  = R_iᵀ (v_j - v_i - g Δt) - Δv(b_gi, b_ai)
//   r_p  = R_iᵀ (p_j - p_i - v_i Δt - ½ g Δt²) - Δp(b_gi, b_ai)
//   r_bg = b_gj - b_gi,   r_ba = b_aj - b_ai
// with the first-order bias-corrected deltas of ImuPreintegration, whitened by L⁻¹ where
// L Lᵀ = blockdiag(Σ_preint, σ_bg,rw² Δt I, σ_ba,rw² Δt I). Parameter blocks: the two 16-double
// state blocks of state_manifold.hpp. Jacobians are analytic (Forster appendix) and lifted to the
// ambient block with StateManifold::liftJacobian. Each evaluation computes both Jacobians and is
// memoised (evaluation_cache.hpp; not thread-safe for concurrent evaluation of one factor).
//
// BiasRandomWalkFactor residual (6): [b_gj - b_gi; b_aj - b_ai] whitened by the random-walk
// covariance over Δt. Use it between states that have no IMU factor (the IMU factor already
// contains these rows).
#pragma once

#include <ceres/sized_cost_function.h>

#include "proprio/factors/evaluation_cache.hpp"
#include "proprio/factors/imu_preintegration.hpp"
#include "proprio/factors/state_manifold.hpp"

namespace proprio::factors {

using Mat15 = Eigen::Matrix<double, 15, 15>;

class ImuFactor final : public ceres::SizedCostFunction<15, kStateSize, kStateSize> {
 public:
  /// `preintegration` must outlive the factor; call refresh() after it is re-integrated (this
  /// also drops the memoised evaluation).
  explicit ImuFactor(const ImuPreintegration* preintegration);
  void refresh();
  bool Evaluate(double const* const* parameters, double* residuals, double** jacobians) const override;

  const ImuPreintegration& preintegration() const { return *pre_; }
  const Mat15& sqrtInformation() const { return sqrt_info_; }

  /// Unwhitened residual and tangent Jacobians (15 x 15 each, w.r.t. the tangent of state i and
  /// j), for tests and the linear checks.
  void evaluateTangent(const double* xi, const double* xj, Eigen::Matrix<double, 15, 1>* r, Mat15* Ji, Mat15* Jj) const;

 private:
  const ImuPreintegration* pre_;
  Mat15 sqrt_info_;
  mutable EvaluationCache cache_;
};

class BiasRandomWalkFactor final : public ceres::SizedCostFunction<6, kStateSize, kStateSize> {
 public:
  BiasRandomWalkFactor(const ImuNoise& noise, double dt);
  bool Evaluate(double const* const* parameters, double* residuals, double** jacobians) const override;

 private:
  double w_g_, w_a_;  // 1 / σ
};

}  // namespace proprio::factors
