// Robust losses applied inside a factor, per measurement, with the same residual and Jacobian
// correction Ceres applies per residual block (Triggs et al., "Bundle Adjustment — A Modern
// Synthesis", 1999, sec. 4.3; ceres/internal/corrector.cc): for s = |r|², ρ(s), ρ', ρ'',
//   α = 1 - sqrt(1 + 2 s ρ''/ρ')  (α = 0 when ρ'' <= 0 or s = 0),
//   r̃ = sqrt(ρ') / (1 - α) · r,   J̃ = sqrt(ρ') (I - α r rᵀ / s) J,
// so that J̃ᵀ r̃ = ρ' Jᵀ r (the gradient of ½ ρ(|r|²)) and ½|r̃|² ≈ ½ρ to second order.
#pragma once

#include <ceres/loss_function.h>

#include <Eigen/Core>
#include <cmath>
#include <memory>
#include <string>

namespace proprio::factors {

enum class RobustLoss { kNone, kHuber, kCauchy };

/// "none", "huber", "cauchy" <-> RobustLoss; parse throws InputError(kBadOption).
RobustLoss parseRobustLoss(const std::string& name);
std::string robustLossName(RobustLoss loss);

/// A Ceres loss for `kind` with scale `scale` (in whitened units), or nullptr for kNone.
std::unique_ptr<ceres::LossFunction> makeLoss(RobustLoss kind, double scale);

/// Applies the correction above to an m-vector r and (optionally) its m x n row-major Jacobian J
/// in place. Returns ρ(s) (for s when loss is null).
template <typename Residual, typename Jacobian>
double applyRobustCorrection(const ceres::LossFunction* loss, Eigen::MatrixBase<Residual>& r,
                             Eigen::MatrixBase<Jacobian>* J) {
  const double s = r.squaredNorm();
  if (loss == nullptr) return s;
  double rho[3];
  loss->Evaluate(s, rho);
  const double sqrt_rho1 = std::sqrt(rho[1]);
  double scale = sqrt_rho1;
  double alpha_over_s = 0.0;
  if (s > 0.0 && rho[2] > 0.0) {
    const double alpha = 1.0 - std::sqrt(1.0 + 2.0 * s * rho[2] / rho[1]);
    scale = sqrt_rho1 / (1.0 - alpha);
    alpha_over_s = alpha / s;
  }
  if (J != nullptr) {
    if (alpha_over_s != 0.0) {
      const auto rtJ = (r.transpose() * (*J)).eval();
      (*J) = sqrt_rho1 * ((*J) - alpha_over_s * r * rtJ);
    } else {
      (*J) *= sqrt_rho1;
    }
  }
  r *= scale;
  return rho[0];
}

}  // namespace proprio::factors
