// Leg odometry (eq. 8) on kinematically generated motions with the stance feet fixed in the world:
// joint angles from inverse kinematics, joint rates by central differences, so the only error is
// the difference quotient's (~1e-9 m/s).
#include <gtest/gtest.h>

#include <random>

#include "kinematic_motion.hpp"
#include "proprio/legged/compliance.hpp"
#include "proprio/legged/leg_odometry.hpp"

namespace proprio::legged {
namespace {

using test::BasePose;

// Base swaying and rotating on all axes above fixed feet.
BasePose swayingBase(double t) {
  BasePose b;
  const double w = 2.0 * M_PI * 0.8;
  const Vec3 rpy(0.08 * std::sin(w * t), 0.06 * std::sin(1.3 * w * t + 0.4), 0.1 * std::sin(0.7 * w * t));
  b.R = rotationFromRollPitchYaw(rpy.x(), rpy.y(), rpy.z());
  b.p = Vec3(0.04 * std::sin(w * t), 0.03 * std::cos(1.1 * w * t), 0.6 + 0.03 * std::sin(1.7 * w * t));
  b.v = Vec3(0.04 * w * std::cos(w * t), -0.03 * 1.1 * w * std::sin(1.1 * w * t), 0.03 * 1.7 * w * std::cos(1.7 * w * t));
  // omega_b by central difference of R (exact to ~1e-10 for this smooth motion).
  const double h = 1e-6;
  const auto R_at = [&](double s) {
    return rotationFromRollPitchYaw(0.08 * std::sin(w * s), 0.06 * std::sin(1.3 * w * s + 0.4), 0.1 * std::sin(0.7 * w * s));
  };
  b.omega_b = logSO3(R_at(t - h).transpose() * R_at(t + h)) / (2.0 * h);
  return b;
}

std::vector<Vec3> feetInWorld(const RobotModel& m, const BasePose& b0, const Eigen::VectorXd& q) {
  std::vector<Vec3> feet;
  for (const auto& leg : m.legs()) feet.push_back(b0.p + b0.R * footPosition(leg, q.segment(leg.first_joint, leg.dof)));
  return feet;
}

TEST(LegOdometry, EqualsTheBaseVelocityWithAllFeetFixed) {
  const RobotModel m = loadShippedRobot("hyq");
  const Eigen::VectorXd q0 = test::nominalStance(m);
  const std::vector<Vec3> feet = feetInWorld(m, swayingBase(0.0), q0);
  LegOdometry lo(m);
  bool stance[4] = {true, true, true, true};
  double max_err = 0.0;
  for (double t = 0.05; t < 2.0; t += 0.0731) {
    const BasePose b = swayingBase(t);
    const test::JointSample s = test::jointsAt(m, feet, swayingBase, t, q0);
    ASSERT_TRUE(lo.update(s.q, s.qd, b.omega_b, stance));
    const Vec3 v_b_true = b.R.transpose() * b.v;
    max_err = std::max(max_err, (lo.velocity() - v_b_true).norm());
    for (int l = 0; l < 4; ++l) max_err = std::max(max_err, (lo.legVelocity(l) - v_b_true).norm());
  }
  EXPECT_LT(max_err, 1e-6);
  EXPECT_EQ(lo.numStance(), 4);
}

TEST(LegOdometry, PureRotationAboutAStandingFoot) {
  // The base spins about a vertical axis through the LF foot: v_w_b = omega_w x (p_w_b - p_w_foot).
  // Dropping omega x p_b_foot (or flipping its sign) gives an error of |omega| |p| ~ 0.5 m/s.
  const RobotModel m = loadShippedRobot("hyq");
  const Eigen::VectorXd q0 = test::nominalStance(m);
  const Vec3 foot_w = footPosition(m.leg(0), q0.segment(0, 3)) + Vec3(0, 0, 0.6);
  const double rate = 0.8;  // [rad/s]
  const test::Motion spin = [&](double t) {
    BasePose b;
    b.R = rotationFromRollPitchYaw(0.0, 0.0, rate * t);
    const Vec3 r0 = Vec3(0, 0, 0.6) - foot_w;  // base origin relative to the foot at t = 0
    b.p = foot_w + b.R * r0;
    b.v = Vec3(0, 0, rate).cross(b.p - foot_w);
    b.omega_b = Vec3(0, 0, rate);
    return b;
  };
  // Only LF is on the ground; the other legs keep their joint angles.
  LegOdometry lo(m);
  bool stance[4] = {true, false, false, false};
  double max_err = 0.0;
  for (double t = 0.1; t < 1.5; t += 0.1) {
    const BasePose b = spin(t);
    const auto q_at = [&](double s) {
      const BasePose bs = spin(s);
      Eigen::VectorXd q = q0;
      q.segment(0, 3) = test::legInverseKinematics(m.leg(0), bs.R.transpose() * (foot_w - bs.p), q0.segment(0, 3));
      return q;
    };
    const double h = 1e-5;
    const Eigen::VectorXd q = q_at(t);
    const Eigen::VectorXd qd = (q_at(t + h) - q_at(t - h)) / (2.0 * h);
    ASSERT_TRUE(lo.update(q, qd, b.omega_b, stance));
    EXPECT_EQ(lo.numStance(), 1);
    const Vec3 v_b_true = b.R.transpose() * b.v;
    EXPECT_GT(v_b_true.norm(), 0.3);
    max_err = std::max(max_err, (lo.velocity() - v_b_true).norm());
    // The printed sign of the paper (J qd - omega x p) would be off by 2 |omega x p|.
    const Vec3 p = lo.footPosition(0);
    const Vec3 wrong = -(footJacobian(m.leg(0), q.segment(0, 3)) * qd.segment(0, 3) - b.omega_b.cross(p));
    EXPECT_GT((wrong - v_b_true).norm(), 0.5);
  }
  EXPECT_LT(max_err, 1e-6);
}

TEST(LegOdometry, NoMeasurementWithoutStanceLegs) {
  const RobotModel m = loadShippedRobot("hyq");
  LegOdometry lo(m);
  bool stance[4] = {false, false, false, false};
  const Eigen::VectorXd q = test::nominalStance(m);
  EXPECT_FALSE(lo.update(q, Eigen::VectorXd::Ones(12), Vec3(0.1, 0.2, 0.3), stance));
  EXPECT_FALSE(lo.valid());
  EXPECT_EQ(lo.velocity(), Vec3::Zero());
  EXPECT_TRUE(lo.legVelocity(2).allFinite());
}

TEST(LegOdometry, AnalyticJacobiansMatchCentralDifferences) {
  const RobotModel m = loadShippedRobot("hyq");
  std::mt19937 rng(11);
  std::normal_distribution<double> n(0.0, 1.0);
  LegWorkspace ws;
  for (int l = 0; l < m.numLegs(); ++l) {
    const Leg& leg = m.leg(l);
    LegVector q = leg.q_nominal, qd(leg.dof);
    for (int j = 0; j < leg.dof; ++j) {
      q[j] += 0.3 * n(rng);
      qd[j] = 2.0 * n(rng);
    }
    const Vec3 omega(n(rng), n(rng), n(rng));
    LegVelocityJacobians Jac;
    legBaseVelocity(leg, q, qd, omega, ws, &Jac);
    const double h = 1e-6;
    for (int j = 0; j < leg.dof; ++j) {
      LegVector qp = q, qm = q, qdp = qd, qdm = qd;
      qp[j] += h;
      qm[j] -= h;
      qdp[j] += h;
      qdm[j] -= h;
      const Vec3 dq = (legBaseVelocity(leg, qp, qd, omega, ws) - legBaseVelocity(leg, qm, qd, omega, ws)) / (2 * h);
      const Vec3 dqd = (legBaseVelocity(leg, q, qdp, omega, ws) - legBaseVelocity(leg, q, qdm, omega, ws)) / (2 * h);
      EXPECT_LT((Jac.d_q.col(j) - dq).norm(), 1e-7) << "leg " << l << " joint " << j;
      EXPECT_LT((Jac.d_qd.col(j) - dqd).norm(), 1e-7);
    }
    for (int k = 0; k < 3; ++k) {
      Vec3 wp = omega, wm = omega;
      wp[k] += h;
      wm[k] -= h;
      const Vec3 dw = (legBaseVelocity(leg, q, qd, wp, ws) - legBaseVelocity(leg, q, qd, wm, ws)) / (2 * h);
      EXPECT_LT((Jac.d_omega.col(k) - dw).norm(), 1e-7);
    }
  }
}

TEST(LegOdometry, RollingFeetAddTheRateOfTheRollingDisplacement) {
  // legRollingVelocity through LegKinematicsCache::updateBaseVelocities(qd, omega_b, up_b) is the
  // time derivative of compliance.hpp's rollingDisplacement (the contact points' model), base
  // frame: a central difference of r Log(R_w_foot(t) R_w_foot(0)^T) x e_z with R_w_foot(t) =
  // R_w_b Exp(omega_b t) R_b_foot(q + qd t).
  const RobotModel m = loadShippedRobot("hyq");
  std::mt19937 rng(3);
  std::normal_distribution<double> n(0.0, 1.0);
  LegKinematicsCache kin(m), kin_t(m);
  for (int trial = 0; trial < 20; ++trial) {
    Eigen::VectorXd q = test::nominalStance(m), qd(m.numJoints());
    for (int j = 0; j < m.numJoints(); ++j) {
      q[j] += 0.2 * n(rng);
      qd[j] = 1.5 * n(rng);
    }
    const Vec3 omega_b = 0.5 * Vec3(n(rng), n(rng), n(rng));
    const Mat3 R_w_b = rotationFromRollPitchYaw(0.2 * n(rng), 0.2 * n(rng), n(rng));
    const Vec3 up_b = R_w_b.transpose() * Vec3::UnitZ();
    kin.update(q);
    kin.updateBaseVelocities(qd, omega_b);
    std::vector<Vec3> v_still;
    for (int l = 0; l < m.numLegs(); ++l) v_still.push_back(kin.baseVelocity(l));
    kin.updateBaseVelocities(qd, omega_b, up_b);
    const double h = 1e-6;
    auto footRotationAt = [&](double t, int l) {
      const Eigen::VectorXd q_t = q + t * qd;
      kin_t.update(q_t);
      return Mat3(R_w_b * expSO3(t * omega_b) * kin_t.footRotation(l));
    };
    for (int l = 0; l < m.numLegs(); ++l) {
      const double r = m.leg(l).foot_radius;
      ASSERT_GT(r, 0.0);
      const Mat3 R0 = footRotationAt(0.0, l);
      const Vec3 o_plus = rollingDisplacement(R0, footRotationAt(h, l), r);
      const Vec3 o_minus = rollingDisplacement(R0, footRotationAt(-h, l), r);
      const Vec3 rate_b = R_w_b.transpose() * (o_plus - o_minus) / (2.0 * h);
      const Vec3 added = kin.baseVelocity(l) - v_still[static_cast<std::size_t>(l)];
      EXPECT_LE((added - rate_b).norm(), 1e-7) << "leg " << l << " trial " << trial;
      EXPECT_GT(added.norm(), 1e-3);
      EXPECT_NEAR(added.dot(up_b), 0.0, 1e-12);  // rolling moves the centre along the ground
    }
  }
}

}  // namespace
}  // namespace proprio::legged
