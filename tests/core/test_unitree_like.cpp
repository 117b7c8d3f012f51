// A robot description laid out as published ones are (tests/common/unitree_like_urdf.hpp): a
// massless root `base`, the trunk below it through the fixed joint `floating_base`, an IMU link
// fixed to the trunk, four FR/FL/RR/RL legs with the feet as fixed links of small mass. Loaded from
// files with either `trunk` or `base` as the base link and checked against hand computations: foot
// positions, the merged masses, centres of mass and inertias, the gravity torques those inertias
// give, the foot Jacobian against central differences, and the errors for bases the model cannot
// take.
#include <gtest/gtest.h>

#include <cmath>

#include "proprio/core/error.hpp"
#include "proprio/core/leg_kinematics.hpp"
#include "proprio/core/robot_loader.hpp"
#include "temp_dir.hpp"
#include "unitree_like_urdf.hpp"

namespace proprio {
namespace {

using test::kUnitreeLikeLegs;
using test::UnitreeLikeNumbers;

// ---------------------------------------------------------------------------------------------
// Hand computations, written out element by element (not through the model's helpers).
// ---------------------------------------------------------------------------------------------
Mat3 Rx(double a) {
  Mat3 R;
  R << 1, 0, 0, 0, std::cos(a), -std::sin(a), 0, std::sin(a), std::cos(a);
  return R;
}
Mat3 Ry(double a) {
  Mat3 R;
  R << std::cos(a), 0, std::sin(a), 0, 1, 0, -std::sin(a), 0, std::cos(a);
  return R;
}
Mat3 Rz(double a) {
  Mat3 R;
  R << std::cos(a), -std::sin(a), 0, std::sin(a), std::cos(a), 0, 0, 0, 1;
  return R;
}
/// URDF rpy: R = Rz(yaw) Ry(pitch) Rx(roll).
Mat3 rpy(const std::array<double, 3>& a) { return Rz(a[2]) * Ry(a[1]) * Rx(a[0]); }
Vec3 v(const std::array<double, 3>& a) { return Vec3(a[0], a[1], a[2]); }
Mat3 inertia(const std::array<double, 6>& I) {
  Mat3 M;
  M << I[0], I[1], I[2], I[1], I[3], I[4], I[2], I[4], I[5];
  return M;
}
/// Inertia of a point mass m at d about the origin (parallel-axis term), element by element.
Mat3 pointInertia(double m, const Vec3& d) {
  Mat3 P;
  P(0, 0) = m * (d.y() * d.y() + d.z() * d.z());
  P(1, 1) = m * (d.x() * d.x() + d.z() * d.z());
  P(2, 2) = m * (d.x() * d.x() + d.y() * d.y());
  P(0, 1) = P(1, 0) = -m * d.x() * d.y();
  P(0, 2) = P(2, 0) = -m * d.x() * d.z();
  P(1, 2) = P(2, 1) = -m * d.y() * d.z();
  return P;
}

/// Foot centre in the trunk frame:
///   p = h + Rx(q1) [ (0, sy t_y, 0) + Ry(q2) ((0, 0, -L1) + Ry(q3) (0, 0, -L2)) ],
/// written out with the planar sagittal chain x = -L1 sin q2 - L2 sin(q2 + q3),
/// z = -L1 cos q2 - L2 cos(q2 + q3), y = sy t_y, then turned about x by q1.
Vec3 handFootInTrunk(const UnitreeLikeNumbers& n, const test::UnitreeLikeLeg& leg, const Vec3& q) {
  const double x = -n.thigh_length * std::sin(q[1]) - n.calf_length * std::sin(q[1] + q[2]);
  const double z = -n.thigh_length * std::cos(q[1]) - n.calf_length * std::cos(q[1] + q[2]);
  const double y = leg.sy * n.thigh_y;
  return Vec3(leg.sx * n.hip_x + x, leg.sy * n.hip_y + y * std::cos(q[0]) - z * std::sin(q[0]),
              y * std::sin(q[0]) + z * std::cos(q[0]));
}

/// One link of a leg at q: its frame in the trunk and its own mass properties (link frame).
struct HandLink {
  Mat3 R_t_link;
  Vec3 p_t_link;
  double mass;
  Vec3 com;
  Mat3 I;
};
/// The leg's four URDF links (hip, thigh, calf, foot) posed by hand, each with its own inertia
/// (nothing merged).
std::array<HandLink, 4> handLegLinks(const UnitreeLikeNumbers& n, const test::UnitreeLikeLeg& leg, const Vec3& q) {
  const Vec3 sxy(1.0, leg.sy, 1.0);
  auto mirrorI = [](const std::array<double, 6>& I, double sx, double sy) {
    return inertia({I[0], I[1] * sx * sy, I[2] * sx, I[3], I[4] * sy, I[5]});
  };
  std::array<HandLink, 4> L;
  L[0].R_t_link = Rx(q[0]);
  L[0].p_t_link = Vec3(leg.sx * n.hip_x, leg.sy * n.hip_y, 0.0);
  L[0].mass = n.hip_mass;
  L[0].com = Vec3(leg.sx * n.hip_com[0], leg.sy * n.hip_com[1], n.hip_com[2]);
  L[0].I = mirrorI(n.hip_inertia, leg.sx, leg.sy);
  L[1].R_t_link = Rx(q[0]) * Ry(q[1]);
  L[1].p_t_link = L[0].p_t_link + L[0].R_t_link * Vec3(0.0, leg.sy * n.thigh_y, 0.0);
  L[1].mass = n.thigh_mass;
  L[1].com = v(n.thigh_com).cwiseProduct(sxy);
  L[1].I = mirrorI(n.thigh_inertia, 1.0, leg.sy);
  L[2].R_t_link = Rx(q[0]) * Ry(q[1] + q[2]);
  L[2].p_t_link = L[1].p_t_link + L[1].R_t_link * Vec3(0.0, 0.0, -n.thigh_length);
  L[2].mass = n.calf_mass;
  L[2].com = v(n.calf_com).cwiseProduct(sxy);
  L[2].I = mirrorI(n.calf_inertia, 1.0, leg.sy);
  L[3].R_t_link = L[2].R_t_link;
  L[3].p_t_link = L[2].p_t_link + L[2].R_t_link * Vec3(0.0, 0.0, -n.calf_length);
  L[3].mass = n.foot_mass;
  L[3].com = v(n.foot_com);
  L[3].I = inertia(n.foot_inertia);
  return L;
}

const std::array<Vec3, 4> kConfigs{Vec3(0.0, 0.0, 0.0), Vec3(0.0, 0.9, -1.8), Vec3(0.3, -0.4, -1.2),
                                   Vec3(-0.5, 1.3, -2.5)};

// ---------------------------------------------------------------------------------------------
// The robot on disk, loaded with either base.
// ---------------------------------------------------------------------------------------------
class UnitreeLike : public ::testing::Test {
 protected:
  UnitreeLike() {
    urdf_ = dir_.write("unitree_like.urdf", test::unitreeLikeUrdf(n_));
    yaml_trunk_ = dir_.write("robot_trunk.yaml", test::unitreeLikeRobotYaml("trunk", "unitree_like.urdf", n_));
    yaml_base_ = dir_.write("robot_base.yaml", test::unitreeLikeRobotYaml("base", "unitree_like.urdf", n_));
  }
  /// T_base_trunk of the fixed joint floating_base, by hand.
  Isometry3 T_base_trunk() const {
    Isometry3 T = Isometry3::Identity();
    T.linear() = rpy(n_.floating_base_rpy);
    T.translation() = v(n_.floating_base_xyz);
    return T;
  }
  /// Expects `load` to throw a bad-robot InputError in the URDF file whose message has every
  /// fragment.
  void expectError(const std::filesystem::path& yaml, const std::vector<std::string>& fragments) const {
    try {
      (void)loadRobot(yaml);
      ADD_FAILURE() << "no error";
    } catch (const InputError& e) {
      EXPECT_EQ(e.kind(), ErrorKind::kBadRobot);
      EXPECT_EQ(e.file(), urdf_.string());
      EXPECT_NE(std::string(e.what()).find(urdf_.string()), std::string::npos) << e.what();
      for (const auto& f : fragments) EXPECT_NE(e.message().find(f), std::string::npos) << f << " in " << e.what();
    }
  }

