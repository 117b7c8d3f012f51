// Every analytic Jacobian of the factors against ceres::GradientChecker (numerical central
// differences in the ambient space, compared in the tangent through the manifolds) on random
// points; the robust leg factor against the numerical gradient of its robust cost.
#include <ceres/gradient_checker.h>
#include <gtest/gtest.h>

#include <random>
#include <tuple>

#include "factor_test_utils.hpp"
#include "proprio/core/error.hpp"
#include "proprio/factors/imu_factor.hpp"
#include "proprio/factors/leg_odometry_factor.hpp"
#include "proprio/factors/priors.hpp"
#include "proprio/factors/split_state.hpp"

namespace proprio::factors {
namespace {

using test::AnalyticTrajectory;
using test::randomState;
using test::randomVec;

const StateManifold kStateManifold;

void expectJacobiansCorrect(const ceres::CostFunction& cost, std::vector<const double*> params, double precision) {
  std::vector<const ceres::Manifold*> manifolds(params.size(), &kStateManifold);
  ceres::NumericDiffOptions nd;
  const ceres::GradientChecker checker(&cost, &manifolds, nd);
  ceres::GradientChecker::ProbeResults results;
  const bool ok = checker.Probe(params.data(), precision, &results);
  EXPECT_TRUE(ok) << results.error_log;
  EXPECT_TRUE(results.return_value);
  // The tangent Jacobians are not trivially zero.
  for (const auto& J : results.local_jacobians) EXPECT_GT(J.norm(), 1e-6);
}

struct Fixture {
  PreintegrationOptions options;
  ImuPreintegration pre{&options};
  Fixture() {
    options.mount.R_b_imu = rotationFromRollPitchYaw(0.3, 0.2, -1.0);
    options.mount.p_b_imu = Vec3(0.3, 0.0, 0.1);
    pre.reset(Vec3(0.01, 0.0, -0.01), Vec3(0.05, -0.05, 0.1));
    const AnalyticTrajectory traj;
    for (int k = 0; k < 50; ++k) {
      const ImuReading m = traj.imu(options.mount, 0.2 + k * 1e-3, options.g_w);
      pre.integrate(m.gyro, m.acc, Vec3::Zero(), 1e-3);
    }
  }
};

TEST(FactorJacobians, ImuFactorOnRandomPoints) {
  Fixture f;
  const ImuFactor factor(&f.pre);
  std::mt19937 rng(31);
  for (int trial = 0; trial < 20; ++trial) {
    // State j: the prediction perturbed by small (even trials) or large (odd trials) errors,
    // keeping |r_R| well below π where Log is not differentiable.
    NavBiasState si = randomState(rng), sj = randomState(rng);
    const double s = trial % 2 == 0 ? 0.01 : 0.5;
    const PredictedState p = f.pre.predict(si.R_w_b, si.p_w_b, si.v_w_b, si.b_g, si.b_a);
    sj.R_w_b = p.R_w_b * expSO3(randomVec(rng, s));
    sj.p_w_b = p.p_w_b + randomVec(rng, 10 * s);
    sj.v_w_b = p.v_w_b + randomVec(rng, 10 * s);
    double xi[kStateSize], xj[kStateSize];
    packState(si, xi);
    packState(sj, xj);
    SCOPED_TRACE(trial);
    expectJacobiansCorrect(factor, {xi, xj}, 1e-5);
  }
}

TEST(FactorJacobians, ImuFactorResidualIsZeroOnTheTruth) {
  Fixture f;
  const ImuFactor factor(&f.pre);
  const AnalyticTrajectory traj;
  NavBiasState si, sj;
  si.R_w_b = traj.R(0.2);
  si.p_w_b = traj.p(0.2);
  si.v_w_b = traj.v(0.2);
  si.b_g = f.pre.biasGyroLin();
  si.b_a = f.pre.biasAccLin();
  sj = si;
  // Readings were ideal, so the bias-free deltas describe the motion: use zero bias in a fresh
  // preintegration and check the prediction residual is small (Euler error only).
  ImuPreintegration pre0(&f.options);
  for (int k = 0; k < 50; ++k) {
    const ImuReading m = traj.imu(f.options.mount, 0.2 + (k + 0.5) * 1e-3, f.options.g_w);
    pre0.integrate(m.gyro, m.acc, Vec3::Zero(), 1e-3);
  }
  const ImuFactor f0(&pre0);
  si.b_g.setZero();
  si.b_a.setZero();
  sj.b_g.setZero();
  sj.b_a.setZero();
  sj.R_w_b = traj.R(0.25);
  sj.p_w_b = traj.p(0.25);
  sj.v_w_b = traj.v(0.25);
  double xi[kStateSize], xj[kStateSize];
  packState(si, xi);
  packState(sj, xj);
  Eigen::Matrix<double, 15, 1> r;
  f0.evaluateTangent(xi, xj, &r, nullptr, nullptr);
  EXPECT_LT(r.segment<3>(0).norm(), 1e-12);  // constant rate: exact
  // Sample-and-hold error bound for v and p (test_preintegration.cpp): ½ |ω| dt |f|max T.
  const double bound = 0.5 * traj.omega_b.norm() * 1e-3 * 12.0 * 0.05;
  EXPECT_LT(r.segment<3>(3).norm(), bound);
  EXPECT_LT(r.segment<3>(6).norm(), bound * 0.05);
  EXPECT_LT(r.segment<6>(9).norm(), 1e-15);
}

// Memoised evaluations (evaluation_cache.hpp) equal fresh ones, and refresh() drops the memo.
TEST(FactorJacobians, ImuFactorMemoIsExact) {
  Fixture f;
  ImuFactor factor(&f.pre);
  std::mt19937 rng(39);
  double x1[kStateSize], x2[kStateSize], x3[kStateSize];
  packState(randomState(rng), x1);
  packState(randomState(rng), x2);
  packState(randomState(rng), x3);
  auto eval = [](const ImuFactor& c, const double* xi, const double* xj, bool with_jacobian) {
    Eigen::VectorXd r(15);
    RowMajorMatrix Ji = RowMajorMatrix::Zero(15, kStateSize), Jj = RowMajorMatrix::Zero(15, kStateSize);
    double* jac[] = {Ji.data(), Jj.data()};
    const double* p[] = {xi, xj};
    EXPECT_TRUE(c.Evaluate(p, r.data(), with_jacobian ? jac : nullptr));
    return std::make_tuple(r, Ji, Jj);
  };
  const auto a = eval(factor, x1, x2, false);
  const auto b = eval(factor, x1, x2, true);
  const auto c = eval(factor, x1, x3, true);  // one block changed
  const auto b_again = eval(factor, x1, x2, true);
  const ImuFactor fresh(&f.pre);
  EXPECT_EQ(std::get<0>(a), std::get<0>(b));
  EXPECT_EQ(b, eval(fresh, x1, x2, true));
  EXPECT_EQ(c, eval(fresh, x1, x3, true));
  EXPECT_EQ(b_again, b);
  // Re-integration about another bias changes the deltas; refresh() must drop the memo.
  f.pre.reintegrate(f.pre.biasGyroLin() + Vec3(0.01, 0.0, 0.0), f.pre.biasAccLin());
  factor.refresh();
  const ImuFactor fresh2(&f.pre);
  EXPECT_NE(std::get<0>(eval(factor, x1, x2, true)), std::get<0>(b));
  EXPECT_EQ(eval(factor, x1, x2, true), eval(fresh2, x1, x2, true));
}

TEST(FactorJacobians, BiasRandomWalkFactor) {
  ImuNoise noise;
  const BiasRandomWalkFactor factor(noise, 0.05);
  std::mt19937 rng(32);
  for (int trial = 0; trial < 5; ++trial) {
    double xi[kStateSize], xj[kStateSize];
    packState(randomState(rng), xi);
    packState(randomState(rng), xj);
    std::vector<const ceres::Manifold*> manifolds(2, &kStateManifold);
    const ceres::GradientChecker checker(&factor, &manifolds, ceres::NumericDiffOptions{});
    ceres::GradientChecker::ProbeResults results;
    const double* params[] = {xi, xj};
    EXPECT_TRUE(checker.Probe(params, 1e-6, &results)) << results.error_log;
  }
}

TEST(FactorJacobians, StateAndPartialPriors) {
  std::mt19937 rng(33);
  for (int trial = 0; trial < 10; ++trial) {
    const NavBiasState x0 = randomState(rng);
    StatePriorSigmas s;
    s.theta = Vec3(0.1, 0.1, 0.2);
    s.p = Vec3::Constant(0.5);
    s.v = Vec3::Constant(0.3);
    s.b_g = Vec3::Constant(0.01);
    s.b_a = Vec3::Constant(0.1);
    const auto full = makeStatePrior(&kStateManifold, x0, s);
    const auto pose = makePosePrior(&kStateManifold, x0, Vec3::Constant(0.1), Vec3::Constant(0.2));
    Eigen::Matrix<double, 15, 15> C = Eigen::Matrix<double, 15, 15>::Random();
    C = C * C.transpose() + Eigen::Matrix<double, 15, 15>::Identity();
    const auto dense = makeStatePrior(&kStateManifold, x0, C);
    EXPECT_EQ(pose->num_residuals(), 6);
    double x[kStateSize], x0b[kStateSize];
    packState(x0, x0b);
    TangentVector d;  // |δθ| < π by a margin (Log is not differentiable at π)
    d << randomVec(rng, 0.6), randomVec(rng, 1.0), randomVec(rng, 1.0), randomVec(rng, 0.01), randomVec(rng, 0.1);
    kStateManifold.Plus(x0b, d.data(), x);
    expectJacobiansCorrect(*full, {x}, 1e-6);
    expectJacobiansCorrect(*dense, {x}, 1e-6);
    // Zero at the prior mean.
    Eigen::VectorXd r(15);
    const double* p[] = {x0b};
    full->Evaluate(p, r.data(), nullptr);
    EXPECT_LT(r.norm(), 1e-12);
  }
  EXPECT_THROW(makeStatePrior(&kStateManifold, NavBiasState{}, StatePriorSigmas{}), InputError);
}

std::unique_ptr<LegVelocityFactor> legFactor(const Fixture& f, const LegOdometryFactorOptions& lo, std::mt19937& rng) {
  auto factor = std::make_unique<LegVelocityFactor>(lo, f.options.g_w, f.pre.biasGyroLin(), f.pre.biasAccLin());
  // Samples along the interval: deltas of partial preintegrations.
  ImuPreintegration partial(&f.options, f.pre.biasGyroLin(), f.pre.biasAccLin());
  const auto& readings = f.pre.readings();
  for (std::size_t k = 0; k < readings.size(); ++k) {
    if (k % 10 == 3)
      factor->addSample(partial.deltaTime(), partial.deltas(), randomVec(rng, 0.5), 0.2 + 0.08 * static_cast<double>(k % 10));
    partial.integrate(readings[k].gyro, readings[k].acc, readings[k].domega_b, readings[k].dt);
  }
  return factor;
}

std::unique_ptr<LegVelocityFactor> legFactor(const Fixture& f, RobustLoss loss, std::mt19937& rng) {
  LegOdometryFactorOptions lo;
  lo.loss = loss;
  lo.loss_scale = 1.0;
  return legFactor(f, lo, rng);
}

// The per-sample form (3 N rows) as a Ceres cost function, for GradientChecker.
class PerSampleLegCost final : public ceres::CostFunction {
 public:
  explicit PerSampleLegCost(const LegVelocityFactor* f) : f_(f) {
    mutable_parameter_block_sizes()->push_back(kStateSize);
    set_num_residuals(3 * static_cast<int>(f->numSamples()));
  }
  bool Evaluate(double const* const* parameters, double* residuals, double** jacobians) const override {
    if (jacobians == nullptr || jacobians[0] == nullptr) {
      f_->evaluateSamples(parameters[0], residuals, nullptr);
      return true;
    }
    RowMajorMatrix Jt(num_residuals(), kTangentSize);
    f_->evaluateSamples(parameters[0], residuals, Jt.data());
    kStateManifold.liftJacobian(parameters[0], Jt.data(), num_residuals(), jacobians[0]);
    return true;
  }

