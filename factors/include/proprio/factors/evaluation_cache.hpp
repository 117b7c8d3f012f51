// Memo of a cost function's last evaluation: residuals and the Jacobians of every parameter
// block, keyed by the parameter values (compared bit for bit) and valid until the owner calls
// invalidate() (when the factor's own data change).
//
// Why: Ceres' trust-region minimizer evaluates the Jacobian at the accepted point right after
// evaluating the cost there (TrustRegionMinimizer::HandleSuccessfulStep), and the next keyframe's
// solve, the marginalization and the covariance update evaluate the old factors again at the same
// point. A factor that always computes its Jacobian together with its residual (the compressed
// leg-velocity factor has to) and keeps the result answers those repeated calls with a copy. The
// outputs are those of the uncached evaluation at the same values, bit for bit.
//
// Not thread-safe: one cost function must not be evaluated from two threads at once (Ceres
// evaluates each residual block once per evaluation, so this holds for one Problem; the smoothers
// run with num_threads = 1).
#pragma once

#include <algorithm>
#include <cstring>
#include <vector>

namespace proprio::factors {

class EvaluationCache {
 public:
  EvaluationCache() = default;
  /// Sizes: residual count and each parameter block's (ambient) size.
  void resize(int num_residuals, const std::vector<int>& block_sizes) {
    block_sizes_ = block_sizes;
    int total = 0;
    for (int s : block_sizes_) total += s;
    params_.assign(static_cast<std::size_t>(total), 0.0);
    residuals_.assign(static_cast<std::size_t>(num_residuals), 0.0);
    jacobians_.resize(block_sizes_.size());
    jacobian_ptrs_.resize(block_sizes_.size());
    for (std::size_t k = 0; k < block_sizes_.size(); ++k)
      jacobians_[k].assign(static_cast<std::size_t>(num_residuals * block_sizes_[k]), 0.0);
    valid_ = false;
  }
  void invalidate() { valid_ = false; }

  /// Copies the stored evaluation into the outputs (jacobians and its entries may be null) when
  /// it was made at exactly these parameter values.
  bool lookup(double const* const* parameters, double* residuals, double** jacobians) const {
    if (!valid_) return false;
    std::size_t off = 0;
    for (std::size_t k = 0; k < block_sizes_.size(); ++k) {
      const auto n = static_cast<std::size_t>(block_sizes_[k]);
      if (std::memcmp(params_.data() + off, parameters[k], n * sizeof(double)) != 0) return false;
      off += n;
    }
    copyOut(residuals, jacobians);
    return true;
  }

  /// Buffers to evaluate into (residuals, and one row-major Jacobian per block).
  double* residuals() { return residuals_.data(); }
  double** jacobians() {
    for (std::size_t k = 0; k < jacobians_.size(); ++k) jacobian_ptrs_[k] = jacobians_[k].data();
    return jacobian_ptrs_.data();
  }
  /// Marks the buffers as the evaluation at `parameters` and copies them into the outputs.
  void store(double const* const* parameters, double* residuals, double** jacobians) {
    std::size_t off = 0;
    for (std::size_t k = 0; k < block_sizes_.size(); ++k) {
      const auto n = static_cast<std::size_t>(block_sizes_[k]);
      std::copy(parameters[k], parameters[k] + n, params_.data() + off);
      off += n;
    }
    valid_ = true;
    copyOut(residuals, jacobians);
  }

 private:
  void copyOut(double* residuals, double** jacobians) const {
    std::copy(residuals_.begin(), residuals_.end(), residuals);
    if (jacobians == nullptr) return;
    for (std::size_t k = 0; k < block_sizes_.size(); ++k)
      if (jacobians[k] != nullptr) std::copy(jacobians_[k].begin(), jacobians_[k].end(), jacobians[k]);
  }

  std::vector<int> block_sizes_;
  std::vector<double> params_, residuals_;
  std::vector<std::vector<double>> jacobians_;
  std::vector<double*> jacobian_ptrs_;
  bool valid_ = false;
};

}  // namespace proprio::factors
