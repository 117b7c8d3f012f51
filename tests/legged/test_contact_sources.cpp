// Contact sources other than joint torques (contact.hpp): foot force sensors (per-leg calibration
// F = max(0, scale (raw - offset)) and on/off hysteresis) and given contact flags.
#include <gtest/gtest.h>

#include <vector>

#include "proprio/core/error.hpp"
#include "proprio/core/imu.hpp"
#include "proprio/core/robot_loader.hpp"
#include "proprio/legged/contact.hpp"

namespace proprio::legged {
namespace {

const Vec3 kGw(0.0, 0.0, -kStandardGravity);


ContactOptions footOptions(double on_n, double off_n) {
  ContactOptions o;
  o.source = ContactSource::kFootForce;
  o.foot.on_n = on_n;
  o.foot.off_n = off_n;
  return o;
}

TEST(ContactSources, FootForceCalibrationPerLeg) {
  const RobotModel m = loadShippedRobot("hyq");
  ContactOptions o = footOptions(100.0, 50.0);
  o.foot.scale = {0.5, 1.0, 2.0, 4.0};
  o.foot.offset = {10.0, -5.0, 0.0, 100.0};
  ContactDetector d(m, o, kStandardGravity);
  EXPECT_DOUBLE_EQ(d.calibratedForce(0, 210.0), 100.0);  // 0.5 (210 - 10)
  EXPECT_DOUBLE_EQ(d.calibratedForce(1, 45.0), 50.0);    // 1 (45 + 5)
  EXPECT_DOUBLE_EQ(d.calibratedForce(2, 30.0), 60.0);
  EXPECT_DOUBLE_EQ(d.calibratedForce(3, 90.0), 0.0);     // below the offset: no pull, 0 N
  EXPECT_DOUBLE_EQ(d.epsilon(), 75.0);                    // the centre of the band
  // One value for every leg.
  ContactOptions one = footOptions(100.0, 50.0);
  one.foot.scale = {2.0};
  one.foot.offset = {3.0};
  ContactDetector d1(m, one, kStandardGravity);
  for (int l = 0; l < 4; ++l) EXPECT_DOUBLE_EQ(d1.calibratedForce(l, 13.0), 20.0);
  // The force is put along the estimated vertical, so its world z is the reading.
  const Mat3 R_w_b = rotationFromRollPitchYaw(0.3, -0.2, 1.0);
  const Vec3 g_b = R_w_b.transpose() * kGw;
  Eigen::VectorXd raw(4);
  raw << 213.0, 13.0, 63.0, 3.0;
  d1.updateFromFeet(0.0, raw, g_b);
  EXPECT_NEAR((R_w_b * d1.leg(0).F_b_foot).z(), 420.0, 1e-9);
  EXPECT_NEAR((R_w_b * d1.leg(0).F_b_foot).head<2>().norm(), 0.0, 1e-9);
  EXPECT_DOUBLE_EQ(d1.leg(0).force_norm, 420.0);
  EXPECT_TRUE(d1.leg(0).alpha);
  EXPECT_FALSE(d1.leg(1).alpha);  // 20 N
  EXPECT_TRUE(d1.leg(2).alpha);   // 120 N
  EXPECT_FALSE(d1.leg(3).alpha);  // 0 N
}

TEST(ContactSources, FootForceHysteresisSwitchesExactlyAndDoesNotChatter) {
  const RobotModel m = loadShippedRobot("hyq");
  ContactDetector d(m, footOptions(100.0, 50.0), kStandardGravity);
  // Leg 0's force [N] over samples, and the flag wanted after each: on only above 100, off only
  // at or below 50; bounces inside the band never switch.
  const std::vector<std::pair<double, bool>> seq = {
      {0.0, false},   {99.0, false},  {100.0, false}, {100.0001, true}, {60.0, true},   {99.0, true},
      {50.0001, true}, {70.0, true},  {50.0, false},  {99.9, false},    {51.0, false},  {100.0, false},
      {130.0, true},  {49.0, false}};
  Eigen::VectorXd raw = Eigen::VectorXd::Zero(4);
  int switches = 0;
  bool prev = false;
  for (std::size_t k = 0; k < seq.size(); ++k) {
    raw[0] = seq[k].first;
    d.updateFromFeet(0.001 * static_cast<double>(k), raw, kGw);
    EXPECT_EQ(d.leg(0).alpha, seq[k].second) << "sample " << k << ", " << seq[k].first << " N";
    switches += d.leg(0).alpha != prev ? 1 : 0;
    prev = d.leg(0).alpha;
  }
  EXPECT_EQ(switches, 4);  // on at 100.0001, off at 50, on at 130, off at 49
  // Noise of +-20 N about 75 N (inside the band) after touchdown: one switch, none after.
  ContactDetector n(m, footOptions(100.0, 50.0), kStandardGravity);
  raw[0] = 0.0;
  n.updateFromFeet(0.0, raw, kGw);
  raw[0] = 150.0;
  n.updateFromFeet(0.001, raw, kGw);
  ASSERT_TRUE(n.leg(0).alpha);
  for (int k = 0; k < 1000; ++k) {
    raw[0] = 75.0 + ((k * 7919) % 41 - 20);
    n.updateFromFeet(0.002 + 0.001 * k, raw, kGw);
    ASSERT_TRUE(n.leg(0).alpha) << k;
  }
  // Without the band (the paper's single threshold at 75 N) the same noise chatters.
  ContactDetector c(m, footOptions(75.0001, 75.0), kStandardGravity);
  int chatter = 0;
  bool was = false;
  for (int k = 0; k < 1000; ++k) {
    raw[0] = 75.0 + ((k * 7919) % 41 - 20);
    c.updateFromFeet(0.001 * k, raw, kGw);
    chatter += c.leg(0).alpha != was ? 1 : 0;
    was = c.leg(0).alpha;
  }
  EXPECT_GT(chatter, 100);
}

TEST(ContactSources, FootForceThresholdsFromTheStaticLoad) {
  const RobotModel m = loadShippedRobot("hyq");
  ContactOptions o;
  o.source = ContactSource::kFootForce;
  ContactDetector d(m, o, kStandardGravity);
  const double load = m.totalMass() * kStandardGravity / 4.0;
  EXPECT_NEAR(d.footOn(), 0.30 * load, 1e-9);
  EXPECT_NEAR(d.footOff(), 0.15 * load, 1e-9);
}

TEST(ContactSources, GivenFlagsShareTheWeight) {
  const RobotModel m = loadShippedRobot("hyq");
  ContactOptions o;
  o.source = ContactSource::kGiven;
  ContactDetector d(m, o, kStandardGravity);
  Eigen::VectorXd flags(4);
  flags << 1, 0, 0, 1;
  d.updateFromFeet(0.0, flags, kGw);
  const double half = 0.5 * m.totalMass() * kStandardGravity;
  EXPECT_TRUE(d.leg(0).alpha);
  EXPECT_FALSE(d.leg(1).alpha);
  EXPECT_FALSE(d.leg(2).alpha);
  EXPECT_TRUE(d.leg(3).alpha);
  EXPECT_NEAR(d.leg(0).F_b_foot.z(), half, 1e-9);
  EXPECT_DOUBLE_EQ(d.leg(1).force_norm, 0.0);
  EXPECT_EQ(d.numStance(), 2);
  // Tilted: the share along the estimated vertical.
  const Mat3 R_w_b = rotationFromRollPitchYaw(-0.2, 0.25, 0.5);
  d.updateFromFeet(0.0005, flags, R_w_b.transpose() * kGw);
  EXPECT_NEAR((R_w_b * d.leg(3).F_b_foot - Vec3(0, 0, half)).norm(), 0.0, 1e-9);
  EXPECT_DOUBLE_EQ(d.leg(2).force_norm, 0.0);
  // A sample without flags: no contact (and no allocation either way).
  d.updateFromFeet(0.001, Eigen::VectorXd(), kGw);
  EXPECT_EQ(d.numStance(), 0);
}

TEST(ContactSources, TheSampleOverloadDispatchesOnTheSource) {
  const RobotModel m = loadShippedRobot("hyq");
  LeggedSample s(m.numJoints());
  s.foot_force = Eigen::VectorXd::Constant(4, 300.0);
  s.foot_contact = Eigen::VectorXd::Zero(4);
  BaseMotion base;
  base.f_b = -kGw;
  ContactDetector f(m, footOptions(100.0, 50.0), kStandardGravity);
  f.update(s, base, kGw);
  EXPECT_EQ(f.numStance(), 4);  // tau is zero: the torques are not used
  ContactOptions g;
  g.source = ContactSource::kGiven;
  ContactDetector dg(m, g, kStandardGravity);
  dg.update(s, base, kGw);
  EXPECT_EQ(dg.numStance(), 0);
}

TEST(ContactSources, BadCalibrationIsRefusedNamingTheKey) {
  const RobotModel m = loadShippedRobot("hyq");
  const auto refused = [&](ContactOptions o, const std::string& key) {
    try {
      ContactDetector d(m, o, kStandardGravity);
      ADD_FAILURE() << "accepted, expected an error naming " << key;
    } catch (const InputError& e) {
      EXPECT_EQ(e.kind(), ErrorKind::kBadOption);
      EXPECT_NE(std::string(e.what()).find(key), std::string::npos) << e.what();
    }
  };
  ContactOptions o = footOptions(100.0, 50.0);
  o.foot.scale = {1.0, 1.0};
  refused(o, "foot_force.scale");
  o = footOptions(100.0, 50.0);
  o.foot.scale = {0.0};
  refused(o, "foot_force.scale");
  o = footOptions(100.0, 50.0);
  o.foot.offset = {1.0, 2.0, 3.0};
  refused(o, "foot_force.offset");
  refused(footOptions(50.0, 60.0), "on threshold");
}

}  // namespace
}  // namespace proprio::legged