  UnitreeLikeNumbers n_;
  test::TempDir dir_;
  std::filesystem::path urdf_, yaml_trunk_, yaml_base_;
};

TEST_F(UnitreeLike, LoadsWithEitherBaseAndListsTheMerges) {
  for (const auto& yaml : {yaml_trunk_, yaml_base_}) {
    SCOPED_TRACE(yaml.string());
    const RobotModel m = loadRobot(yaml);
    EXPECT_EQ(m.rootLink(), "base");
    ASSERT_EQ(m.numLegs(), 4);
    EXPECT_EQ(m.numJoints(), 12);
    for (int i = 0; i < 4; ++i) {
      const std::string p = kUnitreeLikeLegs[static_cast<std::size_t>(i)].name;
      const Leg& leg = m.leg(i);
      EXPECT_EQ(leg.name, p);
      EXPECT_EQ(leg.foot_frame, p + "_foot");
      ASSERT_EQ(leg.dof, 3);
      EXPECT_EQ(leg.first_joint, 3 * i);
      const char* parts[3] = {"hip", "thigh", "calf"};
      for (int k = 0; k < 3; ++k) {
        EXPECT_EQ(leg.links[static_cast<std::size_t>(k)].joint_name, p + "_" + parts[k] + "_joint");
        EXPECT_EQ(leg.links[static_cast<std::size_t>(k)].link_name, p + "_" + parts[k]);
        EXPECT_EQ(m.jointNames()[static_cast<std::size_t>(3 * i + k)], p + "_" + parts[k] + "_joint");
      }
      EXPECT_TRUE(leg.links[0].merged.empty());
      EXPECT_TRUE(leg.links[1].merged.empty());
      ASSERT_EQ(leg.links[2].merged.size(), 1u);
      EXPECT_EQ(leg.links[2].merged[0].link, p + "_foot");
      EXPECT_EQ(leg.links[2].merged[0].fixed_joint, p + "_foot_fixed");
    }
  }
  const RobotModel mt = loadRobot(yaml_trunk_);
  EXPECT_EQ(mt.baseLink(), "trunk");
  ASSERT_EQ(mt.baseMerged().size(), 2u);
  EXPECT_EQ(mt.baseMerged()[0].link, "base");
  EXPECT_EQ(mt.baseMerged()[0].fixed_joint, "floating_base");
  EXPECT_EQ(mt.baseMerged()[1].link, "imu_link");
  EXPECT_EQ(mt.baseMerged()[1].fixed_joint, "imu_joint");
  const RobotModel mb = loadRobot(yaml_base_);
  EXPECT_EQ(mb.baseLink(), "base");
  ASSERT_EQ(mb.baseMerged().size(), 2u);
  EXPECT_EQ(mb.baseMerged()[0].link, "imu_link");
  EXPECT_EQ(mb.baseMerged()[0].fixed_joint, "imu_joint");
  EXPECT_EQ(mb.baseMerged()[1].link, "trunk");
  EXPECT_EQ(mb.baseMerged()[1].fixed_joint, "floating_base");

  // The frames of the base's body in each base, and the IMU mount.
  const Isometry3 T = T_base_trunk();
  ASSERT_TRUE(mt.fixedFrameInBase("base"));
  EXPECT_LT((mt.fixedFrameInBase("base")->matrix() - T.inverse().matrix()).norm(), 1e-14);
  ASSERT_TRUE(mb.fixedFrameInBase("trunk"));
  EXPECT_LT((mb.fixedFrameInBase("trunk")->matrix() - T.matrix()).norm(), 1e-14);
  ASSERT_NE(mt.imu("imu"), nullptr);
  ASSERT_NE(mb.imu("imu"), nullptr);
  EXPECT_LT((mt.imu("imu")->p_b_imu - v(n_.imu_xyz)).norm(), 1e-15);
  EXPECT_LT((mt.imu("imu")->R_b_imu - rpy(n_.imu_rpy)).norm(), 1e-15);
  EXPECT_LT((mb.imu("imu")->p_b_imu - (T * v(n_.imu_xyz))).norm(), 1e-15);
  EXPECT_LT((mb.imu("imu")->R_b_imu - T.linear() * rpy(n_.imu_rpy)).norm(), 1e-15);
}

TEST_F(UnitreeLike, FootPositionsMatchAHandComputationInEitherBase) {
  const RobotModel mt = loadRobot(yaml_trunk_);
  const RobotModel mb = loadRobot(yaml_base_);
  const Isometry3 T = T_base_trunk();
  for (int i = 0; i < 4; ++i) {
    for (const Vec3& q : kConfigs) {
      SCOPED_TRACE(std::string(kUnitreeLikeLegs[static_cast<std::size_t>(i)].name) + " q = " +
                   std::to_string(q[0]) + " " + std::to_string(q[1]) + " " + std::to_string(q[2]));
      const Vec3 p_trunk_foot = handFootInTrunk(n_, kUnitreeLikeLegs[static_cast<std::size_t>(i)], q);
      const Vec3 p_t = footPosition(mt.leg(i), q);
      const Vec3 p_b = footPosition(mb.leg(i), q);
      EXPECT_LT((p_t - p_trunk_foot).norm(), 1e-14) << p_t.transpose() << " vs " << p_trunk_foot.transpose();
      EXPECT_LT((p_b - T * p_trunk_foot).norm(), 1e-14) << p_b.transpose() << " vs " << (T * p_trunk_foot).transpose();
      // The Jacobians turn with the base: J_base = R_base_trunk J_trunk.
      const Mat3 J_t = footJacobian(mt.leg(i), q);
      const Mat3 J_b = footJacobian(mb.leg(i), q);
      EXPECT_LT((J_b - T.linear() * J_t).norm(), 1e-14);
    }
  }
  // A number checked once without any formula: FR at q = 0 hangs straight below its thigh joint.
  const Vec3 p0 = footPosition(mt.leg(0), Vec3::Zero());
  EXPECT_NEAR(p0.x(), 0.1881, 1e-15);
  EXPECT_NEAR(p0.y(), -0.04675 - 0.08, 1e-15);
  EXPECT_NEAR(p0.z(), -0.426, 1e-15);
}

TEST_F(UnitreeLike, FootJacobianMatchesCentralDifferences) {
  for (const auto& yaml : {yaml_trunk_, yaml_base_}) {
    const RobotModel m = loadRobot(yaml);
    for (int i = 0; i < 4; ++i) {
      for (const Vec3& q : kConfigs) {
        const Mat3 J = footJacobian(m.leg(i), q);
        Mat3 J_num;
        const double h = 1e-6;
        for (int k = 0; k < 3; ++k) {
          Vec3 qp = q, qm = q;
          qp[k] += h;
          qm[k] -= h;
          J_num.col(k) = (footPosition(m.leg(i), qp) - footPosition(m.leg(i), qm)) / (2.0 * h);
        }
        EXPECT_LT((J - J_num).norm(), 1e-9) << yaml << " leg " << i << "\n" << J << "\nvs\n" << J_num;
        // And against the derivative of the hand formula in the trunk frame.
        if (yaml == yaml_trunk_) {
          Mat3 J_hand;
          for (int k = 0; k < 3; ++k) {
            Vec3 qp = q, qm = q;
            qp[k] += h;
            qm[k] -= h;
            J_hand.col(k) = (handFootInTrunk(n_, kUnitreeLikeLegs[static_cast<std::size_t>(i)], qp) -
                             handFootInTrunk(n_, kUnitreeLikeLegs[static_cast<std::size_t>(i)], qm)) /
                            (2.0 * h);
          }
          EXPECT_LT((J - J_hand).norm(), 1e-9);
        }
      }
    }
  }
}

TEST_F(UnitreeLike, MergedMassesAndInertiasMatchAHandComputation) {
  const RobotModel mt = loadRobot(yaml_trunk_);
  const RobotModel mb = loadRobot(yaml_base_);
  // Total mass: every link's mass.
  const double total = n_.trunk_mass + n_.imu_mass + 4.0 * (n_.hip_mass + n_.thigh_mass + n_.calf_mass + n_.foot_mass);
  EXPECT_NEAR(mt.totalMass(), total, 1e-12);
  EXPECT_NEAR(mb.totalMass(), total, 1e-12);

  // trunk + imu_link (+ the massless base), in the trunk frame, by a route other than the model's:
  // each body's inertia about the trunk origin, summed, then moved to the joint CoM.
  const Mat3 R_imu = rpy(n_.imu_rpy);
  const Vec3 c_trunk = v(n_.trunk_com);
  const Vec3 c_imu = v(n_.imu_xyz) + R_imu * v(n_.imu_com);
  const Mat3 I_imu_trunk = R_imu * inertia(n_.imu_inertia) * R_imu.transpose();
  // The 90 degree yaw swaps the IMU's x and y principal inertias.
  EXPECT_NEAR(I_imu_trunk(0, 0), n_.imu_inertia[3], 1e-20);
  EXPECT_NEAR(I_imu_trunk(1, 1), n_.imu_inertia[0], 1e-20);
  const double m = n_.trunk_mass + n_.imu_mass;
  const Vec3 c = (n_.trunk_mass * c_trunk + n_.imu_mass * c_imu) / m;
  const Mat3 I_origin = inertia(n_.trunk_inertia) + pointInertia(n_.trunk_mass, c_trunk) + I_imu_trunk +
                        pointInertia(n_.imu_mass, c_imu);
  const Mat3 I_c = I_origin - pointInertia(m, c);
  const BodyInertia& bt = mt.baseInertia();
  EXPECT_NEAR(bt.mass, m, 1e-14);
  EXPECT_LT((bt.com - c).norm(), 1e-15) << bt.com.transpose() << " vs " << c.transpose();
  EXPECT_LT((bt.inertia_com - I_c).norm(), 1e-15) << bt.inertia_com << "\nvs\n" << I_c;
  // The shift is not negligible: the merged inertia differs from the plain sum by more than the
  // tolerance above, so a missing parallel-axis term would fail.
  EXPECT_GT((I_c - inertia(n_.trunk_inertia) - I_imu_trunk).norm(), 1e-5);
  // The same body in the base frame: the CoM moved and the inertia turned by floating_base.
  const Isometry3 T = T_base_trunk();
  const BodyInertia& bb = mb.baseInertia();
  EXPECT_NEAR(bb.mass, m, 1e-14);
  EXPECT_LT((bb.com - T * c).norm(), 1e-15);
  EXPECT_LT((bb.inertia_com - T.linear() * I_c * T.linear().transpose()).norm(), 1e-15);

  // calf + foot, in the calf frame: the foot 0.213 m below the calf joint.
  for (int i = 0; i < 4; ++i) {
    const double sy = kUnitreeLikeLegs[static_cast<std::size_t>(i)].sy;
    const Vec3 c_calf(n_.calf_com[0], sy * n_.calf_com[1], n_.calf_com[2]);
    const Vec3 c_foot = Vec3(0.0, 0.0, -n_.calf_length) + v(n_.foot_com);
    const double mc = n_.calf_mass + n_.foot_mass;
    const Vec3 cc = (n_.calf_mass * c_calf + n_.foot_mass * c_foot) / mc;
    const Mat3 I_calf = inertia({n_.calf_inertia[0], n_.calf_inertia[1] * sy, n_.calf_inertia[2], n_.calf_inertia[3],
                                 n_.calf_inertia[4] * sy, n_.calf_inertia[5]});
    const Mat3 Ic = I_calf + pointInertia(n_.calf_mass, c_calf - cc) + inertia(n_.foot_inertia) +
                    pointInertia(n_.foot_mass, c_foot - cc);
    for (const RobotModel* model : {&mt, &mb}) {
      const BodyInertia& calf = model->leg(i).links[2].inertia;
      EXPECT_NEAR(calf.mass, mc, 1e-15);
      EXPECT_LT((calf.com - cc).norm(), 1e-15);
      EXPECT_LT((calf.inertia_com - Ic).norm(), 1e-15) << calf.inertia_com << "\nvs\n" << Ic;
      // Nothing merged into the hip: its own numbers.
      EXPECT_NEAR(model->leg(i).links[0].inertia.mass, n_.hip_mass, 0.0);
    }
  }
}

TEST_F(UnitreeLike, GravityTorquesUseTheMergedInertias) {
  // Static torques holding the leg against gravity, by hand from the four URDF links taken one by
  // one (foot not merged): tau_k = a_k . sum_{j >= k} (c_j - o_k) x m_j (-g), in the trunk frame.
  // The model's h (qd = 0, omega = 0) must give them in both bases, gravity turned into each.
  const RobotModel mt = loadRobot(yaml_trunk_);
  const RobotModel mb = loadRobot(yaml_base_);
  const Isometry3 T = T_base_trunk();
  const Vec3 g_trunk = Rx(0.2) * Ry(-0.15) * Vec3(0.0, 0.0, -9.80665);
  for (int i = 0; i < 4; ++i) {
    for (const Vec3& q : kConfigs) {
      const auto L = handLegLinks(n_, kUnitreeLikeLegs[static_cast<std::size_t>(i)], q);
      const Vec3 axes[3] = {L[0].R_t_link * Vec3::UnitX(), L[1].R_t_link * Vec3::UnitY(), L[2].R_t_link * Vec3::UnitY()};
      Vec3 tau_hand;
      for (int k = 0; k < 3; ++k) {
        Vec3 moment = Vec3::Zero();
        for (int j = k; j < 4; ++j) {
          const Vec3 c_j = L[static_cast<std::size_t>(j)].p_t_link + L[static_cast<std::size_t>(j)].R_t_link * L[static_cast<std::size_t>(j)].com;
          moment += (c_j - L[static_cast<std::size_t>(k)].p_t_link).cross(L[static_cast<std::size_t>(j)].mass * -g_trunk);
        }
        tau_hand[k] = axes[k].dot(moment);
      }
      LegWorkspace ws;
      Eigen::VectorXd h_t(3), h_b(3);
      legBiasTorques(mt.leg(i), q, Eigen::VectorXd::Zero(3), Vec3::Zero(), g_trunk, ws, h_t);
      legBiasTorques(mb.leg(i), q, Eigen::VectorXd::Zero(3), Vec3::Zero(), T.linear() * g_trunk, ws, h_b);
      EXPECT_LT((h_t - tau_hand).norm(), 1e-12) << h_t.transpose() << " vs " << tau_hand.transpose();
      EXPECT_LT((h_b - tau_hand).norm(), 1e-12) << h_b.transpose() << " vs " << tau_hand.transpose();
    }
  }
}

TEST_F(UnitreeLike, BasesTheModelCannotTakeAreErrorsNamingTheLinkAndTheFile) {
  // A base that is not in the URDF.
  expectError(dir_.write("robot_torso.yaml", test::unitreeLikeRobotYaml("torso", "unitree_like.urdf", n_)),
              {"base link 'torso' is not in the URDF"});
  // A leg link as the base: it hangs below the root through moving joints.
  expectError(dir_.write("robot_calf.yaml", test::unitreeLikeRobotYaml("FR_calf", "unitree_like.urdf", n_)),
              {"base link 'FR_calf'", "moving joint 'FR_calf_joint'", "URDF root 'base'"});
  // The trunk below the root through a revolute joint instead of a fixed one.
  std::string text = test::unitreeLikeUrdf(n_);
  const std::string fixed = "name=\"floating_base\" type=\"fixed\"";
  ASSERT_NE(text.find(fixed), std::string::npos);
  text.replace(text.find(fixed), fixed.size(), "name=\"floating_base\" type=\"continuous\"");
  urdf_ = dir_.write("moving_root.urdf", text);
  expectError(dir_.write("robot_moving_root.yaml", test::unitreeLikeRobotYaml("trunk", "moving_root.urdf", n_)),
              {"base link 'trunk'", "URDF root 'base'", "moving joint 'floating_base'"});
  // With the root as the base that joint is the first of every leg's chain: FR has 4 joints.
  expectError(dir_.write("robot_moving_root_base.yaml", test::unitreeLikeRobotYaml("base", "moving_root.urdf", n_)),
              {"leg 'FR' has 4 joints"});
}

}  // namespace
}  // namespace proprio
