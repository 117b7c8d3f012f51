// Linear-Gaussian equivalence of the smoothing machinery (factors::marginalize,
// factors::marginalCovariance, Ceres with SPARSE_NORMAL_CHOLESKY / SuiteSparse) on a
// constant-velocity model with position measurements:
//   * fixed-lag with Schur-complement marginalization of the oldest state gives the batch
//     solution's last-state estimate and covariance (<= 1e-6);
//   * the batch last state equals the Kalman filter's final estimate and covariance (<= 1e-6);
//   * a fixed-lag window longer than the log is the batch problem.
#include <ceres/ceres.h>
#include <gtest/gtest.h>

#include <deque>
#include <random>

#include "proprio/factors/linear_factor.hpp"
#include "proprio/factors/marginalization.hpp"
#include "proprio/smoother/smoother.hpp"

namespace proprio::smoother {
namespace {

using factors::FactorRef;
using factors::LinearGaussianFactor;
using Eigen::MatrixXd;
using Eigen::VectorXd;

struct LinearProblem {
  int n = 2;  // [p v]
  int steps = 40;
  double dt = 0.1;
  MatrixXd F, Q, H, R, P0;
  VectorXd m0;
  std::vector<VectorXd> z;
  LinearProblem() {
    F = MatrixXd::Identity(2, 2);
    F(0, 1) = dt;
    Q.resize(2, 2);
    const double q = 0.5;  // acceleration noise density
    Q << q * dt * dt * dt / 3, q * dt * dt / 2, q * dt * dt / 2, q * dt;
    H = MatrixXd(1, 2);
    H << 1.0, 0.0;
    R = MatrixXd::Constant(1, 1, 0.04);
    P0 = MatrixXd::Identity(2, 2) * 0.3;
    m0 = VectorXd::Zero(2);
    m0 << 0.2, -0.1;
    std::mt19937 rng(5);
    std::normal_distribution<double> nrm(0.0, 1.0);
    VectorXd x = VectorXd::Zero(2);
    x << 0.0, 1.0;
    const Eigen::LLT<MatrixXd> lq(Q);
    for (int k = 0; k <= steps; ++k) {
      if (k > 0) x = F * x + lq.matrixL() * VectorXd::NullaryExpr(2, [&] { return nrm(rng); });
      VectorXd zk = H * x;
      zk[0] += 0.2 * nrm(rng);
      z.push_back(zk);
    }
  }
  static MatrixXd sqrtInfo(const MatrixXd& cov) {
    const Eigen::LLT<MatrixXd> l(cov);
    return MatrixXd(l.matrixL().solve(MatrixXd::Identity(cov.rows(), cov.cols())));
  }
  std::unique_ptr<LinearGaussianFactor> prior() const { return std::make_unique<LinearGaussianFactor>(std::vector<MatrixXd>{MatrixXd::Identity(2, 2)}, m0, sqrtInfo(P0)); }
  std::unique_ptr<LinearGaussianFactor> motion() const {
    return std::make_unique<LinearGaussianFactor>(std::vector<MatrixXd>{F, -MatrixXd::Identity(2, 2)}, VectorXd::Zero(2), sqrtInfo(Q));
  }
  std::unique_ptr<LinearGaussianFactor> meas(int k) const {
    return std::make_unique<LinearGaussianFactor>(std::vector<MatrixXd>{H}, z[static_cast<std::size_t>(k)], sqrtInfo(R));
  }
};

void solve(ceres::Problem& p) {
  requireSuiteSparse();
  ceres::Solver::Options o;
  o.linear_solver_type = ceres::SPARSE_NORMAL_CHOLESKY;
  o.sparse_linear_algebra_library_type = ceres::SUITE_SPARSE;
  o.initial_trust_region_radius = 1e16;
  o.function_tolerance = 1e-16;
  o.gradient_tolerance = 1e-16;
  o.parameter_tolerance = 1e-16;
  ceres::Solver::Summary s;
  ceres::Solve(o, &p, &s);
}

ceres::Problem::Options problemOptions() {
  ceres::Problem::Options po;
  po.cost_function_ownership = ceres::DO_NOT_TAKE_OWNERSHIP;
  po.manifold_ownership = ceres::DO_NOT_TAKE_OWNERSHIP;
  po.enable_fast_removal = true;
  return po;
}

struct Estimate {
  VectorXd x;
  MatrixXd P;
};

const factors::VectorManifold kVec2(2);
const factors::ManifoldOf kMof = [](const double*) -> const factors::TangentManifold* { return &kVec2; };

// The whole log in one problem.
Estimate batch(const LinearProblem& lp) {
  std::vector<std::unique_ptr<LinearGaussianFactor>> costs;
  std::vector<FactorRef> refs;
  std::vector<VectorXd> x(static_cast<std::size_t>(lp.steps + 1), VectorXd::Zero(2));
  std::vector<double*> blocks;
  for (auto& xi : x) blocks.push_back(xi.data());
  auto add = [&](std::unique_ptr<LinearGaussianFactor> c, std::vector<double*> b) {
    refs.push_back({c.get(), nullptr, b});
    costs.push_back(std::move(c));
  };
  add(lp.prior(), {blocks[0]});
  for (int k = 0; k <= lp.steps; ++k) {
    if (k > 0) add(lp.motion(), {blocks[static_cast<std::size_t>(k - 1)], blocks[static_cast<std::size_t>(k)]});
    add(lp.meas(k), {blocks[static_cast<std::size_t>(k)]});
  }
  ceres::Problem p(problemOptions());
  for (const auto& r : refs) p.AddResidualBlock(const_cast<ceres::CostFunction*>(r.cost), nullptr, r.blocks);
  solve(p);
  return {x.back(), factors::marginalCovariance(refs, blocks, blocks.back(), kMof)};
}

// Fixed-lag: a window of `window` states; the oldest is marginalized (Schur complement at the
// current estimate) whenever the window is full, after each solve.
Estimate fixedLag(const LinearProblem& lp, int window) {
  struct F {
    std::unique_ptr<ceres::CostFunction> cost;
    std::vector<double*> blocks;
    ceres::ResidualBlockId id;
  };
  ceres::Problem p(problemOptions());
  std::deque<std::unique_ptr<VectorXd>> states;
  std::vector<F> fs;
  auto add = [&](std::unique_ptr<ceres::CostFunction> c, std::vector<double*> b) {
    const auto id = p.AddResidualBlock(c.get(), nullptr, b);
    fs.push_back({std::move(c), std::move(b), id});
  };
  for (int k = 0; k <= lp.steps; ++k) {
    states.push_back(std::make_unique<VectorXd>(VectorXd::Zero(2)));
    double* bk = states.back()->data();
    if (k == 0) {
      add(lp.prior(), {bk});
    } else {
      double* bprev = states[states.size() - 2]->data();
      *states.back() = lp.F * *states[states.size() - 2];  // prediction as the initial guess
      add(lp.motion(), {bprev, bk});
    }
    add(lp.meas(k), {bk});
    solve(p);
    while (static_cast<int>(states.size()) > window) {
      double* b0 = states.front()->data();
      std::vector<FactorRef> touching;
      std::vector<std::size_t> idx;
      for (std::size_t i = 0; i < fs.size(); ++i)
        if (std::find(fs[i].blocks.begin(), fs[i].blocks.end(), b0) != fs[i].blocks.end()) {
          touching.push_back({fs[i].cost.get(), nullptr, fs[i].blocks});
          idx.push_back(i);
        }
      factors::MarginalizationResult m = factors::marginalize(touching, {b0}, kMof);
      for (auto it = idx.rbegin(); it != idx.rend(); ++it) {
        p.RemoveResidualBlock(fs[*it].id);
        fs.erase(fs.begin() + static_cast<std::ptrdiff_t>(*it));
      }
      p.RemoveParameterBlock(b0);
      states.pop_front();
      if (m.prior) add(std::move(m.prior), m.kept_blocks);
    }
  }
  std::vector<FactorRef> refs;
  for (const auto& f : fs) refs.push_back({f.cost.get(), nullptr, f.blocks});
  std::vector<double*> blocks;
  for (const auto& s : states) blocks.push_back(s->data());
  return {*states.back(), factors::marginalCovariance(refs, blocks, blocks.back(), kMof)};
}

Estimate kalman(const LinearProblem& lp) {
  VectorXd x = lp.m0;
  MatrixXd P = lp.P0;
  for (int k = 0; k <= lp.steps; ++k) {
    if (k > 0) {
      x = lp.F * x;
      P = lp.F * P * lp.F.transpose() + lp.Q;
    }
    const MatrixXd S = lp.H * P * lp.H.transpose() + lp.R;
    const MatrixXd K = P * lp.H.transpose() * S.inverse();
    x += K * (lp.z[static_cast<std::size_t>(k)] - lp.H * x);
    P = (MatrixXd::Identity(2, 2) - K * lp.H) * P;
  }
  return {x, P};
}

TEST(LinearEquivalence, FixedLagWithMarginalizationEqualsBatch) {
  const LinearProblem lp;
  const Estimate b = batch(lp);
  for (int window : {2, 5, 12}) {
    const Estimate f = fixedLag(lp, window);
    EXPECT_LT((f.x - b.x).cwiseAbs().maxCoeff(), 1e-6) << "window " << window;
    EXPECT_LT((f.P - b.P).cwiseAbs().maxCoeff(), 1e-6) << "window " << window;
  }
  EXPECT_GT(b.P(0, 0), 1e-4);  // a real covariance, not a degenerate one
}

TEST(LinearEquivalence, BatchLastStateEqualsKalmanFilter) {
  const LinearProblem lp;
  const Estimate b = batch(lp);
  const Estimate k = kalman(lp);
  EXPECT_LT((b.x - k.x).cwiseAbs().maxCoeff(), 1e-6);
  EXPECT_LT((b.P - k.P).cwiseAbs().maxCoeff(), 1e-6);
}

TEST(LinearEquivalence, WindowLongerThanTheLogIsBatch) {
  const LinearProblem lp;
  const Estimate b = batch(lp);
  const Estimate f = fixedLag(lp, lp.steps + 10);
  EXPECT_LT((f.x - b.x).cwiseAbs().maxCoeff(), 1e-9);
  EXPECT_LT((f.P - b.P).cwiseAbs().maxCoeff(), 1e-9);
}

}  // namespace
}  // namespace proprio::smoother
