#include "proprio/factors/split_state.hpp"

#include <algorithm>
#include <stdexcept>

namespace proprio::factors {

SplitStateCost::SplitStateCost(const ceres::CostFunction* inner, std::vector<bool> is_state)
    : inner_(inner), is_state_(std::move(is_state)) {
  const auto& sizes = inner_->parameter_block_sizes();
  if (sizes.size() != is_state_.size()) throw std::logic_error("SplitStateCost: one is_state flag per inner block");
  const auto n = sizes.size();
  x_.resize(n);
  J_.resize(n);
  params_.resize(n);
  jacobians_.resize(n);
  int outer = 0;
  for (std::size_t k = 0; k < n; ++k) {
    first_.push_back(outer);
    if (is_state_[k]) {
      if (sizes[k] != kStateSize) throw std::logic_error("SplitStateCost: a state block has 16 doubles");
      mutable_parameter_block_sizes()->push_back(kQuatBlockSize);
      mutable_parameter_block_sizes()->push_back(kEuclidBlockSize);
      J_[k].resize(static_cast<std::size_t>(inner_->num_residuals() * kStateSize));
      outer += 2;
    } else {
      mutable_parameter_block_sizes()->push_back(sizes[k]);
      outer += 1;
    }
  }
  set_num_residuals(inner_->num_residuals());
}

std::vector<double*> SplitStateCost::outerBlocks(const std::vector<double*>& inner_blocks) const {
  std::vector<double*> out;
  for (std::size_t k = 0; k < inner_blocks.size(); ++k) {
    out.push_back(inner_blocks[k]);
    if (is_state_[k]) out.push_back(inner_blocks[k] + kP);
  }
  return out;
}

bool SplitStateCost::Evaluate(double const* const* parameters, double* residuals, double** jacobians) const {
  for (std::size_t k = 0; k < is_state_.size(); ++k) {
    const auto o = static_cast<std::size_t>(first_[k]);
    if (is_state_[k]) {
      std::copy(parameters[o], parameters[o] + kQuatBlockSize, x_[k].data());
      std::copy(parameters[o + 1], parameters[o + 1] + kEuclidBlockSize, x_[k].data() + kP);
      params_[k] = x_[k].data();
    } else {
      params_[k] = parameters[o];
    }
  }
  if (jacobians == nullptr) return inner_->Evaluate(params_.data(), residuals, nullptr);
  for (std::size_t k = 0; k < is_state_.size(); ++k) {
    const auto o = static_cast<std::size_t>(first_[k]);
    if (is_state_[k])
      jacobians_[k] = (jacobians[o] != nullptr || jacobians[o + 1] != nullptr) ? J_[k].data() : nullptr;
    else
      jacobians_[k] = jacobians[o];
  }
  if (!inner_->Evaluate(params_.data(), residuals, jacobians_.data())) return false;
  const int rows = num_residuals();
  for (std::size_t k = 0; k < is_state_.size(); ++k) {
    if (!is_state_[k] || jacobians_[k] == nullptr) continue;
    const auto o = static_cast<std::size_t>(first_[k]);
    const double* J = J_[k].data();
    for (int r = 0; r < rows; ++r) {
      const double* row = J + r * kStateSize;
      if (jacobians[o] != nullptr) std::copy(row, row + kQuatBlockSize, jacobians[o] + r * kQuatBlockSize);
      if (jacobians[o + 1] != nullptr) std::copy(row + kP, row + kStateSize, jacobians[o + 1] + r * kEuclidBlockSize);
    }
  }
  return true;
}

}  // namespace proprio::factors
