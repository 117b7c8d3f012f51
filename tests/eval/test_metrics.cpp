// Every metric of evaluateRun on hand-built cases with known answers.
#include <gtest/gtest.h>

#include <random>

#include "eval_cases.hpp"
#include "proprio/core/error.hpp"
#include "proprio/eval/evaluate.hpp"

namespace proprio::eval {
namespace {

using nlohmann::json;
using test::EstSample;
using test::Motion;

constexpr double kT0 = 10.0;
constexpr double kDuration = 30.0;
constexpr double kRadToDeg = 57.29577951308232;

double at(const json& j, const char* key, int c = -1) {
  const json& v = c < 0 ? j.at(key) : j.at(key).at(static_cast<std::size_t>(c));
  EXPECT_TRUE(v.is_number()) << key << " is " << v.dump();
  return v.is_number() ? v.get<double>() : std::nan("");
}

TEST(Metrics, PerfectEstimateHasZeroError) {
  const Motion m;
  const data::Dataset ds = test::makeDataset(m, kDuration, kT0);
  const data::Trajectory est =
      test::makeEstimate(kT0, kDuration, [&](double t) { return EstSample{m.p(t), m.q(t), m.v(t)}; });
  const json r = evaluateRun(ds, est, nullptr);
  const json& o = r.at("overall");
  EXPECT_EQ(r.at("association").at("used").get<std::size_t>(), ds.groundtruth->size());
  for (const char* k : {"ate_m", "ate_se3_m", "ate_sim3_m", "xy_drift_m", "drift_norm_m", "rpe_1s_m", "rpe_10s_m",
                        "rpe_1m_m", "rpe_5m_m", "rpe_1s_deg", "final_yaw_drift_deg"})
    EXPECT_LT(std::abs(at(o, k)), 1e-9) << k;
  for (int c = 0; c < 3; ++c) {
    EXPECT_LT(at(o, "vel_rmse_mps", c), 1e-12);
    EXPECT_LT(at(o, "max_drift_m", c), 1e-9);
  }
  EXPECT_LT(at(o, "roll_pitch_rmse_deg", 0), 1e-9);
  EXPECT_TRUE(o.at("nees_p_mean").is_null());
  EXPECT_TRUE(o.at("contact_precision").is_null());
  // One segment (no meta segments): the whole log labelled with meta.terrain.
  ASSERT_EQ(r.at("segments").size(), 1u);
  EXPECT_EQ(r.at("segments")[0].at("label"), "rigid");
  EXPECT_TRUE(r.at("terrains").contains("rigid"));
  // Walking at 0.3 m/s for 30 s with gait sway: the smoothed path is the forward walk between
  // the first and last key points (their mean times 0.25 s inside the ends): 0.3 (30 - 0.5) m,
  // while the raw polyline through every sample is longer.
  double raw = 0.0;
  for (std::size_t k = 1; k < ds.groundtruth->size(); ++k) raw += (ds.groundtruth->p_w_b[k] - ds.groundtruth->p_w_b[k - 1]).norm();
  EXPECT_NEAR(at(o, "distance_m"), 0.3 * (kDuration - 0.5), 0.01 * 0.3 * kDuration);
  EXPECT_GT(raw, at(o, "distance_m") * 1.03);
}

TEST(Metrics, ConstantOffsetIsRemovedByEveryAlignment) {
  const Motion m;
  const data::Dataset ds = test::makeDataset(m, kDuration, kT0);
  const Vec3 c(0.1, -0.2, 0.3);
  const data::Trajectory est =
      test::makeEstimate(kT0, kDuration, [&](double t) { return EstSample{m.p(t) + c, m.q(t), m.v(t)}; });
  const json r = evaluateRun(ds, est, nullptr);
  const json& o = r.at("overall");
  EXPECT_LT(at(o, "ate_m"), 1e-9);
  EXPECT_LT(at(o, "ate_se3_m"), 1e-9);
  EXPECT_LT(at(o, "drift_norm_m"), 1e-9);
  for (int i = 0; i < 3; ++i) {
    EXPECT_NEAR(at(r.at("alignment").at("start"), "t_m", i), -c[i], 1e-9);
    EXPECT_NEAR(at(r.at("alignment").at("yaw_translation"), "t_m", i), -c[i], 1e-9);
    EXPECT_LT(at(o, "max_drift_m", i), 1e-9);
  }
  EXPECT_LT(at(o, "rpe_10s_m"), 1e-9);
}

TEST(Metrics, KnownRotationOfTheEstimateWorld) {
  // The estimator's world is the true world turned by R0 and shifted by t0:
  //   p_est = R0^T (p - t0), R_est = R0^T R, v_est = R0^T v.
  const Motion m;
  const data::Dataset ds = test::makeDataset(m, kDuration, kT0);
  const Vec3 t0(1.0, 2.0, -0.5);
  {
    const double yaw0 = 0.7;
    const Mat3 R0 = rotationFromRollPitchYaw(0.0, 0.0, yaw0);
    const data::Trajectory est = test::makeEstimate(kT0, kDuration, [&](double t) {
      return EstSample{R0.transpose() * (m.p(t) - t0), Quat(R0.transpose() * m.q(t).toRotationMatrix()),
                       R0.transpose() * m.v(t)};
    });
    const json r = evaluateRun(ds, est, nullptr);
    const json& o = r.at("overall");
    EXPECT_NEAR(at(r.at("alignment").at("start"), "rpy_deg", 2), yaw0 * kRadToDeg, 1e-7);
    EXPECT_NEAR(at(r.at("alignment").at("yaw_translation"), "rpy_deg", 2), yaw0 * kRadToDeg, 1e-7);
    EXPECT_LT(at(o, "ate_m"), 1e-9);
    EXPECT_LT(at(o, "drift_norm_m"), 1e-9);
    EXPECT_LT(at(o, "vel_rmse_mps", 0), 1e-9);
    EXPECT_LT(std::abs(at(o, "yaw_drift_deg_per_min")), 1e-7);
    EXPECT_LT(at(o, "roll_pitch_rmse_deg", 0), 1e-7);  // roll and pitch do not depend on yaw
    EXPECT_LT(at(o, "rpe_1s_m"), 1e-9);
  }
  {
    // A pitch of 3 deg: SE(3) removes it, yaw + translation cannot (the 9 m walked along x tilt
    // by 3 deg); the tilt shows in roll/pitch; relative errors are blind to it.
    const Mat3 R0 = rotationFromRollPitchYaw(0.0, 3.0 / kRadToDeg, 0.0);
    const data::Trajectory est = test::makeEstimate(kT0, kDuration, [&](double t) {
      return EstSample{R0.transpose() * (m.p(t) - t0), Quat(R0.transpose() * m.q(t).toRotationMatrix()),
                       R0.transpose() * m.v(t)};
    });
    const json r = evaluateRun(ds, est, nullptr);
    const json& o = r.at("overall");
    EXPECT_LT(at(o, "ate_se3_m"), 1e-9);
    EXPECT_GT(at(o, "ate_m"), 0.01);
    const double rp = std::hypot(at(o, "roll_pitch_rmse_deg", 0), at(o, "roll_pitch_rmse_deg", 1));
    EXPECT_NEAR(rp, 3.0, 0.15);
    EXPECT_LT(at(o, "rpe_1s_m"), 1e-9);
    EXPECT_LT(at(o, "rpe_10s_deg"), 1e-7);
  }
}

TEST(Metrics, LinearDriftGivesKnownRatesAndRpe) {
  const Motion m;
  const data::Dataset ds = test::makeDataset(m, kDuration, kT0);
  const Vec3 vd(0.01, -0.02, 0.005);  // [m/s]
  const data::Trajectory est = test::makeEstimate(
      kT0, kDuration, [&](double t) { return EstSample{m.p(t) + vd * (t - kT0), m.q(t), m.v(t) + vd}; });
  const json r = evaluateRun(ds, est, nullptr);
  const json& o = r.at("overall");
  for (int i = 0; i < 3; ++i) {
    EXPECT_NEAR(at(o, "final_drift_m", i), vd[i] * kDuration, 1e-9);
    EXPECT_NEAR(at(o, "max_drift_m", i), std::abs(vd[i]) * kDuration, 1e-9);
    EXPECT_NEAR(at(o, "vel_rmse_mps", i), std::abs(vd[i]), 1e-9);
  }
  EXPECT_NEAR(at(o, "z_drift_rate_m_per_min"), vd.z() * 60.0, 1e-9);
  EXPECT_NEAR(at(o, "xy_drift_m"), vd.head<2>().norm() * kDuration, 1e-9);
  EXPECT_NEAR(at(o, "yaw_drift_deg_per_min"), 0.0, 1e-9);
  // The attitudes are exact, so the relative error over a window dt is R_i^T vd dt: |vd| dt.
  EXPECT_NEAR(at(o, "rpe_1s_m"), vd.norm() * 1.0, 1e-9);
  EXPECT_NEAR(at(o, "rpe_10s_m"), vd.norm() * 10.0, 1e-9);
  EXPECT_NEAR(at(o, "rpe_1s_deg"), 0.0, 1e-7);
  // Drift as a share of the distance: |vd| T / (about 0.3 T).
  EXPECT_NEAR(at(o, "drift_pct_distance"), 100.0 * vd.norm() * kDuration / at(o, "distance_m"), 1e-9);
  EXPECT_NEAR(at(o, "drift_pct_distance"), 100.0 * vd.norm() / 0.3, 0.4);
  // ATE after the full-span fit: the ramp vd (t - tbar) is what no rigid fit removes along z
  // (x and y partly go into the yaw): at least the RMS of the z ramp, 0.005 * 30 / sqrt(12).
  EXPECT_GT(at(o, "ate_m"), 0.005 * kDuration / std::sqrt(12.0) - 1e-9);
}

TEST(Metrics, YawDriftRate) {
  // The estimate turns away about the body position at a constant 0.002 rad/s: p, v and R all
  // rotated about world z around the true start point.
  const Motion m;
  const data::Dataset ds = test::makeDataset(m, kDuration, kT0);
  const double wd = 0.002;  // [rad/s]
  const data::Trajectory est = test::makeEstimate(kT0, kDuration, [&](double t) {
    const Mat3 Rz = Eigen::AngleAxisd(wd * (t - kT0), Vec3::UnitZ()).toRotationMatrix();
    return EstSample{m.p(t), Quat(Rz * m.q(t).toRotationMatrix()), m.v(t)};
  });
  const json o = evaluateRun(ds, est, nullptr).at("overall");
  EXPECT_NEAR(at(o, "yaw_drift_deg_per_min"), wd * 60.0 * kRadToDeg, 1e-6);
  EXPECT_NEAR(at(o, "final_yaw_drift_deg"), wd * kDuration * kRadToDeg, 1e-6);
  EXPECT_NEAR(at(o, "rpe_1s_deg"), wd * 1.0 * kRadToDeg, 1e-6);
  EXPECT_NEAR(at(o, "rpe_10s_deg"), wd * 10.0 * kRadToDeg, 1e-6);
}

TEST(Metrics, RpeOverDistanceIsNullWhenTheRobotStaysInPlace) {
  Motion m;
  m.vx = 0.0;
  const data::Dataset ds = test::makeDataset(m, kDuration, kT0);
  const data::Trajectory est =
      test::makeEstimate(kT0, kDuration, [&](double t) { return EstSample{m.p(t), m.q(t), m.v(t)}; });
  const json r = evaluateRun(ds, est, nullptr);
  EXPECT_TRUE(r.at("overall").at("rpe_5m_m").is_null());
  EXPECT_TRUE(r.at("overall").at("drift_pct_distance").is_null());
  EXPECT_EQ(r.at("alignment").at("yaw_translation").at("method"), "attitude yaw + mean translation");
  bool noted = false;
  for (const auto& n : r.at("notes")) noted |= n.get<std::string>().rfind("rpe_5m", 0) == 0;
  EXPECT_TRUE(noted);
}

TEST(Metrics, NeesOfAConsistentGaussianEstimateIsThree) {
  const Motion m;
  const data::Dataset ds = test::makeDataset(m, kDuration, kT0);
  std::mt19937 rng(2024);
  const Vec3 sp(0.02, 0.03, 0.01), sv(0.05, 0.04, 0.02);
  std::normal_distribution<double> n(0.0, 1.0);
  for (double inflate : {1.0, 4.0}) {
    data::Trajectory est = test::makeEstimate(kT0, kDuration, [&](double t) {
      return EstSample{m.p(t) + sp.cwiseProduct(Vec3(n(rng), n(rng), n(rng))), m.q(t),
                       m.v(t) + sv.cwiseProduct(Vec3(n(rng), n(rng), n(rng)))};
    });
    est.var_p.assign(est.size(), inflate * sp.cwiseAbs2());
    est.var_v.assign(est.size(), inflate * sv.cwiseAbs2());
    const json o = evaluateRun(ds, est, nullptr).at("overall");
    // 7501 samples: the mean of chi2(3) has a standard deviation of sqrt(6 / 7501) = 0.028.
    EXPECT_NEAR(at(o, "nees_p_mean"), 3.0 / inflate, 0.12 / inflate);
    EXPECT_NEAR(at(o, "nees_v_mean"), 3.0 / inflate, 0.12 / inflate);
    if (inflate == 1.0) {
      EXPECT_NEAR(at(o, "nees_p_above_chi2_95"), 0.05, 0.01);
      EXPECT_NEAR(at(o, "vel_rmse_mps", 0), sv.x(), 0.003);
    }
  }
}

TEST(Metrics, SegmentsAndTerrainsSeeTheirOwnDrift) {
  // z drifts at 0.001 m/s on the rigid parts and 0.01 m/s on the soft middle.
  const Motion m;
  data::Dataset ds = test::makeDataset(m, kDuration, kT0);
  ds.meta.terrain = "mixed";
  ds.meta.segments = {{kT0, kT0 + 10.0, "rigid"}, {kT0 + 10.0, kT0 + 20.0, "soft"}, {kT0 + 20.0, kT0 + 31.0, "rigid"}};
  auto zdrift = [](double dt) {
    return dt < 10.0 ? 0.001 * dt : dt < 20.0 ? 0.01 + 0.01 * (dt - 10.0) : 0.11 + 0.001 * (dt - 20.0);
  };
  auto vz = [](double dt) { return dt < 10.0 ? 0.001 : dt < 20.0 ? 0.01 : 0.001; };
  const data::Trajectory est = test::makeEstimate(kT0, kDuration, [&](double t) {
    const double dt = t - kT0;
    return EstSample{m.p(t) + Vec3(0, 0, zdrift(dt)), m.q(t), m.v(t) + Vec3(0, 0, vz(dt))};
  });
  const json r = evaluateRun(ds, est, nullptr);
  ASSERT_EQ(r.at("segments").size(), 3u);
  const json& soft = r.at("segments")[1];
  EXPECT_EQ(soft.at("label"), "soft");
  EXPECT_NEAR(at(soft, "z_drift_rate_m_per_min"), 0.6, 1e-9);
  // The segment [10, 20) ends at the last sample before 20 s (19.996 s).
  EXPECT_NEAR(at(soft, "final_drift_m", 2), 0.01 * 9.996, 1e-9);
  EXPECT_NEAR(at(r.at("segments")[0], "z_drift_rate_m_per_min"), 0.06, 1e-9);
  // Terrain "rigid" pools the two rigid segments: the same slope 0.001 m/s, drift 2 x ~10 mm.
  const json& rigid = r.at("terrains").at("rigid");
  EXPECT_NEAR(at(rigid, "z_drift_rate_m_per_min"), 0.06, 1e-9);
  EXPECT_NEAR(at(rigid, "final_drift_m", 2), 0.001 * (9.996 + 10.0), 1e-9);
  EXPECT_NEAR(at(r.at("terrains").at("soft"), "vel_rmse_mps", 2), 0.01, 1e-12);
  EXPECT_NEAR(at(r.at("overall"), "final_drift_m", 2), 0.12, 1e-9);
}

/// Ground-truth contacts at 1 kHz for 2 feet, trotting (period 0.7 s, stance 0.45 s, the feet
/// half a period apart), and an estimate that is the truth delayed by `delay_ms` with optional
/// dropouts of `drop_ms` in the middle of each stance.
struct ContactCase {
  data::Dataset ds;
  data::ContactEstimates est;
};

ContactCase contactCase(int delay_ms, int drop_ms) {
  const Motion m;
  ContactCase c{test::makeDataset(m, kDuration, kT0), {}};
  const int n = static_cast<int>(kDuration * 1000.0) + 1;
  const std::vector<std::string> feet{"LF", "RF"};
  auto truth = [](int f, int k) {  // k in ms from kT0
    const int phase = (k + 350 * f) % 700;
    return phase >= 100 && phase < 550;  // stance [100, 550) ms of each cycle
  };
  data::ContactStream gt;
  gt.feet = feet;
  gt.contact.resize(2, n);
  gt.force_w = Eigen::MatrixXd::Zero(6, n);
  c.est.feet = feet;
  c.est.alpha.resize(2, n);
  c.est.force_norm = Eigen::MatrixXd::Zero(2, n);
  for (int k = 0; k < n; ++k) {
    const double t = kT0 + 0.001 * k;
    gt.t.push_back(t);
    c.est.t.push_back(t);
    for (int f = 0; f < 2; ++f) {
      gt.contact(f, k) = truth(f, k) ? 1 : 0;
      const int kd = k - delay_ms;
      bool e = kd >= 0 && truth(f, kd);
      const int phase = kd >= 0 ? (kd + 350 * f) % 700 : -1;
      if (e && drop_ms > 0 && phase >= 300 && phase < 300 + drop_ms) e = false;
      c.est.alpha(f, k) = e ? 1 : 0;
    }
  }
  c.ds.contacts = gt;
  return c;
}

TEST(Metrics, KnownContactDelay) {
  const Motion m;
  ContactCase c = contactCase(20, 0);
  const data::Trajectory est =
      test::makeEstimate(kT0, kDuration, [&](double t) { return EstSample{m.p(t), m.q(t), m.v(t)}; });
  const json o = evaluateRun(c.ds, est, &c.est).at("overall");
  EXPECT_NEAR(at(o, "touchdown_latency_ms"), 20.0, 1e-6);
  EXPECT_NEAR(at(o, "liftoff_latency_ms"), 20.0, 1e-6);
  EXPECT_NEAR(at(o, "touchdown_latency_std_ms"), 0.0, 1e-6);
  EXPECT_NEAR(at(o, "toggles_per_stance"), 2.0, 1e-12);
  EXPECT_NEAR(at(o, "chatter_per_stance"), 0.0, 1e-12);
  EXPECT_EQ(o.at("touchdowns_missed").get<int>(), 0);
  // Each 450 ms stance: 430 ms true positive, 20 ms false negative at its start and 20 ms false
  // positive after its end: precision = recall = 430 / 450 (to the partial cycles at the ends).
  EXPECT_NEAR(at(o, "contact_precision"), 430.0 / 450.0, 0.002);
  EXPECT_NEAR(at(o, "contact_recall"), 430.0 / 450.0, 0.002);
  // Cycles of 700 ms over 30 s, two feet: complete stances 2 x 42 or so.
  EXPECT_NEAR(o.at("stances").get<double>(), 2.0 * 30.0 / 0.7, 2.0);
  ASSERT_TRUE(o.at("contact_per_foot").contains("RF"));
  EXPECT_NEAR(at(o.at("contact_per_foot").at("RF"), "touchdown_latency_ms"), 20.0, 1e-6);
}

TEST(Metrics, ChatterCountsExtraToggles) {
  const Motion m;
  ContactCase c = contactCase(0, 5);  // one 5 ms dropout per stance: two extra toggles
  const data::Trajectory est =
      test::makeEstimate(kT0, kDuration, [&](double t) { return EstSample{m.p(t), m.q(t), m.v(t)}; });
  const json o = evaluateRun(c.ds, est, &c.est).at("overall");
  EXPECT_NEAR(at(o, "toggles_per_stance"), 4.0, 1e-12);
  EXPECT_NEAR(at(o, "chatter_per_stance"), 2.0, 1e-12);
  EXPECT_NEAR(at(o, "touchdown_latency_ms"), 0.0, 1e-6);
  EXPECT_NEAR(at(o, "contact_precision"), 1.0, 1e-12);
  EXPECT_NEAR(at(o, "contact_recall"), 445.0 / 450.0, 0.002);
}

TEST(Metrics, BadInputIsReported) {
  const Motion m;
  data::Dataset ds = test::makeDataset(m, 2.0, kT0);
  const data::Trajectory est = test::makeEstimate(kT0, 2.0, [&](double t) { return EstSample{m.p(t), m.q(t), m.v(t)}; });
  EvalOptions bad;
  bad.max_gap_s = 0.0;
  try {
    evaluateRun(ds, est, nullptr, bad);
    ADD_FAILURE() << "no error";
  } catch (const InputError& e) {
    EXPECT_EQ(e.kind(), ErrorKind::kBadOption);
  }
  const data::Trajectory late =
      test::makeEstimate(kT0 + 5.0, 1.0, [&](double t) { return EstSample{m.p(t), m.q(t), m.v(t)}; });
  try {
    evaluateRun(ds, late, nullptr);
    ADD_FAILURE() << "no error";
  } catch (const InputError& e) {
    EXPECT_EQ(e.kind(), ErrorKind::kBadValue);
  }
  ds.groundtruth.reset();
  try {
    evaluateRun(ds, est, nullptr);
    ADD_FAILURE() << "no error";
  } catch (const InputError& e) {
    EXPECT_EQ(e.kind(), ErrorKind::kMissingKey);
  }
}

}  // namespace
}  // namespace proprio::eval
