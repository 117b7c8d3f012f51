// Marginalization by Schur complement: on a linear problem it is exact (the reduced problem
// gives the full problem's solution and covariance on the kept blocks); on the navigation
// manifold the prior it produces has correct Jacobians and its cost matches the eliminated
// factors to second order.
#include <ceres/ceres.h>
#include <ceres/gradient_checker.h>
#include <gtest/gtest.h>

#include <map>
#include <random>

#include "factor_test_utils.hpp"
#include "proprio/factors/imu_factor.hpp"
#include "proprio/factors/linear_factor.hpp"
#include "proprio/factors/marginalization.hpp"

namespace proprio::factors {
namespace {

using test::AnalyticTrajectory;
using test::blockRelativeJacobianError;
using test::randomState;
using test::randomVec;

ceres::Solver::Summary solveQuiet(ceres::Problem& p) {
  ceres::Solver::Options o;
  o.linear_solver_type = ceres::DENSE_QR;
  o.function_tolerance = 1e-16;
  o.gradient_tolerance = 1e-16;
  o.parameter_tolerance = 1e-16;
  o.max_num_iterations = 50;
  o.initial_trust_region_radius = 1e16;  // Gauss-Newton steps: exact in one step on linear problems
  ceres::Solver::Summary s;
  ceres::Solve(o, &p, &s);
  return s;
}

TEST(Marginalization, LinearChainIsExact) {
  std::mt19937 rng(41);
  const int n = 2;
  const VectorManifold vm(n);
  std::vector<Eigen::VectorXd> x(4, Eigen::VectorXd::Zero(n));
  auto blk = [&](int i) { return x[static_cast<std::size_t>(i)].data(); };
  std::vector<std::unique_ptr<LinearGaussianFactor>> costs;
  std::vector<FactorRef> refs;
  auto add = [&](std::vector<int> ids, std::vector<Eigen::MatrixXd> A, int m) {
    Eigen::VectorXd b = Eigen::VectorXd::Random(m);
    Eigen::MatrixXd W = Eigen::MatrixXd::Random(m, m) + 3.0 * Eigen::MatrixXd::Identity(m, m);
    costs.push_back(std::make_unique<LinearGaussianFactor>(A, b, W));
    FactorRef r{costs.back().get(), nullptr, {}};
    for (int i : ids) r.blocks.push_back(blk(i));
    refs.push_back(r);
  };
  const Eigen::MatrixXd I = Eigen::MatrixXd::Identity(n, n);
  add({0}, {I}, n);
  for (int i = 0; i < 3; ++i) add({i, i + 1}, {Eigen::MatrixXd::Random(n, n) + I, -I}, n);
  add({3}, {Eigen::MatrixXd::Random(1, n)}, 1);
  add({1, 3}, {Eigen::MatrixXd::Random(1, n), Eigen::MatrixXd::Random(1, n)}, 1);
  const ManifoldOf mof = [&](const double*) { return &vm; };

  // Full solution.
  ceres::Problem::Options po;
  po.cost_function_ownership = ceres::DO_NOT_TAKE_OWNERSHIP;
  po.manifold_ownership = ceres::DO_NOT_TAKE_OWNERSHIP;
  {
    ceres::Problem full(po);
    for (const auto& r : refs) full.AddResidualBlock(const_cast<ceres::CostFunction*>(r.cost), nullptr, r.blocks);
    solveQuiet(full);
  }
  const std::vector<Eigen::VectorXd> x_full = x;
  std::vector<double*> all = {blk(0), blk(1), blk(2), blk(3)};
  const Eigen::MatrixXd cov_full = marginalCovariance(refs, all, blk(3), mof);

  // Perturb, marginalize block 0 at the perturbed point (linear: the point does not matter).
  for (auto& xi : x) xi += Eigen::VectorXd::Random(n);
  std::vector<FactorRef> touching, rest;
  for (const auto& r : refs)
    (std::find(r.blocks.begin(), r.blocks.end(), blk(0)) != r.blocks.end() ? touching : rest).push_back(r);
  MarginalizationResult m = marginalize(touching, {blk(0)}, mof);
  ASSERT_TRUE(m.prior);
  ASSERT_EQ(m.kept_blocks.size(), 1u);
  rest.push_back(FactorRef{m.prior.get(), nullptr, m.kept_blocks});
  {
    ceres::Problem reduced(po);
    for (const auto& r : rest) reduced.AddResidualBlock(const_cast<ceres::CostFunction*>(r.cost), nullptr, r.blocks);
    for (int i = 1; i < 4; ++i) reduced.SetManifold(blk(i), const_cast<VectorManifold*>(&vm));
    solveQuiet(reduced);
  }
  for (int i = 1; i < 4; ++i) EXPECT_LT((x[static_cast<std::size_t>(i)] - x_full[static_cast<std::size_t>(i)]).norm(), 1e-9);
  const Eigen::MatrixXd cov_red = marginalCovariance(rest, {blk(1), blk(2), blk(3)}, blk(3), mof);
  EXPECT_LT((cov_red - cov_full).norm(), 1e-10 * cov_full.norm());
}

TEST(Marginalization, NavigationPriorJacobiansAndSecondOrderCost) {
  const StateManifold sm;
  PreintegrationOptions o;
  ImuPreintegration pre(&o);
  const AnalyticTrajectory traj;
  for (int k = 0; k < 50; ++k) {
    const ImuReading m = traj.imu(o.mount, 0.1 + k * 1e-3, o.g_w);
    pre.integrate(m.gyro, m.acc, Vec3::Zero(), 1e-3);
  }
  std::mt19937 rng(42);
  NavBiasState s0 = randomState(rng);
  StatePriorSigmas sig;
  sig.theta = Vec3::Constant(0.05);
  sig.p = Vec3::Constant(0.1);
  sig.v = Vec3::Constant(0.1);
  sig.b_g = Vec3::Constant(0.01);
  sig.b_a = Vec3::Constant(0.1);
  const auto prior = makeStatePrior(&sm, s0, sig);
  const ImuFactor imu(&pre);
  double x0[kStateSize], x1[kStateSize];
  packState(s0, x0);
  const PredictedState p1 = pre.predict(s0.R_w_b, s0.p_w_b, s0.v_w_b, s0.b_g, s0.b_a);
  NavBiasState s1 = s0;
  s1.R_w_b = p1.R_w_b * expSO3(randomVec(rng, 0.02));
  s1.p_w_b = p1.p_w_b + randomVec(rng, 0.02);
  s1.v_w_b = p1.v_w_b;
  packState(s1, x1);
  const ManifoldOf mof = [&](const double*) { return &sm; };
  const std::vector<FactorRef> refs = {{prior.get(), nullptr, {x0}}, {&imu, nullptr, {x0, x1}}};
  {
    // Linearise where x0 is optimal given x1 (as in a smoother after its solve), so that the
    // comparison below isolates the quadratic approximation.
    ceres::Problem::Options po;
    po.cost_function_ownership = ceres::DO_NOT_TAKE_OWNERSHIP;
    po.manifold_ownership = ceres::DO_NOT_TAKE_OWNERSHIP;
    ceres::Problem p(po);
    p.AddResidualBlock(prior.get(), nullptr, x0);
    p.AddResidualBlock(const_cast<ImuFactor*>(&imu), nullptr, x0, x1);
    p.SetManifold(x0, const_cast<StateManifold*>(&sm));
    p.SetManifold(x1, const_cast<StateManifold*>(&sm));
    p.SetParameterBlockConstant(x1);
    solveQuiet(p);
  }
  MarginalizationResult m = marginalize(refs, {x0}, mof);
  ASSERT_TRUE(m.prior);
  ASSERT_EQ(m.kept_blocks.size(), 1u);
  EXPECT_EQ(m.kept_blocks[0], x1);
  EXPECT_EQ(m.prior->num_residuals(), 15);

  // Jacobians at random points away from the linearisation point.
  std::vector<const ceres::Manifold*> manifolds = {&sm};
  const ceres::GradientChecker checker(m.prior.get(), &manifolds, ceres::NumericDiffOptions{});
  for (int trial = 0; trial < 10; ++trial) {
    double y[kStateSize];
    TangentVector d;
    d << randomVec(rng, 0.3), randomVec(rng, 0.3), randomVec(rng, 0.3), randomVec(rng, 0.01), randomVec(rng, 0.1);
    sm.Plus(x1, d.data(), y);
    ceres::GradientChecker::ProbeResults res;
    const double* params[] = {y};
    checker.Probe(params, 1e-6, &res);
    EXPECT_LT(blockRelativeJacobianError(res), 1e-8) << res.error_log;
  }

  // At x1 ⊞ δ (small), the prior's cost equals min over x0 of the eliminated factors' cost, up to
  // a constant, to second order: compare cost differences for two small δ.
  auto reducedCost = [&](const double* y) {
    Eigen::VectorXd r(15);
    const double* p[] = {y};
    m.prior->Evaluate(p, r.data(), nullptr);
    return 0.5 * r.squaredNorm();
  };
  auto eliminatedCost = [&](const double* y) {
    // min over x0 by Gauss-Newton with x1 fixed.
    double z0[kStateSize], z1[kStateSize];
    std::copy(x0, x0 + kStateSize, z0);
    std::copy(y, y + kStateSize, z1);
    ceres::Problem::Options po;
    po.cost_function_ownership = ceres::DO_NOT_TAKE_OWNERSHIP;
    po.manifold_ownership = ceres::DO_NOT_TAKE_OWNERSHIP;
    ceres::Problem p(po);
    p.AddResidualBlock(prior.get(), nullptr, z0);
    p.AddResidualBlock(const_cast<ImuFactor*>(&imu), nullptr, z0, z1);
    p.SetManifold(z0, const_cast<StateManifold*>(&sm));
    p.SetManifold(z1, const_cast<StateManifold*>(&sm));
    p.SetParameterBlockConstant(z1);
    const auto s = solveQuiet(p);
    return s.final_cost;
  };
  // The eliminated factors are not quadratic, so the relative mismatch of the cost change is
  // O(|δ|): it must be small and shrink tenfold when δ does.
  const double c0r = reducedCost(x1), c0e = eliminatedCost(x1);
  for (int trial = 0; trial < 3; ++trial) {
    TangentVector d;
    d << randomVec(rng, 1e-3), randomVec(rng, 1e-3), randomVec(rng, 1e-3), randomVec(rng, 1e-5), randomVec(rng, 1e-4);
    double rel[2];
    for (int level = 0; level < 2; ++level) {
      double y[kStateSize];
      const TangentVector dl = d * (level == 0 ? 1.0 : 0.1);
      sm.Plus(x1, dl.data(), y);
      const double dr = reducedCost(y) - c0r, de = eliminatedCost(y) - c0e;
      rel[level] = std::abs(dr - de) / std::abs(de);
    }
    EXPECT_LT(rel[0], 1e-2) << "trial " << trial;
    EXPECT_LT(rel[1], 0.2 * rel[0]) << "trial " << trial;
  }
}

}  // namespace
}  // namespace proprio::factors
