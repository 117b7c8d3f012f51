// Robot model built in code: structure, fixed-joint folding, inertia lumping, forward kinematics
// against a reference that walks the description directly, foot Jacobians against central
// differences, and the errors of RobotModel::build.
#include <gtest/gtest.h>

#include <random>

#include "proprio/core/error.hpp"
#include "robots_in_code.hpp"

namespace proprio {
namespace {

using test::CodeRobot;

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

Eigen::VectorXd randomQ(std::mt19937& rng, int n, double range = 1.5) {
  std::uniform_real_distribution<double> u(-range, range);
  Eigen::VectorXd q(n);
  for (int i = 0; i < n; ++i) q[i] = u(rng);
  return q;
}

TEST(RobotModel, PlanarLegStructure) {
  const RobotModel m = test::planarLeg().build();
  ASSERT_EQ(m.numLegs(), 1);
  EXPECT_EQ(m.numJoints(), 2);
  EXPECT_EQ(m.jointNames(), (std::vector<std::string>{"hip", "knee"}));
  const Leg& leg = m.leg(0);
  EXPECT_EQ(leg.dof, 2);
  EXPECT_EQ(leg.first_joint, 0);
  EXPECT_DOUBLE_EQ(leg.foot_radius, 0.02);
  EXPECT_DOUBLE_EQ(m.totalMass(), 6.8);
  // Continuous knee: no limits.
  EXPECT_LT(leg.links[1].lower, -1e8);
  // Closed form: hip at (0.1, 0, -0.05), links 0.3 and 0.28 about +y (positive angle swings the
  // foot towards -x): p = hip + (-l1 sin q1 - l2 sin(q1+q2), 0, -l1 cos q1 - l2 cos(q1+q2)).
  std::mt19937 rng(2);
  for (int k = 0; k < 50; ++k) {
    const Eigen::VectorXd q = randomQ(rng, 2, 3.0);
    const Vec3 p = footPosition(leg, q);
    const Vec3 expect(0.1 - 0.3 * std::sin(q[0]) - 0.28 * std::sin(q[0] + q[1]), 0.0,
                      -0.05 - 0.3 * std::cos(q[0]) - 0.28 * std::cos(q[0] + q[1]));
    EXPECT_LT((p - expect).norm(), 1e-15);
  }
}

TEST(RobotModel, BipedAndHexapodStructure) {
  const RobotModel b = test::biped().build();
  ASSERT_EQ(b.numLegs(), 2);
  EXPECT_EQ(b.numJoints(), 12);
  EXPECT_EQ(b.leg(1).first_joint, 6);
  EXPECT_EQ(b.jointNames()[6], "r_hip_yaw");
  EXPECT_EQ(b.jointIndex("l_ankle_roll"), 5);
  EXPECT_EQ(b.jointIndex("nope"), -1);
  EXPECT_EQ(b.legIndex("R"), 1);
  EXPECT_EQ(b.legIndex("X"), -1);
  // q = 0: foot straight below the hip, 0.06+0.04+0.03+0.38+0.37+0.05 = 0.93 m below the pelvis.
  const Vec3 pl = footPosition(b.leg(0), LegVector::Zero(6));
  EXPECT_LT((pl - Vec3(0.04, 0.11, -0.93)).norm(), 1e-15);

  const RobotModel h = test::hexapod().build();
  ASSERT_EQ(h.numLegs(), 6);
  EXPECT_EQ(h.numJoints(), 18);
  for (int i = 0; i < 6; ++i) {
    EXPECT_EQ(h.leg(i).dof, 3);
    EXPECT_EQ(h.leg(i).first_joint, 3 * i);
  }
  // Leg masses sum with the body to the total.
  EXPECT_NEAR(h.totalMass(), 4.0 + 6 * 0.37, 1e-12);
}

TEST(RobotModel, ForwardKinematicsMatchesDescriptionWalk) {
  // The model folds fixed joints into the moving ones; the reference composes every URDF joint.
  std::mt19937 rng(4);
  for (const auto& [name, robot] : allRobots()) {
    const RobotModel m = robot.build();
    for (const Leg& leg : m.legs()) {
      const test::RefLeg ref = test::makeRefLeg(robot, leg);
      for (int k = 0; k < 30; ++k) {
        const Eigen::VectorXd q = randomQ(rng, leg.dof, 3.0);
        LegWorkspace ws;
        const Vec3 p = legForwardKinematics(leg, q, ws);
        EXPECT_LT((p - test::refPose(ref.foot, q).translation()).norm(), 1e-14) << name << " " << leg.name;
        // Link frames in the workspace are the moving joints' child frames.
        for (const auto& rl : ref.links) {
          if (rl.path.back()->type == JointType::kFixed) continue;
          int i = -1;
          for (int j = 0; j < leg.dof; ++j)
            if (leg.links[static_cast<std::size_t>(j)].joint_name == rl.path.back()->name) i = j;
          ASSERT_GE(i, 0);
          const Isometry3 T = test::refPose(rl, q);
          EXPECT_LT((ws.p_b_i[static_cast<std::size_t>(i)] - T.translation()).norm(), 1e-14);
          EXPECT_LT((ws.R_b_i[static_cast<std::size_t>(i)] - T.linear()).norm(), 1e-14);
        }
      }
    }
  }
}

TEST(RobotModel, FootJacobianMatchesCentralDifferences) {
  std::mt19937 rng(6);
  const double h = 1e-6;
  int checked = 0;
  for (const auto& [name, robot] : allRobots()) {
    const RobotModel m = robot.build();
    for (const Leg& leg : m.legs()) {
      for (int k = 0; k < 20; ++k) {
        const Eigen::VectorXd q = randomQ(rng, leg.dof, 2.5);
        const LegJacobian J = footJacobian(leg, q);
        ASSERT_EQ(J.cols(), leg.dof);
        for (int i = 0; i < leg.dof; ++i) {
          Eigen::VectorXd qp = q, qm = q;
          qp[i] += h;
          qm[i] -= h;
          const Vec3 col = (footPosition(leg, qp) - footPosition(leg, qm)) / (2.0 * h);
          // Central difference: truncation ~h^2 |p'''| ~ 1e-12, rounding ~1e-16 / h ~ 1e-10 [m/rad].
          EXPECT_LT((J.col(i) - col).norm(), 1e-9) << name << " " << leg.name << " joint " << i;
        }
        // footVelocity = J qd, and agrees with the time derivative along q + t qd.
        const Eigen::VectorXd qd = randomQ(rng, leg.dof, 3.0);
        const Vec3 v = footVelocity(leg, q, qd);
        EXPECT_LT((v - J * qd).norm(), 1e-14);
        const Vec3 v_num = (footPosition(leg, q + h * qd) - footPosition(leg, q - h * qd)) / (2.0 * h);
        EXPECT_LT((v - v_num).norm(), 1e-8 * (1.0 + qd.norm()));
        ++checked;
      }
    }
  }
  EXPECT_EQ(checked, 20 * (1 + 2 + 6 + 1 + 4 + 4 + 4));
}

TEST(RobotModel, FixedJointsAreFoldedAndInertiaLumped) {
  const CodeRobot robot = test::fixedJointLeg();
  const RobotModel m = robot.build();
  ASSERT_EQ(m.numLegs(), 1);
  const Leg& leg = m.leg(0);
  ASSERT_EQ(leg.dof, 3);
  EXPECT_EQ(m.jointNames(), (std::vector<std::string>{"j1", "j2", "j3"}));

  auto desc_joint = [&](const std::string& n) -> const JointDescription& {
    for (const auto& j : robot.description.joints)
      if (j.name == n) return j;
    throw std::logic_error(n);
  };
  auto desc_link = [&](const std::string& n) -> const BodyInertia& {
    for (const auto& l : robot.description.links)
      if (l.name == n) return l.inertia;
    throw std::logic_error(n);
  };
  // Folded transforms: products of the fixed joints before each moving joint.
  const Isometry3 T1 = desc_joint("mount_fixed").T_parent_child * desc_joint("j1").T_parent_child;
  const Isometry3 T2 = desc_joint("bracket_fixed").T_parent_child * desc_joint("j2").T_parent_child;
  const Isometry3 T3 = desc_joint("l2a_fixed").T_parent_child * desc_joint("l2b_fixed").T_parent_child *
                       desc_joint("j3").T_parent_child;
  EXPECT_LT((leg.links[0].T_prev_joint.matrix() - T1.matrix()).norm(), 1e-15);
  EXPECT_LT((leg.links[1].T_prev_joint.matrix() - T2.matrix()).norm(), 1e-15);
  EXPECT_LT((leg.links[2].T_prev_joint.matrix() - T3.matrix()).norm(), 1e-15);
  EXPECT_LT((leg.T_last_foot.matrix() - desc_joint("foot_fixed").T_parent_child.matrix()).norm(), 1e-15);

  // Lumped inertia, computed here from the definition: mass, first and second moments of the
  // point-mass-plus-rotational-inertia pieces, about the owner's frame origin.
  struct Piece {
    const BodyInertia* b;
    Isometry3 T;  // piece frame in the owner frame
  };
  auto lump = [](const std::vector<Piece>& pieces) {
    double mass_sum = 0.0;
    Vec3 first = Vec3::Zero();
    for (const auto& p : pieces) {
      mass_sum += p.b->mass;
      first += p.b->mass * (p.T * p.b->com);
    }
    const Vec3 c = first / mass_sum;
    Mat3 I = Mat3::Zero();
    for (const auto& p : pieces) {
      const Vec3 d = p.T * p.b->com - c;
      I += p.T.linear() * p.b->inertia_com * p.T.linear().transpose() +
           p.b->mass * (d.squaredNorm() * Mat3::Identity() - d * d.transpose());
    }
    BodyInertia out;
    out.mass = mass_sum;
    out.com = c;
    out.inertia_com = I;
    return out;
  };
  auto expectSame = [](const BodyInertia& a, const BodyInertia& b, const char* what) {
    EXPECT_NEAR(a.mass, b.mass, 1e-14) << what;
    EXPECT_LT((a.com - b.com).norm(), 1e-15) << what;
    EXPECT_LT((a.inertia_com - b.inertia_com).norm(), 1e-15) << what;
  };
  const Isometry3 I3 = Isometry3::Identity();
  expectSame(leg.links[0].inertia,
             lump({{&desc_link("l1"), I3},
                   {&desc_link("sensor"), desc_joint("sensor_fixed").T_parent_child},
                   {&desc_link("bracket"), desc_joint("bracket_fixed").T_parent_child}}),
             "l1 + sensor + bracket");
  expectSame(leg.links[1].inertia,
             lump({{&desc_link("l2"), I3}, {&desc_link("l2a"), desc_joint("l2a_fixed").T_parent_child}}), "l2 + l2a");
  expectSame(leg.links[2].inertia,
             lump({{&desc_link("l3"), I3}, {&desc_link("foot"), desc_joint("foot_fixed").T_parent_child}}), "l3 + foot");
  expectSame(m.baseInertia(),
             lump({{&desc_link("base"), I3},
                   {&desc_link("mount"), desc_joint("mount_fixed").T_parent_child},
                   {&desc_link("imu"), desc_joint("imu_fixed").T_parent_child}}),
             "base + mount + imu");
  EXPECT_NEAR(m.totalMass(), 8.0 + 0.5 + 0.3 + 1.1 + 0.25 + 0.7 + 1.6 + 0.4 + 0.8 + 0.15, 1e-12);

  // Frames rigidly attached to the base, and the IMU mount.
  ASSERT_TRUE(m.fixedFrameInBase("imu").has_value());
  EXPECT_LT((m.fixedFrameInBase("mount")->matrix() - desc_joint("mount_fixed").T_parent_child.matrix()).norm(), 1e-15);
  EXPECT_FALSE(m.fixedFrameInBase("l1").has_value());
  EXPECT_FALSE(m.fixedFrameInBase("sensor").has_value());
  EXPECT_TRUE(m.fixedFrameInBase("base").has_value());
  ASSERT_EQ(m.imus().size(), 1u);
  const ImuMount* imu = m.imu("imu0");
  ASSERT_NE(imu, nullptr);
  EXPECT_EQ(m.imu("other"), nullptr);
  EXPECT_LT((imu->R_b_imu - desc_joint("imu_fixed").T_parent_child.linear()).norm(), 1e-15);
  EXPECT_LT((imu->p_b_imu - Vec3(0.1, 0.0, 0.08)).norm(), 1e-15);
}

TEST(RobotModel, BaseBelowTheRootThroughFixedJoints) {
  // planarLeg under a massive root `mount` that carries the leg: mount -fixed-> base, and the hip
  // hangs from mount, not from base. With `base` as the base the model is the one with `mount` as
  // the base seen through T_base_mount; the base body is mount + base either way.
  CodeRobot r = test::planarLeg();
  test::addLink(r.description, "mount", test::body(2.0, Vec3(0.03, -0.02, 0.01), Vec3(0.01, 0.02, 0.03), 0.2, 0.0, 0.1));
  const Isometry3 T_mount_base = test::pose(Vec3(0.05, 0.02, 0.1), 0.1, -0.2, 0.4);
  test::addJoint(r.description, "mount_fixed", JointType::kFixed, "mount", "base", T_mount_base);
  r.description.joints[0].parent_link = "mount";  // hip
  CodeRobot at_root = r;
  at_root.config.base_link = "mount";
  const RobotModel m = r.build();
  const RobotModel m_root = at_root.build();
  EXPECT_EQ(m.rootLink(), "mount");
  EXPECT_EQ(m_root.rootLink(), "mount");
  const Isometry3 T_base_mount = T_mount_base.inverse();
  ASSERT_TRUE(m.fixedFrameInBase("mount"));
  EXPECT_LT((m.fixedFrameInBase("mount")->matrix() - T_base_mount.matrix()).norm(), 1e-15);
  std::mt19937 rng(5);
  for (int trial = 0; trial < 10; ++trial) {
    const Eigen::VectorXd q = randomQ(rng, 2);
    EXPECT_LT((footPosition(m.leg(0), q) - T_base_mount * footPosition(m_root.leg(0), q)).norm(), 1e-14);
    EXPECT_LT((footJacobian(m.leg(0), q) - T_base_mount.linear() * footJacobian(m_root.leg(0), q)).norm(), 1e-14);
  }
  const BodyInertia& b = m.baseInertia();
  const BodyInertia& b_root = m_root.baseInertia();
  EXPECT_NEAR(b.mass, 7.0, 1e-14);
  EXPECT_LT((b.com - T_base_mount * b_root.com).norm(), 1e-15);
  EXPECT_LT((b.inertia_com - T_base_mount.linear() * b_root.inertia_com * T_base_mount.linear().transpose()).norm(), 1e-14);
  ASSERT_EQ(m.baseMerged().size(), 1u);
  EXPECT_EQ(m.baseMerged()[0].link, "mount");
  EXPECT_EQ(m.baseMerged()[0].fixed_joint, "mount_fixed");
  ASSERT_EQ(m_root.baseMerged().size(), 1u);
  EXPECT_EQ(m_root.baseMerged()[0].link, "base");
  EXPECT_EQ(m_root.baseMerged()[0].fixed_joint, "mount_fixed");
  // The foot is merged into the shank in both.
  ASSERT_EQ(m.leg(0).links[1].merged.size(), 1u);
  EXPECT_EQ(m.leg(0).links[1].merged[0].link, "foot");
}

TEST(RobotModel, CombinedInertiaIsAssociativeAndShiftsCorrectly) {
  // Two point masses 1 kg at +-0.1 m on x: CoM at 0, Iyy = Izz = 0.02, Ixx = 0.
  BodyInertia a;
  a.mass = 1.0;
  a.com = Vec3(0.1, 0.0, 0.0);
  BodyInertia b = a;
  b.com = Vec3(-0.1, 0.0, 0.0);
  const BodyInertia c = a.combinedWith(b, Isometry3::Identity());
  EXPECT_DOUBLE_EQ(c.mass, 2.0);
  EXPECT_LT(c.com.norm(), 1e-17);
  EXPECT_LT((c.inertia_com - Vec3(0.0, 0.02, 0.02).asDiagonal().toDenseMatrix()).norm(), 1e-16);
}

// ----------------------------------------------------------------------------------------------
// Errors
// ----------------------------------------------------------------------------------------------
void expectBadRobot(const CodeRobot& r, const std::string& fragment) {
  try {
    (void)RobotModel::build(r.description, r.config, "robot-under-test");
    ADD_FAILURE() << "no error; expected one mentioning '" << fragment << "'";
  } catch (const InputError& e) {
    EXPECT_EQ(e.kind(), ErrorKind::kBadRobot);
    EXPECT_EQ(e.file(), "robot-under-test");
    EXPECT_NE(e.message().find(fragment), std::string::npos) << e.what();
  }
}

TEST(RobotModelErrors, MissingFootFrame) {
  CodeRobot r = test::planarLeg();
  r.config.legs[0].foot_frame = "toe";
  expectBadRobot(r, "foot frame 'toe'");
}

TEST(RobotModelErrors, MovingJointOnNoLeg) {
  // A tail: a revolute joint whose child is on no path to a foot.
  CodeRobot r = test::planarLeg();
  test::addLink(r.description, "tail", test::body(0.3, Vec3(-0.1, 0, 0), Vec3(1e-3, 1e-3, 1e-3)));
  test::addJoint(r.description, "tail_joint", JointType::kRevolute, "base", "tail", test::pose(Vec3(-0.2, 0, 0)),
                 Vec3::UnitY());
  expectBadRobot(r, "'tail_joint' moves but lies on no leg");
  // The same below a leg joint (a moving appendage on the thigh).
  CodeRobot r2 = test::planarLeg();
  test::addLink(r2.description, "flap", test::body(0.1, Vec3::Zero(), Vec3(1e-4, 1e-4, 1e-4)));
  test::addJoint(r2.description, "flap_joint", JointType::kRevolute, "thigh", "flap", test::pose(Vec3(0, 0.05, 0)));
  expectBadRobot(r2, "'flap_joint' moves but lies on no leg");
}

TEST(RobotModelErrors, TooManyJointsOnALeg) {
  CodeRobot r;
  r.description.name = "snake";
  test::addLink(r.description, "base", test::body(1.0, Vec3::Zero(), Vec3(0.01, 0.01, 0.01)));
  std::string parent = "base";
  for (int i = 0; i <= kMaxLegDof; ++i) {
    const std::string link = "s" + std::to_string(i);
    test::addLink(r.description, link, test::body(0.1, Vec3(0, 0, -0.05), Vec3(1e-4, 1e-4, 1e-4)));
    test::addJoint(r.description, "j" + std::to_string(i), JointType::kRevolute, parent, link,
                   test::pose(Vec3(0, 0, -0.1)), Vec3::UnitY());
    parent = link;
  }
  r.config.base_link = "base";
  r.config.legs = {{"tip", parent, 0.0, {}}};
  expectBadRobot(r, "has " + std::to_string(kMaxLegDof + 1) + " joints; at most " + std::to_string(kMaxLegDof));
  // kMaxLegDof joints are fine.
  r.config.legs[0].foot_frame = "s" + std::to_string(kMaxLegDof - 1);
  EXPECT_NO_THROW({
    // The last joint is then on no leg: remove it.
    CodeRobot ok = r;
    ok.description.joints.pop_back();
    ok.description.links.pop_back();
    const RobotModel m = ok.build();
    EXPECT_EQ(m.leg(0).dof, kMaxLegDof);
  });
}

TEST(RobotModelErrors, BaseBelowAMovingJoint) {
  CodeRobot r = test::planarLeg();
  r.config.base_link = "thigh";
  r.config.legs[0].foot_frame = "foot";
  expectBadRobot(r, "base link 'thigh' hangs below the URDF root 'base' through the moving joint 'hip'");
}

TEST(RobotModelErrors, TwoLegsSharingAJoint) {
  // A branching leg: two feet below the same hip joint.
  CodeRobot r = test::planarLeg();
  test::addLink(r.description, "shank2", test::body(0.3, Vec3(0, 0, -0.1), Vec3(1e-3, 1e-3, 1e-4)));
  test::addLink(r.description, "foot2");
  test::addJoint(r.description, "knee2", JointType::kRevolute, "thigh", "shank2", test::pose(Vec3(0, 0.05, -0.3)),
                 Vec3::UnitY());
  test::addJoint(r.description, "foot2_fixed", JointType::kFixed, "shank2", "foot2", test::pose(Vec3(0, 0, -0.2)));
  r.config.legs.push_back({"L2", "foot2", 0.0, {}});
  expectBadRobot(r, "joint 'hip' belongs to two legs");
  // Two legs naming the same foot.
  CodeRobot r2 = test::planarLeg();
  r2.config.legs.push_back({"again", "foot", 0.0, {}});
  expectBadRobot(r2, "belongs to two legs");
}

TEST(RobotModelErrors, OtherBadDescriptions) {
  {
    CodeRobot r = test::planarLeg();
    r.config.base_link = "nothing";
    expectBadRobot(r, "base link 'nothing' is not in the URDF");
  }
  {
    CodeRobot r = test::planarLeg();
    r.config.legs[0].nominal_q = {0.1, 0.2, 0.3};
    expectBadRobot(r, "nominal stance gives 3 angles");
  }
  {
    CodeRobot r = test::planarLeg();
    r.config.legs.clear();
    expectBadRobot(r, "defines no legs");
  }
  {
    CodeRobot r = test::planarLeg();
    r.config.imus = {{"imu", "shank"}};
    expectBadRobot(r, "IMU frame 'shank' is not rigidly attached");
  }
  {
    CodeRobot r = test::planarLeg();
    r.description.joints.push_back(r.description.joints[0]);
    expectBadRobot(r, "joint 'hip' is defined twice");
  }
}

}  // namespace
}  // namespace proprio
