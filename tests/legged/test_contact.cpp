// GRF and contact (eqs. 3-4) on kinematically generated torques: tau from core's inverse dynamics
// with a known foot force, so the estimate must return that force to round-off.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <random>

#include "kinematic_motion.hpp"
#include "proprio/core/error.hpp"
#include "proprio/legged/contact.hpp"

namespace proprio::legged {
namespace {

struct GrfCase {
  Eigen::VectorXd q, qd, tau;
  std::vector<Vec3> F;  // true force on each foot, base frame [N]
  Vec3 omega_b, g_b;
};

// Torques of every leg holding force F_l with the base rotating at omega_b (no leg or base
// acceleration, so that tau - h = -J^T F exactly).
GrfCase makeCase(const RobotModel& m, std::mt19937& rng, const std::vector<Vec3>& F) {
  std::normal_distribution<double> n(0.0, 1.0);
  GrfCase c;
  c.q = test::nominalStance(m);
  c.qd = Eigen::VectorXd(m.numJoints());
  for (int j = 0; j < m.numJoints(); ++j) {
    c.q[j] += 0.2 * n(rng);
    c.qd[j] = 1.5 * n(rng);
  }
  c.tau = Eigen::VectorXd::Zero(m.numJoints());
  c.omega_b = Vec3(n(rng), n(rng), n(rng)) * 0.8;
  c.g_b = rotationFromRollPitchYaw(0.2 * n(rng), 0.2 * n(rng), n(rng)).transpose() * Vec3(0, 0, -kStandardGravity);
  c.F = F;
  LegWorkspace ws;
  for (int l = 0; l < m.numLegs(); ++l) {
    const Leg& leg = m.leg(l);
    BaseMotion base;
    base.omega_b = c.omega_b;
    base.f_b = -c.g_b;
    LegVector tau(leg.dof);
    const LegVector zero = LegVector::Zero(leg.dof);
    legInverseDynamics(leg, c.q.segment(leg.first_joint, leg.dof), c.qd.segment(leg.first_joint, leg.dof), zero, base,
                       ws, tau, &c.F[static_cast<std::size_t>(l)]);
    c.tau.segment(leg.first_joint, leg.dof) = tau;
  }
  return c;
}

TEST(Contact, DefaultThresholdIs035OfTheStaticLoadPerLeg) {
  const RobotModel m = loadShippedRobot("hyq");
  ContactDetector d(m, ContactOptions{}, kStandardGravity);
  EXPECT_NEAR(d.epsilon(), 0.35 * m.totalMass() * kStandardGravity / 4.0, 1e-12);
  EXPECT_GT(d.epsilon(), 65.0);  // HyQ: ~ 86 kg -> ~ 74 N, above the 60 N swing-leg residual
  EXPECT_LT(d.epsilon(), 80.0);
  ContactOptions abs;
  abs.epsilon_n = 75.0;
  EXPECT_DOUBLE_EQ(ContactDetector(m, abs, kStandardGravity).epsilon(), 75.0);
}

TEST(Contact, RecoversTheFootForceFromTorquesExactly) {
  const RobotModel m = loadShippedRobot("hyq");
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> u(-200.0, 200.0);
  ContactDetector d(m, ContactOptions{}, kStandardGravity);
  for (int trial = 0; trial < 20; ++trial) {
    std::vector<Vec3> F;
    for (int l = 0; l < m.numLegs(); ++l) F.emplace_back(u(rng), u(rng), 300.0 + u(rng));
    const GrfCase c = makeCase(m, rng, F);
    d.update(0.001 * trial, c.q, c.qd, c.tau, c.omega_b, c.g_b);
    for (int l = 0; l < m.numLegs(); ++l) {
      EXPECT_LT((d.leg(l).F_b_foot - F[static_cast<std::size_t>(l)]).norm(), 1e-8) << "leg " << l;
      EXPECT_NEAR(d.leg(l).force_norm, F[static_cast<std::size_t>(l)].norm(), 1e-8);
      EXPECT_TRUE(d.leg(l).alpha);
    }
  }
}

TEST(Contact, DroppingTheRotationOrGravityTermsIsDetected) {
  // The same torques interpreted without the base rotation give a different force: the h term
  // matters (this guards against passing omega_b = 0 or the wrong g_b).
  const RobotModel m = loadShippedRobot("hyq");
  std::mt19937 rng(3);
  const GrfCase c = makeCase(m, rng, std::vector<Vec3>(4, Vec3(0, 0, 0)));
  ContactDetector d(m, ContactOptions{}, kStandardGravity);
  d.update(0.0, c.q, c.qd, c.tau, c.omega_b, c.g_b);
  for (int l = 0; l < 4; ++l) EXPECT_LT(d.leg(l).force_norm, 1e-8);
  d.update(0.001, c.q, c.qd, c.tau, Vec3::Zero(), Vec3(0, 0, -kStandardGravity));
  double max_err = 0.0;
  for (int l = 0; l < 4; ++l) max_err = std::max(max_err, d.leg(l).force_norm);
  EXPECT_GT(max_err, 1.0);
}

// A leg whose vertical force follows a given profile; returns the alpha sequence of leg 0.
std::vector<bool> alphaSequence(const RobotModel& m, const ContactOptions& o, const std::vector<double>& fz,
                                double dt) {
  std::mt19937 rng(1);
  ContactDetector d(m, o, kStandardGravity);
  std::vector<bool> out;
  for (std::size_t k = 0; k < fz.size(); ++k) {
    std::vector<Vec3> F(4, Vec3(0, 0, 400.0));
    F[0] = Vec3(0, 0, fz[k]);
    const GrfCase c = makeCase(m, rng, F);
    d.update(static_cast<double>(k) * dt, c.q, c.qd, c.tau, c.omega_b, c.g_b);
    out.push_back(d.leg(0).alpha);
    EXPECT_EQ(d.numStance(), static_cast<int>(d.leg(0).alpha) + 3);
  }
  return out;
}

TEST(Contact, SingleThresholdHysteresisAndDwell) {
  const RobotModel m = loadShippedRobot("hyq");
  ContactOptions o;
  o.epsilon_n = 50.0;
  // Chatter around the threshold: 55, 45, 55, 45, ... then well above, then well below.
  std::vector<double> fz;
  for (int k = 0; k < 6; ++k) fz.push_back(k % 2 == 0 ? 55.0 : 45.0);
  fz.insert(fz.end(), {100.0, 100.0, 10.0, 10.0});
  const auto plain = alphaSequence(m, o, fz, 0.001);
  const std::vector<bool> expect_plain = {true, false, true, false, true, false, true, true, false, false};
  EXPECT_EQ(plain, expect_plain);

  o.hysteresis_n = 20.0;  // on above 60, off below 40
  const auto hyst = alphaSequence(m, o, fz, 0.001);
  const std::vector<bool> expect_hyst = {true, true, true, true, true, true, true, true, false, false};
  EXPECT_EQ(hyst, expect_hyst);

  o.hysteresis_n = 0.0;
  o.min_dwell_s = 0.0025;  // a state is held for at least 2.5 ms
  const auto dwell = alphaSequence(m, o, fz, 0.001);
  // t=0 on; t=1,2 ms held (dwell); t=3 ms: 45 -> off; 4,5 held; t=6 ms: 100 -> on; ...
  const std::vector<bool> expect_dwell = {true, true, true, false, false, false, true, true, true, false};
  EXPECT_EQ(dwell, expect_dwell);
}

TEST(Contact, LegInertiaRemovesTheTorquesOfAnAcceleratingSwingLeg) {
  // Every leg swings on q(t) = q0 + A sin(w t) (2.5 Hz, 0.4 rad: about 100 rad/s^2 peak) with no
  // ground force while the base rocks and heaves; the torques are the legs' full inverse dynamics.
  // The paper's h (qdd = 0, no base acceleration) reads the legs' inertia as a load; with
  // `inertia` the detector differentiates qd (30 Hz low-pass) and uses the base's measured
  // motion, and what is left is the low-pass's lag.
  const RobotModel m = loadShippedRobot("hyq");
  const Eigen::VectorXd q0 = test::nominalStance(m);
  const double w = 2.0 * M_PI * 2.5, A = 0.4, dt = 1e-3;
  ContactOptions paper_o, inertia_o;
  inertia_o.inertia = true;
  ContactDetector paper(m, paper_o, kStandardGravity), inertia(m, inertia_o, kStandardGravity);
  double sum_paper = 0.0, sum_inertia = 0.0, max_inertia = 0.0;
  int n = 0;
  LegWorkspace ws;
  for (int k = 0; k <= 2000; ++k) {
    const double t = k * dt;
    Eigen::VectorXd q(m.numJoints()), qd(m.numJoints()), qdd(m.numJoints()), tau(m.numJoints());
    for (int j = 0; j < m.numJoints(); ++j) {
      const double ph = 0.7 * j;
      q[j] = q0[j] + A * std::sin(w * t + ph);
      qd[j] = A * w * std::cos(w * t + ph);
      qdd[j] = -A * w * w * std::sin(w * t + ph);
    }
    BaseMotion base;
    base.omega_b = Vec3(0.3 * std::sin(3.0 * t), 0.2 * std::cos(2.0 * t), 0.1);
    base.domega_b = Vec3(0.9 * std::cos(3.0 * t), -0.4 * std::sin(2.0 * t), 0.0);
    const Vec3 g_b(0.0, 0.0, -kStandardGravity);
    base.f_b = -g_b + Vec3(0.5 * std::sin(4.0 * t), 0.0, 3.0 * std::sin(2.0 * M_PI * 1.4 * t));
    for (int l = 0; l < m.numLegs(); ++l) {
      const Leg& leg = m.leg(l);
      LegVector tau_l(leg.dof);
      legInverseDynamics(leg, q.segment(leg.first_joint, leg.dof), qd.segment(leg.first_joint, leg.dof),
                         qdd.segment(leg.first_joint, leg.dof), base, ws, tau_l);
      tau.segment(leg.first_joint, leg.dof) = tau_l;
    }
    paper.update(t, q, qd, tau, base, g_b);
    inertia.update(t, q, qd, tau, base, g_b);
    if (t < 0.5) continue;  // the low-pass settles
    for (int l = 0; l < m.numLegs(); ++l) {
      sum_paper += std::pow(paper.leg(l).force_norm, 2);
      sum_inertia += std::pow(inertia.leg(l).force_norm, 2);
      max_inertia = std::max(max_inertia, inertia.leg(l).force_norm);
      EXPECT_FALSE(inertia.leg(l).alpha) << "t " << t << " leg " << l;
    }
    n += m.numLegs();
  }
  const double rms_paper = std::sqrt(sum_paper / n), rms_inertia = std::sqrt(sum_inertia / n);
  std::printf("swinging legs, |F| RMS: paper's h %.1f N, with the legs' inertia %.1f N (max %.1f N)\n", rms_paper,
              rms_inertia, max_inertia);
  EXPECT_GT(rms_paper, 30.0);
  EXPECT_LT(rms_inertia, 0.2 * rms_paper);
  EXPECT_LT(max_inertia, paper.epsilon());
}

TEST(Contact, LegInertiaKeepsTheStanceForce) {
  // A held foot force (makeCase: no accelerations) is recovered with inertia on as well.
  const RobotModel m = loadShippedRobot("hyq");
  std::mt19937 rng(5);
  const std::vector<Vec3> F{Vec3(10, -5, 250), Vec3(0, 0, 0), Vec3(-20, 8, 180), Vec3(3, 1, 90)};
  const GrfCase c = makeCase(m, rng, F);
  ContactOptions o;
  o.inertia = true;
  ContactDetector d(m, o, kStandardGravity);
  for (int k = 0; k < 3; ++k) d.update(0.001 * k, c.q, c.qd, c.tau, c.omega_b, c.g_b);
  for (int l = 0; l < m.numLegs(); ++l)
    EXPECT_LE((d.leg(l).F_b_foot - F[static_cast<std::size_t>(l)]).norm(), 1e-9 * (1.0 + F[static_cast<std::size_t>(l)].norm()));
  EXPECT_EQ(d.jointAccelerations().norm(), 0.0);  // constant qd
}

TEST(Contact, OptionsAreValidated) {
  const RobotModel m = loadShippedRobot("hyq");
  ContactOptions o;
  o.epsilon_fraction = -1.0;
  EXPECT_THROW(ContactDetector(m, o, kStandardGravity), InputError);
  o = ContactOptions{};
  o.epsilon_n = 10.0;
  o.hysteresis_n = 25.0;
  EXPECT_THROW(ContactDetector(m, o, kStandardGravity), InputError);
  o = ContactOptions{};
  o.min_dwell_s = std::nan("");
  EXPECT_THROW(o.validate(), InputError);
  o = ContactOptions{};
  o.qdd_cutoff_hz = 0.0;
  EXPECT_THROW(o.validate(), InputError);
  o = ContactOptions{};
  o.qdd_max_dt_s = -1.0;
  EXPECT_THROW(o.validate(), InputError);
}

}  // namespace
}  // namespace proprio::legged
