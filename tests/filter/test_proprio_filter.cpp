// The streaming filter on a kinematically generated standing-and-swaying motion (all feet fixed,
// exact IMU from core's idealImuReading, torques from core's inverse dynamics with the static
// foot loads), input rejection, and the YAML options.
#include <gtest/gtest.h>

#include "kinematic_motion.hpp"
#include "proprio/core/error.hpp"
#include "proprio/filter/options_yaml.hpp"
#include "proprio/filter/proprio_filter.hpp"

namespace proprio::filter {
namespace {

constexpr double kDeg = M_PI / 180.0;

test::BasePose sway(double t) {
  test::BasePose b;
  const double w = 2.0 * M_PI * 0.5;
  const auto R_at = [&](double s) { return rotationFromRollPitchYaw(0.05 * std::sin(w * s), 0.04 * std::sin(1.3 * w * s), 0.0); };
  b.R = R_at(t);
  b.p = Vec3(0.02 * std::sin(w * t), 0.0, 0.6 + 0.02 * std::sin(2 * w * t));
  b.v = Vec3(0.02 * w * std::cos(w * t), 0.0, 0.04 * w * std::cos(2 * w * t));
  b.a = Vec3(-0.02 * w * w * std::sin(w * t), 0.0, -0.08 * w * w * std::sin(2 * w * t));
  const double h = 1e-5;
  b.omega_b = logSO3(R_at(t - h).transpose() * R_at(t + h)) / (2 * h);
  const Vec3 wp = logSO3(R_at(t).transpose() * R_at(t + 2 * h)) / (2 * h);
  const Vec3 wm = logSO3(R_at(t - 2 * h).transpose() * R_at(t)) / (2 * h);
  b.domega_b = (wp - wm) / (2 * h);
  return b;
}

struct Fixture {
  std::shared_ptr<const RobotModel> model = std::make_shared<const RobotModel>(loadShippedRobot("hyq"));
  ImuExtrinsics mount;
  std::vector<Vec3> feet;
  Fixture() {
    mount.R_b_imu = rotationFromRollPitchYaw(M_PI, 0.0, M_PI / 4);
    mount.p_b_imu = Vec3(0.316, 0.0, 0.089);
    const test::BasePose b0 = sway(0.0);
    const Eigen::VectorXd q0 = test::nominalStance(*model);
    for (const auto& leg : model->legs())
      feet.push_back(b0.p + b0.R * footPosition(leg, q0.segment(leg.first_joint, leg.dof)));
  }
};

TEST(ProprioFilter, TracksAKinematicMotionWithExactSensors) {
  Fixture fx;
  FilterOptions o;
  // The sway's own acceleration (up to 0.8 m/s^2) tilts the measured gravity by up to ~5 deg; with
  // exact leg odometry, removing the base acceleration it implies leaves the true gravity.
  o.nlo.remove_legodom_acceleration = true;
  ProprioFilter f(fx.model, fx.mount, o);
  const test::BasePose b0 = sway(0.0);
  f.setInitialState(b0.R, b0.p, b0.v, Vec3::Zero());
  Eigen::VectorXd q = test::nominalStance(*fx.model);
  const Eigen::VectorXd tau = Eigen::VectorXd::Constant(12, 0.0);
  double max_v_err = 0.0, max_tilt = 0.0;
  for (int k = 0; k <= 4000; ++k) {
    const double t = 1e-3 * k;
    const test::BasePose b = sway(t);
    const test::JointSample s = test::jointsAt(*fx.model, fx.feet, sway, t, q);
    q = s.q;
    // Torques that hold 150 N on every foot (all legs in contact).
    Eigen::VectorXd tq(12);
    LegWorkspace ws;
    for (const auto& leg : fx.model->legs()) {
      LegVector tl(leg.dof);
      BaseMotion bm;
      bm.omega_b = b.omega_b;
      bm.f_b = b.R.transpose() * Vec3(0, 0, kStandardGravity);
      const Vec3 F = b.R.transpose() * Vec3(0, 0, 150.0);
      legInverseDynamics(leg, s.q.segment(leg.first_joint, leg.dof), s.qd.segment(leg.first_joint, leg.dof),
                         LegVector::Zero(leg.dof), bm, ws, tl, &F);
      tq.segment(leg.first_joint, leg.dof) = tl;
    }
    const ImuReading imu = idealImuReading(fx.mount, b.R, b.omega_b, b.domega_b, b.a, Vec3(0, 0, -kStandardGravity));
    legged::LeggedSample in;
    in.t = t;
    in.gyro = imu.gyro;
    in.acc = imu.acc;
    in.q = s.q;
    in.qd = s.qd;
    in.tau = tq;
    ASSERT_TRUE(f.update(in));
    if (k > 500) {
      max_v_err = std::max(max_v_err, (f.velocity() - b.v).norm());
      max_tilt = std::max(max_tilt, test::tiltError(f.rotation(), b.R));
    }
    for (int l = 0; l < 4; ++l) {
      ASSERT_NEAR(f.contacts().leg(l).force_norm, 150.0, 0.5);  // g_b from the estimated attitude
      ASSERT_TRUE(f.contacts().leg(l).alpha);
    }
    // Exact leg odometry in the base frame (the feet are fixed), up to the gyro-bias estimate's
    // lever arm |b| |p_b_foot| (< 1 m).
    ASSERT_LT((f.legOdometry().velocity() - b.R.transpose() * b.v).norm(), 1e-6 + f.gyroBiasBase().norm());
  }
  EXPECT_LT(max_tilt, 0.3 * kDeg);  // the sway's own accelerations disturb the gravity direction
  EXPECT_LT(max_v_err, 0.01);
  EXPECT_LT((f.position() - sway(4.0).p).norm(), 0.01);
  EXPECT_EQ(f.stats().legodom_missing, 0);
  EXPECT_TRUE(f.varPosition().allFinite());
  EXPECT_GT(f.varVelocity().minCoeff(), 0.0);
}

TEST(ProprioFilter, RejectsNonFiniteInputAndTimeGoingBackwards) {
  Fixture fx;
  ProprioFilter f(fx.model, fx.mount, FilterOptions{});
  const Eigen::VectorXd q = test::nominalStance(*fx.model);
  const Eigen::VectorXd z = Eigen::VectorXd::Zero(12);
  legged::LeggedSample in;
  in.acc = fx.mount.R_b_imu.transpose() * Vec3(0, 0, kStandardGravity);
  in.q = q;
  in.qd = z;
  in.tau = z;
  in.t = 0.0;
  EXPECT_TRUE(f.update(in));
  in.t = 0.001;
  in.gyro.x() = std::nan("");
  EXPECT_FALSE(f.update(in));
  in.gyro.x() = 0.0;
  in.t = 0.0;
  EXPECT_FALSE(f.update(in));
  in.t = 0.002;
  EXPECT_TRUE(f.update(in));
  in.t = 0.5;  // a 498 ms gap
  EXPECT_TRUE(f.update(in));
  EXPECT_EQ(f.stats().rejected_samples, 2);
  EXPECT_EQ(f.stats().time_gaps, 1);
  EXPECT_EQ(f.stats().legodom_missing, 2);  // no torque: no stance leg
  EXPECT_TRUE(f.position().allFinite());
  EXPECT_TRUE(f.rotation().allFinite());
}

TEST(FilterOptionsYaml, DefaultsRoundTripBitForBit) {
  FilterOptions o;
  o.nlo.k_p = 0.1 + 0.2;  // not exactly representable in short decimal
  o.init.attitude = InitialAttitude::kRollPitchYaw;
  o.init.rpy = Vec3(0.1, -0.2, 1.0 / 3.0);
  o.xkf.enabled = false;
  const std::string text = filterOptionsToYaml(o);
  const FilterOptions back = filterOptionsFromYaml(YAML::Load(text), "<text>");
  EXPECT_EQ(filterOptionsToYaml(back), text);
  EXPECT_EQ(back.nlo.k_p, o.nlo.k_p);
  EXPECT_EQ(back.init.rpy, o.init.rpy);
  EXPECT_FALSE(back.xkf.enabled);
  EXPECT_EQ(back.init.attitude, InitialAttitude::kRollPitchYaw);
}

TEST(FilterOptionsYaml, AbsentKeysKeepDefaultsAndEmptyIsDefault) {
  const FilterOptions o = filterOptionsFromYaml(YAML::Load("contact: {epsilon_n: 80}\n"), "c.yaml");
  EXPECT_EQ(o.contact.epsilon_n, 80.0);
  EXPECT_EQ(o.nlo.k_p, NloOptions{}.k_p);
  EXPECT_EQ(filterOptionsToYaml(filterOptionsFromYaml(YAML::Node(), "x")), filterOptionsToYaml(FilterOptions{}));
}

TEST(FilterOptionsYaml, ErrorsCarryLineAndColumn) {
  const auto expectError = [](const std::string& text, ErrorKind kind, int line, int column, const std::string& what) {
    try {
      filterOptionsFromYaml(YAML::Load(text), "cfg.yaml");
      ADD_FAILURE() << "no error for: " << text;
    } catch (const InputError& e) {
      EXPECT_EQ(e.kind(), kind) << e.what();
      EXPECT_EQ(e.file(), "cfg.yaml");
      EXPECT_EQ(e.line(), line) << e.what();
      EXPECT_EQ(e.column(), column) << e.what();
      EXPECT_NE(std::string(e.what()).find(what), std::string::npos) << e.what();
    }
  };
  expectError("nlo:\n  k_p: 1\n  kp_typo: 2\n", ErrorKind::kBadValue, 3, 3, "unknown key 'filter.nlo.kp_typo'");
  expectError("contact:\n  epsilon_n: abc\n", ErrorKind::kBadValue, 2, 14, "epsilon_n");
  expectError("kf: 3\n", ErrorKind::kBadValue, 1, 5, "expected a map");
  expectError("init:\n  attitude: magic\n", ErrorKind::kBadValue, 2, 13, "expected one of accelerometer, rpy");
  expectError("nlo:\n  sigma: 0.5\n", ErrorKind::kBadOption, 1, 1, "sigma");
}

}  // namespace
}  // namespace proprio::filter
