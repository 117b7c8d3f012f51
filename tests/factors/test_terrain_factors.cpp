// The terrain-aware factors: every analytic Jacobian against ceres::GradientChecker on random
// points (keyframe and stance block, with and without a robust loss), the force binning of a
// stance, and the foothold factor on a kinematic trajectory with a fixed foot (zero residual to
// 1e-6 at the truth, for a ground stiff enough that the sinkage is negligible).
#include <ceres/gradient_checker.h>
#include <gtest/gtest.h>

#include <random>

#include "factor_test_utils.hpp"
#include "proprio/core/error.hpp"
#include "proprio/core/leg_kinematics.hpp"
#include "proprio/core/robot_loader.hpp"
#include "proprio/factors/terrain_factors.hpp"

namespace proprio::factors {
namespace {

using test::AnalyticTrajectory;
using test::blockRelativeJacobianError;
using test::randomState;
using test::randomVec;

const StateManifold kStateManifold;

/// A stance's force history: a load rising to 500 N and falling over 0.4 s, at 1 kHz.
std::shared_ptr<StanceSinkage> stanceHistory(const legged::ComplianceOptions& law, double bin_s) {
  auto s = std::make_shared<StanceSinkage>(law, bin_s);
  for (int i = 0; i < 400; ++i) s->add(80.0 + 420.0 * std::pow(std::sin(M_PI * i / 400.0), 2), 1e-3);
  return s;
}

TEST(TerrainFactors, StanceSinkageBinsTheForceAtTheLawsStep) {
  legged::ComplianceOptions kv;
  kv.law = legged::ComplianceLaw::kKelvinVoigt;
  StanceSinkage s(kv, 0.01);
  int closed = 0;
  EXPECT_TRUE(s.add(100.0, 0.0));  // the touchdown sample is its own bin
  for (int i = 1; i <= 30; ++i) closed += s.add(100.0 + i, 1e-3) ? 1 : 0;
  EXPECT_EQ(closed, 3);
  ASSERT_EQ(s.size(), 4u);
  EXPECT_DOUBLE_EQ(s.force(1), 100.0 + 5.5);  // mean of 101..110
  EXPECT_DOUBLE_EQ(s.force(3), 100.0 + 25.5);
  // The sinkage follows the law bin by bin from the static sinkage under the first force.
  legged::ComplianceParams th;
  th.log_k = std::log(5000.0);
  th.log_c = std::log(200.0);
  legged::SinkageState d = legged::staticSinkage(100.0, th, kv);
  EXPECT_DOUBLE_EQ(s.at(0, th).d, d.d);
  for (std::size_t b = 1; b < 4; ++b) d = legged::sinkageStep(d, s.force(b), 0.01, th, kv);
  EXPECT_DOUBLE_EQ(s.at(3, th).d, d.d);
  EXPECT_DOUBLE_EQ(s.at(3, th).dd_dlogc, d.dd_dlogc);
}

/// A foothold factor with four samples of a 40 ms interval on the analytic trajectory; the last
/// two with their horizontal sigma widened 2.5 times.
struct FootholdCase {
  static constexpr double kXyScale = 2.5;
  PreintegrationOptions options;
  std::shared_ptr<StanceSinkage> sinkage;
  std::unique_ptr<FootholdFactor> make(const FootholdFactorOptions& fo) const {
    const AnalyticTrajectory traj;
    ImuPreintegration pre(&options, Vec3(0.01, 0.0, -0.01), Vec3(0.05, -0.05, 0.1));
    auto factor = std::make_unique<FootholdFactor>(fo, sinkage, options.g_w, pre.biasGyroLin(), pre.biasAccLin());
    std::mt19937 rng(5);
    std::size_t bin = 5;
    for (int k = 0; k < 40; ++k) {
      const ImuReading m = traj.imu(options.mount, 0.2 + k * 1e-3, options.g_w);
      pre.integrate(m.gyro, m.acc, Vec3::Zero(), 1e-3);
      if (k % 10 == 9)
        factor->addSample(pre.deltaTime(), pre.deltas(), Vec3(0.3, 0.2, -0.6) + randomVec(rng, 0.05),
                          randomVec(rng, 0.005), bin += 7, k >= 20 ? kXyScale : 1.0);
    }
    factor->finalize();
    return factor;
  }
  FootholdCase() {
    options.mount.R_b_imu = rotationFromRollPitchYaw(0.3, 0.2, -1.0);
    options.mount.p_b_imu = Vec3(0.3, 0.0, 0.1);
    sinkage = stanceHistory(legged::ComplianceOptions{}, 0.01);  // Hunt-Crossley, n = 1.5
  }
};

/// A keyframe and a stance block near (or, with `far`, away from) its predicted contact points.
void randomPoint(std::mt19937& rng, bool far, double* xi, double* s) {
  const NavBiasState si = randomState(rng);
  packState(si, xi);
  const double off = far ? 0.3 : 0.02;
  s[0] = si.p_w_b.x() + off * randomVec(rng, 1.0).x();
  s[1] = si.p_w_b.y() + off * randomVec(rng, 1.0).y();
  s[2] = si.p_w_b.z() - 0.6;
  s[3] = std::log(2e4) + 0.5 * randomVec(rng, 1.0).x();
  s[4] = std::log(2e4) + 0.5 * randomVec(rng, 1.0).y();
}

TEST(TerrainFactors, FootholdFactorJacobiansOnRandomPoints) {
  // Central differences in the tangent (the state through its manifold); block-wise relative
  // error. (ceres::GradientChecker's numerical estimate of the log k column differed here from
  // every fixed-step central difference by up to 60 %, while those agreed with each other and
  // with the analytic value for steps from 1e-5 to 0.1: it is not used for this factor.)
  const FootholdCase c;
  FootholdFactorOptions fo;
  fo.loss = RobustLoss::kNone;
  const auto factor = c.make(fo);
  ASSERT_EQ(factor->num_residuals(), 12);
  std::mt19937 rng(7);
  for (int trial = 0; trial < 10; ++trial) {
    double xi[kStateSize], s[kStanceSize];
    randomPoint(rng, trial % 2 == 1, xi, s);
    const int m = factor->num_residuals();
    Eigen::VectorXd r(m);
    RowMajorMatrix Ja(m, kStateSize), Js(m, kStanceSize);
    double* jac[] = {Ja.data(), Js.data()};
    const double* p[] = {xi, s};
    ASSERT_TRUE(factor->Evaluate(p, r.data(), jac));
    RowMajorMatrix P(kStateSize, kTangentSize);
    kStateManifold.PlusJacobian(xi, P.data());
    const RowMajorMatrix Ji = Ja * P;
    const RowMajorMatrix Ni = test::centralDifferenceJacobian(*factor, {xi, s}, 0, &kStateManifold, 1e-6);
    const RowMajorMatrix Ns = test::centralDifferenceJacobian(*factor, {xi, s}, 1, nullptr, 1e-6);
    EXPECT_LT((Ji - Ni).cwiseAbs().maxCoeff(), 1e-6 * Ni.cwiseAbs().maxCoeff()) << "keyframe block, trial " << trial;
    EXPECT_LT((Js - Ns).cwiseAbs().maxCoeff(), 1e-6 * Ns.cwiseAbs().maxCoeff()) << "stance block, trial " << trial;
    // The compliance columns are real: the sinkage depends on theta.
    EXPECT_GT(Js.col(kStanceLogK).norm(), 1e-3);
    EXPECT_GT(Js.col(kStanceLogC).norm(), 1e-4);
  }
}

TEST(TerrainFactors, FootholdFactorWhitensEachSamplesHorizontalAxesWithItsOwnSigma) {
  // Residual = e_k / sigma on z; on x and y e_k / (sigma scale_k): 1 for the first two samples,
  // FootholdCase::kXyScale for the last two.
  const FootholdCase c;
  FootholdFactorOptions fo;
  fo.loss = RobustLoss::kNone;
  fo.sigma_m = 0.02;
  const auto factor = c.make(fo);
  std::mt19937 rng(3);
  double xi[kStateSize], s[kStanceSize];
  randomPoint(rng, false, xi, s);
  Eigen::VectorXd r(12), e(12);
  const double* p[] = {xi, s};
  ASSERT_TRUE(factor->Evaluate(p, r.data(), nullptr));
  factor->evaluateTangent(xi, s, e.data(), nullptr, nullptr);
  for (int k = 0; k < 4; ++k) {
    const double scale = k >= 2 ? FootholdCase::kXyScale : 1.0;
    for (int a = 0; a < 3; ++a) {
      const double sigma = a < 2 ? fo.sigma_m * scale : fo.sigma_m;
      EXPECT_NEAR(r(3 * k + a), e(3 * k + a) / sigma, 1e-12 * std::abs(e(3 * k + a) / sigma) + 1e-15)
          << "sample " << k << " axis " << a;
    }
  }
}

TEST(TerrainFactors, RobustFootholdFactorGradientIsTheRobustCostsGradient) {
  // With a loss, J^T r of the corrected rows is the gradient of 1/2 sum rho(|r_k|^2) (robust.hpp).
  const FootholdCase c;
  FootholdFactorOptions plain, robust;
  plain.loss = RobustLoss::kNone;
  robust.loss = RobustLoss::kCauchy;
  robust.loss_scale = 1.0;
  const auto f_plain = c.make(plain), f_robust = c.make(robust);
  const auto loss = makeLoss(RobustLoss::kCauchy, 1.0);
  const auto cost = [&](const double* xi, const double* s) {
    Eigen::VectorXd r(f_plain->num_residuals());
    const double* p[] = {xi, s};
    f_plain->Evaluate(p, r.data(), nullptr);
    double total = 0.0;
    for (int k = 0; k < r.size(); k += 3) {
      double rho[3];
      loss->Evaluate(r.segment<3>(k).squaredNorm(), rho);
      total += 0.5 * rho[0];
    }
    return total;
  };
  std::mt19937 rng(11);
  for (int trial = 0; trial < 6; ++trial) {
    double xi[kStateSize], s[kStanceSize];
    randomPoint(rng, true, xi, s);
    const int m = f_robust->num_residuals();
    Eigen::VectorXd r(m);
    RowMajorMatrix Ji(m, kStateSize), Js(m, kStanceSize);
    double* jac[] = {Ji.data(), Js.data()};
    const double* p[] = {xi, s};
    ASSERT_TRUE(f_robust->Evaluate(p, r.data(), jac));
    // Tangent gradient of the state block: Ji (ambient) times the PlusJacobian.
    RowMajorMatrix P(kStateSize, kTangentSize);
    kStateManifold.PlusJacobian(xi, P.data());
    const Eigen::VectorXd g_state = (Ji * P).transpose() * r;
    const Eigen::VectorXd g_stance = Js.transpose() * r;
    const double h = 1e-6;
    for (int j = 0; j < kTangentSize; ++j) {
      Eigen::VectorXd d = Eigen::VectorXd::Zero(kTangentSize);
      d[j] = h;
      double xp[kStateSize], xm[kStateSize];
      kStateManifold.Plus(xi, d.data(), xp);
      d[j] = -h;
      kStateManifold.Plus(xi, d.data(), xm);
      const double num = (cost(xp, s) - cost(xm, s)) / (2 * h);
      EXPECT_NEAR(g_state[j], num, 1e-6 * (1.0 + std::abs(num))) << "state tangent " << j;
    }
    for (int j = 0; j < kStanceSize; ++j) {
      double sp[kStanceSize], sm[kStanceSize];
      std::copy(s, s + kStanceSize, sp);
      std::copy(s, s + kStanceSize, sm);
      sp[j] += h;
      sm[j] -= h;
      const double num = (cost(xi, sp) - cost(xi, sm)) / (2 * h);
      EXPECT_NEAR(g_stance[j], num, 1e-6 * (1.0 + std::abs(num))) << "stance " << j;
    }
  }
}

TEST(TerrainFactors, StanceFactorsJacobians) {
  std::mt19937 rng(3);
  // Without their robust loss (with it, J^T r is the robust cost's gradient: robust.hpp, checked on
  // the foothold factor above).
  const StanceWalkFactor walk(0.2, 0.3, RobustLoss::kNone, 2.0);
  const TerrainHeightFactor height(0.01, RobustLoss::kNone, 2.0);
  const TerrainHeightFactor height_plain(0.02, RobustLoss::kNone, 2.0);
  std::array<double, kStanceSize> mean{0.1, 0.2, -0.6, 9.0, 8.0}, sigma{0.0, 0.0, 0.02, 1.0, 0.0};
  const StanceValuePrior prior(mean, sigma, RobustLoss::kNone, 2.0);
  EXPECT_EQ(prior.num_residuals(), 2);
  for (int trial = 0; trial < 10; ++trial) {
    double a[kStanceSize], b[kStanceSize];
    for (int i = 0; i < kStanceSize; ++i) {
      a[i] = mean[static_cast<std::size_t>(i)] + 0.1 * randomVec(rng, 1.0).x();
      b[i] = a[i] + 0.05 * randomVec(rng, 1.0).y();
    }
    for (const ceres::CostFunction* f : std::initializer_list<const ceres::CostFunction*>{&walk, &height, &height_plain}) {
      const ceres::GradientChecker checker(f, static_cast<const std::vector<const ceres::Manifold*>*>(nullptr), ceres::NumericDiffOptions{});
      const double* params[] = {a, b};
      ceres::GradientChecker::ProbeResults res;
      checker.Probe(params, 1e-6, &res);
      EXPECT_LT(blockRelativeJacobianError(res), 1e-7) << res.error_log;
    }
    const ceres::GradientChecker checker(&prior, static_cast<const std::vector<const ceres::Manifold*>*>(nullptr), ceres::NumericDiffOptions{});
    const double* params[] = {a};
    ceres::GradientChecker::ProbeResults res;
    checker.Probe(params, 1e-6, &res);
    EXPECT_LT(blockRelativeJacobianError(res), 1e-7) << res.error_log;
  }
  // The height factor's residual: (z_b - z_a) / sigma.
  double a[kStanceSize] = {0, 0, 0.10, 0, 0}, b[kStanceSize] = {0, 0, 0.13, 0, 0};
  const double* params[] = {a, b};
  double r = 0.0;
  ASSERT_TRUE(height_plain.Evaluate(params, &r, nullptr));
  EXPECT_NEAR(r, 1.5, 1e-12);
}

TEST(TerrainFactors, FootholdFactorIsZeroOnAKinematicTrajectoryWithAFixedFoot) {
  // The base moves on the analytic trajectory; the foot stays at a fixed world point; the joint
  // angles are whatever puts it there (here: the foot's base-frame position directly, which is
  // all the factor reads). The ground is stiff (k = 1e12): the sinkage is below 1e-7 m.
  PreintegrationOptions options;
  options.mount.R_b_imu = rotationFromRollPitchYaw(0.1, -0.2, 0.4);
  options.mount.p_b_imu = Vec3(0.3, 0.0, 0.1);
  const AnalyticTrajectory traj;
  const double t0 = 0.3;
  ImuPreintegration pre(&options);
  legged::ComplianceOptions kv;
  kv.law = legged::ComplianceLaw::kKelvinVoigt;
  auto sinkage = std::make_shared<StanceSinkage>(kv, 1e-3);
  sinkage->add(300.0, 0.0);
  FootholdFactor factor(FootholdFactorOptions{}, sinkage, options.g_w, Vec3::Zero(), Vec3::Zero());
  const Vec3 foot_w(0.7, -0.2, 0.01);
  for (int k = 1; k <= 2000; ++k) {
    // 20 kHz readings at the midpoints of their intervals: the preintegration's sample-and-hold
    // scheme is first order in the step (its error over the 0.1 s is 1e-5 m at 1 kHz).
    const double t = t0 + k * 5e-5;
    const ImuReading m = traj.imu(options.mount, t - 2.5e-5, options.g_w);
    pre.integrate(m.gyro, m.acc, Vec3::Zero(), 5e-5);
    sinkage->add(300.0, 5e-5);
    if (k % 200 == 0) {
      const Vec3 p_b_foot = traj.R(t).transpose() * (foot_w - traj.p(t));
      factor.addSample(pre.deltaTime(), pre.deltas(), p_b_foot, Vec3::Zero(), sinkage->size() - 1);
    }
  }
  factor.finalize();
  NavBiasState x0;
  x0.R_w_b = traj.R(t0);
  x0.p_w_b = traj.p(t0);
  x0.v_w_b = traj.v(t0);
  double xi[kStateSize];
  packState(x0, xi);
  double s[kStanceSize] = {foot_w.x(), foot_w.y(), foot_w.z(), std::log(1e12), std::log(1e3)};
  std::vector<double> e(static_cast<std::size_t>(factor.num_residuals()));
  factor.evaluateTangent(xi, s, e.data(), nullptr, nullptr);
  double worst = 0.0;
  for (double v : e) worst = std::max(worst, std::abs(v));
  EXPECT_LT(worst, 1e-6) << "largest contact-point error [m]";
  // A foothold 1 cm higher shows as exactly that.
  s[2] += 0.01;
  factor.evaluateTangent(xi, s, e.data(), nullptr, nullptr);
  EXPECT_NEAR(e[2], -0.01, 1e-6);
}

}  // namespace
}  // namespace proprio::factors
