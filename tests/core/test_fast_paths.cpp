// The fast paths of core against their reference implementations:
//   (a) grfFromTorques' closed-form 3 x 3 solve against the complete orthogonal decomposition
//       (grfFromTorquesCod) on random well-conditioned J, and its fallback on singular and
//       nearly singular J;
//   (b) legBiasTorquesFromKinematics (rotations from the forward kinematics) against
//       legBiasTorques (its own trigonometry) on every robot in code;
//   (c) projectToSO3 (Newton polar iteration) against projectToSO3Svd on near-orthogonal,
//       far-from-orthogonal, det < 0 and det = 0 matrices;
//   (d) the three-joint pair path (leg3PairForwardKinematics, leg3PairBiasTorques) against
//       legForwardKinematics and legBiasTorques on every three-joint leg of the robots in code,
//       paired with itself and with every other three-joint leg (also of another robot), with
//       the pair's foot velocities and GRFs (and their per-lane fallback at a singular J), and
//       grfFromTorques3 (fixed size) against grfFromTorques.
#include <gtest/gtest.h>

#include <Eigen/Eigenvalues>
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <random>
#include <stdexcept>
#include <vector>

#include "proprio/core/leg_kinematics.hpp"
#include "proprio/core/so3.hpp"
#include "robots_in_code.hpp"

