// URDF loader and robot config: a URDF string built here, the shipped HyQ against
// shared/reference/hyq.md, and robot.yaml errors with line and column.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstring>

#include "proprio/core/error.hpp"
#include "robots_in_code.hpp"
#include "temp_dir.hpp"

namespace proprio {
namespace {

constexpr double kPi = 3.14159265358979323846;
constexpr double kDeg = kPi / 180.0;

const char* kSmallUrdf = R"(<?xml version="1.0"?>
<robot name="tiny">
  <link name="body">
    <inertial><origin xyz="0.1 0 0" rpy="0 0 0"/><mass value="3.0"/>
      <inertia ixx="0.1" ixy="0" ixz="0" iyy="0.2" iyz="0" izz="0.3"/></inertial>
  </link>
  <link name="upper">
    <inertial><origin xyz="0 0 -0.1" rpy="0 0 1.5707963267948966"/><mass value="1.0"/>
      <inertia ixx="0.01" ixy="0" ixz="0" iyy="0.02" iyz="0" izz="0.005"/></inertial>
  </link>
  <link name="lower"/>
  <link name="toe"/>
  <link name="marker"/>
  <joint name="shoulder" type="revolute">
    <parent link="body"/><child link="upper"/>
    <origin xyz="0.2 0.1 -0.05" rpy="0.1 -0.2 0.3"/><axis xyz="0 2 0"/>
    <limit lower="-1.0" upper="0.5" effort="40" velocity="8"/>
  </joint>
  <joint name="elbow" type="continuous">
    <parent link="upper"/><child link="lower"/>
    <origin xyz="0 0 -0.25" rpy="0 0 0"/><axis xyz="1 0 0"/>
  </joint>
  <joint name="toe_fixed" type="fixed">
    <parent link="lower"/><child link="toe"/>
    <origin xyz="0 0.01 -0.2" rpy="0 0 0"/>
  </joint>
  <joint name="marker_fixed" type="fixed">
    <parent link="body"/><child link="marker"/>
    <origin xyz="0 0 0.1" rpy="0 0 -1.0"/>
  </joint>
</robot>)";

TEST(UrdfLoader, TextThatIsNotUtf8IsRefused) {
  // A multi-byte UTF-8 sequence cut by the end of the text made TinyXML (inside urdfdom) read
  // past the string (heap-buffer-overflow under ASan; found by fuzz_urdf): invalid UTF-8 and NUL
  // bytes are refused first, at their line and column.
  for (const std::string& tail : std::vector<std::string>{"\xd7", "\xf0\x9f\x98", "\xc0\xaf", "\xed\xa0\x80", std::string(1, '\0')}) {
    const std::string xml = std::string(kSmallUrdf) + "\n  " + tail;
    try {
      (void)parseUrdfString(xml, "bad.urdf");
      ADD_FAILURE() << "accepted a URDF ending in bytes that are not UTF-8";
    } catch (const InputError& e) {
      EXPECT_EQ(e.kind(), ErrorKind::kBadRobot);
      EXPECT_EQ(e.line(), 1 + static_cast<int>(std::count(kSmallUrdf, kSmallUrdf + std::strlen(kSmallUrdf), '\n')) + 1);
      EXPECT_EQ(e.column(), 3);
      EXPECT_NE(e.message().find("not UTF-8"), std::string::npos) << e.what();
    }
  }
  // UTF-8 names are fine.
  std::string xml = kSmallUrdf;
  xml.replace(xml.find("marker\"/>"), 6, "m\xc3\xa4rker");
  xml.replace(xml.find("link=\"marker\""), 13, "link=\"m\xc3\xa4rker\"");
  EXPECT_EQ(parseUrdfString(xml, "utf8.urdf").links.size(), 5u);
}

TEST(UrdfLoader, JointsThatLoopAreRefusedWithoutLeaking) {
  // A joint from a link to itself parses in urdfdom and tied the links in a shared_ptr cycle that
  // outlived the model (a leak: the ASan stage's LeakSanitizer fails this test without the fix;
  // found by fuzz_urdf). The model refuses the second parent.
  std::string xml = kSmallUrdf;
  xml.replace(xml.find("</robot>"), 8, R"(<joint name="loop" type="fixed"><parent link="marker"/><child link="marker"/></joint></robot>)");
  const RobotDescription d = parseUrdfString(xml, "loop.urdf");
  ASSERT_EQ(d.joints.size(), 5u);
  RobotConfig config;
  config.base_link = "body";
  config.legs.push_back({"leg", "toe", 0.02, {}});
  try {
    (void)RobotModel::build(d, config, "loop.urdf");
    FAIL() << "a link with two parent joints was accepted";
  } catch (const InputError& e) {
    EXPECT_EQ(e.kind(), ErrorKind::kBadRobot);
    EXPECT_NE(e.message().find("more than one parent joint"), std::string::npos) << e.what();
  }
}

TEST(UrdfLoader, ParsesAUrdfString) {
  const RobotDescription d = parseUrdfString(kSmallUrdf, "tiny.urdf");
  EXPECT_EQ(d.name, "tiny");
  ASSERT_EQ(d.links.size(), 5u);
  ASSERT_EQ(d.joints.size(), 4u);
  auto joint = [&](const std::string& n) -> const JointDescription& {
    for (const auto& j : d.joints)
      if (j.name == n) return j;
    throw std::logic_error(n);
  };
  auto link = [&](const std::string& n) -> const LinkDescription& {
    for (const auto& l : d.links)
      if (l.name == n) return l;
    throw std::logic_error(n);
  };
  const JointDescription& s = joint("shoulder");
  EXPECT_EQ(s.type, JointType::kRevolute);
  EXPECT_EQ(s.parent_link, "body");
  EXPECT_EQ(s.child_link, "upper");
  EXPECT_LT((s.axis - Vec3::UnitY()).norm(), 1e-15);  // normalised
  // URDF rpy is fixed-axis roll, pitch, yaw: R = Rz(yaw) Ry(pitch) Rx(roll).
  const Mat3 R_expect = expSO3(0.3 * Vec3::UnitZ()) * expSO3(-0.2 * Vec3::UnitY()) * expSO3(0.1 * Vec3::UnitX());
  EXPECT_LT((s.T_parent_child.linear() - R_expect).norm(), 1e-12);
  EXPECT_LT((s.T_parent_child.translation() - Vec3(0.2, 0.1, -0.05)).norm(), 1e-15);
  EXPECT_DOUBLE_EQ(s.lower, -1.0);
  EXPECT_DOUBLE_EQ(s.upper, 0.5);
  EXPECT_DOUBLE_EQ(s.effort, 40.0);
  EXPECT_DOUBLE_EQ(s.velocity, 8.0);
  EXPECT_EQ(joint("elbow").type, JointType::kContinuous);
  EXPECT_EQ(joint("toe_fixed").type, JointType::kFixed);
  // Inertia given in a frame turned by yaw 90 deg: Ixx and Iyy swap in the link frame.
  const BodyInertia& up = link("upper").inertia;
  EXPECT_DOUBLE_EQ(up.mass, 1.0);
  EXPECT_LT((up.com - Vec3(0, 0, -0.1)).norm(), 1e-15);
  EXPECT_LT((up.inertia_com - Vec3(0.02, 0.01, 0.005).asDiagonal().toDenseMatrix()).norm(), 1e-12);
  EXPECT_EQ(link("toe").inertia.mass, 0.0);

  RobotConfig cfg;
  cfg.base_link = "body";
  cfg.legs = {{"arm", "toe", 0.0, {}}};
  cfg.imus = {{"m", "marker"}};
  const RobotModel m = RobotModel::build(d, cfg, "tiny.urdf");
  EXPECT_EQ(m.jointNames(), (std::vector<std::string>{"shoulder", "elbow"}));
  EXPECT_DOUBLE_EQ(m.totalMass(), 4.0);
  EXPECT_LT(m.leg(0).links[1].lower, -1e8);  // continuous
  // Foot by hand: p = o1 + R1 Ry(q1) ((0,0,-0.25) + Rx(q2) (0, 0.01, -0.2)).
  const double q1 = 0.4, q2 = -0.7;
  const Vec3 expect = Vec3(0.2, 0.1, -0.05) + R_expect * expSO3(q1 * Vec3::UnitY()) *
                                                  (Vec3(0, 0, -0.25) + expSO3(q2 * Vec3::UnitX()) * Vec3(0, 0.01, -0.2));
  EXPECT_LT((footPosition(m.leg(0), Eigen::Vector2d(q1, q2)) - expect).norm(), 1e-12);
  ASSERT_NE(m.imu("m"), nullptr);
  EXPECT_LT((m.imu("m")->R_b_imu - expSO3(-1.0 * Vec3::UnitZ())).norm(), 1e-12);
}

TEST(UrdfLoader, RejectsBadUrdf) {
  try {
    (void)parseUrdfString("<robot name='x'><link name='a'/><joint name='j' type='revolute'>", "broken.urdf");
    ADD_FAILURE() << "no error";
  } catch (const InputError& e) {
    EXPECT_EQ(e.kind(), ErrorKind::kBadRobot);
    EXPECT_EQ(e.file(), "broken.urdf");
  }
  std::string prismatic = kSmallUrdf;
  prismatic.replace(prismatic.find("type=\"continuous\""), 17, "type=\"prismatic\"");
  prismatic.replace(prismatic.find("<axis xyz=\"1 0 0\"/>"), 19,
                    "<axis xyz=\"1 0 0\"/><limit lower=\"0\" upper=\"1\" effort=\"1\" velocity=\"1\"/>");
  try {
    (void)parseUrdfString(prismatic, "prismatic.urdf");
    ADD_FAILURE() << "no error";
  } catch (const InputError& e) {
    EXPECT_EQ(e.kind(), ErrorKind::kBadRobot);
    EXPECT_NE(e.message().find("'elbow'"), std::string::npos) << e.what();
  }
  try {
    (void)parseUrdfFile("/nonexistent/robot.urdf");
    ADD_FAILURE() << "no error";
  } catch (const InputError& e) {
    EXPECT_EQ(e.kind(), ErrorKind::kIo);
  }
}

// ----------------------------------------------------------------------------------------------
// The shipped HyQ against shared/reference/hyq.md
// ----------------------------------------------------------------------------------------------
class Hyq : public ::testing::Test {
 protected:
  static void SetUpTestSuite() { model_ = new RobotModel(loadShippedRobot("hyq")); }
  static void TearDownTestSuite() {
    delete model_;
    model_ = nullptr;
  }
  static const RobotModel& m() { return *model_; }
  static RobotModel* model_;
};
RobotModel* Hyq::model_ = nullptr;

TEST_F(Hyq, LegsJointsAndMass) {
  const auto names = shippedRobotNames();
  EXPECT_NE(std::find(names.begin(), names.end(), "hyq"), names.end());
  EXPECT_EQ(m().name(), "hyq");
  EXPECT_EQ(m().baseLink(), "trunk");
  ASSERT_EQ(m().numLegs(), 4);
  const std::vector<std::string> legs = {"LF", "RF", "LH", "RH"};
  std::vector<std::string> joints;
  for (const auto& l : legs)
    for (const char* j : {"haa", "hfe", "kfe"}) {
      std::string lower = l;
      for (auto& c : lower) c = static_cast<char>(std::tolower(c));
      joints.push_back(lower + "_" + j + "_joint");
    }
  EXPECT_EQ(m().jointNames(), joints);
  for (int i = 0; i < 4; ++i) {
    EXPECT_EQ(m().leg(i).name, legs[static_cast<std::size_t>(i)]);
    EXPECT_EQ(m().leg(i).dof, 3);
    EXPECT_EQ(m().leg(i).first_joint, 3 * i);
    EXPECT_DOUBLE_EQ(m().leg(i).foot_radius, 0.02);
    EXPECT_DOUBLE_EQ(m().leg(i).links[0].inertia.mass, 2.93);
    EXPECT_DOUBLE_EQ(m().leg(i).links[1].inertia.mass, 2.64);
    EXPECT_DOUBLE_EQ(m().leg(i).links[2].inertia.mass, 0.88);
  }
  EXPECT_NEAR(m().totalMass(), 85.8, 1e-9);
  EXPECT_NEAR(m().baseInertia().mass, 60.0, 1e-12);
}

TEST_F(Hyq, FootPositions) {
  // q = 0: legs straight down, (+-0.3735, +-0.207, -0.776) with 0.08 + 0.35 + 0.346 = 0.776.
  const double sx[4] = {1, 1, -1, -1}, sy[4] = {1, -1, 1, -1};
  for (int i = 0; i < 4; ++i) {
    const Vec3 p = footPosition(m().leg(i), Eigen::Vector3d::Zero());
    EXPECT_LT((p - Vec3(sx[i] * 0.3735, sy[i] * 0.207, -0.776)).norm(), 1e-12) << m().leg(i).name;
    // Nominal stance from the robot config: front (0, 0.7, -1.4), hind (0, -0.7, 1.4): z ≈ -0.61.
    const Leg& leg = m().leg(i);
    const double hfe = sx[i] > 0 ? 0.7 : -0.7;
    EXPECT_LT((leg.q_nominal - Eigen::Vector3d(0.0, hfe, -2.0 * hfe)).norm(), 1e-15);
    const Vec3 pn = footPosition(leg, leg.q_nominal);
    EXPECT_NEAR(pn.z(), -0.61, 0.005) << leg.name;
    EXPECT_NEAR(pn.z(), -0.08 - (0.35 + 0.346) * std::cos(0.7), 1e-12);
    EXPECT_NEAR(pn.x(), sx[i] * 0.3735 - (0.35 - 0.346) * std::sin(hfe), 1e-12);
    EXPECT_NEAR(pn.y(), sy[i] * 0.207, 1e-12);
  }
}

TEST_F(Hyq, JointAxesAndSigns) {
  for (int i = 0; i < 4; ++i) {
    const Leg& leg = m().leg(i);
    const bool left = leg.name[0] == 'L';
    LegWorkspace ws;
    legForwardKinematics(leg, Eigen::Vector3d::Zero(), ws);
    EXPECT_LT((ws.axis_b_i[0] - (left ? -1.0 : 1.0) * Vec3::UnitX()).norm(), 1e-15) << leg.name;
    EXPECT_LT((ws.axis_b_i[1] - Vec3::UnitY()).norm(), 1e-15) << leg.name;
    EXPECT_LT((ws.axis_b_i[2] - Vec3::UnitY()).norm(), 1e-15) << leg.name;
    // A positive HAA angle moves the foot towards the midline, from q = 0 and from the stance.
    for (const Eigen::Vector3d& q0 : {Eigen::Vector3d::Zero().eval(), Eigen::Vector3d(leg.q_nominal)}) {
      const Vec3 p0 = footPosition(leg, q0);
      const Vec3 p_haa = footPosition(leg, q0 + Eigen::Vector3d(0.2, 0.0, 0.0));
      EXPECT_LT(std::abs(p_haa.y()), std::abs(p0.y()) - 0.05) << leg.name;
      // A positive HFE angle swings the foot backwards (towards -x).
      const Vec3 p_hfe = footPosition(leg, q0 + Eigen::Vector3d(0.0, 0.2, 0.0));
      EXPECT_LT(p_hfe.x(), p0.x() - 0.05) << leg.name;
      // So does a positive KFE angle (the lower leg turns about +y).
      const Vec3 p_kfe = footPosition(leg, q0 + Eigen::Vector3d(0.0, 0.0, 0.2));
      EXPECT_LT(p_kfe.x(), p0.x() - 0.02) << leg.name;
    }
  }
}

TEST_F(Hyq, JointLimits) {
  for (const Leg& leg : m().legs()) {
    const bool front = leg.name[1] == 'F';
    EXPECT_NEAR(leg.links[0].lower, -70 * kDeg, 1e-6) << leg.name;
    EXPECT_NEAR(leg.links[0].upper, 25 * kDeg, 1e-6);
    EXPECT_NEAR(leg.links[1].lower, (front ? -50 : -70) * kDeg, 1e-6);
    EXPECT_NEAR(leg.links[1].upper, (front ? 70 : 50) * kDeg, 1e-6);
    EXPECT_NEAR(leg.links[2].lower, (front ? -140 : 20) * kDeg, 1e-6);
    EXPECT_NEAR(leg.links[2].upper, (front ? -20 : 140) * kDeg, 1e-6);
    // The nominal stance is inside the limits.
    for (int j = 0; j < 3; ++j) {
      EXPECT_GE(leg.q_nominal[j], leg.links[static_cast<std::size_t>(j)].lower);
      EXPECT_LE(leg.q_nominal[j], leg.links[static_cast<std::size_t>(j)].upper);
    }
    for (const auto& l : leg.links) {
      EXPECT_GE(l.effort, 120.0);
      EXPECT_LE(l.effort, 150.0);
      EXPECT_DOUBLE_EQ(l.velocity, 12.0);
    }
  }
}

TEST_F(Hyq, ImuMounts) {
  ASSERT_EQ(m().imus().size(), 2u);
  const ImuMount* kvh = m().imu("kvh1775");
  const ImuMount* gx5 = m().imu("gx5");
  ASSERT_NE(kvh, nullptr);
  ASSERT_NE(gx5, nullptr);
  EXPECT_LT((kvh->p_b_imu - Vec3(0.316, 0.0, 0.089)).norm(), 1e-12);
  // Roll pi, yaw pi/4 (URDF rpy: R = Rz(yaw) Rx(roll)): upside down, turned by 45 deg.
  const Mat3 R_kvh = expSO3(kPi / 4 * Vec3::UnitZ()) * expSO3(kPi * Vec3::UnitX());
  EXPECT_LT((kvh->R_b_imu - R_kvh).norm(), 1e-12);
  EXPECT_NEAR((kvh->R_b_imu * Vec3::UnitZ()).z(), -1.0, 1e-12);
  EXPECT_LT((gx5->p_b_imu - Vec3(0.270, 0.0, 0.097)).norm(), 1e-12);
  EXPECT_LT((gx5->R_b_imu - Mat3::Identity()).norm(), 1e-12);
}

TEST(ShippedRobots, UnknownNameIsAnError) {
  try {
    (void)shippedRobotConfig("robby");
    ADD_FAILURE() << "no error";
  } catch (const InputError& e) {
    EXPECT_EQ(e.kind(), ErrorKind::kBadValue);
    EXPECT_NE(e.message().find("hyq"), std::string::npos) << "lists the shipped robots: " << e.what();
  }
}

// ----------------------------------------------------------------------------------------------
// robot.yaml errors: kind, line and column
// ----------------------------------------------------------------------------------------------
struct YamlCase {
  const char* what;
  std::string yaml;
  ErrorKind kind;
  int line;
  int column;
};

const std::string kGoodYaml =
    "# test robot\n"                                   // 1
    "name: tiny\n"                                     // 2
    "urdf: tiny.urdf\n"                                // 3
    "base_link: body\n"                                // 4
    "legs:\n"                                          // 5
    "  - {name: arm, foot_frame: toe, foot_radius: 0.01}\n"  // 6
    "imus:\n"                                          // 7
    "  - {name: m, frame: marker}\n";                  // 8

TEST(RobotConfig, GoodConfigLoads) {
  test::TempDir dir;
  dir.write("tiny.urdf", kSmallUrdf);
  const auto yaml = dir.write("robot.yaml", kGoodYaml);
  std::filesystem::path urdf;
  const RobotConfig cfg = parseRobotConfig(yaml, &urdf);
  EXPECT_EQ(urdf, dir.path() / "tiny.urdf");
  EXPECT_EQ(cfg.base_link, "body");
  ASSERT_EQ(cfg.legs.size(), 1u);
  EXPECT_DOUBLE_EQ(cfg.legs[0].foot_radius, 0.01);
  const RobotModel m = loadRobot(yaml);
  EXPECT_EQ(m.numJoints(), 2);
  EXPECT_NE(m.imu("m"), nullptr);
}

TEST(RobotConfig, ErrorsCarryLineAndColumn) {
  const std::vector<YamlCase> cases = {
      // The top-level map starts at line 2, column 1 (after the comment).
      {"missing base_link",
       "# test robot\nname: tiny\nurdf: tiny.urdf\nlegs:\n  - {name: arm, foot_frame: toe}\n", ErrorKind::kMissingKey,
       2, 1},
      {"missing foot_frame (at the leg's map)", "urdf: tiny.urdf\nbase_link: body\nlegs:\n  - {name: arm}\n",
       ErrorKind::kMissingKey, 4, 5},
      {"legs is a number", "urdf: tiny.urdf\nbase_link: body\nlegs: 5\n", ErrorKind::kBadValue, 3, 7},
      {"foot_radius is a word", "urdf: tiny.urdf\nbase_link: body\nlegs:\n  - {name: arm, foot_frame: toe, foot_radius: abc}\n",
       ErrorKind::kBadValue, 4, 47},
      {"base_link is a list", "urdf: tiny.urdf\nbase_link: [a, b]\nlegs:\n  - {name: arm, foot_frame: toe}\n",
       ErrorKind::kBadValue, 2, 12},
      {"nominal stance angle not finite",
       "urdf: tiny.urdf\nbase_link: body\nlegs:\n  - {name: arm, foot_frame: toe}\nnominal_stance:\n  arm: [0.1, .nan]\n",
       ErrorKind::kNonFinite, 6, 14},
      {"unclosed flow map", "urdf: tiny.urdf\nbase_link: body\nlegs:\n  - {name: arm, foot_frame: toe\n",
       ErrorKind::kBadYaml, 5, 1},
      {"misspelt leg key", "urdf: tiny.urdf\nbase_link: body\nlegs:\n  - {name: arm, foot_frame: toe, foot_radus: 0.02}\n",
       ErrorKind::kBadValue, 4, 34},
      {"unknown top-level key", "urdf: tiny.urdf\nbase_link: body\nlgs: []\nlegs:\n  - {name: arm, foot_frame: toe}\n",
       ErrorKind::kBadValue, 3, 1},
      {"an indented key after a complete map entry", "urdf: tiny.urdf\nbase_link: body\n  legs: - x\n", ErrorKind::kBadYaml, 3, 7},
  };
  test::TempDir dir;
  dir.write("tiny.urdf", kSmallUrdf);
  for (const auto& c : cases) {
    const auto yaml = dir.write("robot.yaml", c.yaml);
    try {
      (void)loadRobot(yaml);
      ADD_FAILURE() << c.what << ": no error";
    } catch (const InputError& e) {
      EXPECT_EQ(e.kind(), c.kind) << c.what << ": " << e.what();
      EXPECT_EQ(e.file(), yaml.string()) << c.what;
      EXPECT_EQ(e.line(), c.line) << c.what << ": " << e.what();
      EXPECT_EQ(e.column(), c.column) << c.what << ": " << e.what();
      const std::string prefix = yaml.string() + ":" + std::to_string(c.line) + ":" + std::to_string(c.column) + ": error [";
      EXPECT_EQ(std::string(e.what()).rfind(prefix, 0), 0u) << e.what();
    }
  }
  // A foot frame the URDF lacks: kBadRobot naming the URDF.
  dir.write("robot.yaml", "urdf: tiny.urdf\nbase_link: body\nlegs:\n  - {name: arm, foot_frame: hand}\n");
  try {
    (void)loadRobot(dir.path() / "robot.yaml");
    ADD_FAILURE() << "no error";
  } catch (const InputError& e) {
    EXPECT_EQ(e.kind(), ErrorKind::kBadRobot);
    EXPECT_EQ(e.file(), (dir.path() / "tiny.urdf").string());
    EXPECT_NE(e.message().find("'hand'"), std::string::npos);
  }
  // A missing robot.yaml.
  try {
    (void)loadRobot(dir.path() / "absent.yaml");
    ADD_FAILURE() << "no error";
  } catch (const InputError& e) {
    EXPECT_EQ(e.kind(), ErrorKind::kIo);
  }
}

}  // namespace
}  // namespace proprio