 private:
  const LegVelocityFactor* f_;
};

/// Residual and tangent Jacobian of a one-block cost function at x.
void evaluateTangent(const ceres::CostFunction& cost, const double* x, Eigen::VectorXd& r, RowMajorMatrix& Jt) {
  const int m = cost.num_residuals();
  r.resize(m);
  RowMajorMatrix Ja(m, kStateSize), P(kStateSize, kTangentSize);
  double* jac[] = {Ja.data()};
  const double* p[] = {x};
  ASSERT_TRUE(cost.Evaluate(p, r.data(), jac));
  kStateManifold.PlusJacobian(x, P.data());
  Jt = Ja * P;
}

TEST(FactorJacobians, LegVelocityFactorWithoutLoss) {
  Fixture f;
  std::mt19937 rng(34);
  const auto factor = legFactor(f, RobustLoss::kNone, rng);
  EXPECT_EQ(factor->numSamples(), 5u);
  EXPECT_EQ(factor->num_residuals(), LegVelocityFactor::kCompressedResiduals);
  const PerSampleLegCost per_sample(factor.get());
  EXPECT_EQ(per_sample.num_residuals(), 15);
  for (int trial = 0; trial < 20; ++trial) {
    NavBiasState s = randomState(rng);
    s.b_g = f.pre.biasGyroLin() + randomVec(rng, 0.01);
    double x[kStateSize];
    packState(s, x);
    expectJacobiansCorrect(per_sample, {x}, 1e-5);
  }
}

// The compressed rows have the cost, gradient and Gauss-Newton matrix of the per-sample rows
// (leg_odometry_factor.hpp), with and without a robust loss, and also when the samples do not
// observe every direction (one sample: rank 3 of 12).
TEST(FactorJacobians, LegVelocityCompressionKeepsCostGradientAndGaussNewtonMatrix) {
  Fixture f;
  for (RobustLoss loss : {RobustLoss::kNone, RobustLoss::kHuber, RobustLoss::kCauchy}) {
    for (bool one_sample : {false, true}) {
      for (bool isotropic : {true, false}) {  // the two ways Evaluate accumulates the Gram matrix
        std::mt19937 rng(37);
        std::unique_ptr<LegVelocityFactor> factor;
        LegOdometryFactorOptions lo;
        lo.loss = loss;
        lo.loss_scale = 1.0;
        if (!isotropic) lo.sigma_v = Vec3(0.05, 0.08, 0.12);
        if (one_sample) {
          factor = std::make_unique<LegVelocityFactor>(lo, f.options.g_w, f.pre.biasGyroLin(), f.pre.biasAccLin());
          factor->addSample(f.pre.deltaTime(), f.pre.deltas(), randomVec(rng, 0.5), 0.7);
        } else {
          factor = legFactor(f, lo, rng);
        }
        const PerSampleLegCost per_sample(factor.get());
        for (int trial = 0; trial < 10; ++trial) {
          SCOPED_TRACE(robustLossName(loss) + (one_sample ? " one sample" : " five samples") +
                       (isotropic ? " isotropic" : " anisotropic") + " trial " + std::to_string(trial));
          NavBiasState s = randomState(rng);
          s.b_g = f.pre.biasGyroLin() + randomVec(rng, 0.01);
          double x[kStateSize];
          packState(s, x);
          Eigen::VectorXd e, rc;
          RowMajorMatrix A, Jc;
          evaluateTangent(per_sample, x, e, A);
          evaluateTangent(*factor, x, rc, Jc);
          const Eigen::MatrixXd H = A.transpose() * A, Hc = Jc.transpose() * Jc;
          const Eigen::VectorXd g = A.transpose() * e, gc = Jc.transpose() * rc;
          EXPECT_LT((Hc - H).norm(), 1e-10 * H.norm());
          EXPECT_LT((gc - g).norm(), 1e-12 * std::sqrt(H.norm() * e.squaredNorm()));
          EXPECT_NEAR(rc.squaredNorm(), e.squaredNorm(), 1e-12 * e.squaredNorm());
          EXPECT_EQ(Jc.col(kDP).norm() + Jc.col(kDP + 1).norm() + Jc.col(kDP + 2).norm(), 0.0);
          EXPECT_GT(H.norm(), 1e-3);  // not trivially zero
        }
      }
    }
  }
}

// Memoised evaluations equal fresh ones; changing a sample's weight drops the memo.
TEST(FactorJacobians, LegVelocityFactorMemoIsExact) {
  Fixture f;
  std::mt19937 rng(38);
  const auto factor = legFactor(f, RobustLoss::kCauchy, rng);
  std::mt19937 rng_same(38);
  const auto fresh = legFactor(f, RobustLoss::kCauchy, rng_same);
  double x1[kStateSize], x2[kStateSize];
  packState(randomState(rng), x1);
  packState(randomState(rng), x2);
  auto eval = [](const LegVelocityFactor& c, const double* x, bool with_jacobian) {
    Eigen::VectorXd r(c.num_residuals());
    RowMajorMatrix J = RowMajorMatrix::Zero(c.num_residuals(), kStateSize);
    double* jac[] = {J.data()};
    const double* p[] = {x};
    EXPECT_TRUE(c.Evaluate(p, r.data(), with_jacobian ? jac : nullptr));
    return std::make_pair(r, J);
  };
  const auto a1 = eval(*factor, x1, false);  // residuals only, then the Jacobian at the same point
  const auto b1 = eval(*factor, x1, true);
  const auto a2 = eval(*factor, x2, true);
  const auto b1_again = eval(*factor, x1, true);
  EXPECT_EQ(a1.first, b1.first);
  EXPECT_EQ(b1.first, eval(*fresh, x1, true).first);
  EXPECT_EQ(b1.second, eval(*fresh, x1, true).second);
  EXPECT_EQ(b1_again.first, b1.first);
  EXPECT_EQ(b1_again.second, b1.second);
  EXPECT_EQ(a2.first, eval(*fresh, x2, true).first);
  factor->sample(2).weight *= 0.5;
  fresh->sample(2).weight *= 0.5;
  const auto c1 = eval(*factor, x1, true);
  EXPECT_NE(c1.first, b1.first);
  EXPECT_EQ(c1.first, eval(*fresh, x1, true).first);
}

// With a robust loss the factor returns Ceres' corrected residual and Jacobian (compressed); the
// correct property is Jᵀ r = ∇ ½ Σ ρ(|e_k|²), checked numerically along the tangent.
TEST(FactorJacobians, LegVelocityFactorRobustGradient) {
  Fixture f;
  for (RobustLoss loss : {RobustLoss::kHuber, RobustLoss::kCauchy}) {
    std::mt19937 rng(35);
    const auto factor = legFactor(f, loss, rng);
    const auto plain = legFactor(f, RobustLoss::kNone, rng);
    std::mt19937 rng2(35);
    const auto plain_same = legFactor(f, RobustLoss::kNone, rng2);
    const auto rho = makeLoss(loss, 1.0);
    auto robustCost = [&](const double* x) {
      Eigen::VectorXd e(3 * static_cast<int>(plain_same->numSamples()));
      plain_same->evaluateSamples(x, e.data(), nullptr);
      double c = 0.0;
      for (int k = 0; k < e.size() / 3; ++k) {
        double out[3];
        rho->Evaluate(e.segment<3>(3 * k).squaredNorm(), out);
        c += 0.5 * out[0];
      }
      return c;
    };
    for (int trial = 0; trial < 5; ++trial) {
      double x[kStateSize];
      packState(randomState(rng), x);
      Eigen::VectorXd r(factor->num_residuals());
      RowMajorMatrix Ja(factor->num_residuals(), kStateSize), P(kStateSize, kTangentSize);
      double* jac[] = {Ja.data()};
      const double* p[] = {x};
      factor->Evaluate(p, r.data(), jac);
      kStateManifold.PlusJacobian(x, P.data());
      const Eigen::VectorXd grad = (Ja * P).transpose() * r;
      Eigen::VectorXd num(kTangentSize);
      for (int c = 0; c < kTangentSize; ++c) {
        TangentVector d = TangentVector::Zero();
        double xp[kStateSize], xm[kStateSize];
        const double h = 1e-6;
        d[c] = h;
        kStateManifold.Plus(x, d.data(), xp);
        d[c] = -h;
        kStateManifold.Plus(x, d.data(), xm);
        num[c] = (robustCost(xp) - robustCost(xm)) / (2 * h);
      }
      EXPECT_LT((grad - num).norm(), 1e-5 * (1.0 + num.norm())) << robustLossName(loss);
      // The loss really changes the cost (the residuals are outside the quadratic region).
      Eigen::VectorXd e(plain->num_residuals());
      plain->Evaluate(p, e.data(), nullptr);
      EXPECT_LT(r.squaredNorm(), 0.9 * e.squaredNorm());
    }
  }
}

TEST(FactorJacobians, LegVelocityPredictionMatchesImuPrediction) {
  Fixture f;
  LegOdometryFactorOptions lo;
  lo.loss = RobustLoss::kNone;
  LegVelocityFactor factor(lo, f.options.g_w, f.pre.biasGyroLin(), f.pre.biasAccLin());
  factor.addSample(f.pre.deltaTime(), f.pre.deltas(), Vec3::Zero(), 1.0);
  std::mt19937 rng(36);
  const NavBiasState s = randomState(rng);
  double x[kStateSize];
  packState(s, x);
  const PredictedState p = f.pre.predict(s.R_w_b, s.p_w_b, s.v_w_b, s.b_g, s.b_a);
  EXPECT_LT((factor.predictedVelocity(x, 0) - p.R_w_b.transpose() * p.v_w_b).norm(), 1e-12);
}

// The factors seen through SplitStateCost (each state as a quaternion block with
// QuaternionManifold and a Euclidean block without a manifold, split_state.hpp): Ceres' numerical
// check of the IMU factor on random points, and the leg factor's tangent Jacobian unchanged.
TEST(FactorJacobians, SplitStateBlocks) {
  Fixture f;
  const ImuFactor imu(&f.pre);
  const SplitStateCost split(&imu, {true, true});
  EXPECT_EQ(split.parameter_block_sizes(), (std::vector<int32_t>{4, 12, 4, 12}));
  const QuaternionManifold qm;
  std::vector<const ceres::Manifold*> manifolds{&qm, nullptr, &qm, nullptr};
  const ceres::GradientChecker checker(&split, &manifolds, ceres::NumericDiffOptions{});
  std::mt19937 rng(40);
  for (int trial = 0; trial < 10; ++trial) {
    NavBiasState si = randomState(rng), sj = randomState(rng);
    const PredictedState p = f.pre.predict(si.R_w_b, si.p_w_b, si.v_w_b, si.b_g, si.b_a);
    sj.R_w_b = p.R_w_b * expSO3(randomVec(rng, 0.1));
    sj.p_w_b = p.p_w_b + randomVec(rng, 0.5);
    sj.v_w_b = p.v_w_b + randomVec(rng, 0.5);
    double xi[kStateSize], xj[kStateSize];
    packState(si, xi);
    packState(sj, xj);
    // Ceres evaluates at points whose blocks are not adjacent: copy them apart.
    double qi[4], ei[12], qj[4], ej[12];
    std::copy(xi, xi + 4, qi);
    std::copy(xi + 4, xi + 16, ei);
    std::copy(xj, xj + 4, qj);
    std::copy(xj + 4, xj + 16, ej);
    const double* params[] = {qi, ei, qj, ej};
    ceres::GradientChecker::ProbeResults results;
    EXPECT_TRUE(checker.Probe(params, 1e-5, &results)) << results.error_log;
    // Residuals and tangent Jacobians equal the single-block ones.
    Eigen::VectorXd r1(15), r2(15);
    RowMajorMatrix Ja(15, kStateSize), P(kStateSize, kTangentSize);
    double* jac1[] = {Ja.data(), nullptr};
    const double* p1[] = {xi, xj};
    ASSERT_TRUE(imu.Evaluate(p1, r1.data(), jac1));
    kStateManifold.PlusJacobian(xi, P.data());
    const RowMajorMatrix Jt = Ja * P;
    RowMajorMatrix Jq(15, 4), Je(15, 12), Pq(4, 3);
    double* jac2[] = {Jq.data(), Je.data(), nullptr, nullptr};
    ASSERT_TRUE(split.Evaluate(params, r2.data(), jac2));
    qm.PlusJacobian(qi, Pq.data());
    EXPECT_EQ(r1, r2);
    EXPECT_LT((Jq * Pq - Jt.leftCols<3>()).norm(), 1e-12 * Jt.norm());
    EXPECT_EQ(Je, Jt.rightCols<12>());
  }
  // The compressed leg factor: same rows, same tangent Jacobian.
  const auto leg = legFactor(f, RobustLoss::kCauchy, rng);
  const SplitStateCost split_leg(leg.get(), {true});
  double x[kStateSize];
  packState(randomState(rng), x);
  Eigen::VectorXd r1, r2(LegVelocityFactor::kCompressedResiduals);
  RowMajorMatrix Jt;
  evaluateTangent(*leg, x, r1, Jt);
  RowMajorMatrix Jq(13, 4), Je(13, 12), Pq(4, 3);
  double* jac[] = {Jq.data(), Je.data()};
  const double* p[] = {x, x + 4};
  ASSERT_TRUE(split_leg.Evaluate(p, r2.data(), jac));
  qm.PlusJacobian(x, Pq.data());
  EXPECT_EQ(r1, r2);
  EXPECT_LT((Jq * Pq - Jt.leftCols<3>()).norm(), 1e-12 * Jt.norm());
  EXPECT_EQ(Je, Jt.rightCols<12>());
}

}  // namespace
}  // namespace proprio::factors
