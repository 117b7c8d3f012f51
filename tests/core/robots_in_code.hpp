// Robots built in code for the core tests (no files), and a reference forward kinematics that
// walks the RobotDescription's joints directly, without the model's fixed-joint folding and
// inertia lumping, so that the tests can check the model against it.
#pragma once

#include <map>
#include <stdexcept>
#include <string>
#include <vector>

#include "proprio/core/leg_kinematics.hpp"
#include "proprio/core/robot_loader.hpp"
#include "proprio/core/robot_model.hpp"
#include "../common/unitree_like_urdf.hpp"

namespace proprio::test {

inline Isometry3 pose(const Vec3& xyz, double roll = 0.0, double pitch = 0.0, double yaw = 0.0) {
  Isometry3 T = Isometry3::Identity();
  T.linear() = rotationFromRollPitchYaw(roll, pitch, yaw);
  T.translation() = xyz;
  return T;
}

/// A body of mass m [kg] with its CoM at com [m] and principal inertias `principal` [kg m^2]
/// along axes turned by (roll, pitch, yaw) from the link frame.
inline BodyInertia body(double m, const Vec3& com, const Vec3& principal, double roll = 0.0,
                        double pitch = 0.0, double yaw = 0.0) {
  BodyInertia b;
  b.mass = m;
  b.com = com;
  const Mat3 R = rotationFromRollPitchYaw(roll, pitch, yaw);
  b.inertia_com = R * principal.asDiagonal() * R.transpose();
  return b;
}

struct CodeRobot {
  RobotDescription description;
  RobotConfig config;
  RobotModel build() const { return RobotModel::build(description, config, description.name); }
};

inline void addLink(RobotDescription& d, const std::string& name, const BodyInertia& inertia = {}) {
  d.links.push_back({name, inertia});
}

inline void addJoint(RobotDescription& d, const std::string& name, JointType type, const std::string& parent,
                     const std::string& child, const Isometry3& T, const Vec3& axis = Vec3::UnitZ()) {
  JointDescription j;
  j.name = name;
  j.type = type;
  j.parent_link = parent;
  j.child_link = child;
  j.T_parent_child = T;
  j.axis = axis.normalized();
  d.joints.push_back(j);
}

/// Planar 2-link leg (hip and knee pitch about y) under a 5 kg base.
inline CodeRobot planarLeg() {
  CodeRobot r;
  auto& d = r.description;
  d.name = "planar";
  addLink(d, "base", body(5.0, Vec3(0.01, 0.0, 0.02), Vec3(0.05, 0.08, 0.09)));
  addLink(d, "thigh", body(1.2, Vec3(0.01, 0.0, -0.15), Vec3(0.010, 0.011, 0.002)));
  addLink(d, "shank", body(0.6, Vec3(0.0, 0.005, -0.12), Vec3(0.006, 0.006, 0.001)));
  addLink(d, "foot");
  addJoint(d, "hip", JointType::kRevolute, "base", "thigh", pose(Vec3(0.1, 0.0, -0.05)), Vec3::UnitY());
  addJoint(d, "knee", JointType::kContinuous, "thigh", "shank", pose(Vec3(0.0, 0.0, -0.3)), Vec3::UnitY());
  addJoint(d, "foot_fixed", JointType::kFixed, "shank", "foot", pose(Vec3(0.0, 0.0, -0.28)));
  r.config.base_link = "base";
  r.config.legs = {{"L", "foot", 0.02, {}}};
  return r;
}

/// Biped with 6-DoF legs: hip yaw (z), hip roll (x), hip pitch (y), knee (y), ankle pitch (y),
/// ankle roll (x), and a foot 5 cm below and 3 cm in front of the ankle.
inline CodeRobot biped() {
  CodeRobot r;
  auto& d = r.description;
  d.name = "biped";
  addLink(d, "pelvis", body(12.0, Vec3(0.0, 0.0, 0.05), Vec3(0.2, 0.15, 0.12)));
  r.config.base_link = "pelvis";
  for (const char* side : {"l", "r"}) {
    const std::string s = side;
    const double y = s == "l" ? 0.09 : -0.09;
    const double sgn = s == "l" ? 1.0 : -1.0;
    const std::string names[6] = {"hip_yaw", "hip_roll", "hip_pitch", "knee", "ankle_pitch", "ankle_roll"};
    const Vec3 axes[6] = {Vec3::UnitZ(), Vec3::UnitX(), Vec3::UnitY(), Vec3::UnitY(), Vec3::UnitY(), Vec3::UnitX()};
    const Isometry3 origins[6] = {pose(Vec3(0.0, y, -0.06)), pose(Vec3(0.0, sgn * 0.02, -0.04)),
                                  pose(Vec3(0.01, 0.0, -0.03)), pose(Vec3(0.0, 0.0, -0.38)),
                                  pose(Vec3(0.0, 0.0, -0.37)), pose(Vec3(0.0, 0.0, 0.0))};
    const BodyInertia bodies[6] = {
        body(0.8, Vec3(0.0, 0.0, -0.02), Vec3(0.002, 0.002, 0.001)),
        body(1.0, Vec3(0.0, sgn * 0.01, -0.02), Vec3(0.003, 0.002, 0.002)),
        body(3.5, Vec3(0.01, sgn * 0.01, -0.18), Vec3(0.05, 0.05, 0.008), 0.05, 0.0, 0.1),
        body(2.2, Vec3(0.0, 0.0, -0.17), Vec3(0.03, 0.03, 0.004), 0.0, -0.04, 0.0),
        body(0.4, Vec3(0.0, 0.0, -0.01), Vec3(0.0005, 0.0005, 0.0004)),
        body(0.9, Vec3(0.03, 0.0, -0.04), Vec3(0.002, 0.004, 0.004))};
    std::string parent = "pelvis";
    for (int i = 0; i < 6; ++i) {
      const std::string link = s + "_" + names[i] + "_link";
      addLink(d, link, bodies[i]);
      addJoint(d, s + "_" + names[i], JointType::kRevolute, parent, link, origins[i], axes[i]);
      parent = link;
    }
    addLink(d, s + "_foot");
    addJoint(d, s + "_foot_fixed", JointType::kFixed, parent, s + "_foot", pose(Vec3(0.03, 0.0, -0.05)));
    r.config.legs.push_back({s == "l" ? "L" : "R", s + "_foot", 0.0, {}});
  }
  return r;
}

/// Hexapod: six 3-DoF legs (coxa about the mount's z, femur and tibia about y) on mounts around
/// the body, each mount turned by its yaw so that the leg points outwards.
inline CodeRobot hexapod() {
  CodeRobot r;
  auto& d = r.description;
  d.name = "hexapod";
  addLink(d, "body", body(4.0, Vec3(0.0, 0.0, 0.01), Vec3(0.03, 0.05, 0.07)));
  r.config.base_link = "body";
  const char* leg_names[6] = {"L1", "L2", "L3", "R1", "R2", "R3"};
  const double yaws[6] = {0.8, 1.5708, 2.3, -0.8, -1.5708, -2.3};
  for (int k = 0; k < 6; ++k) {
    const std::string n = leg_names[k];
    const double yaw = yaws[k];
    const Vec3 mount(0.15 * std::cos(yaw), 0.1 * std::sin(yaw), 0.0);
    addLink(d, n + "_coxa", body(0.1, Vec3(0.02, 0.0, 0.0), Vec3(1e-4, 2e-4, 2e-4)));
    addLink(d, n + "_femur", body(0.15, Vec3(0.05, 0.0, 0.0), Vec3(1e-4, 4e-4, 4e-4), 0.0, 0.0, 0.05));
    addLink(d, n + "_tibia", body(0.12, Vec3(0.06, 0.0, -0.005), Vec3(1e-4, 5e-4, 5e-4)));
    addLink(d, n + "_tip");
    // The femur and tibia frames are rolled by -pi/2 so that their pitch axis is the local z,
    // exercising joint origins with rotations.
    addJoint(d, n + "_coxa_joint", JointType::kRevolute, "body", n + "_coxa", pose(mount, 0.0, 0.0, yaw), Vec3::UnitZ());
    addJoint(d, n + "_femur_joint", JointType::kRevolute, n + "_coxa", n + "_femur",
             pose(Vec3(0.04, 0.0, 0.0), -1.5707963267948966, 0.0, 0.0), Vec3::UnitZ());
    addJoint(d, n + "_tibia_joint", JointType::kRevolute, n + "_femur", n + "_tibia", pose(Vec3(0.1, 0.0, 0.0), 0.0, 0.0, -1.2),
             Vec3::UnitZ());
    addJoint(d, n + "_tip_fixed", JointType::kFixed, n + "_tibia", n + "_tip", pose(Vec3(0.13, 0.0, 0.0)));
    r.config.legs.push_back({n, n + "_tip", 0.01, {}});
  }
  return r;
}

/// One leg whose chain has fixed joints between the moving ones, massive links on the fixed
/// joints, a massive side branch (a sensor hanging from the first moving link) and massive
/// frames on the base (a mount before the first joint, an IMU):
///   base -fixed-> mount -rev(x)-> l1 -fixed-> bracket -rev(z)-> l2 -fixed-> l2a -fixed-> l2b
///        -rev(diag)-> l3 -fixed-> foot(massive);   l1 -fixed-> sensor;   base -fixed-> imu.
inline CodeRobot fixedJointLeg() {
  CodeRobot r;
  auto& d = r.description;
  d.name = "fixed_chain";
  addLink(d, "base", body(8.0, Vec3(0.02, -0.01, 0.03), Vec3(0.1, 0.2, 0.25)));
  addLink(d, "mount", body(0.5, Vec3(0.01, 0.0, -0.01), Vec3(0.001, 0.001, 0.001)));
  addLink(d, "imu", body(0.3, Vec3(0.0, 0.0, 0.01), Vec3(2e-4, 2e-4, 3e-4)));
  addLink(d, "l1", body(1.1, Vec3(0.0, 0.02, -0.05), Vec3(0.004, 0.003, 0.002), 0.1, 0.2, 0.3));
  addLink(d, "sensor", body(0.25, Vec3(0.03, 0.0, 0.0), Vec3(1e-4, 1e-4, 1e-4)));
  addLink(d, "bracket", body(0.7, Vec3(0.02, 0.01, -0.02), Vec3(0.002, 0.001, 0.002), -0.2, 0.0, 0.4));
  addLink(d, "l2", body(1.6, Vec3(0.01, 0.0, -0.12), Vec3(0.02, 0.02, 0.003)));
  addLink(d, "l2a", body(0.4, Vec3(0.0, -0.01, -0.03), Vec3(5e-4, 6e-4, 2e-4), 0.3, -0.1, 0.0));
  addLink(d, "l2b");
  addLink(d, "l3", body(0.8, Vec3(0.0, 0.0, -0.1), Vec3(0.006, 0.006, 0.001), 0.0, 0.15, 0.0));
  addLink(d, "foot", body(0.15, Vec3(0.0, 0.0, 0.0), Vec3(3e-5, 3e-5, 3e-5)));
  addJoint(d, "mount_fixed", JointType::kFixed, "base", "mount", pose(Vec3(0.2, 0.1, -0.02), 0.1, -0.05, 0.3));
  addJoint(d, "imu_fixed", JointType::kFixed, "base", "imu", pose(Vec3(0.1, 0.0, 0.08), 3.14159, 0.0, 0.7));
  addJoint(d, "j1", JointType::kRevolute, "mount", "l1", pose(Vec3(0.03, 0.0, -0.01), 0.0, 0.2, 0.0), Vec3::UnitX());
  addJoint(d, "sensor_fixed", JointType::kFixed, "l1", "sensor", pose(Vec3(0.0, 0.05, -0.02), 0.0, 0.0, 1.0));
  addJoint(d, "bracket_fixed", JointType::kFixed, "l1", "bracket", pose(Vec3(0.0, 0.01, -0.08), 0.4, 0.0, -0.3));
  addJoint(d, "j2", JointType::kRevolute, "bracket", "l2", pose(Vec3(0.02, 0.0, -0.02), -0.3, 0.1, 0.0), Vec3::UnitZ());
  addJoint(d, "l2a_fixed", JointType::kFixed, "l2", "l2a", pose(Vec3(0.0, 0.0, -0.2), 0.0, 0.0, 0.5));
  addJoint(d, "l2b_fixed", JointType::kFixed, "l2a", "l2b", pose(Vec3(0.01, 0.0, -0.05), 0.2, 0.0, 0.0));
  addJoint(d, "j3", JointType::kRevolute, "l2b", "l3", pose(Vec3(0.0, 0.0, -0.02)), Vec3(1.0, 1.0, 0.0));
  addJoint(d, "foot_fixed", JointType::kFixed, "l3", "foot", pose(Vec3(0.01, 0.0, -0.25), 0.0, 0.3, 0.0));
  r.config.base_link = "base";
  r.config.legs = {{"leg", "foot", 0.02, {}}};
  r.config.imus = {{"imu0", "imu"}};
  return r;
}

/// The Unitree-style quadruped of unitree_like_urdf.hpp (massless root `base` -> fixed -> `trunk`,
/// FR/FL/RR/RL legs, feet as fixed links), parsed from its URDF text, with `base_link` as the base.
inline CodeRobot unitreeLike(const std::string& base_link) {
  CodeRobot r;
  r.description = parseUrdfString(unitreeLikeUrdf(), "unitree_like.urdf");
  r.config.base_link = base_link;
  for (const auto& leg : kUnitreeLikeLegs)
    r.config.legs.push_back({leg.name, std::string(leg.name) + "_foot", 0.02, {0.0, 0.9, -1.8}});
  r.config.imus = {{"imu", "imu_link"}};
  return r;
}

/// The shipped HyQ, as a description and config (read from datasets/robots/hyq).
inline CodeRobot hyq() {
  CodeRobot r;
  std::filesystem::path urdf;
  r.config = parseRobotConfig(shippedRobotConfig("hyq"), &urdf);
  r.description = parseUrdfFile(urdf);
  return r;
}

// ----------------------------------------------------------------------------------------------
// Reference kinematics straight from the description.
// ----------------------------------------------------------------------------------------------
/// A description link of one leg with its path of joints from the base; `q_index` is the index
/// of a moving joint in the leg's q vector (-1 for fixed joints).
struct RefLink {
  std::string name;
  BodyInertia inertia;
  std::vector<const JointDescription*> path;
  std::vector<int> q_index;
};

struct RefLeg {
  std::vector<RefLink> links;  ///< every description link that moves with the leg's joints
  RefLink foot;
};

inline RefLeg makeRefLeg(const CodeRobot& robot, const Leg& leg) {
  const RobotDescription& d = robot.description;
  std::map<std::string, const JointDescription*> parent_joint;
  for (const auto& j : d.joints) parent_joint[j.child_link] = &j;
  std::map<std::string, int> leg_joint;
  for (int i = 0; i < leg.dof; ++i) leg_joint[leg.links[static_cast<std::size_t>(i)].joint_name] = i;
  auto make = [&](const LinkDescription& l) {
    RefLink r;
    r.name = l.name;
    r.inertia = l.inertia;
    std::string cur = l.name;
    while (cur != robot.config.base_link) {
      auto it_j = parent_joint.find(cur);
      if (it_j == parent_joint.end()) {  // above the base (a root it hangs from): on no leg
        r.q_index.assign(1, -2);
        return r;
      }
      const JointDescription* j = it_j->second;
      r.path.insert(r.path.begin(), j);
      int idx = -1;
      if (j->type != JointType::kFixed) {
        auto it = leg_joint.find(j->name);
        idx = it == leg_joint.end() ? -2 : it->second;
      }
      r.q_index.insert(r.q_index.begin(), idx);
      cur = j->parent_link;
    }
    return r;
  };
  RefLeg out;
  for (const auto& l : d.links) {
    if (l.name == robot.config.base_link) continue;
    RefLink r = make(l);
    bool on_leg = false;
    bool foreign = false;
    for (int idx : r.q_index) {
      on_leg = on_leg || idx >= 0;
      foreign = foreign || idx == -2;
    }
    if (foreign || !on_leg) continue;
    if (l.name == leg.foot_frame) out.foot = r;
    out.links.push_back(r);
  }
  if (out.foot.name.empty()) throw std::logic_error("reference leg without foot");
  return out;
}

/// T_b_link(q): T = prod over the path of T_parent_child * Rot(axis, q_joint).
inline Isometry3 refPose(const RefLink& l, const Eigen::VectorXd& q) {
  Isometry3 T = Isometry3::Identity();
  for (std::size_t k = 0; k < l.path.size(); ++k) {
    T = T * l.path[k]->T_parent_child;
    if (l.q_index[k] >= 0) T.rotate(Eigen::AngleAxisd(q[l.q_index[k]], l.path[k]->axis));
  }
  return T;
}

}  // namespace proprio::test