namespace proprio {
namespace {

/// The test robots with three-joint legs: HyQ's (axis-aligned joints), the hexapod's (rotated
/// joint frames), the fixed-joint chain's (rotated frames, a diagonal axis, lumped inertias) and
/// the Unitree-style robot's with either base (merged feet; base `base` turns every leg's frame).
std::vector<RobotModel> threeJointRobots() {
  std::vector<RobotModel> robots;
  for (const auto& robot : {test::hexapod(), test::fixedJointLeg(), test::hyq(), test::unitreeLike("trunk"),
                            test::unitreeLike("base")})
    robots.push_back(robot.build());
  return robots;
}

/// Every three-joint leg of `robots` (pointers into it).
std::vector<const Leg*> threeJointLegs(const std::vector<RobotModel>& robots) {
  std::vector<const Leg*> legs;
  for (const RobotModel& m : robots)
    for (const Leg& leg : m.legs())
      if (leg.dof == 3) legs.push_back(&leg);
  return legs;
}

Mat3 randomMat(std::mt19937& rng, double range) {
  std::uniform_real_distribution<double> u(-range, range);
  Mat3 M;
  for (int i = 0; i < 9; ++i) M.data()[i] = u(rng);
  return M;
}

double hadamardRatio(const Mat3& J) {
  return std::abs(J.determinant()) / (J.col(0).norm() * J.col(1).norm() * J.col(2).norm());
}

TEST(FastPaths, GrfClosedFormMatchesCodOnWellConditionedJ) {
  std::mt19937 rng(11);
  std::uniform_real_distribution<double> scale(-3.0, 1.0);
  int fast = 0;
  for (int trial = 0; trial < 2000; ++trial) {
    // Columns of very different lengths, as for a leg's hip, knee and foot joints (0.01 .. 10 m).
    Mat3 Jm = randomMat(rng, 1.0);
    for (int c = 0; c < 3; ++c) Jm.col(c) *= std::pow(10.0, scale(rng));
    if (hadamardRatio(Jm) < kGrfMinHadamardRatio) continue;
    ++fast;
    const LegJacobian J = Jm;
    const Eigen::Vector3d tau = 200.0 * Eigen::Vector3d(randomMat(rng, 1.0).col(0));
    const Eigen::Vector3d h = 20.0 * Eigen::Vector3d(randomMat(rng, 1.0).col(1));
    const Vec3 F_fast = grfFromTorques(J, tau, h);
    const Vec3 F_cod = grfFromTorquesCod(J, tau, h);
    ASSERT_TRUE(F_fast.allFinite());
    EXPECT_LE((F_fast - F_cod).norm(), 1e-9 * F_cod.norm()) << "trial " << trial << " ratio " << hadamardRatio(Jm);
    // And it solves J^T F = -(tau - h).
    EXPECT_LE((Jm.transpose() * F_fast + (tau - h)).norm(), 1e-9 * (tau - h).norm());
  }
  EXPECT_GT(fast, 1500);  // most random J are well conditioned: the closed form was exercised
}

TEST(FastPaths, GrfFallsBackOnSingularAndNearlySingularJ) {
  std::mt19937 rng(12);
  for (int trial = 0; trial < 200; ++trial) {
    Mat3 Jm = randomMat(rng, 0.5);
    // Column 2 in the span of columns 0 and 1, plus a perturbation from 0 (exactly singular) to
    // 1e-5 (Hadamard ratio well below the threshold).
    const double eps = trial % 2 == 0 ? 0.0 : 1e-5 * (trial % 7);
    Jm.col(2) = 0.7 * Jm.col(0) - 0.3 * Jm.col(1) + eps * Jm.col(0).cross(Jm.col(1));
    ASSERT_LT(hadamardRatio(Jm), kGrfMinHadamardRatio);
    const LegJacobian J = Jm;
    const Eigen::Vector3d tau(10.0, -20.0, 5.0);
    const Eigen::Vector3d h(1.0, 2.0, -3.0);
    const Vec3 F = grfFromTorques(J, tau, h);
    ASSERT_TRUE(F.allFinite()) << "trial " << trial;
    EXPECT_EQ(F, grfFromTorquesCod(J, tau, h)) << "trial " << trial;  // the same code path
  }
  // A zero column (a joint that cannot move the foot) is singular too.
  LegJacobian J = Mat3::Identity();
  J.col(1).setZero();
  const Vec3 F = grfFromTorques(J, Eigen::Vector3d(1, 2, 3), Eigen::Vector3d::Zero());
  ASSERT_TRUE(F.allFinite());
  EXPECT_LT((F - Vec3(-1.0, 0.0, -3.0)).norm(), 1e-12);  // minimum norm: no force along y
}

TEST(FastPaths, BiasTorquesFromKinematicsMatchLegBiasTorques) {
  std::mt19937 rng(13);
  std::uniform_real_distribution<double> u(-1.5, 1.5);
  for (const auto& robot : {test::planarLeg(), test::biped(), test::hexapod(), test::fixedJointLeg(), test::hyq(),
                            test::unitreeLike("trunk"), test::unitreeLike("base")}) {
    const RobotModel m = robot.build();
    for (const Leg& leg : m.legs()) {
      for (int trial = 0; trial < 20; ++trial) {
        LegVector q(leg.dof), qd(leg.dof);
        for (int i = 0; i < leg.dof; ++i) {
          q[i] = u(rng);
          qd[i] = 4.0 * u(rng);
        }
        const Vec3 omega_b(u(rng), u(rng), u(rng));
        const Vec3 g_b = expSO3(Vec3(0.3 * u(rng), 0.3 * u(rng), 0.0)) * Vec3(0, 0, -9.81);
        LegWorkspace ws_ref, ws_fk;
        LegVector h_ref(leg.dof), h_fast(leg.dof);
        legBiasTorques(leg, q, qd, omega_b, g_b, ws_ref, h_ref);
        legForwardKinematics(leg, q, ws_fk);
        legBiasTorquesFromKinematics(leg, ws_fk, qd, omega_b, g_b, h_fast);
        // The same arithmetic on the same rotations: equal to the last bit.
        EXPECT_EQ(h_fast, h_ref) << leg.name << " trial " << trial;
        EXPECT_GT(h_ref.norm(), 0.0);
      }
    }
  }
}

TEST(FastPaths, ThreeJointPairMatchesGeneralKinematicsAndBiasTorques) {
  // Every three-joint leg of threeJointRobots().
  const std::vector<RobotModel> robots = threeJointRobots();
  const std::vector<const Leg*> legs = threeJointLegs(robots);
  ASSERT_EQ(legs.size(), 19u);
  std::mt19937 rng(16);
  std::uniform_real_distribution<double> u(-1.5, 1.5);
  auto random3 = [&](double scale) { return Vec3(scale * u(rng), scale * u(rng), scale * u(rng)); };
  double worst_h = 0.0, worst_J = 0.0;
  int cases = 0;
  for (const Leg* a : legs) {
    for (const Leg* b : legs) {
      const Leg3PairConstants pair(*a, *b);
      for (int trial = 0; trial < 10; ++trial) {
        const Vec3 q_a = random3(1.0), q_b = a == b ? q_a : random3(1.0);
        const Vec3 qd_a = random3(4.0), qd_b = a == b ? qd_a : random3(4.0);
        const Vec3 omega_b = random3(1.0);
        const Vec3 g_b = expSO3(Vec3(0.3 * u(rng), 0.3 * u(rng), 0.0)) * Vec3(0, 0, -9.81);
        Leg3PairKinematics fk;
        leg3PairForwardKinematics(pair, q_a, q_b, fk);
        Vec3 h_a, h_b;
        leg3PairBiasTorques(pair, fk, qd_a, qd_b, omega_b, g_b, h_a, h_b);
        const Leg* leg[2] = {a, b};
        const Vec3 q[2] = {q_a, q_b}, qd[2] = {qd_a, qd_b}, h[2] = {h_a, h_b};
        for (int lane = 0; lane < 2; ++lane) {
          LegWorkspace ws;
          LegJacobian J_ref;
          const Vec3 p_ref = legForwardKinematics(*leg[lane], q[lane], ws, &J_ref);
          LegVector h_ref(3);
          legBiasTorques(*leg[lane], q[lane], qd[lane], omega_b, g_b, ws, h_ref);
          const Mat3 J = fk.jacobian(lane);
          EXPECT_LE((fk.footPosition(lane) - p_ref).norm(), 1e-12 * p_ref.norm()) << leg[lane]->name;
          EXPECT_LE((J - J_ref).norm(), 1e-12 * J_ref.norm()) << leg[lane]->name;
          EXPECT_LE((h[lane] - h_ref).norm(), 1e-12 * h_ref.norm()) << leg[lane]->name << " trial " << trial;
          ASSERT_GT(h_ref.norm(), 0.0);
          worst_h = std::max(worst_h, (h[lane] - h_ref).norm() / h_ref.norm());
          worst_J = std::max(worst_J, (J - J_ref).norm() / J_ref.norm());
          for (int i = 0; i < 3; ++i) {
            EXPECT_LE((fk.p_b[static_cast<std::size_t>(i)].lane(lane) - ws.p_b_i[static_cast<std::size_t>(i)]).norm(),
                      1e-12 * (1.0 + ws.p_b_i[static_cast<std::size_t>(i)].norm()));
            EXPECT_LE((fk.axis_b[static_cast<std::size_t>(i)].lane(lane) - ws.axis_b_i[static_cast<std::size_t>(i)]).norm(),
                      1e-12);
            EXPECT_LE((fk.R_prev[static_cast<std::size_t>(i)].lane(lane) - ws.R_prev_i[static_cast<std::size_t>(i)]).norm(),
                      1e-12);
          }
          // The GRF from the fixed-size Jacobian: the same function as the general form.
          const Vec3 tau = random3(50.0);
          EXPECT_EQ(grfFromTorques3(J, tau, h[lane]), grfFromTorques(LegJacobian(J), tau, h[lane]));
          ++cases;
        }
        // Foot velocities and GRFs of both lanes against the one-leg functions.
        Vec3 v_a, v_b, F_a, F_b;
        leg3PairFootVelocities(fk, qd_a, qd_b, v_a, v_b);
        const Vec3 tau_a = random3(50.0), tau_b = random3(50.0);
        leg3PairGroundReactionForces(fk, tau_a, tau_b, h_a, h_b, F_a, F_b);
        const Vec3 v_lane[2] = {v_a, v_b}, F_lane[2] = {F_a, F_b}, tau_lane[2] = {tau_a, tau_b};
        for (int lane = 0; lane < 2; ++lane) {
          const Vec3 v_ref = footVelocity(*leg[lane], q[lane], qd[lane]);
          EXPECT_LE((v_lane[lane] - v_ref).norm(), 1e-12 * v_ref.norm());
          const Vec3 F_ref = grfFromTorques3(fk.jacobian(lane), tau_lane[lane], h[lane]);
          EXPECT_LE((F_lane[lane] - F_ref).norm(), 1e-14 * F_ref.norm());
        }
      }
    }
  }
  EXPECT_EQ(cases, 19 * 19 * 10 * 2);
  std::printf("three-joint pair path: worst relative difference h %.2e, J %.2e\n", worst_h, worst_J);
}

TEST(FastPaths, ThreeJointPairInverseDynamicsMatchesTheGeneralRecursion) {
  // The legs' free-motion inverse dynamics with joint and base accelerations (the GRF with the
  // legs' inertia removed, legged/contact.hpp) by the pair path and by the one-leg paths, against
  // legInverseDynamics (no foot force) on every three-joint leg; with qdd = 0, domega = 0 and
  // f_b = -g_b it is the paper's h.
  const std::vector<RobotModel> robots = threeJointRobots();
  const std::vector<const Leg*> legs = threeJointLegs(robots);
  std::mt19937 rng(17);
  std::uniform_real_distribution<double> u(-1.5, 1.5);
  auto random3 = [&](double scale) { return Vec3(scale * u(rng), scale * u(rng), scale * u(rng)); };
  double worst = 0.0, inertial = 0.0;
  for (const Leg* a : legs) {
    for (const Leg* b : legs) {
      const Leg3PairConstants pair(*a, *b);
      for (int trial = 0; trial < 5; ++trial) {
        const Vec3 q_a = random3(1.0), q_b = a == b ? q_a : random3(1.0);
        const Vec3 qd_a = random3(4.0), qd_b = a == b ? qd_a : random3(4.0);
        const Vec3 qdd_a = random3(60.0), qdd_b = a == b ? qdd_a : random3(60.0);
        BaseMotion base;
        base.omega_b = random3(1.0);
        base.domega_b = random3(5.0);
        base.f_b = Vec3(0, 0, 9.81) + random3(3.0);
        Leg3PairKinematics fk;
        leg3PairForwardKinematics(pair, q_a, q_b, fk);
        Vec3 h_a, h_b;
        leg3PairInverseDynamics(pair, fk, qd_a, qd_b, qdd_a, qdd_b, base, h_a, h_b);
        const Leg* leg[2] = {a, b};
        const Vec3 q[2] = {q_a, q_b}, qd[2] = {qd_a, qd_b}, qdd[2] = {qdd_a, qdd_b}, h[2] = {h_a, h_b};
        for (int lane = 0; lane < 2; ++lane) {
          LegWorkspace ws;
          LegVector q_l = q[lane], qd_l = qd[lane], qdd_l = qdd[lane];
          LegVector h_ref(3), h_one(3), h_bias(3);
          legInverseDynamics(*leg[lane], q_l, qd_l, qdd_l, base, ws, h_ref);
          legForwardKinematics(*leg[lane], q_l, ws);
          legInverseDynamicsFromKinematics(*leg[lane], ws, qd_l, qdd_l, base, h_one);
          EXPECT_EQ(h_one, h_ref) << leg[lane]->name;
          EXPECT_LE((h[lane] - Vec3(h_ref)).norm(), 1e-12 * h_ref.norm()) << leg[lane]->name << " trial " << trial;
          worst = std::max(worst, (h[lane] - Vec3(h_ref)).norm() / h_ref.norm());
          // The accelerations matter: the paper's h at the same state differs.
          legBiasTorques(*leg[lane], q_l, qd_l, base.omega_b, -base.f_b, ws, h_bias);
          inertial = std::max(inertial, (h_ref - h_bias).norm() / h_ref.norm());
        }
        // The paper's case through the full path equals leg3PairBiasTorques.
        BaseMotion paper;
        paper.omega_b = base.omega_b;
        paper.f_b = base.f_b;
        Vec3 p_a, p_b, r_a, r_b;
        leg3PairInverseDynamics(pair, fk, qd_a, qd_b, Vec3::Zero(), Vec3::Zero(), paper, p_a, p_b);
        leg3PairBiasTorques(pair, fk, qd_a, qd_b, paper.omega_b, -paper.f_b, r_a, r_b);
        EXPECT_LE((p_a - r_a).norm(), 1e-12 * r_a.norm());
        EXPECT_LE((p_b - r_b).norm(), 1e-12 * r_b.norm());
      }
    }
  }
  EXPECT_GT(inertial, 0.1);
  std::printf("pair inverse dynamics: worst relative difference %.2e\n", worst);
}

TEST(FastPaths, ThreeJointPairGrfFallsBackPerLane) {
  // HyQ's straight leg (q = 0: J has a zero row) in one lane, a bent leg in the other: the
  // singular lane takes grfFromTorques3's decomposition (finite, minimum norm), the other the
  // closed form, each equal to the one-leg function.
  const RobotModel hyq = test::hyq().build();
  const Leg3PairConstants pair(hyq.leg(0), hyq.leg(1));
  const Vec3 q_bent(0.1, 0.7, -1.4);
  for (int singular_lane = 0; singular_lane < 2; ++singular_lane) {
    const Vec3 q_a = singular_lane == 0 ? Vec3::Zero() : q_bent;
    const Vec3 q_b = singular_lane == 1 ? Vec3::Zero() : q_bent;
    Leg3PairKinematics fk;
    leg3PairForwardKinematics(pair, q_a, q_b, fk);
    const Vec3 tau_a(10.0, -20.0, 5.0), tau_b(-3.0, 40.0, 12.0), h_a(1.0, 2.0, -3.0), h_b(0.5, -1.0, 2.0);
    Vec3 F_a, F_b;
    leg3PairGroundReactionForces(fk, tau_a, tau_b, h_a, h_b, F_a, F_b);
    ASSERT_TRUE(F_a.allFinite() && F_b.allFinite());
    EXPECT_EQ(F_a, grfFromTorques3(fk.jacobian(0), tau_a, h_a));
    EXPECT_EQ(F_b, grfFromTorques3(fk.jacobian(1), tau_b, h_b));
    const Mat3 J_singular = fk.jacobian(singular_lane);
    EXPECT_LT(std::abs(J_singular.determinant()), 1e-12);
  }
}

TEST(FastPaths, ThreeJointPairRejectsOtherLegs) {
  const RobotModel planar = test::planarLeg().build();
  const RobotModel hyq = test::hyq().build();
  EXPECT_THROW(Leg3PairConstants(planar.leg(0), hyq.leg(0)), std::invalid_argument);
  EXPECT_THROW(Leg3PairConstants(hyq.leg(0), planar.leg(0)), std::invalid_argument);
}

double orthoError(const Mat3& R) { return (R.transpose() * R - Mat3::Identity()).norm(); }

TEST(FastPaths, ProjectToSO3MatchesSvdNearOrthogonal) {
  std::mt19937 rng(14);
  std::uniform_real_distribution<double> u(-3.0, 3.0);
  for (int trial = 0; trial < 1000; ++trial) {
    const Mat3 R = expSO3(Vec3(u(rng), u(rng), u(rng)));
    const double size = std::pow(10.0, -1.0 - 0.01 * trial);  // 1e-1 .. 1e-11
    const Mat3 M = R + size * randomMat(rng, 1.0);
    const Mat3 P = projectToSO3(M);
    const Mat3 P_svd = projectToSO3Svd(M);
    EXPECT_LT((P - P_svd).norm(), 1e-12) << "trial " << trial;
    EXPECT_LT(orthoError(P), 1e-14);
    EXPECT_NEAR(P.determinant(), 1.0, 1e-14);
  }
  // An exact rotation is returned as itself (to rounding).
  const Mat3 R = expSO3(Vec3(0.3, -0.2, 0.1));
  EXPECT_LT((projectToSO3(R) - R).norm(), 1e-15);
}

TEST(FastPaths, ProjectToSO3MatchesSvdFarFromOrthogonal) {
  std::mt19937 rng(15);
  int positive = 0;
  for (int trial = 0; trial < 1000; ++trial) {
    // General random matrices (condition numbers up to ~1e4) and strongly scaled rotations.
    Mat3 M = randomMat(rng, 1.0);
    if (trial % 2 == 1) M = expSO3(Vec3(M.col(0))) * Vec3(100.0, 1.0, 0.01).asDiagonal() * expSO3(Vec3(M.col(1)));
    const Eigen::SelfAdjointEigenSolver<Mat3> eig(M.transpose() * M, Eigen::EigenvaluesOnly);
    if (!(eig.eigenvalues()(0) > 1e-8 * eig.eigenvalues()(2))) continue;  // condition number > 1e4
    if (M.determinant() > 0.0) ++positive;
    const Mat3 P = projectToSO3(M);
    const Mat3 P_svd = projectToSO3Svd(M);
    EXPECT_LT((P - P_svd).norm(), 1e-12) << "trial " << trial << " det " << M.determinant();
    EXPECT_LT(orthoError(P), 1e-13);
    EXPECT_NEAR(P.determinant(), 1.0, 1e-13);
  }
  EXPECT_GT(positive, 300);  // the Newton path was exercised (det < 0 goes to the SVD)
}

TEST(FastPaths, ProjectToSO3HandlesNegativeAndZeroDeterminant) {
  // A reflection of a rotation: the closest rotation flips the axis of the smallest singular value.
  const Mat3 R = expSO3(Vec3(0.4, 0.1, -0.7));
  const Mat3 M = R * Vec3(1.0, 0.9, -0.5).asDiagonal();
  ASSERT_LT(M.determinant(), 0.0);
  const Mat3 P = projectToSO3(M);
  EXPECT_LT((P - R).norm(), 1e-14);
  EXPECT_NEAR(P.determinant(), 1.0, 1e-14);
  EXPECT_EQ(P, projectToSO3Svd(M));
  // det = 0 (rank 2): still a rotation.
  Mat3 S = R;
  S.col(2).setZero();
  const Mat3 PS = projectToSO3(S);
  EXPECT_LT(orthoError(PS), 1e-14);
  EXPECT_NEAR(PS.determinant(), 1.0, 1e-14);
  EXPECT_LT((PS - R).norm(), 1e-14);
  // -R (det -1): the SVD path, a proper rotation.
  const Mat3 PN = projectToSO3(-R);
  EXPECT_NEAR(PN.determinant(), 1.0, 1e-14);
  EXPECT_LT(orthoError(PN), 1e-14);
}

}  // namespace
}  // namespace proprio
