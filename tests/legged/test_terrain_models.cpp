// The terrain bookkeeping shared by the terrain-aware estimators: stance segmentation with its
// merge gap, the terrain map's nearest and earliest footholds, and a spherical foot's rolling.
#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "proprio/core/error.hpp"
#include "proprio/legged/compliance.hpp"
#include "proprio/legged/motion_monitor.hpp"
#include "proprio/legged/sample.hpp"
#include "proprio/legged/sensor_monitor.hpp"
#include "proprio/legged/stance.hpp"
#include "proprio/legged/terrain_map.hpp"

namespace proprio::legged {
namespace {

// A hole in the data (no sample for longer than the merge gap) ends a stance even when the flag
// is on at both sides: the stance closes and a new one opens at the same sample.
TEST(StanceTracker, AHoleInTheDataEndsTheStanceAndOpensANewOne) {
  StanceOptions o;
  o.merge_gap_s = 0.08;
  StanceTracker tr(1, o);
  const bool on[1] = {true};
  for (int k = 0; k <= 100; ++k) tr.update(1e-3 * k, on);
  const long long first = tr.leg(0).id;
  tr.update(0.1 + 0.05, on);  // a 50 ms hole: shorter than the merge gap, the stance goes on
  EXPECT_FALSE(tr.leg(0).liftoff);
  EXPECT_EQ(tr.leg(0).id, first);
  tr.update(0.15 + 2.0, on);  // a 2 s hole
  const StanceState& s = tr.leg(0);
  EXPECT_TRUE(s.liftoff);
  EXPECT_TRUE(s.touchdown);
  EXPECT_EQ(s.ended_id, first);
  EXPECT_EQ(s.id, first + 1);
  EXPECT_TRUE(s.in_stance);
  EXPECT_NEAR(s.t_touchdown, 2.15, 1e-12);
}

// A foot back on the ground after a short drop, but elsewhere (a scuff at the start of a swing),
// has stepped: the stance ends and a new one opens there; back within merge_max_slide_m (chatter,
// sinking vertically on foam) it goes on. Without positions, or with the option 0, drops merge.
TEST(StanceTracker, AFootBackElsewhereAfterADropOpensANewStance) {
  StanceOptions o;
  o.merge_gap_s = 0.08;
  o.merge_max_slide_m = 0.005;
  for (const bool give_positions : {true, false}) {
    StanceTracker tr(1, o);
    int touchdowns = 0, liftoffs = 0;
    for (int k = 0; k <= 400; ++k) {
      const double t = 1e-3 * k;
      // On from 0; a 20 ms drop at 0.100 s back 4 mm away, 30 mm down (sinking: merges); a 40 ms
      // drop at 0.200 s back 12 mm away (splits).
      const bool on = !(t >= 0.100 && t < 0.120) && !(t >= 0.200 && t < 0.240);
      Vec3 p(0.0, 0.0, 0.0);
      if (t >= 0.120) p = Vec3(0.004, 0.0, -0.03);
      if (t >= 0.240) p = Vec3(0.004 + 0.012 / std::sqrt(2.0), 0.012 / std::sqrt(2.0), -0.03);
      const bool flags[1] = {on};
      tr.update(t, flags, give_positions ? &p : nullptr);
      if (tr.leg(0).touchdown) ++touchdowns;
      if (tr.leg(0).liftoff) {
        ++liftoffs;
        if (give_positions) {
          EXPECT_NEAR(t, 0.240, 1e-9);
        }
      }
    }
    EXPECT_EQ(touchdowns, give_positions ? 2 : 1);
    EXPECT_EQ(liftoffs, give_positions ? 1 : 0);
    EXPECT_EQ(tr.slideSplits(), give_positions ? 1 : 0);
  }
  o.merge_max_slide_m = 0.0;  // never
  StanceTracker off(1, o);
  const bool on[1] = {true}, drop[1] = {false};
  const Vec3 here(0.0, 0.0, 0.0), there(0.5, 0.0, 0.0);
  off.update(0.0, on, &here);
  off.update(0.01, drop, &here);
  off.update(0.02, on, &there);
  EXPECT_FALSE(off.leg(0).liftoff);
  EXPECT_EQ(off.slideSplits(), 0);
  o.merge_max_slide_m = -0.01;
  EXPECT_THROW(o.validate(), InputError);
}

// The sensor monitor counts clipped IMU axes, dead torque channels and encoder spikes, and stays
// quiet on a live quantised sensor (its noise does not repeat its largest reading exactly).
TEST(SensorMonitor, CountsClippingDeadTorqueAndSpikesNotQuantisedRest) {
  SensorMonitor m(2);
  LeggedSample s(2);
  const double lsb = 0.0048;  // a 16-bit accelerometer at +-16 g, with 2 LSB of noise
  std::mt19937 rng(5);
  std::normal_distribution<double> noise(0.0, 2.0 * lsb);
  for (int k = 0; k < 2000; ++k) {
    s.t = 1e-3 * k;
    s.acc = Vec3(0.0, 0.0, lsb * std::round((9.81 + 0.6 * std::sin(0.02 * k) + noise(rng)) / lsb));
    s.tau = Eigen::Vector2d(5.0 + std::sin(0.01 * k), 3.0);
    s.q = Eigen::Vector2d(0.3 * std::sin(0.005 * k), 0.1);
    m.update(s);
  }
  EXPECT_EQ(m.health().imu_saturations, 0);
  EXPECT_EQ(m.health().dead_torques, 0);
  EXPECT_EQ(m.health().encoder_spikes, 0);
  for (int k = 2000; k < 2100; ++k) {  // acc z at 12.0 (above every earlier reading), for 5 samples twice
    s.t = 1e-3 * k;
    s.acc.z() = (k % 50) < 5 ? 12.0 : 9.8;
    s.tau(1) = k >= 2020 && k < 2090 ? 0.0 : 3.0;  // 70 ms of a dead channel
    s.q(0) = k == 2050 ? 1.5 : 0.3 * std::sin(0.005 * k);  // a 1.2 rad step, and back
    m.update(s);
  }
  EXPECT_EQ(m.health().imu_saturations, 2);
  EXPECT_EQ(m.health().dead_torques, 1);
  EXPECT_EQ(m.health().encoder_spikes, 2);
}

// A stuck encoder: one exact angle for >= stuck_s after the joint was moving, while the other
// joints of its leg move; a still joint of a moving leg (joint 2, as HyQ's HAA in a trot in place),
// and a joint without a leg are not counted.
TEST(SensorMonitor, CountsAStuckEncoderOnlyWhileItsLegMoves) {
  // Two legs of two joints; joint 2 stands still for the whole run while joint 3 moves.
  SensorMonitor m(4, std::vector<int>{0, 0, 1, 1});
  LeggedSample s(4);
  const double lsb = 7.85e-5;  // an 80000-count encoder [rad]
  const auto quantised = [&](double q) { return lsb * std::round(q / lsb); };
  for (int k = 0; k < 3000; ++k) {
    s.t = 1e-3 * k;
    const bool stuck = k >= 1000 && k < 1500;  // joint 1 frozen for 0.5 s
    s.q(0) = quantised(0.3 * std::sin(2 * M_PI * 1.4 * s.t));
    s.q(1) = stuck ? s.q(1) : quantised(-0.6 + 0.4 * std::sin(2 * M_PI * 1.4 * s.t + 1.0));
    s.q(2) = quantised(0.2);
    s.q(3) = quantised(-0.7 + 0.3 * std::sin(2 * M_PI * 1.4 * s.t));
    s.tau.setConstant(5.0);
    m.update(s);
    if (k == 1150) {
      EXPECT_EQ(m.health().stuck_encoders, 0) << "0.15 s: shorter than stuck_s";
    }
  }
  EXPECT_EQ(m.health().stuck_encoders, 1);
  EXPECT_EQ(m.health().encoder_spikes, 1);  // the release: a step to where the joint is
  // Without the joints' legs: not detected.
  SensorMonitor no_legs(4);
  for (int k = 0; k < 3000; ++k) {
    s.t = 1e-3 * k;
    s.q(0) = quantised(0.3 * std::sin(2 * M_PI * 1.4 * s.t));
    no_legs.update(s);
  }
  EXPECT_EQ(no_legs.health().stuck_encoders, 0);
  EXPECT_THROW(SensorMonitor(4, std::vector<int>{0, 0, 1}), InputError);
  SensorMonitorOptions bad;
  bad.stuck_s = 0.0;
  EXPECT_THROW(SensorMonitor(4, std::vector<int>{0, 0, 1, 1}, bad), InputError);
}

// Flight: n_stance = 0 for >= flight_s, once per episode, with its time; a trot's two-foot
// stances and a short drop of every contact are not. Slip: the stance feet's mean world velocity
// v_w_b - legodom_v_w above slip_speed_mps for >= slip_s.
TEST(MotionMonitor, CountsFlightPhasesAndSlips) {
  MotionMonitor m;
  LeggedEstimate e;
  e.v_w_b = Vec3(0.2, 0.0, 0.0);
  for (int k = 0; k < 3000; ++k) {
    e.t = 1e-3 * k;
    e.n_stance = (k >= 1000 && k < 1500) ? 0 : (k >= 2000 && k < 2050 ? 0 : 2);  // 0.5 s flight, a 50 ms drop
    // Leg odometry agrees (to 0.05 m/s) except for 0.1 s of a foot sliding at 0.6 m/s, 10 ms of a
    // sideways impact and 0.2 s of the feet sinking at 0.8 m/s (vertical: no slip).
    e.legodom_v_w = e.v_w_b + Vec3(0.05, 0.0, 0.0);
    if (k >= 2500 && k < 2600) e.legodom_v_w = e.v_w_b - Vec3(0.6, 0.0, 0.0);
    if (k >= 2700 && k < 2710) e.legodom_v_w = e.v_w_b - Vec3(0.0, 0.8, 0.0);
    if (k >= 2750 && k < 2950) e.legodom_v_w = e.v_w_b - Vec3(0.0, 0.0, 0.8);
    m.update(e);
  }
  EXPECT_EQ(m.health().flight_phases, 1);
  EXPECT_NEAR(m.health().flight_time_s, 0.499, 1e-9);
  EXPECT_EQ(m.health().slip_episodes, 1);
  EXPECT_EQ(m.health().slip_samples, 110);
  MotionMonitorOptions bad;
  bad.slip_speed_mps = -1.0;
  EXPECT_THROW(MotionMonitor{bad}, InputError);
}

// Samples beyond what any sensor reads are invalid (rejected by every estimator), as are NaNs.
TEST(LeggedSample, ValuesBeyondTheSensorLimitsAreInvalid) {
  LeggedSample s(3);
  EXPECT_TRUE(s.valid(3));
  s.acc = Vec3(0.0, 0.0, 1e200);
  EXPECT_FALSE(s.valid(3));
  s.acc = Vec3(0.0, 0.0, SampleLimits::kAcc);
  EXPECT_TRUE(s.valid(3));
  s.gyro.x() = 2.0 * SampleLimits::kGyro;
  EXPECT_FALSE(s.valid(3));
  s.gyro.x() = 0.0;
  s.tau(1) = std::nan("");
  EXPECT_FALSE(s.valid(3));
  s.tau(1) = 0.0;
  s.joints_dt = INFINITY;
  EXPECT_FALSE(s.valid(3));
}

TEST(StanceTracker, ShortDropsDoNotSplitAStanceAndIdsIncrease) {
  StanceOptions o;
  o.merge_gap_s = 0.02;
  StanceTracker tr(2, o);
  // Leg 0: on from 0.10 s, a 10 ms drop at 0.20 s (chatter), off for good at 0.40 s.
  // Leg 1: on from 0.30 s.
  int touchdowns0 = 0, liftoffs0 = 0;
  long long id0 = -1;
  for (int k = 0; k <= 500; ++k) {
    const double t = 1e-3 * k;
    const bool c0 = t >= 0.10 && t < 0.40 && !(t >= 0.20 && t < 0.21);
    const bool c1 = t >= 0.30;
    const bool flags[2] = {c0, c1};
    tr.update(t, flags);
    const StanceState& s0 = tr.leg(0);
    if (s0.touchdown) {
      ++touchdowns0;
      id0 = s0.id;
      EXPECT_NEAR(s0.t_touchdown, 0.10, 1e-12);
    }
    if (s0.liftoff) {
      ++liftoffs0;
      EXPECT_EQ(s0.ended_id, id0);
      EXPECT_NEAR(t, 0.40 + 0.02, 1.5e-3);  // closes once the flag has been off for the gap
      EXPECT_NEAR(s0.t_last_contact, 0.399, 1e-9);
    }
    if (t > 0.205 && t < 0.209) {
      EXPECT_TRUE(s0.in_stance);
      EXPECT_FALSE(s0.contact);
    }
  }
  EXPECT_EQ(touchdowns0, 1);
  EXPECT_EQ(liftoffs0, 1);
  EXPECT_GT(tr.leg(1).id, id0);
  EXPECT_EQ(tr.stancesStarted(), 2);
  o.merge_gap_s = -1.0;
  EXPECT_THROW(o.validate(), InputError);
}

TEST(TerrainMap, NearestAndEarliestWithinRadiusAndTime) {
  TerrainMap map(3);
  map.put({Vec3(0.0, 0.0, 0.10), 1e-4, 1.0, 0, 1});
  map.put({Vec3(0.02, 0.0, 0.11), 1e-4, 2.0, 0, 2});
  map.put({Vec3(1.0, 0.0, 0.50), 1e-4, 3.0, 1, 3});
  const Vec3 q(0.03, 0.0, 0.0);
  ASSERT_NE(map.nearest(q, 0.1, 0.0, 10.0, -1), nullptr);
  EXPECT_EQ(map.nearest(q, 0.1, 0.0, 10.0, -1)->id, 2);
  EXPECT_EQ(map.earliest(q, 0.1, 0.0, 10.0, -1)->id, 1);      // the spot's first foothold
  EXPECT_EQ(map.nearest(q, 0.1, 0.0, 10.0, 2)->id, 1);        // excluding a stance
  EXPECT_EQ(map.nearest(q, 0.1, 1.5, 10.0, -1)->id, 2);       // too old
  EXPECT_EQ(map.nearest(q, 0.005, 0.0, 10.0, -1), nullptr);   // too far
  map.put({Vec3(0.02, 0.0, 0.12), 1e-4, 2.0, 0, 2});          // the same stance again: updated
  EXPECT_EQ(map.size(), 3u);
  EXPECT_DOUBLE_EQ(map.nearest(q, 0.1, 0.0, 10.0, -1)->p_w.z(), 0.12);
  map.put({Vec3(5.0, 0.0, 0.0), 1e-4, 4.0, 1, 4});            // capacity 3: the oldest slot goes
  EXPECT_EQ(map.size(), 3u);
  EXPECT_EQ(map.earliest(q, 0.1, 0.0, 10.0, -1)->id, 2);
  // Eligibility: another foot's foothold only if the base moved less than the bound since.
  TerrainMap two(4);
  two.put({Vec3(0.0, 0.0, 0.10), 1e-4, 1.0, 0, 1, true, Vec3(0.0, 0.0, 0.6)});
  two.put({Vec3(0.03, 0.0, 0.30), 1e-4, 2.0, 1, 2, true, Vec3(0.1, 0.0, 0.6)});
  ASSERT_NE(two.nearest(q, 0.1, 0.0, 10.0, -1), nullptr);
  EXPECT_EQ(two.nearest(q, 0.1, 0.0, 10.0, -1)->id, 2);  // everything eligible by default
  // A foot of leg 0 with the base at x = 0.8: leg 1's foothold (base then at 0.1) is 0.7 m of
  // travel away, beyond 0.3 m; leg 0's own is always eligible.
  const FootholdEligibility walked{0, Vec3(0.8, 0.0, 0.6), 0.3};
  ASSERT_NE(two.nearest(q, 0.1, 0.0, 10.0, -1, walked), nullptr);
  EXPECT_EQ(two.nearest(q, 0.1, 0.0, 10.0, -1, walked)->id, 1);
  // Leg 2 in place (base at x = 0.05): both are eligible, leg 1's is the nearer; after 0.7 m of
  // travel neither is.
  const FootholdEligibility in_place{2, Vec3(0.05, 0.0, 0.6), 0.3};
  ASSERT_NE(two.nearest(q, 0.1, 0.0, 10.0, -1, in_place), nullptr);
  EXPECT_EQ(two.nearest(q, 0.1, 0.0, 10.0, -1, in_place)->id, 2);
  EXPECT_EQ(two.earliest(q, 0.1, 0.0, 10.0, -1, FootholdEligibility{2, Vec3(0.8, 0.0, 0.6), 0.3}), nullptr);
  TerrainHeightOptions h;
  EXPECT_DOUBLE_EQ(h.cross_foot_max_travel_m, 0.3);
  EXPECT_NEAR(h.variance(0.0), h.sigma0_m * h.sigma0_m, 1e-18);
  EXPECT_NEAR(h.variance(0.2), h.sigma0_m * h.sigma0_m + std::pow(h.slope_per_m * 0.2, 2), 1e-18);
  h.radius_m = 0.0;
  EXPECT_THROW(h.validate(), InputError);
}

TEST(Rolling, ASphericalFootRollsItsRadiusTimesItsRotation) {
  // A foot of radius 2 cm pitching by 0.3 rad about world y rolls 6 mm forward (+x); a yaw of the
  // foot (about z) moves nothing.
  const Mat3 R0 = rotationFromRollPitchYaw(0.0, 0.2, 0.5);
  const Mat3 pitch = Eigen::AngleAxisd(0.3, Vec3::UnitY()).toRotationMatrix();
  const Vec3 d = rollingDisplacement(R0, pitch * R0, 0.02);
  EXPECT_LT((d - Vec3(0.006, 0.0, 0.0)).norm(), 1e-12);
  const Mat3 yaw = Eigen::AngleAxisd(0.7, Vec3::UnitZ()).toRotationMatrix();
  EXPECT_LT(rollingDisplacement(R0, yaw * R0, 0.02).norm(), 1e-15);
  const Mat3 roll = Eigen::AngleAxisd(-0.1, Vec3::UnitX()).toRotationMatrix();
  EXPECT_LT((rollingDisplacement(R0, roll * R0, 0.02) - Vec3(0.0, 0.002, 0.0)).norm(), 1e-12);
}

TEST(Rolling, ASunkSphereRollsAboutItsContactCapAndTheAccumulatorSumsSteps) {
  // r - d/2: 2 cm foot on rigid ground (1 mm) 1.95 cm, sunk 2 cm 1 cm, sunk 4 cm or more 0;
  // a negative sinkage (above the surface) is no sinkage.
  EXPECT_DOUBLE_EQ(rollingRadius(0.02, 0.001), 0.0195);
  EXPECT_DOUBLE_EQ(rollingRadius(0.02, 0.02), 0.01);
  EXPECT_DOUBLE_EQ(rollingRadius(0.02, 0.05), 0.0);
  EXPECT_DOUBLE_EQ(rollingRadius(0.02, -0.01), 0.02);
  // 30 steps of 0.01 rad about world y at a constant radius: the accumulator equals the one-shot
  // displacement from the touchdown orientation.
  const Mat3 R0 = rotationFromRollPitchYaw(0.1, 0.2, 0.5);
  RollingAccumulator acc;
  acc.reset(R0);
  Mat3 R = R0;
  for (int k = 0; k < 30; ++k) {
    R = Eigen::AngleAxisd(0.01, Vec3::UnitY()).toRotationMatrix() * R;
    acc.update(R, 0.02);
  }
  EXPECT_LT((acc.o - rollingDisplacement(R0, R, 0.02)).norm(), 1e-12);
  // Half the steps at half the radius: 3/4 of the distance; reset starts again from zero.
  acc.reset(R0);
  R = R0;
  for (int k = 0; k < 30; ++k) {
    R = Eigen::AngleAxisd(0.01, Vec3::UnitY()).toRotationMatrix() * R;
    acc.update(R, k < 15 ? 0.02 : 0.01);
  }
  EXPECT_LT((acc.o - Vec3(0.75 * 0.006, 0.0, 0.0)).norm(), 1e-12);
  acc.reset(R);
  EXPECT_EQ(acc.o.norm(), 0.0);
}

}  // namespace
}  // namespace proprio::legged
