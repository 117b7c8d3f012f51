// Tests of the HyQ simulator: what the data must show (issue 3, items 1-5), determinism, options.
// Every run uses a fixed seed; the logs are simulated once per binary and shared.
#include <gtest/gtest.h>

#include <algorithm>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <map>
#include <numeric>
#include <unistd.h>

#include "proprio/core/error.hpp"
#include "proprio/core/imu.hpp"
#include "proprio/core/leg_kinematics.hpp"
#include "proprio/datasets/io.hpp"
#include "proprio/legged/contact.hpp"
#include "sim_metrics.hpp"
#include "sim_test_utils.hpp"

namespace proprio::sim {
namespace {

using test::expectSeedDeterminism;

constexpr double kSettleEnd = 3.0;  // ignore the first seconds (settling, first steps) [s]

SimOptions defaultMotion(Terrain terrain, double duration, bool noise) {
  SimOptions o;
  o.terrain = terrain;
  o.duration_s = duration;
  o.seed = 7;
  o.sensor_noise = noise;
  return o;
}

// Simulated once per binary: seeded runs of the default motion (trot in place).
const SimResult& run(Terrain terrain, bool noise) {
  static std::map<std::pair<int, bool>, SimResult> cache;
  const auto key = std::make_pair(static_cast<int>(terrain), noise);
  auto it = cache.find(key);
  if (it == cache.end()) it = cache.emplace(key, simulate(defaultMotion(terrain, noise ? 40.0 : 16.0, noise))).first;
  return it->second;
}

double median(std::vector<double> v) {
  std::sort(v.begin(), v.end());
  return v[v.size() / 2];
}

std::vector<double> accZ(const SimResult& r) {
  std::vector<double> az;
  for (std::size_t k = 0; k < r.dataset.imu.size(); ++k)
    if (r.dataset.imu.t[k] >= kSettleEnd) az.push_back(r.dataset.imu.acc[k].z());
  return az;
}

// Mean length [s] of the phases in which acc_z stays on one side of its mean.
double meanSignPhase(const std::vector<double>& a) {
  const double mean = std::accumulate(a.begin(), a.end(), 0.0) / static_cast<double>(a.size());
  int changes = 0;
  for (std::size_t k = 1; k < a.size(); ++k)
    if ((a[k] > mean) != (a[k - 1] > mean)) ++changes;
  return static_cast<double>(a.size()) * 1e-3 / std::max(1, changes);
}

// ---------------------------------------------------------------------------------------------
// 1. Touchdown spikes and vibration on rigid ground; none of it on foam.
// ---------------------------------------------------------------------------------------------
TEST(SimPhysics, AccZEnergyAbove20HzRigidAtLeastFiveTimesSoft) {
  const double rigid = test::powerAbove(accZ(run(Terrain::kRigid, true)), 1000.0, 20.0);
  const double soft = test::powerAbove(accZ(run(Terrain::kSoft, true)), 1000.0, 20.0);
  RecordProperty("rigid_power_above_20hz", std::to_string(rigid));
  RecordProperty("soft_power_above_20hz", std::to_string(soft));
  std::printf("acc_z power above 20 Hz: rigid %.3f, soft %.3f (m/s^2)^2, ratio %.1f\n", rigid, soft, rigid / soft);
  EXPECT_GE(rigid, 5.0 * soft);
  // The rigid log must really contain vibration, not just be the smaller of two noise floors:
  // KVH white noise alone gives (1.2e-3)^2 * 1000 * (480/500) ~ 1.4e-3 (m/s^2)^2 above 20 Hz.
  EXPECT_GT(rigid, 0.5);
}

TEST(SimPhysics, AccZHasTouchdownSpikesOnRigidAndLongerPhasesOnSoft) {
  const std::vector<double> rigid = accZ(run(Terrain::kRigid, true));
  const std::vector<double> soft = accZ(run(Terrain::kSoft, true));
  auto peak = [](const std::vector<double>& a) {
    const double m = std::accumulate(a.begin(), a.end(), 0.0) / static_cast<double>(a.size());
    double p = 0.0;
    for (double x : a) p = std::max(p, std::abs(x - m));
    return p;
  };
  std::printf("acc_z peak deviation: rigid %.2f, soft %.2f m/s^2; mean sign phase rigid %.4f s, soft %.4f s\n",
              peak(rigid), peak(soft), meanSignPhase(rigid), meanSignPhase(soft));
  EXPECT_GT(peak(rigid), 2.0 * peak(soft));
  EXPECT_GT(meanSignPhase(soft), 3.0 * meanSignPhase(rigid));
}

// ---------------------------------------------------------------------------------------------
// 2. GRF loading and unloading: 10 % -> 90 % of each stance's quasi-static vertical force
//    (test::riseFall: 10 ms centred moving average, reference = median over the middle half of
//    the stance, loading = the final 10 -> 90 % transit after touchdown, unloading = the final
//    90 -> 10 % transit before lift-off), median over the stances; stances whose window leaves
//    the log are skipped. Issue 3: soft >= 2x rigid for both.
// ---------------------------------------------------------------------------------------------
TEST(SimPhysics, GrfLoadingAndUnloadingOnSoftAtLeastTwiceRigid) {
  auto times = [](const SimResult& r, std::vector<double>& rise, std::vector<double>& fall) {
    std::size_t n = 0;
    for (const auto& s : test::stances(r.truth, kSettleEnd)) {
      ++n;
      const auto rf = test::riseFall(r.truth, s, 60);
      if (!rf.valid) continue;
      rise.push_back(rf.rise);
      fall.push_back(rf.fall);
    }
    return n;
  };
  std::vector<double> rr, rf, sr, sf;
  const std::size_t n_rigid = times(run(Terrain::kRigid, true), rr, rf);
  const std::size_t n_soft = times(run(Terrain::kSoft, true), sr, sf);
  std::printf("GRF 10->90 %% loading median: rigid %.3f s, soft %.3f s (ratio %.1f); unloading: rigid %.3f s, soft %.3f s "
              "(ratio %.1f); %zu/%zu and %zu/%zu stances measured\n",
              median(rr), median(sr), median(sr) / median(rr), median(rf), median(sf), median(sf) / median(rf), rr.size(),
              n_rigid, sr.size(), n_soft);
  // Nearly every complete stance must be measurable (a transit not found is not quietly dropped).
  ASSERT_GE(rr.size(), 100u);
  ASSERT_GE(sr.size(), 100u);
  EXPECT_GE(rr.size() + 2, n_rigid);
  EXPECT_GE(sr.size() + 2, n_soft);
  // The rigid times are real transits, not the sample period (the impact spike is averaged out).
  EXPECT_GT(median(rr), 0.010);
  EXPECT_GT(median(rf), 0.010);
  EXPECT_GE(median(sr), 2.0 * median(rr));
  EXPECT_GE(median(sf), 2.0 * median(rf));
}

// ---------------------------------------------------------------------------------------------
// 3. Stance feet move in the world on foam and hardly on rigid ground.
// ---------------------------------------------------------------------------------------------
TEST(SimPhysics, StanceFootSpeedSoftVersusRigid) {
  auto rms = [](const SimResult& r) {
    double sum = 0.0;
    std::size_t n = 0;
    for (const auto& s : test::stances(r.truth, kSettleEnd)) {
      const double v = test::stanceFootRmsSpeed(r.truth, s);
      sum += v * v;
      ++n;
    }
    return std::sqrt(sum / static_cast<double>(n));
  };
  const double rigid = rms(run(Terrain::kRigid, true));
  const double soft = rms(run(Terrain::kSoft, true));
  std::printf("stance-foot RMS speed (middle half of each stance): rigid %.5f m/s, soft %.4f m/s, ratio %.0f\n", rigid,
              soft, soft / rigid);
  EXPECT_GE(soft, 0.02);
  EXPECT_LE(rigid, 0.005);
  EXPECT_GE(soft, 20.0 * rigid);
}

// ---------------------------------------------------------------------------------------------
// 4. A force threshold at the filter's default epsilon chatters on foam, rarely on rigid ground.
// ---------------------------------------------------------------------------------------------
// Asserted at legged::ContactOptions{}.epsilon_fraction (0.35 of the static load per leg); the
// paper-style 0.2 is printed for comparison (it lies inside the swinging leg's apparent force).
TEST(SimPhysics, ForceThresholdChattersOnSoftOnly) {
  auto fraction = [](const SimResult& r, double fraction_of_static_load) {
    const std::vector<std::vector<double>> F = test::forceFromTorques(r);
    const double eps = fraction_of_static_load * r.dataset.robot->totalMass() * kStandardGravity /
                       static_cast<double>(r.dataset.robot->numLegs());
    int chattering = 0, n = 0;
    for (const auto& s : test::stances(r.truth, kSettleEnd)) {
      // A clean stance switches on once and off once in the widened window.
      if (test::thresholdToggles(F[static_cast<std::size_t>(s.leg)], s, 40, eps) > 2) ++chattering;
      ++n;
    }
    return static_cast<double>(chattering) / n;
  };
  const double eps_filter = legged::ContactOptions{}.epsilon_fraction;
  const double rigid = fraction(run(Terrain::kRigid, true), eps_filter);
  const double soft = fraction(run(Terrain::kSoft, true), eps_filter);
  std::printf("stances with more than one toggle per edge at the filter default %.2f of the static load: rigid %.1f %%, "
              "soft %.1f %%; at 0.2 (not asserted): rigid %.1f %%, soft %.1f %%\n",
              eps_filter, 100 * rigid, 100 * soft, 100 * fraction(run(Terrain::kRigid, true), 0.2),
              100 * fraction(run(Terrain::kSoft, true), 0.2));
  EXPECT_GE(soft, 0.10);
  EXPECT_LT(rigid, 0.02);
}

// ---------------------------------------------------------------------------------------------
// 5. Consistency of the truth and the noise-free sensors.
// ---------------------------------------------------------------------------------------------
class SimConsistency : public ::testing::TestWithParam<Terrain> {};

TEST_P(SimConsistency, ForwardKinematicsOfTrueJointsGivesTrueFeet) {
  const SimResult& r = run(GetParam(), false);
  const RobotModel& m = *r.dataset.robot;
  LegWorkspace ws;
  double worst = 0.0;
  for (std::size_t k = 0; k < r.truth.t.size(); ++k) {
    const auto kk = static_cast<Eigen::Index>(k);
    for (int l = 0; l < m.numLegs(); ++l) {
      const Leg& leg = m.leg(l);
      const Eigen::VectorXd q = r.truth.q.col(kk).segment(leg.first_joint, leg.dof);
      const Vec3 p = r.truth.p_w_b[k] + r.truth.R_w_b[k] * legForwardKinematics(leg, q, ws);
      worst = std::max(worst, (p - r.truth.p_w_foot[static_cast<std::size_t>(l)][k]).norm());
      // Noise-free sensors log the true joints.
      ASSERT_EQ(r.dataset.joints.q(leg.first_joint, kk), r.truth.q(leg.first_joint, kk));
    }
  }
  std::printf("FK of true joints vs true feet: worst %.2e m\n", worst);
  EXPECT_LE(worst, 1e-9);
  EXPECT_EQ(r.stats.ik_failures, 0u);
  EXPECT_EQ(r.stats.joint_limit_violations, 0u);
}

TEST_P(SimConsistency, StrapdownOfNoiseFreeImuReproducesTruthOver10s) {
  const SimResult& r = run(GetParam(), false);
  const ImuExtrinsics ext{r.dataset.meta.R_b_imu, r.dataset.meta.p_b_imu};
  const Vec3 g_w(0, 0, -kStandardGravity);
  const std::size_t k0 = 4000, k1 = k0 + 10000;
  ASSERT_LT(k1 + 1, r.dataset.imu.size());
  // The IMU rides on the trunk's structural mode: start with its velocity and compare with the
  // rigid truth displaced by the mount deflection (both along base z, a fraction of a mm).
  const Vec3 z0 = r.truth.R_w_b[k0].col(2);
  NavState x{r.truth.R_w_b[k0], r.truth.p_w_b[k0], r.truth.v_w_b[k0] + z0 * r.truth.mount_deflection_rate_mps[k0]};
  double worst_p = 0.0, worst_R = 0.0;
  for (std::size_t k = k0; k < k1; ++k) {
    // Sample k+1 is the mean over (t_k, t_k+1]; the tangential lever-arm term needs the angular
    // acceleration, from the gyro by central differences.
    const Vec3 w = baseAngularVelocity(ext, r.dataset.imu.gyro[k + 1]);
    const Vec3 dw = (baseAngularVelocity(ext, r.dataset.imu.gyro[k + 2]) - baseAngularVelocity(ext, r.dataset.imu.gyro[k])) / 2e-3;
    const Vec3 f = baseSpecificForce(ext, r.dataset.imu.acc[k + 1], w, dw);
    x = integrateStrapdown(x, w, f, 1e-3, g_w);
    const Vec3 p_expected = r.truth.p_w_b[k + 1] + r.truth.R_w_b[k + 1].col(2) * (r.truth.mount_deflection_m[k + 1] -
                                                                                   r.truth.mount_deflection_m[k0]);
    worst_p = std::max(worst_p, (x.p_w_b - p_expected).norm());
    worst_R = std::max(worst_R, rotationAngleBetween(x.R_w_b, r.truth.R_w_b[k + 1]));
  }
  std::printf("strapdown over 10 s: worst position error %.4f m, attitude %.2e rad\n", worst_p, worst_R);
  EXPECT_LE(worst_p, 0.01);
  EXPECT_LE(worst_R, 1e-3);
}

TEST_P(SimConsistency, NoiseFreeTorquesGiveTrueFootForcesThroughFullInverseDynamics) {
  const SimResult& r = run(GetParam(), false);
  const RobotModel& m = *r.dataset.robot;
  const Vec3 g_w(0, 0, -kStandardGravity);
  const double weight = m.totalMass() * kStandardGravity;
  LegWorkspace ws;
  Eigen::VectorXd tau0(3), h(3);
  double worst = 0.0, sq_h_stance = 0.0, sq_h_swing = 0.0;
  std::size_t n_stance = 0, n_swing = 0;
  for (std::size_t k = 1000; k < r.truth.t.size(); ++k) {
    const auto kk = static_cast<Eigen::Index>(k);
    const Mat3& R = r.truth.R_w_b[k];
    BaseMotion base;
    base.omega_b = r.truth.omega_b[k];
    base.domega_b = r.truth.domega_b[k];
    base.f_b = R.transpose() * (r.truth.a_w_b[k] - g_w);
    for (int l = 0; l < m.numLegs(); ++l) {
      const Leg& leg = m.leg(l);
      const Eigen::VectorXd q = r.truth.q.col(kk).segment(leg.first_joint, leg.dof);
      const Eigen::VectorXd qd = r.truth.qd.col(kk).segment(leg.first_joint, leg.dof);
      const Eigen::VectorXd qdd = r.truth.qdd.col(kk).segment(leg.first_joint, leg.dof);
      const Eigen::VectorXd tau = r.dataset.joints.tau.col(kk).segment(leg.first_joint, leg.dof);
      LegJacobian J;
      legForwardKinematics(leg, q, ws, &J);
      legInverseDynamics(leg, q, qd, qdd, base, ws, tau0);
      const Vec3 F_true = R.transpose() * r.truth.F_w_foot[static_cast<std::size_t>(l)][k];
      worst = std::max(worst, (grfFromTorques(J, tau, tau0) - F_true).norm());
      // The estimators' simplified model (paper eq. 3, h without leg inertia): its error is
      // real and is reported, not asserted away.
      legBiasTorques(leg, q, qd, base.omega_b, R.transpose() * g_w, ws, h);
      const double e = (grfFromTorques(J, tau, h) - F_true).squaredNorm();
      if (r.truth.contact[static_cast<std::size_t>(l)][k]) {
        sq_h_stance += e;
        ++n_stance;
      } else {
        sq_h_swing += e;
        ++n_swing;
      }
    }
  }
  std::printf("full ID force error: worst %.3e N (%.2e of body weight); simplified h: RMS %.1f N in stance, %.1f N in swing\n",
              worst, worst / weight, std::sqrt(sq_h_stance / n_stance), std::sqrt(sq_h_swing / n_swing));
  EXPECT_LE(worst, 0.005 * weight);
}

TEST_P(SimConsistency, JointRatesAndAccelerationsMatchDifferencesOfTheAngles) {
  // qd = J^-1 v_rel and qdd = J^-1 (a_rel - Jdot qd) against central differences of the true
  // angles at 1 kHz, RMS relative error over the legs in mid-swing (30 ms away from contact and
  // from the stance schedule), where the foot force is smooth: in stance the contact stiffness
  // (~140 Hz) and the 1 kHz force command make qdd vary within a sample.
  const SimResult& r = run(GetParam(), false);
  const RobotModel& m = *r.dataset.robot;
  const Eigen::MatrixXd& q = r.truth.q;
  double e_qd = 0.0, n_qd = 0.0, e_qdd = 0.0, n_qdd = 0.0;
  for (int l = 0; l < m.numLegs(); ++l) {
    const auto ul = static_cast<std::size_t>(l);
    const Leg& leg = m.leg(l);
    for (Eigen::Index k = 1030; k + 31 < q.cols(); ++k) {
      bool swing = true;
      for (Eigen::Index j = k - 30; j <= k + 30 && swing; ++j)
        swing = !r.truth.contact[ul][static_cast<std::size_t>(j)] && !r.truth.scheduled_stance[ul][static_cast<std::size_t>(j)];
      if (!swing) continue;
      const auto seg = [&](const Eigen::MatrixXd& M, Eigen::Index c) { return M.col(c).segment(leg.first_joint, leg.dof); };
      const Eigen::VectorXd qd_fd = (seg(q, k + 1) - seg(q, k - 1)) / 2e-3;
      const Eigen::VectorXd qdd_fd = (seg(q, k + 1) - 2 * seg(q, k) + seg(q, k - 1)) / 1e-6;
      e_qd += (qd_fd - seg(r.truth.qd, k)).squaredNorm();
      n_qd += seg(r.truth.qd, k).squaredNorm();
      e_qdd += (qdd_fd - seg(r.truth.qdd, k)).squaredNorm();
      n_qdd += seg(r.truth.qdd, k).squaredNorm();
    }
  }
  ASSERT_GT(n_qd, 0.0);
  const double rel_qd = std::sqrt(e_qd / n_qd), rel_qdd = std::sqrt(e_qdd / n_qdd);
  std::printf("mid-swing central differences vs analytic: qd %.2e, qdd %.2e (relative RMS)\n", rel_qd, rel_qdd);
  // Semi-implicit Euler: the stored velocity is the one that moved the position over the last
  // sub-step, i.e. it lags the position by h / 2 = 0.125 ms: ~omega h / 2 ~ 0.3 % at the swing's
  // 10-20 Hz content. A wrong Jdot qd or a frame error would give errors of order 1.
  EXPECT_LT(rel_qd, 5e-3);
  EXPECT_LT(rel_qdd, 1e-2);
}

INSTANTIATE_TEST_SUITE_P(Terrains, SimConsistency, ::testing::Values(Terrain::kRigid, Terrain::kSoft),
                         [](const auto& p) { return std::string(toString(p.param)); });

// ---------------------------------------------------------------------------------------------
// Determinism, noise, every motion and terrain, options.
// ---------------------------------------------------------------------------------------------
TEST(SimDeterminism, SameSeedByteIdenticalFilesDifferentSeedDifferentNoise) {
  expectSeedDeterminism(defaultMotion(Terrain::kSoft, 4.0, true), 8, "sim");
}

TEST(SimDeterminism, NoiseStatisticsMatchTheGrade) {
  // Noisy minus noise-free IMU, first second of standing: white noise plus a turn-on bias.
  for (ImuGrade g : {ImuGrade::kKvh1775, ImuGrade::kGx5}) {
    SimOptions o = defaultMotion(Terrain::kRigid, 1.0, true);
    o.imu = g;
    const SimResult noisy = simulate(o);
    o.sensor_noise = false;
    const SimResult clean = simulate(o);
    const ImuNoise n = imuNoiseFor(g);
    Eigen::Vector3d mean = Eigen::Vector3d::Zero(), sq = Eigen::Vector3d::Zero();
    const std::size_t N = noisy.dataset.imu.size();
    for (std::size_t k = 0; k < N; ++k) {
      const Vec3 d = noisy.dataset.imu.acc[k] - clean.dataset.imu.acc[k];
      mean += d / static_cast<double>(N);
      sq += d.cwiseProduct(d) / static_cast<double>(N);
    }
    const Vec3 sd = (sq - mean.cwiseProduct(mean)).cwiseSqrt();
    const double expected = n.acc_noise_density * std::sqrt(1000.0);
    for (int i = 0; i < 3; ++i) EXPECT_NEAR(sd[i], expected, 0.1 * expected) << toString(g);
  }
}

struct MotionCase {
  Terrain terrain;
  Motion motion;
};

class SimMotions : public ::testing::TestWithParam<MotionCase> {};

TEST_P(SimMotions, StaysUprightWithinLimitsAndFollowsThePlan) {
  SimOptions o;
  o.terrain = GetParam().terrain;
  o.motion = GetParam().motion;
  o.duration_s = o.terrain == Terrain::kMixed ? 80.0 : 24.0;
  const SimResult r = simulate(o);
  // Trot in place stays inside the joint limits (SimConsistency); the moving motions and the
  // step onto the 0.2 m block graze them in a few swing samples, which are counted.
  const double joint_samples = static_cast<double>(r.truth.q.size());
  std::printf("%s/%s: %zu joint samples outside the limits (%.3f %%)\n", std::string(toString(o.terrain)).c_str(),
              std::string(toString(o.motion)).c_str(), r.stats.joint_limit_violations,
              100.0 * static_cast<double>(r.stats.joint_limit_violations) / joint_samples);
  EXPECT_LT(static_cast<double>(r.stats.joint_limit_violations), 0.01 * joint_samples);
  EXPECT_EQ(r.stats.ik_failures, 0u);
  double worst_tilt = 0.0, min_z = 1e9, max_z = -1e9, max_x = -1e9;
  for (std::size_t k = 0; k < r.truth.t.size(); ++k) {
    const Vec3 rpy = rollPitchYawFromRotation(r.truth.R_w_b[k]);
    worst_tilt = std::max({worst_tilt, std::abs(rpy.x()), std::abs(rpy.y())});
    min_z = std::min(min_z, r.truth.p_w_b[k].z());
    max_z = std::max(max_z, r.truth.p_w_b[k].z());
    max_x = std::max(max_x, r.truth.p_w_b[k].x());
    ASSERT_TRUE(r.truth.p_w_b[k].allFinite());
  }
  // Stepping onto the 0.2 m block with the front feet first pitches the trunk (the feet span
  // 0.75 m: atan(0.2 / 0.75) = 0.26 rad if the trunk followed them).
  EXPECT_LT(worst_tilt, o.terrain == Terrain::kMixed ? 0.2 : 0.1);
  EXPECT_GT(min_z, 0.4);
  EXPECT_LT(max_z - min_z, o.terrain == Terrain::kMixed ? 0.35 : 0.12);
  if (o.terrain == Terrain::kMixed) {
    // The robot walks onto the block and back: both labels, in order rigid, soft, rigid.
    const auto& seg = r.dataset.meta.segments;
    ASSERT_GE(seg.size(), 3u);
    EXPECT_EQ(seg[0].label, "rigid");
    EXPECT_EQ(seg[1].label, "soft");
    EXPECT_EQ(seg[2].label, "rigid");
    EXPECT_GT(max_x, 1.8);
    EXPECT_EQ(data::terrainAt(r.dataset.meta, 40.0), "soft");
    EXPECT_EQ(data::terrainAt(r.dataset.meta, 5.0), "rigid");
  }
}

INSTANTIATE_TEST_SUITE_P(
    All, SimMotions,
    ::testing::Values(MotionCase{Terrain::kRigid, Motion::kForwardBackward}, MotionCase{Terrain::kRigid, Motion::kSideToSide},
                      MotionCase{Terrain::kRigid, Motion::kYaw}, MotionCase{Terrain::kSoft, Motion::kMixed},
                      MotionCase{Terrain::kSoft, Motion::kForwardBackward}, MotionCase{Terrain::kMixed, Motion::kTrotInPlace}),
    [](const auto& p) {
      return std::string(toString(p.param.terrain)) + "_" + std::string(toString(p.param.motion));
    });

TEST(SimOptionsTest, ValidateRejectsBadValuesAndParsersRoundTrip) {
  auto expectBad = [](auto mutate) {
    SimOptions o;
    mutate(o);
    try {
      o.validate();
      ADD_FAILURE() << "no error";
    } catch (const InputError& e) {
      EXPECT_EQ(e.kind(), ErrorKind::kBadOption);
    }
  };
  expectBad([](SimOptions& o) { o.duration_s = 0.0; });
  expectBad([](SimOptions& o) { o.duration_s = std::nan(""); });
  expectBad([](SimOptions& o) { o.duty_factor = 0.5; });
  expectBad([](SimOptions& o) { o.ground_stiffness_npm = 5e4; });
  expectBad([](SimOptions& o) { o.ground_stiffness_npm = 1e9; });
  expectBad([](SimOptions& o) { o.substeps = 0; });
  expectBad([](SimOptions& o) { o.foam_height_m = -1.0; });
  EXPECT_NO_THROW(SimOptions{}.validate());
  for (Terrain t : {Terrain::kRigid, Terrain::kSoft, Terrain::kMixed}) EXPECT_EQ(parseTerrain(toString(t)), t);
  for (Motion m : {Motion::kTrotInPlace, Motion::kForwardBackward, Motion::kSideToSide, Motion::kYaw, Motion::kMixed})
    EXPECT_EQ(parseMotion(toString(m)), m);
  for (ImuGrade g : {ImuGrade::kKvh1775, ImuGrade::kGx5}) EXPECT_EQ(parseImuGrade(toString(g)), g);
  EXPECT_THROW(parseTerrain("mud"), InputError);
  EXPECT_THROW(parseMotion("gallop"), InputError);
  EXPECT_THROW(parseImuGrade("adis"), InputError);
}

}  // namespace
}  // namespace proprio::sim
