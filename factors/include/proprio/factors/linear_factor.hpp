// A linear-Gaussian factor on Euclidean blocks, r = W (Σ_k A_k x_k - b), for linear test
// problems that go through the same graph, marginalization and covariance code as the
// navigation factors (VectorManifold blocks).
#pragma once

#include <ceres/cost_function.h>

#include <vector>

#include "proprio/factors/state_manifold.hpp"

namespace proprio::factors {

class LinearGaussianFactor final : public ceres::CostFunction {
 public:
  /// A[k] is m x n_k; W m x m (square-root information); b m.
  LinearGaussianFactor(std::vector<Eigen::MatrixXd> A, Eigen::VectorXd b, Eigen::MatrixXd W);
  bool Evaluate(double const* const* parameters, double* residuals, double** jacobians) const override;

 private:
  std::vector<Eigen::MatrixXd> A_;
  Eigen::VectorXd b_;
  Eigen::MatrixXd W_;
};

}  // namespace proprio::factors
