// Linear-Gaussian equivalence of the production smoothing machinery (smoother::WindowGraph:
// Ceres with SPARSE_NORMAL_CHOLESKY / SuiteSparse, Schur-complement marginalization, the recursive
// information of the newest keyframe) on a constant-velocity model with position measurements,
// against an independent batch solve of the same measurements:
//   * fixed-lag with marginalization of the oldest keyframe: at every step, every state in the
//     window equals the batch solution of all measurements up to that step (<= 1e-6);
//   * the recursive covariance of the newest keyframe equals the batch marginal (the inverse of the
//     batch information matrix) at every step, to 1e-6 relative;
//   * the batch last state equals the Kalman filter's final estimate and covariance (<= 1e-6);
//   * a WindowGraph that keeps its history (the batch smoother) restores the batch problem.
#include <ceres/ceres.h>
#include <gtest/gtest.h>

#include <deque>
#include <functional>
#include <random>

#include "proprio/factors/linear_factor.hpp"
#include "proprio/factors/marginalization.hpp"
#include "proprio/smoother/window_graph.hpp"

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

// Measurements 0..last in one problem (independent of WindowGraph): every state, and the
// marginal covariance of the last one.
struct BatchSolution {
  std::vector<VectorXd> x;
  MatrixXd P_last;
};
BatchSolution batchUpTo(const LinearProblem& lp, int last) {
  std::vector<std::unique_ptr<LinearGaussianFactor>> costs;
  std::vector<FactorRef> refs;
  std::vector<VectorXd> x(static_cast<std::size_t>(last + 1), VectorXd::Zero(2));
  std::vector<double*> blocks;
  for (auto& xi : x) blocks.push_back(xi.data());
  auto add = [&](std::unique_ptr<LinearGaussianFactor> c, std::vector<double*> b) {
    refs.push_back({c.get(), nullptr, b});
    costs.push_back(std::move(c));
  };
  add(lp.prior(), {blocks[0]});
  for (int k = 0; k <= last; ++k) {
    if (k > 0) add(lp.motion(), {blocks[static_cast<std::size_t>(k - 1)], blocks[static_cast<std::size_t>(k)]});
    add(lp.meas(k), {blocks[static_cast<std::size_t>(k)]});
  }
  ceres::Problem p(problemOptions());
  for (const auto& r : refs) p.AddResidualBlock(const_cast<ceres::CostFunction*>(r.cost), nullptr, r.blocks);
  solve(p);
  MatrixXd P = factors::marginalCovariance(refs, blocks, blocks.back(), kMof);
  return {std::move(x), std::move(P)};
}

Estimate batch(const LinearProblem& lp) {
  const BatchSolution b = batchUpTo(lp, lp.steps);
  return {b.x.back(), b.P_last};
}

SolveOptions exactSolve() {
  SolveOptions o;
  o.max_iterations = 10;
  o.initial_trust_region_radius = 1e16;
  o.function_tolerance = 1e-16;
  o.gradient_tolerance = 1e-16;
  o.parameter_tolerance = 1e-16;
  return o;
}

