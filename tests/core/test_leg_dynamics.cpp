// Leg inverse dynamics (RNEA) checked by independent routes that use only the reference
// kinematics of the description (robots_in_code.hpp) and numerical differentiation:
//   (a) static gravity torques = dV/dq from the link CoM Jacobians;
//   (b) fixed base: M qdd + c + g against the Euler-Lagrange equations of L = T - V;
//   (c) moving base: joint torques by d'Alembert's principle and the wrench on the base by the
//       rate of change of the leg's linear and angular momentum;
//   (d) a foot force changes tau by exactly -J^T F;
//   (e) legBiasTorques and grfFromTorques.
#include <gtest/gtest.h>

#include <Eigen/SVD>
#include <random>

#include "proprio/core/imu.hpp"
#include "robots_in_code.hpp"

namespace proprio {
namespace {

using Eigen::VectorXd;
using test::CodeRobot;
using test::RefLeg;

struct NamedRobot {
  std::string name;
  CodeRobot robot;
};

std::vector<NamedRobot> allRobots() {
  return {{"planar", test::planarLeg()},
          {"biped", test::biped()},
          {"hexapod", test::hexapod()},
          {"fixed_chain", test::fixedJointLeg()},
          {"hyq", test::hyq()},
          {"unitree_like base trunk", test::unitreeLike("trunk")},
          {"unitree_like base base", test::unitreeLike("base")}};
}

VectorXd randomVec(std::mt19937& rng, int n, double range) {
  std::uniform_real_distribution<double> u(-range, range);
  VectorXd v(n);
  for (int i = 0; i < n; ++i) v[i] = u(rng);
  return v;
}

Vec3 randomVec3(std::mt19937& rng, double range) { return randomVec(rng, 3, range); }

VectorXd inverseDynamics(const Leg& leg, const VectorXd& q, const VectorXd& qd, const VectorXd& qdd,
                         const BaseMotion& base, const Vec3* F = nullptr, Wrench* on_base = nullptr) {
  LegWorkspace ws;
  VectorXd tau(leg.dof);
  legInverseDynamics(leg, q, qd, qdd, base, ws, tau, F, on_base);
  return tau;
}

/// Potential energy of the leg's links in a uniform field g_b (base frame, base at rest):
/// V = -sum m g_b . p_com.
double potential(const RefLeg& ref, const VectorXd& q, const Vec3& g_b) {
  double V = 0.0;
  for (const auto& l : ref.links) V -= l.inertia.mass * g_b.dot(test::refPose(l, q) * l.inertia.com);
  return V;
}

/// Numerical link Jacobians in the base frame, from central differences of the reference link
/// poses: Jv (CoM velocity) and Jw (angular velocity, from (R(q+h) - R(q-h)) R(q)^T / 2h).
struct LinkJacobians {
  std::vector<Eigen::Matrix<double, 3, Eigen::Dynamic>> Jv, Jw;
};

LinkJacobians numericLinkJacobians(const RefLeg& ref, const VectorXd& q, double h) {
  LinkJacobians out;
  const int n = static_cast<int>(q.size());
  for (const auto& l : ref.links) {
    Eigen::Matrix<double, 3, Eigen::Dynamic> Jv(3, n), Jw(3, n);
    const Mat3 R0 = test::refPose(l, q).linear();
    for (int i = 0; i < n; ++i) {
      VectorXd qp = q, qm = q;
      qp[i] += h;
      qm[i] -= h;
      const Isometry3 Tp = test::refPose(l, qp), Tm = test::refPose(l, qm);
      Jv.col(i) = (Tp * l.inertia.com - Tm * l.inertia.com) / (2.0 * h);
      Jw.col(i) = vex((Tp.linear() - Tm.linear()) / (2.0 * h) * R0.transpose());
    }
    out.Jv.push_back(Jv);
    out.Jw.push_back(Jw);
  }
  return out;
}

/// Mass matrix from the numerical link Jacobians:
/// T = 1/2 qd^T M qd = 1/2 sum (m |Jv qd|^2 + (Jw qd)^T R I_com R^T (Jw qd)).
Eigen::MatrixXd massMatrix(const RefLeg& ref, const VectorXd& q, double h) {
  const LinkJacobians J = numericLinkJacobians(ref, q, h);
  const int n = static_cast<int>(q.size());
  Eigen::MatrixXd M = Eigen::MatrixXd::Zero(n, n);
  for (std::size_t k = 0; k < ref.links.size(); ++k) {
    const auto& l = ref.links[k];
    const Mat3 R = test::refPose(l, q).linear();
    M += l.inertia.mass * J.Jv[k].transpose() * J.Jv[k] +
         J.Jw[k].transpose() * R * l.inertia.inertia_com * R.transpose() * J.Jw[k];
  }
  return M;
}

double maxAbs(const VectorXd& v) { return v.cwiseAbs().maxCoeff(); }

// ----------------------------------------------------------------------------------------------
// (a) static gravity torques
// ----------------------------------------------------------------------------------------------
TEST(LegDynamics, StaticTorquesAreGravityTorquesOfTheLinkWeights) {
  // Base at rest in a field g_b of any direction: tau = dV/dq = -sum_i J_com_i^T (m_i g_b).
  std::mt19937 rng(31);
  const double h = 1e-6;
  double worst = 0.0;
  for (const auto& [name, robot] : allRobots()) {
    const RobotModel m = robot.build();
    for (const Leg& leg : m.legs()) {
      const RefLeg ref = test::makeRefLeg(robot, leg);
      for (int k = 0; k < 5; ++k) {
        const VectorXd q = randomVec(rng, leg.dof, 2.0);
        const Vec3 g_b = kStandardGravity * randomVec3(rng, 1.0).normalized();
        VectorXd expect = VectorXd::Zero(leg.dof);
        for (const auto& l : ref.links) {
          for (int i = 0; i < leg.dof; ++i) {
            VectorXd qp = q, qm = q;
            qp[i] += h;
            qm[i] -= h;
            const Vec3 Jcom_i = (test::refPose(l, qp) * l.inertia.com - test::refPose(l, qm) * l.inertia.com) / (2.0 * h);
            expect[i] -= Jcom_i.dot(l.inertia.mass * g_b);
          }
        }
        BaseMotion base;
        base.f_b = -g_b;
        const VectorXd zero = VectorXd::Zero(leg.dof);
        const VectorXd tau = inverseDynamics(leg, q, zero, zero, base);
        const double err = maxAbs(tau - expect);
        worst = std::max(worst, err / (1.0 + maxAbs(expect)));
        // Central differences of CoM positions (|p| < 1 m, m g < 600 N): rounding ~1e-16 * 600 / 1e-6.
        EXPECT_LT(err, 1e-7 * (1.0 + maxAbs(expect))) << name << " " << leg.name << "\n" << tau.transpose()
                                                      << "\n" << expect.transpose();
        // Also through dV/dq directly.
        for (int i = 0; i < leg.dof; ++i) {
          VectorXd qp = q, qm = q;
          qp[i] += h;
          qm[i] -= h;
          const double dV = (potential(ref, qp, g_b) - potential(ref, qm, g_b)) / (2.0 * h);
          EXPECT_NEAR(tau[i], dV, 1e-7 * (1.0 + maxAbs(expect)));
        }
      }
    }
  }
  RecordProperty("worst_relative_error", ::testing::PrintToString(worst));
}

// ----------------------------------------------------------------------------------------------
// (b) Euler-Lagrange, fixed base
// ----------------------------------------------------------------------------------------------
TEST(LegDynamics, FixedBaseMatchesEulerLagrange) {
  // q(t) = q0 + A sin(W t + phase) (exact qd, qdd). L(q, qd) = T - V with T = 1/2 qd^T M(q) qd,
  // M from the numerical link Jacobians (link velocities from finite differences of link poses).
  // tau = d/dt (dL/dqd) - dL/dq, with d/dt and d/dq by central differences.
  std::mt19937 rng(37);
  const double hJ = 1e-5;  // link Jacobians
  const double hq = 1e-4;  // dL/dq
  const double ht = 1e-4;  // d/dt
  double worst = 0.0;
  for (const auto& [name, robot] : allRobots()) {
    const RobotModel m = robot.build();
    for (const Leg& leg : m.legs()) {
      const RefLeg ref = test::makeRefLeg(robot, leg);
      const int n = leg.dof;
      const VectorXd q0 = randomVec(rng, n, 1.5), A = randomVec(rng, n, 0.8), W = randomVec(rng, n, 6.0),
                     ph = randomVec(rng, n, 3.0);
      const Vec3 g_b = kStandardGravity * randomVec3(rng, 1.0).normalized();
      auto qAt = [&](double t) { return VectorXd(q0 + A.cwiseProduct((W * t + ph).array().sin().matrix())); };
      auto qdAt = [&](double t) {
        return VectorXd(A.cwiseProduct(W).cwiseProduct((W * t + ph).array().cos().matrix()));
      };
      auto qddAt = [&](double t) {
        return VectorXd(-A.cwiseProduct(W).cwiseProduct(W).cwiseProduct((W * t + ph).array().sin().matrix()));
      };
      auto lagrangian = [&](const VectorXd& q, const VectorXd& qd) {
        return 0.5 * qd.dot(massMatrix(ref, q, hJ) * qd) - potential(ref, q, g_b);
      };
      for (double t : {0.0, 0.37}) {
        const VectorXd q = qAt(t), qd = qdAt(t), qdd = qddAt(t);
        const VectorXd p_plus = massMatrix(ref, qAt(t + ht), hJ) * qdAt(t + ht);
        const VectorXd p_minus = massMatrix(ref, qAt(t - ht), hJ) * qdAt(t - ht);
        VectorXd el = (p_plus - p_minus) / (2.0 * ht);
        for (int i = 0; i < n; ++i) {
          VectorXd qp = q, qm = q;
          qp[i] += hq;
          qm[i] -= hq;
          el[i] -= (lagrangian(qp, qd) - lagrangian(qm, qd)) / (2.0 * hq);
        }
        BaseMotion base;
        base.f_b = -g_b;
        const VectorXd tau = inverseDynamics(leg, q, qd, qdd, base);
        const double err = maxAbs(tau - el);
        worst = std::max(worst, err / (1.0 + maxAbs(tau)));
        // Error model: Jacobian truncation hJ^2 ~ 1e-10 and rounding 1e-16/hJ ~ 1e-11 in M, divided
        // by ht or hq (1e-4) -> 1e-7, plus time/angle truncation ~1e-8 (torques of 1-100 N m).
        EXPECT_LT(err, 2e-6 * (1.0 + maxAbs(tau))) << name << " " << leg.name << " t=" << t << "\n"
                                                   << tau.transpose() << "\n" << el.transpose();
        // The same mass matrix: M qdd = ID(q, 0, qdd, no gravity).
        const VectorXd Mqdd = inverseDynamics(leg, q, VectorXd::Zero(n), qdd, BaseMotion{});
        EXPECT_LT(maxAbs(Mqdd - massMatrix(ref, q, hJ) * qdd), 1e-8 * (1.0 + maxAbs(Mqdd))) << name;
      }
    }
  }
  RecordProperty("worst_relative_error", ::testing::PrintToString(worst));
}

// ----------------------------------------------------------------------------------------------
// (c) moving base
// ----------------------------------------------------------------------------------------------
/// Base trajectory with exact derivatives: R_w_b(t) = R0 Exp(a t) Exp(b t), so
///   omega_b = Exp(-b t) a + b,  domega_b = -b x (Exp(-b t) a);
/// p_w_b(t) = p0 + v0 t + c * sin(w t) (componentwise), a_w_b = -w^2 c sin(w t).
struct BaseTrajectory {
  Mat3 R0;
  Vec3 a, b, p0, v0, c;
  double w;
  Mat3 R(double t) const { return R0 * expSO3(a * t) * expSO3(b * t); }
  Vec3 p(double t) const { return p0 + v0 * t + c * std::sin(w * t); }
  BaseMotion motion(double t, const Vec3& g_w) const {
    BaseMotion m;
    const Vec3 ea = expSO3(-b * t) * a;
    m.omega_b = ea + b;
    m.domega_b = -b.cross(ea);
    const Vec3 a_w = -w * w * c * std::sin(w * t);
    m.f_b = R(t).transpose() * (a_w - g_w);
    return m;
  }
};

TEST(LegDynamics, MovingBaseMatchesDAlembertAndMomentumBalance) {
  std::mt19937 rng(41);
  const Vec3 g_w(0.0, 0.0, -kStandardGravity);
  const double h = 1e-4;   // time steps for velocities, accelerations and momentum rates
  const double hJ = 1e-6;  // link Jacobians in q
  double worst_tau = 0.0, worst_force = 0.0, worst_moment = 0.0;
  for (const auto& [name, robot] : allRobots()) {
    const RobotModel m = robot.build();
    for (const Leg& leg : m.legs()) {
      const RefLeg ref = test::makeRefLeg(robot, leg);
      const int n = leg.dof;
      BaseTrajectory base;
      base.R0 = expSO3(randomVec3(rng, 2.0));
      base.a = randomVec3(rng, 1.5);
      base.b = randomVec3(rng, 1.5);
      base.p0 = randomVec3(rng, 1.0);
      base.v0 = randomVec3(rng, 1.0);
      base.c = randomVec3(rng, 0.1);
      base.w = 7.0;
      const VectorXd q0 = randomVec(rng, n, 1.5), A = randomVec(rng, n, 0.8), W = randomVec(rng, n, 6.0),
                     ph = randomVec(rng, n, 3.0);
      auto qAt = [&](double t) { return VectorXd(q0 + A.cwiseProduct((W * t + ph).array().sin().matrix())); };
      const Vec3 F_b = randomVec3(rng, 200.0);  // ground force on the foot, base frame [N]

      const double t = 0.21;
      const VectorXd q = qAt(t);
      const VectorXd qd = A.cwiseProduct(W).cwiseProduct((W * t + ph).array().cos().matrix());
      const VectorXd qdd = -A.cwiseProduct(W).cwiseProduct(W).cwiseProduct((W * t + ph).array().sin().matrix());

      // World poses of every link along the trajectory.
      auto comAt = [&](const test::RefLink& l, double s) {
        return Vec3(base.R(s) * (test::refPose(l, qAt(s)) * l.inertia.com) + base.p(s));
      };
      auto rotAt = [&](const test::RefLink& l, double s) { return Mat3(base.R(s) * test::refPose(l, qAt(s)).linear()); };
      auto velAt = [&](const test::RefLink& l, double s) { return Vec3((comAt(l, s + h) - comAt(l, s - h)) / (2.0 * h)); };
      auto omegaAt = [&](const test::RefLink& l, double s) {
        return Vec3(vex((rotAt(l, s + h) - rotAt(l, s - h)) / (2.0 * h) * rotAt(l, s).transpose()));
      };
      // Linear and angular momentum of the leg about the world origin, world frame.
      auto momentum = [&](double s, Vec3& P, Vec3& H) {
        P.setZero();
        H.setZero();
        for (const auto& l : ref.links) {
          const Vec3 v = velAt(l, s);
          const Mat3 R = rotAt(l, s);
          P += l.inertia.mass * v;
          H += comAt(l, s).cross(l.inertia.mass * v) + R * l.inertia.inertia_com * R.transpose() * omegaAt(l, s);
        }
      };
      Vec3 P_plus, H_plus, P_minus, H_minus;
      momentum(t + h, P_plus, H_plus);
      momentum(t - h, P_minus, H_minus);
      const Vec3 dP = (P_plus - P_minus) / (2.0 * h);
      const Vec3 dH = (H_plus - H_minus) / (2.0 * h);

      Wrench on_base;
      const VectorXd tau = inverseDynamics(leg, q, qd, qdd, base.motion(t, g_w), &F_b, &on_base);

      // Momentum balance of the leg in the world: external forces are the base's reaction
      // (-on_base), the ground force at the foot and gravity.
      const Mat3 R_w_b = base.R(t);
      const Vec3 p_w_b = base.p(t);
      const Vec3 F_w = R_w_b * F_b;
      const Vec3 p_w_foot = R_w_b * test::refPose(ref.foot, q).translation() + p_w_b;
      double mass = 0.0;
      Vec3 gravity_moment = Vec3::Zero();
      for (const auto& l : ref.links) {
        mass += l.inertia.mass;
        gravity_moment += comAt(l, t).cross(l.inertia.mass * g_w);
      }
      const Vec3 f_base_on_leg = -R_w_b * on_base.force;
      const Vec3 m_base_on_leg = -R_w_b * on_base.moment;  // about the base origin
      const Vec3 force_sum = f_base_on_leg + F_w + mass * g_w;
      const Vec3 moment_sum = p_w_b.cross(f_base_on_leg) + m_base_on_leg + p_w_foot.cross(F_w) + gravity_moment;
      // Rates from nested central differences in time: rounding ~1e-16 |p| / h^2 ~ 1e-8 m/s^2 per kg.
      const double force_scale = 1.0 + F_w.norm() + mass * kStandardGravity;
      const double moment_scale = force_scale * (1.0 + p_w_b.norm());
      worst_force = std::max(worst_force, (force_sum - dP).norm() / force_scale);
      worst_moment = std::max(worst_moment, (moment_sum - dH).norm() / moment_scale);
      EXPECT_LT((force_sum - dP).norm(), 1e-6 * force_scale) << name << " " << leg.name;
      EXPECT_LT((moment_sum - dH).norm(), 1e-6 * moment_scale) << name << " " << leg.name;

      // d'Alembert for the joints: tau = sum_i Jv_i^T m_i (a_i - g) + Jw_i^T dH_i/dt - J_foot^T F,
      // with the link accelerations from second differences of the world poses and the world
      // Jacobians R_w_b * (base-frame numerical Jacobians).
      const LinkJacobians J = numericLinkJacobians(ref, q, hJ);
      VectorXd expect = VectorXd::Zero(n);
      for (std::size_t k = 0; k < ref.links.size(); ++k) {
        const auto& l = ref.links[k];
        const Vec3 acc = (comAt(l, t + h) - 2.0 * comAt(l, t) + comAt(l, t - h)) / (h * h);
        const Mat3 R = rotAt(l, t);
        const Mat3 I_w = R * l.inertia.inertia_com * R.transpose();
        const Vec3 omega = omegaAt(l, t);
        const Vec3 alpha = (omegaAt(l, t + h) - omegaAt(l, t - h)) / (2.0 * h);
        const Vec3 dHi = I_w * alpha + omega.cross(I_w * omega);
        expect += (R_w_b * J.Jv[k]).transpose() * (l.inertia.mass * (acc - g_w)) + (R_w_b * J.Jw[k]).transpose() * dHi;
      }
      expect -= footJacobian(leg, q).transpose() * F_b;
      const double err = maxAbs(tau - expect);
      worst_tau = std::max(worst_tau, err / (1.0 + maxAbs(tau)));
      EXPECT_LT(err, 1e-6 * (1.0 + maxAbs(tau))) << name << " " << leg.name << "\n"
                                                 << tau.transpose() << "\n" << expect.transpose();
    }
  }
  RecordProperty("worst_tau_relative_error", ::testing::PrintToString(worst_tau));
  RecordProperty("worst_force_relative_error", ::testing::PrintToString(worst_force));
  RecordProperty("worst_moment_relative_error", ::testing::PrintToString(worst_moment));
}

// ----------------------------------------------------------------------------------------------
// (d) external force, (e) bias torques and GRF
// ----------------------------------------------------------------------------------------------
TEST(LegDynamics, FootForceEntersAsMinusJTransposeF) {
  std::mt19937 rng(43);
  for (const auto& [name, robot] : allRobots()) {
    const RobotModel m = robot.build();
    for (const Leg& leg : m.legs()) {
      for (int k = 0; k < 10; ++k) {
        const int n = leg.dof;
        const VectorXd q = randomVec(rng, n, 2.0), qd = randomVec(rng, n, 3.0), qdd = randomVec(rng, n, 20.0);
        BaseMotion base;
        base.omega_b = randomVec3(rng, 2.0);
        base.domega_b = randomVec3(rng, 5.0);
        base.f_b = randomVec3(rng, 15.0);
        const Vec3 F = randomVec3(rng, 500.0);
        Wrench w0, w1;
        const VectorXd tau0 = inverseDynamics(leg, q, qd, qdd, base, nullptr, &w0);
        const VectorXd tau1 = inverseDynamics(leg, q, qd, qdd, base, &F, &w1);
        const VectorXd expect = -footJacobian(leg, q).transpose() * F;
        EXPECT_LT(maxAbs((tau1 - tau0) - expect), 1e-12 * (1.0 + maxAbs(expect))) << name;
        // The foot force passes through the leg to the base: F on the base, moment p_foot x F.
        const Vec3 p_foot = footPosition(leg, q);
        EXPECT_LT((w1.force - w0.force - F).norm(), 1e-12 * F.norm()) << name;
        EXPECT_LT((w1.moment - w0.moment - p_foot.cross(F)).norm(), 1e-12 * F.norm()) << name;
      }
    }
  }
}

TEST(LegDynamics, StaticWrenchOnBaseIsTheLegWeight) {
  // At rest with no foot force, the leg hangs on the base: force = sum m g, moment = sum c x m g.
  std::mt19937 rng(47);
  for (const auto& [name, robot] : allRobots()) {
    const RobotModel m = robot.build();
    for (const Leg& leg : m.legs()) {
      const RefLeg ref = test::makeRefLeg(robot, leg);
      const VectorXd q = randomVec(rng, leg.dof, 2.0);
      const Vec3 g_b = kStandardGravity * randomVec3(rng, 1.0).normalized();
      Vec3 f = Vec3::Zero(), mo = Vec3::Zero();
      for (const auto& l : ref.links) {
        const Vec3 c = test::refPose(l, q) * l.inertia.com;
        f += l.inertia.mass * g_b;
        mo += c.cross(l.inertia.mass * g_b);
      }
      BaseMotion base;
      base.f_b = -g_b;
      Wrench w;
      const VectorXd zero = VectorXd::Zero(leg.dof);
      inverseDynamics(leg, q, zero, zero, base, nullptr, &w);
      EXPECT_LT((w.force - f).norm(), 1e-12 * (1.0 + f.norm())) << name;
      EXPECT_LT((w.moment - mo).norm(), 1e-12 * (1.0 + f.norm())) << name;
    }
  }
}

TEST(LegDynamics, BiasTorquesAreInverseDynamicsWithoutAccelerations) {
  std::mt19937 rng(53);
  for (const auto& [name, robot] : allRobots()) {
    const RobotModel m = robot.build();
    for (const Leg& leg : m.legs()) {
      const int n = leg.dof;
      const VectorXd q = randomVec(rng, n, 2.0), qd = randomVec(rng, n, 4.0);
      const Vec3 omega_b = randomVec3(rng, 2.0);
      const Vec3 g_b = expSO3(randomVec3(rng, 1.0)) * Vec3(0.0, 0.0, -kStandardGravity);
      LegWorkspace ws;
      VectorXd h(n);
      legBiasTorques(leg, q, qd, omega_b, g_b, ws, h);
      BaseMotion base;
      base.omega_b = omega_b;
      base.f_b = -g_b;
      const VectorXd id = inverseDynamics(leg, q, qd, VectorXd::Zero(n), base);
      EXPECT_LT(maxAbs(h - id), 1e-13 * (1.0 + maxAbs(id))) << name;
      // h is not trivially the gravity part: with qd and omega it differs from the static torques.
      BaseMotion at_rest;
      at_rest.f_b = -g_b;
      const VectorXd g_only = inverseDynamics(leg, q, VectorXd::Zero(n), VectorXd::Zero(n), at_rest);
      EXPECT_GT(maxAbs(h - g_only), 1e-6) << name;
    }
  }
}

TEST(LegDynamics, GroundReactionForceFromTorques) {
  std::mt19937 rng(59);
  // Square (HyQ, hexapod, fixed chain) and 6-DoF least-squares (biped): tau = h - J^T F gives F back.
  for (const auto& [name, robot] : allRobots()) {
    const RobotModel m = robot.build();
    for (const Leg& leg : m.legs()) {
      if (leg.dof < 3) continue;
      for (int k = 0; k < 10; ++k) {
        const int n = leg.dof;
        const VectorXd q = randomVec(rng, n, 1.2), qd = randomVec(rng, n, 3.0);
        const Vec3 g_b(0.0, 0.0, -kStandardGravity);
        LegWorkspace ws;
        VectorXd h(n);
        legBiasTorques(leg, q, qd, Vec3::Zero(), g_b, ws, h);
        const LegJacobian J = footJacobian(leg, q);
        const Vec3 F = randomVec3(rng, 400.0);
        const VectorXd tau = h - J.transpose() * F;
        const Vec3 F_back = grfFromTorques(J, tau, h);
        // Condition number of J amplifies rounding; skip nothing, but scale the bound with it.
        Eigen::JacobiSVD<Eigen::MatrixXd> svd(J);
        const double cond = svd.singularValues()(0) / svd.singularValues()(2);
        EXPECT_LT((F_back - F).norm(), 1e-13 * cond * (1.0 + F.norm())) << name << " cond " << cond;
        // Consistent with the full dynamics: the stance torques of an ID with that foot force.
        BaseMotion base;
        base.f_b = -g_b;
        const VectorXd tau_id = inverseDynamics(leg, q, qd, VectorXd::Zero(n), base, &F);
        EXPECT_LT((grfFromTorques(J, tau_id, h) - F).norm(), 1e-12 * cond * (1.0 + F.norm())) << name;
        if (n > 3) {
          // Least squares: with torques outside the range of J^T, F satisfies the normal equations
          // J J^T F = -J (tau - h).
          const VectorXd tau_noisy = tau + randomVec(rng, n, 5.0);
          const Vec3 F_ls = grfFromTorques(J, tau_noisy, h);
          const Vec3 normal = J * J.transpose() * F_ls + J * (tau_noisy - h);
          EXPECT_LT(normal.norm(), 1e-10 * (1.0 + (J * (tau_noisy - h)).norm())) << name;
        }
      }
    }
  }
  // Fewer joints than 3 (the planar leg): the minimum-norm solution, which lies in the range of J.
  const CodeRobot planar = test::planarLeg();
  const RobotModel m = planar.build();
  const Leg& leg = m.leg(0);
  const VectorXd q = randomVec(rng, 2, 1.0);
  const LegJacobian J = footJacobian(leg, q);
  const Vec3 F = J * Eigen::Vector2d(30.0, -12.0);  // in the range of J
  const VectorXd h = Eigen::Vector2d(1.0, 2.0);
  const Vec3 F_back = grfFromTorques(J, VectorXd(h - J.transpose() * F), h);
  EXPECT_LT((F_back - F).norm(), 1e-10 * F.norm());
  // A force along y (normal to the leg plane) produces no torque and is not recovered.
  const Vec3 F_y(0.0, 50.0, 0.0);
  const VectorXd tau_y = J.transpose() * F_y;
  EXPECT_LT(tau_y.norm(), 1e-12);
  EXPECT_LT((grfFromTorques(J, VectorXd(h - J.transpose() * (F + F_y)), h) - F).norm(), 1e-10 * F.norm());
}

TEST(LegDynamics, GroundReactionForceAtASingularPoseIsFinite) {
  // HyQ at q = 0: the leg is straight, J has a zero z row (a vertical force makes no torque).
  // The result is the minimum-norm force: the horizontal components are recovered, z = 0.
  const RobotModel m = test::hyq().build();
  for (const Leg& leg : m.legs()) {
    const Eigen::Vector3d q = Eigen::Vector3d::Zero();
    const LegJacobian J = footJacobian(leg, q);
    EXPECT_LT(J.row(2).norm(), 1e-15);
    const Vec3 F(40.0, -25.0, 300.0);
    const Eigen::Vector3d h(1.0, -2.0, 0.5);
    const Eigen::Vector3d tau = h - J.transpose() * F;
    const Vec3 F_back = grfFromTorques(J, tau, h);
    ASSERT_TRUE(F_back.allFinite()) << leg.name << ": " << F_back.transpose();
    EXPECT_LT((F_back - Vec3(F.x(), F.y(), 0.0)).norm(), 1e-9) << leg.name << ": " << F_back.transpose();
  }
}

}  // namespace
}  // namespace proprio
