// The navigation state given to Ceres as two parameter blocks over its 16 doubles
// (state_manifold.hpp): the quaternion q = x[0, 4) with QuaternionManifold (4 -> 3) and the
// Euclidean rest e = x[4, 16) = [p v b_g b_a] with no manifold.
//
// Why: Ceres multiplies every Jacobian block by its parameter block's PlusJacobian (a dense
// rows x ambient x tangent product per evaluation). For one 16 -> 15 state block that is
// rows x 16 x 15; split, it is rows x 4 x 3 for q and nothing for e. The tangent, its order
// [δθ δp δv δb_g δb_a] and the Gauss-Newton system are unchanged.
//
// SplitStateCost wraps a cost function written for 16-double state blocks (every factor of this
// library) so that Ceres sees the split blocks: inner state block k becomes the two blocks
// (q_k, e_k); Evaluate reassembles [q_k | e_k], calls the inner factor and splits its ambient
// Jacobian into the columns [0, 4) (q_k) and [4, 16) (e_k). The factors' quaternion columns are
// J_θ · 4 Mᵀ (TangentManifold::liftJacobian) and QuaternionManifold's PlusJacobian is M, so the
// tangent Jacobian Ceres forms is J_θ, as with the single block. Inner blocks that are not
// states pass through. Not thread-safe for concurrent evaluation (scratch buffers).
#pragma once

#include <ceres/cost_function.h>

#include <array>
#include <vector>

#include "proprio/factors/state_manifold.hpp"

namespace proprio::factors {

inline constexpr int kQuatBlockSize = 4;    ///< the q block (ambient)
inline constexpr int kEuclidBlockSize = 12; ///< the e block [p v b_g b_a], at block + kP

class SplitStateCost final : public ceres::CostFunction {
 public:
  /// `inner` must outlive this. is_state[k]: inner block k is a 16-double state (split),
  /// otherwise it is passed through with its size.
  SplitStateCost(const ceres::CostFunction* inner, std::vector<bool> is_state);
  bool Evaluate(double const* const* parameters, double* residuals, double** jacobians) const override;

  const ceres::CostFunction& inner() const { return *inner_; }
  /// The Ceres blocks for the inner blocks (a state x becomes x, x + kP).
  std::vector<double*> outerBlocks(const std::vector<double*>& inner_blocks) const;

 private:
  const ceres::CostFunction* inner_;
  std::vector<bool> is_state_;
  std::vector<int> first_;  // first outer block of each inner block
  mutable std::vector<std::array<double, kStateSize>> x_;
  mutable std::vector<std::vector<double>> J_;
  mutable std::vector<const double*> params_;
  mutable std::vector<double*> jacobians_;
};

}  // namespace proprio::factors
