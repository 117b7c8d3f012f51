// Alignment (Umeyama SE(3)/Sim(3), yaw + translation) and time association.
#include <gtest/gtest.h>

#include <random>

#include "eval_cases.hpp"
#include "proprio/eval/alignment.hpp"
#include "proprio/eval/association.hpp"

namespace proprio::eval {
namespace {

Mat3 randomRotation(std::mt19937& rng) {
  std::normal_distribution<double> n(0.0, 1.0);
  Quat q(n(rng), n(rng), n(rng), n(rng));
  return q.normalized().toRotationMatrix();
}

std::vector<Vec3> randomTrajectory(std::mt19937& rng, int n) {
  std::normal_distribution<double> step(0.0, 0.05);
  std::vector<Vec3> p{Vec3::Zero()};
  for (int k = 1; k < n; ++k) p.push_back(p.back() + Vec3(step(rng), step(rng), step(rng)));
  return p;
}

TEST(Alignment, UmeyamaRecoversRandomSE3To1e9) {
  std::mt19937 rng(42);
  std::uniform_real_distribution<double> u(-20.0, 20.0);
  for (int trial = 0; trial < 20; ++trial) {
    const std::vector<Vec3> p_gt = randomTrajectory(rng, 2000);
    const Mat3 R = randomRotation(rng);
    const Vec3 t(u(rng), u(rng), u(rng));
    // The estimate lives in a world frame turned by (R, t): p_gt = R p_est + t.
    std::vector<Vec3> p_est;
    for (const auto& p : p_gt) p_est.push_back(R.transpose() * (p - t));
    const Similarity S = alignUmeyama(p_est, p_gt, false);
    EXPECT_LT((S.R - R).cwiseAbs().maxCoeff(), 1e-9) << "trial " << trial;
    EXPECT_LT((S.t - t).cwiseAbs().maxCoeff(), 1e-9) << "trial " << trial;
    EXPECT_EQ(S.s, 1.0);
    EXPECT_LT(alignedRmse(S, p_est, p_gt), 1e-9);
    EXPECT_NEAR(S.R.determinant(), 1.0, 1e-12);
  }
}

TEST(Alignment, UmeyamaSim3RecoversScale) {
  std::mt19937 rng(7);
  const std::vector<Vec3> p_gt = randomTrajectory(rng, 1000);
  const Mat3 R = randomRotation(rng);
  const Vec3 t(1.0, -2.0, 3.0);
  const double s = 1.37;
  std::vector<Vec3> p_est;
  for (const auto& p : p_gt) p_est.push_back(R.transpose() * (p - t) / s);
  const Similarity S = alignUmeyama(p_est, p_gt, true);
  EXPECT_NEAR(S.s, s, 1e-9);
  EXPECT_LT((S.R - R).cwiseAbs().maxCoeff(), 1e-9);
  EXPECT_LT((S.t - t).cwiseAbs().maxCoeff(), 1e-9);
}

TEST(Alignment, UmeyamaNoiseGivesKnownResidual) {
  // Pure translation offset plus zero-mean noise: the fit leaves the noise (RMSE close to its
  // standard deviation times sqrt(3)).
  std::mt19937 rng(3);
  std::normal_distribution<double> noise(0.0, 0.01);
  const std::vector<Vec3> p_gt = randomTrajectory(rng, 5000);
  std::vector<Vec3> p_est;
  for (const auto& p : p_gt) p_est.push_back(p + Vec3(0.5, 0.0, 0.0) + Vec3(noise(rng), noise(rng), noise(rng)));
  const Similarity S = alignUmeyama(p_est, p_gt, false);
  EXPECT_NEAR(alignedRmse(S, p_est, p_gt), 0.01 * std::sqrt(3.0), 0.0006);
  EXPECT_NEAR(S.t.x(), -0.5, 0.01);
}

TEST(Alignment, YawTranslationRecoversYawAndTranslation) {
  std::mt19937 rng(11);
  const std::vector<Vec3> p_gt = randomTrajectory(rng, 1500);
  const double yaw = 2.5;  // beyond pi/2 on purpose
  const Mat3 R = Eigen::AngleAxisd(yaw, Vec3::UnitZ()).toRotationMatrix();
  const Vec3 t(3.0, 4.0, -1.0);
  std::vector<Vec3> p_est;
  for (const auto& p : p_gt) p_est.push_back(R.transpose() * (p - t));
  const Similarity S = alignYawTranslation(p_est, p_gt);
  EXPECT_NEAR(S.yaw(), yaw, 1e-9);
  EXPECT_LT((S.t - t).cwiseAbs().maxCoeff(), 1e-9);
  EXPECT_LT((S.R - R).cwiseAbs().maxCoeff(), 1e-9);
}

TEST(Alignment, YawTranslationCannotUndoRoll) {
  // A roll of the estimate's world is outside the 4-DoF group: the fit keeps a residual while
  // SE(3) removes it.
  std::mt19937 rng(5);
  const std::vector<Vec3> p_gt = randomTrajectory(rng, 1500);
  const Mat3 R = rotationFromRollPitchYaw(0.1, 0.0, 0.3);
  std::vector<Vec3> p_est;
  for (const auto& p : p_gt) p_est.push_back(R.transpose() * p);
  EXPECT_GT(alignedRmse(alignYawTranslation(p_est, p_gt), p_est, p_gt), 1e-3);
  EXPECT_LT(alignedRmse(alignUmeyama(p_est, p_gt, false), p_est, p_gt), 1e-9);
}

TEST(Alignment, YawFromAttitudeRecoversYaw) {
  std::mt19937 rng(9);
  const std::vector<Vec3> p_gt = randomTrajectory(rng, 500);
  std::vector<Quat> q_gt, q_est;
  std::vector<Vec3> p_est;
  const double yaw = -3.0;  // near the +-pi wrap: a circular mean is needed
  const Mat3 R = Eigen::AngleAxisd(yaw, Vec3::UnitZ()).toRotationMatrix();
  const Vec3 t(0.2, 0.1, 0.0);
  for (std::size_t k = 0; k < p_gt.size(); ++k) {
    const Mat3 R_gt = randomRotation(rng);
    q_gt.emplace_back(R_gt);
    q_est.emplace_back(R.transpose() * R_gt);
    p_est.push_back(R.transpose() * (p_gt[k] - t));
  }
  const Similarity S = alignYawTranslationFromAttitude(p_est, q_est, p_gt, q_gt);
  EXPECT_NEAR(S.yaw(), yaw, 1e-9);
  EXPECT_LT((S.t - t).cwiseAbs().maxCoeff(), 1e-9);
}

TEST(Alignment, RejectsMismatchedSizes) {
  EXPECT_THROW(alignUmeyama({Vec3::Zero()}, {}, false), std::invalid_argument);
  EXPECT_THROW(alignYawTranslation({}, {}), std::invalid_argument);
}

TEST(Association, InterpolatesLinearlyAndSlerpsAttitude) {
  // Estimate: linear position and velocity, constant-rate rotation about a fixed axis; both are
  // reproduced exactly by linear interpolation and slerp at stamps between estimate samples.
  const Vec3 axis = Vec3(0.3, -0.5, 0.8).normalized();
  auto p = [](double t) { return Vec3(1.0 + 0.5 * t, -0.2 * t, 0.6 + 0.01 * t); };
  auto v = [](double t) { return Vec3(0.5 + 0.1 * t, -0.2, 0.01); };
  auto q = [&](double t) { return Quat(Eigen::AngleAxisd(0.4 * t, axis)); };
  data::Trajectory est;
  for (int k = 0; k <= 2000; ++k) {
    const double t = 0.001 * k;
    est.t.push_back(t);
    est.p_w_b.push_back(p(t));
    est.v_w_b.push_back(v(t));
    est.q_w_b.push_back(q(t));
  }
  data::GroundTruthStream gt;
  for (int k = 0; k < 600; ++k) {  // 250 Hz, offset 1.3 ms; the last stamps fall after the estimate
    const double t = 0.0013 + 0.004 * k;
    gt.t.push_back(t);
    gt.p_w_b.push_back(Vec3::Zero());
    gt.q_w_b.push_back(Quat::Identity());
  }
  const AssociatedTrajectory a = associate(gt, est, 0.05);
  ASSERT_GT(a.size(), 400u);
  EXPECT_EQ(a.size() + a.skipped_outside, gt.size());
  EXPECT_EQ(a.skipped_outside, 600u - 500u);  // 0.0013 + 0.004 k <= 2.0 for k <= 499
  double max_p = 0.0, max_v = 0.0, max_q = 0.0;
  for (std::size_t i = 0; i < a.size(); ++i) {
    max_p = std::max(max_p, (a.p_est[i] - p(a.t[i])).norm());
    max_v = std::max(max_v, (a.v_est[i] - v(a.t[i])).norm());
    max_q = std::max(max_q, rotationAngleBetween(a.q_est[i].toRotationMatrix(), q(a.t[i]).toRotationMatrix()));
  }
  EXPECT_LT(max_p, 1e-12);
  EXPECT_LT(max_v, 1e-12);
  EXPECT_LT(max_q, 1e-12);
  EXPECT_FALSE(a.gt_velocity_from_file);
}

TEST(Association, SkipsStampsInsideEstimateGaps) {
  data::Trajectory est;
  for (int k = 0; k <= 1000; ++k) {
    if (k > 400 && k < 600) continue;  // a 0.2 s hole
    est.t.push_back(0.001 * k);
    est.p_w_b.push_back(Vec3::Zero());
    est.v_w_b.push_back(Vec3::Zero());
    est.q_w_b.push_back(Quat::Identity());
  }
  data::GroundTruthStream gt;
  for (int k = 0; k <= 250; ++k) {
    gt.t.push_back(0.001 * (4 * k));  // the same doubles as the estimate stamps
    gt.p_w_b.push_back(Vec3::Zero());
    gt.q_w_b.push_back(Quat::Identity());
  }
  const AssociatedTrajectory a = associate(gt, est, 0.05);
  // Stamps strictly inside (0.4, 0.6): 0.404 ... 0.596 = 49 stamps.
  EXPECT_EQ(a.skipped_in_gap, 49u);
  EXPECT_EQ(a.size(), 251u - 49u);
}

TEST(Association, CentralDifferenceVelocityWhenFileHasNone) {
  data::GroundTruthStream gt;
  for (int k = 0; k < 100; ++k) {
    const double t = 0.004 * k;
    gt.t.push_back(t);
    gt.p_w_b.push_back(Vec3(2.0 * t, -t, 0.5 * t));
    gt.q_w_b.push_back(Quat::Identity());
  }
  for (const auto& v : groundTruthVelocity(gt)) EXPECT_LT((v - Vec3(2.0, -1.0, 0.5)).norm(), 1e-9);
}

}  // namespace
}  // namespace proprio::eval
