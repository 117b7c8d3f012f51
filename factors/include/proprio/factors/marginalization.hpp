// Marginalization by Schur complement, and covariances from the same linearisation.
//
// Given the factors that touch a set of blocks M to be removed, all linearised at the current
// values x̄ (tangent Jacobians J = J_ambient · PlusJacobian(x̄), robust losses applied with the
// Triggs correction, robust.hpp), the Gauss-Newton system over [M | K] (K = the other blocks
// those factors touch)
//   H = Σ Jᵀ J,  g = Σ Jᵀ r,
// is reduced to K:
//   H* = H_KK - H_KM H_MM⁺ H_MK,   g* = g_K - H_KM H_MM⁺ g_M,
// and written as a LinearizedPriorFactor (priors.hpp) r = S (x_K ⊟ x̄_K) + r_0 with
// H* = U Λ Uᵀ,  S = Λ^½ Uᵀ,  r_0 = Λ^-½ Uᵀ g*  (eigenvalues below rel_eigen_floor · λ_max dropped),
// so that ½|r|² = ½ δᵀ H* δ + δᵀ g* + const. The manifolds are handled by linearising in the
// tangent at x̄ and measuring later deviations with Minus(x, x̄) (first-order consistent: its
// Jacobian at x = x̄ is the identity).
#pragma once

#include <ceres/cost_function.h>
#include <ceres/loss_function.h>

#include <functional>
#include <memory>
#include <vector>

#include "proprio/factors/priors.hpp"
#include "proprio/factors/state_manifold.hpp"

namespace proprio::factors {

struct FactorRef {
  const ceres::CostFunction* cost = nullptr;
  const ceres::LossFunction* loss = nullptr;  ///< may be null
  std::vector<double*> blocks;                ///< parameter blocks in the cost's order
};

/// The manifold of a block (every block a factor touches must have one).
using ManifoldOf = std::function<const TangentManifold*(const double*)>;

/// Dense Gauss-Newton system over `blocks` (in that order): H (n x n) and g (n), n = Σ tangent
/// sizes. Every block a factor touches must be in `blocks`. Returns false if a factor fails to
/// evaluate.
bool linearize(const std::vector<FactorRef>& factors, const std::vector<double*>& blocks, const ManifoldOf& manifold_of,
               Eigen::MatrixXd& H, Eigen::VectorXd& g);

struct MarginalizationResult {
  std::unique_ptr<LinearizedPriorFactor> prior;  ///< null when nothing is kept
  std::vector<double*> kept_blocks;               ///< the prior's parameter blocks, in order
};

/// Marginalizes `marginalized` out of `factors` (see the top of the file).
MarginalizationResult marginalize(const std::vector<FactorRef>& factors, const std::vector<double*>& marginalized,
                                  const ManifoldOf& manifold_of, double rel_eigen_floor = 1e-12);

/// Covariance (tangent) of `target` given `factors`: the inverse of H* after eliminating every
/// other block. `blocks` lists every block the factors touch.
Eigen::MatrixXd marginalCovariance(const std::vector<FactorRef>& factors, const std::vector<double*>& blocks,
                                   const double* target, const ManifoldOf& manifold_of);

}  // namespace proprio::factors
