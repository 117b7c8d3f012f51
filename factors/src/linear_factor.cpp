#include "proprio/factors/linear_factor.hpp"

namespace proprio::factors {

LinearGaussianFactor::LinearGaussianFactor(std::vector<Eigen::MatrixXd> A, Eigen::VectorXd b, Eigen::MatrixXd W)
    : A_(std::move(A)), b_(std::move(b)), W_(std::move(W)) {
  for (const auto& a : A_) mutable_parameter_block_sizes()->push_back(static_cast<int>(a.cols()));
  set_num_residuals(static_cast<int>(b_.size()));
}

bool LinearGaussianFactor::Evaluate(double const* const* parameters, double* residuals, double** jacobians) const {
  Eigen::VectorXd e = -b_;
  for (std::size_t k = 0; k < A_.size(); ++k)
    e += A_[k] * Eigen::Map<const Eigen::VectorXd>(parameters[k], A_[k].cols());
  Eigen::Map<Eigen::VectorXd>(residuals, b_.size()) = W_ * e;
  if (jacobians == nullptr) return true;
  for (std::size_t k = 0; k < A_.size(); ++k)
    if (jacobians[k] != nullptr) Eigen::Map<RowMajorMatrix>(jacobians[k], A_[k].rows(), A_[k].cols()) = W_ * A_[k];
  return true;
}

}  // namespace proprio::factors