// The production fixed-lag machinery: WindowGraph with a window of `window` keyframes; each step
// adds a keyframe (the prediction as its initial guess), its motion and measurement factors,
// solves, updates the frontier's recursive information and marginalizes the oldest keyframes
// beyond the window. `check(k, graph)` runs after every step.
void fixedLag(const LinearProblem& lp, int window, const std::function<void(int, const WindowGraph&)>& check) {
  WindowGraph g(/*keep_history=*/false);
  for (int k = 0; k <= lp.steps; ++k) {
    VectorXd guess = VectorXd::Zero(2);
    if (k > 0) guess = lp.F * Eigen::Map<const VectorXd>(g.newest(), 2);
    double* bprev = k > 0 ? g.newest() : nullptr;
    double* bk = g.addKeyframe(0.1 * k, &kVec2, guess.data(), /*split_state=*/false);
    if (k == 0)
      g.addFactor(GenericTerm{lp.prior()}, {bk});
    else
      g.addFactor(GenericTerm{lp.motion()}, {bprev, bk});
    g.addFactor(GenericTerm{lp.meas(k)}, {bk});
    g.solve(exactSolve());
    ASSERT_TRUE(g.updateRecursiveInformation()) << "step " << k;
    while (static_cast<int>(g.numKeyframes()) > window) g.marginalizeOldest();
    check(k, g);
  }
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

TEST(LinearEquivalence, FixedLagWithMarginalizationEqualsBatchAtEveryStep) {
  const LinearProblem lp;
  std::vector<BatchSolution> batches;
  for (int k = 0; k <= lp.steps; ++k) batches.push_back(batchUpTo(lp, k));
  for (int window : {2, 5, 12}) {
    double worst_x = 0.0, worst_cov = 0.0;
    long long marginalized = 0;
    fixedLag(lp, window, [&](int k, const WindowGraph& g) {
      const BatchSolution& b = batches[static_cast<std::size_t>(k)];
      // Window state i is state k - (n - 1) + i of the log.
      const auto n = static_cast<int>(g.numKeyframes());
      for (int i = 0; i < n; ++i) {
        const VectorXd xi = Eigen::Map<const VectorXd>(g.keyframe(static_cast<std::size_t>(i)), 2);
        worst_x = std::max(worst_x, (xi - b.x[static_cast<std::size_t>(k - (n - 1) + i)]).cwiseAbs().maxCoeff());
      }
      // The recursive covariance of the newest keyframe against the batch marginal.
      worst_cov = std::max(worst_cov, (g.newestCovariance() - b.P_last).norm() / b.P_last.norm());
      marginalized = g.marginalizations();
    });
    EXPECT_LT(worst_x, 1e-6) << "window " << window;
    EXPECT_LT(worst_cov, 1e-6) << "window " << window;
    EXPECT_EQ(marginalized, lp.steps + 1 - window) << "window " << window;  // it does marginalize
  }
  EXPECT_GT(batches.back().P_last(0, 0), 1e-4);  // a real covariance, not a degenerate one
}

TEST(LinearEquivalence, BatchLastStateEqualsKalmanFilter) {
  const LinearProblem lp;
  const Estimate b = batch(lp);
  const Estimate k = kalman(lp);
  EXPECT_LT((b.x - k.x).cwiseAbs().maxCoeff(), 1e-6);
  EXPECT_LT((b.P - k.P).cwiseAbs().maxCoeff(), 1e-6);
}

TEST(LinearEquivalence, AGraphWithHistoryRestoresTheBatchProblem) {
  // The batch smoother's path: a window of 3 while streaming, then every factor in one problem.
  const LinearProblem lp;
  const BatchSolution b = batchUpTo(lp, lp.steps);
  WindowGraph g(/*keep_history=*/true);
  for (int k = 0; k <= lp.steps; ++k) {
    const VectorXd guess = VectorXd::Zero(2);
    double* bprev = k > 0 ? g.newest() : nullptr;
    double* bk = g.addKeyframe(0.1 * k, &kVec2, guess.data(), false);
    if (k == 0)
      g.addFactor(GenericTerm{lp.prior()}, {bk});
    else
      g.addFactor(GenericTerm{lp.motion()}, {bprev, bk});
    g.addFactor(GenericTerm{lp.meas(k)}, {bk});
    g.solve(exactSolve());
    while (g.numKeyframes() > 3) g.marginalizeOldest();
  }
  g.restoreFullProblem();
  ASSERT_EQ(g.numKeyframes(), static_cast<std::size_t>(lp.steps + 1));
  for (const auto& f : g.factors()) EXPECT_FALSE(f->isMarginal());
  g.solve(exactSolve());
  double worst = 0.0;
  for (int k = 0; k <= lp.steps; ++k)
    worst = std::max(worst, (Eigen::Map<const VectorXd>(g.keyframe(static_cast<std::size_t>(k)), 2) -
                             b.x[static_cast<std::size_t>(k)])
                                .cwiseAbs()
                                .maxCoeff());
  EXPECT_LT(worst, 1e-9);
}

// Auxiliary variables (the smoother's stance blocks): a 1-D offset c_s per segment of 5 steps,
// observed with every state of its segment (y_k = x_k[0] + c_s + noise), random-walking from
// segment to segment, anchored to its segment's last keyframe and marginalized with it. At every
// step the fixed-lag window (keyframes and offsets) equals the batch solution, and the recursive
// covariance of the newest keyframe its batch marginal.
TEST(LinearEquivalence, AuxiliaryVariablesMarginalizedWithTheirAnchorEqualBatch) {
  const LinearProblem lp;
  const int seg = 5;
  const factors::VectorManifold kVec1(1);
  std::mt19937 rng(9);
  std::normal_distribution<double> nrm(0.0, 1.0);
  std::vector<double> y;
  for (int k = 0; k <= lp.steps; ++k) y.push_back(lp.z[static_cast<std::size_t>(k)][0] + 0.3 + 0.05 * nrm(rng));
  const MatrixXd Ry = MatrixXd::Constant(1, 1, 1.0 / 0.1);           // sqrt information of y
  const MatrixXd Wc = MatrixXd::Constant(1, 1, 1.0 / 0.05);          // random walk between segments
  const MatrixXd W0 = MatrixXd::Constant(1, 1, 1.0 / 1.0);           // prior on the first offset
  const auto yFactor = [&](int k) {
    MatrixXd Hx(1, 2);
    Hx << 1.0, 0.0;
    return std::make_unique<LinearGaussianFactor>(std::vector<MatrixXd>{Hx, MatrixXd::Identity(1, 1)},
                                                  VectorXd::Constant(1, y[static_cast<std::size_t>(k)]), Ry);
  };
  const auto walk = [&] {
    return std::make_unique<LinearGaussianFactor>(std::vector<MatrixXd>{-MatrixXd::Identity(1, 1), MatrixXd::Identity(1, 1)},
                                                  VectorXd::Zero(1), Wc);
  };
  const auto offsetPrior = [&] {
    return std::make_unique<LinearGaussianFactor>(std::vector<MatrixXd>{MatrixXd::Identity(1, 1)}, VectorXd::Zero(1), W0);
  };
  // Batch up to step `last`: states and offsets, and the last state's marginal covariance.
  const auto batchAux = [&](int last, std::vector<VectorXd>& xs, std::vector<double>& cs, MatrixXd& P) {
    const int nseg = last / seg + 1;
    xs.assign(static_cast<std::size_t>(last + 1), VectorXd::Zero(2));
    std::vector<VectorXd> c(static_cast<std::size_t>(nseg), VectorXd::Zero(1));
    std::vector<std::unique_ptr<LinearGaussianFactor>> costs;
    std::vector<FactorRef> refs;
    std::vector<double*> blocks;
    for (auto& x : xs) blocks.push_back(x.data());
    for (auto& v : c) blocks.push_back(v.data());
    const auto add = [&](std::unique_ptr<LinearGaussianFactor> f, std::vector<double*> b) {
      refs.push_back({f.get(), nullptr, b});
      costs.push_back(std::move(f));
    };
    add(lp.prior(), {xs[0].data()});
    add(offsetPrior(), {c[0].data()});
    for (int k = 0; k <= last; ++k) {
      const auto ku = static_cast<std::size_t>(k);
      if (k > 0) add(lp.motion(), {xs[ku - 1].data(), xs[ku].data()});
      add(lp.meas(k), {xs[ku].data()});
      add(yFactor(k), {xs[ku].data(), c[static_cast<std::size_t>(k / seg)].data()});
      if (k % seg == 0 && k > 0) add(walk(), {c[static_cast<std::size_t>(k / seg - 1)].data(), c[static_cast<std::size_t>(k / seg)].data()});
    }
    ceres::Problem p(problemOptions());
    for (const auto& r : refs) p.AddResidualBlock(const_cast<ceres::CostFunction*>(r.cost), nullptr, r.blocks);
    solve(p);
    const factors::ManifoldOf mof = [&](const double* b) -> const factors::TangentManifold* {
      for (const auto& x : xs)
        if (x.data() == b) return &kVec2;
      return &kVec1;
    };
    P = factors::marginalCovariance(refs, blocks, xs.back().data(), mof);
    cs.clear();
    for (const auto& v : c) cs.push_back(v[0]);
  };
  for (int window : {2, 4, 9}) {
    WindowGraph g(/*keep_history=*/false);
    std::vector<double*> offsets;  // per segment, while in the window (null once marginalized)
    double worst_x = 0.0, worst_c = 0.0, worst_cov = 0.0;
    for (int k = 0; k <= lp.steps; ++k) {
      const VectorXd guess = VectorXd::Zero(2);
      double* bprev = k > 0 ? g.newest() : nullptr;
      double* bk = g.addKeyframe(0.1 * k, &kVec2, guess.data(), false);
      if (k == 0)
        g.addFactor(GenericTerm{lp.prior()}, {bk});
      else
        g.addFactor(GenericTerm{lp.motion()}, {bprev, bk});
      g.addFactor(GenericTerm{lp.meas(k)}, {bk});
      if (k % seg == 0) {
        const double zero = 0.0;
        offsets.push_back(g.addVariable(&kVec1, &zero));
        if (k == 0)
          g.addFactor(GenericTerm{offsetPrior()}, {offsets.back()});
        else
          g.addFactor(GenericTerm{walk()}, {offsets[offsets.size() - 2], offsets.back()});
      }
      g.addFactor(GenericTerm{yFactor(k)}, {bk, offsets.back()});
      g.setAnchor(offsets.back(), bk);  // the offset is marginalized with its segment's last keyframe
      g.solve(exactSolve());
      ASSERT_TRUE(g.updateRecursiveInformation()) << "step " << k;
      while (static_cast<int>(g.numKeyframes()) > window) g.marginalizeOldest();
      for (const auto& r : g.takeRetiredAux())
        for (auto& o : offsets)
          if (o == r.block) o = nullptr;
      std::vector<VectorXd> xs;
      std::vector<double> cs;
      MatrixXd P;
      batchAux(k, xs, cs, P);
      const auto n = static_cast<int>(g.numKeyframes());
      for (int i = 0; i < n; ++i)
        worst_x = std::max(worst_x, (Eigen::Map<const VectorXd>(g.keyframe(static_cast<std::size_t>(i)), 2) -
                                     xs[static_cast<std::size_t>(k - (n - 1) + i)])
                                        .cwiseAbs()
                                        .maxCoeff());
      for (std::size_t s2 = 0; s2 < offsets.size(); ++s2)
        if (offsets[s2] != nullptr) worst_c = std::max(worst_c, std::abs(*offsets[s2] - cs[s2]));
      worst_cov = std::max(worst_cov, (g.newestCovariance() - P).norm() / P.norm());
    }
    EXPECT_LT(worst_x, 1e-6) << "window " << window;
    EXPECT_LT(worst_c, 1e-6) << "window " << window;
    EXPECT_LT(worst_cov, 1e-6) << "window " << window;
    EXPECT_GT(g.marginalizations(), 20) << "window " << window;
  }
}

}  // namespace
}  // namespace proprio::smoother
