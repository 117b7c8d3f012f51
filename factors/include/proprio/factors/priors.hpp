// Priors: a linearised Gaussian prior on any number of manifold blocks, and helpers for the
// pose, velocity and bias priors on one navigation state.
//
// LinearizedPriorFactor residual (m):
//   r = S · [x_1 ⊟ x̄_1; ...; x_n ⊟ x̄_n] + r_0,
// with S (m x Σ tangent sizes) a square-root information and ⊟ each block's TangentManifold::Minus
// (for the state block: δθ = Log(R̄ᵀ R), the rest differences). Its cost ½|r|² equals, to second
// order about x̄, ½ δᵀ SᵀS δ + δᵀ Sᵀ r_0 + const: the marginalization prior (marginalization.hpp)
// and the state priors below are both of this form. Tangent Jacobian of block k:
// S_k · d Minus(x_k ⊞ ε, x̄_k)/dε (Jr⁻¹(δθ) on the rotation rows), lifted to the ambient block.
#pragma once

#include <ceres/cost_function.h>

#include <memory>
#include <vector>

#include "proprio/factors/state_manifold.hpp"

namespace proprio::factors {

class LinearizedPriorFactor final : public ceres::CostFunction {
 public:
  /// `manifolds` must outlive the factor; x_bar[k] has manifolds[k]->AmbientSize() values.
  LinearizedPriorFactor(std::vector<const TangentManifold*> manifolds, std::vector<std::vector<double>> x_bar,
                        RowMajorMatrix S, Eigen::VectorXd r0);
  bool Evaluate(double const* const* parameters, double* residuals, double** jacobians) const override;

  const RowMajorMatrix& sqrtInformation() const { return S_; }
  const Eigen::VectorXd& offset() const { return r0_; }
  const std::vector<std::vector<double>>& linearizationPoint() const { return x_bar_; }

 private:
  std::vector<const TangentManifold*> manifolds_;
  std::vector<std::vector<double>> x_bar_;
  std::vector<int> tangent_offset_;
  RowMajorMatrix S_;
  Eigen::VectorXd r0_;
};

/// Standard deviations of a prior on one navigation state, tangent order [θ p v b_g b_a]. A
/// component with σ <= 0 or σ = inf is left free (its row is dropped).
struct StatePriorSigmas {
  Vec3 theta = Vec3::Constant(-1.0);  ///< [rad]
  Vec3 p = Vec3::Constant(-1.0);      ///< [m]
  Vec3 v = Vec3::Constant(-1.0);      ///< [m/s]
  Vec3 b_g = Vec3::Constant(-1.0);    ///< [rad/s]
  Vec3 b_a = Vec3::Constant(-1.0);    ///< [m/s²]
};

/// A prior r = diag(1/σ) (x ⊟ x0) on the rows with a usable σ. Throws InputError(kBadOption)
/// when no component has one. `manifold` must outlive the factor.
std::unique_ptr<LinearizedPriorFactor> makeStatePrior(const StateManifold* manifold, const NavBiasState& x0,
                                                      const StatePriorSigmas& sigmas);
/// The same from a full 15 x 15 covariance of x0 in the tangent (symmetric positive definite).
std::unique_ptr<LinearizedPriorFactor> makeStatePrior(const StateManifold* manifold, const NavBiasState& x0,
                                                      const Eigen::Matrix<double, 15, 15>& covariance);
/// Pose (θ, p), velocity and bias priors: makeStatePrior with only those sigmas set.
std::unique_ptr<LinearizedPriorFactor> makePosePrior(const StateManifold* manifold, const NavBiasState& x0,
                                                     const Vec3& sigma_theta, const Vec3& sigma_p);
std::unique_ptr<LinearizedPriorFactor> makeVelocityPrior(const StateManifold* manifold, const NavBiasState& x0,
                                                         const Vec3& sigma_v);
std::unique_ptr<LinearizedPriorFactor> makeBiasPrior(const StateManifold* manifold, const NavBiasState& x0,
                                                     const Vec3& sigma_bg, const Vec3& sigma_ba);

}  // namespace proprio::factors
