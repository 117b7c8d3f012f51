#include "proprio/factors/priors.hpp"

#include <Eigen/Cholesky>
#include <cmath>

#include "proprio/core/error.hpp"

namespace proprio::factors {

LinearizedPriorFactor::LinearizedPriorFactor(std::vector<const TangentManifold*> manifolds,
                                             std::vector<std::vector<double>> x_bar, RowMajorMatrix S,
                                             Eigen::VectorXd r0)
    : manifolds_(std::move(manifolds)), x_bar_(std::move(x_bar)), S_(std::move(S)), r0_(std::move(r0)) {
  int offset = 0;
  for (const TangentManifold* m : manifolds_) {
    tangent_offset_.push_back(offset);
    offset += m->TangentSize();
    mutable_parameter_block_sizes()->push_back(m->AmbientSize());
  }
  set_num_residuals(static_cast<int>(S_.rows()));
}

bool LinearizedPriorFactor::Evaluate(double const* const* parameters, double* residuals, double** jacobians) const {
  const int m = static_cast<int>(S_.rows());
  Eigen::VectorXd delta(S_.cols());
  for (std::size_t k = 0; k < manifolds_.size(); ++k)
    manifolds_[k]->Minus(parameters[k], x_bar_[k].data(), delta.data() + tangent_offset_[k]);
  Eigen::Map<Eigen::VectorXd> r(residuals, m);
  r = S_ * delta + r0_;
  if (jacobians == nullptr) return r.allFinite();
  for (std::size_t k = 0; k < manifolds_.size(); ++k) {
    if (jacobians[k] == nullptr) continue;
    const int t = manifolds_[k]->TangentSize();
    RowMajorMatrix D(t, t);
    manifolds_[k]->minusJacobianWrtFirst(parameters[k], x_bar_[k].data(), D.data());
    const RowMajorMatrix Jt = S_.middleCols(tangent_offset_[k], t) * D;
    manifolds_[k]->liftJacobian(parameters[k], Jt.data(), m, jacobians[k]);
  }
  return r.allFinite();
}

namespace {
std::vector<std::vector<double>> oneBlock(const NavBiasState& x0) {
  std::vector<double> block(kStateSize);
  packState(x0, block.data());
  return {block};
}
}  // namespace

std::unique_ptr<LinearizedPriorFactor> makeStatePrior(const StateManifold* manifold, const NavBiasState& x0,
                                                      const StatePriorSigmas& sigmas) {
  Eigen::Matrix<double, 15, 1> s;
  s << sigmas.theta, sigmas.p, sigmas.v, sigmas.b_g, sigmas.b_a;
  std::vector<int> rows;
  for (int i = 0; i < 15; ++i)
    if (std::isfinite(s[i]) && s[i] > 0.0) rows.push_back(i);
  if (rows.empty())
    throw InputError(ErrorKind::kBadOption, "<options>", 0, 0, "a state prior needs at least one finite sigma > 0");
  RowMajorMatrix S = RowMajorMatrix::Zero(static_cast<int>(rows.size()), kTangentSize);
  for (std::size_t r = 0; r < rows.size(); ++r) S(static_cast<int>(r), rows[r]) = 1.0 / s[rows[r]];
  return std::make_unique<LinearizedPriorFactor>(std::vector<const TangentManifold*>{manifold}, oneBlock(x0),
                                                 std::move(S), Eigen::VectorXd::Zero(static_cast<int>(rows.size())));
}

std::unique_ptr<LinearizedPriorFactor> makeStatePrior(const StateManifold* manifold, const NavBiasState& x0,
                                                      const Eigen::Matrix<double, 15, 15>& covariance) {
  const Eigen::LLT<Eigen::Matrix<double, 15, 15>> llt(0.5 * (covariance + covariance.transpose()));
  if (llt.info() != Eigen::Success)
    throw InputError(ErrorKind::kBadOption, "<options>", 0, 0, "a state prior covariance must be positive definite");
  RowMajorMatrix S = llt.matrixL().solve(Eigen::Matrix<double, 15, 15>::Identity());
  return std::make_unique<LinearizedPriorFactor>(std::vector<const TangentManifold*>{manifold}, oneBlock(x0),
                                                 std::move(S), Eigen::VectorXd::Zero(15));
}

std::unique_ptr<LinearizedPriorFactor> makePosePrior(const StateManifold* manifold, const NavBiasState& x0,
                                                     const Vec3& sigma_theta, const Vec3& sigma_p) {
  StatePriorSigmas s;
  s.theta = sigma_theta;
  s.p = sigma_p;
  return makeStatePrior(manifold, x0, s);
}

std::unique_ptr<LinearizedPriorFactor> makeVelocityPrior(const StateManifold* manifold, const NavBiasState& x0,
                                                         const Vec3& sigma_v) {
  StatePriorSigmas s;
  s.v = sigma_v;
  return makeStatePrior(manifold, x0, s);
}

std::unique_ptr<LinearizedPriorFactor> makeBiasPrior(const StateManifold* manifold, const NavBiasState& x0,
                                                     const Vec3& sigma_bg, const Vec3& sigma_ba) {
  StatePriorSigmas s;
  s.b_g = sigma_bg;
  s.b_a = sigma_ba;
  return makeStatePrior(manifold, x0, s);
}

}  // namespace proprio::factors
