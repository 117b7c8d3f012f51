// A Unitree-style 12-joint quadruped as URDF text, laid out the way published robot descriptions
// are: a massless root link `base`, the trunk below it through the fixed joint `floating_base`, an
// `imu_link` fixed to the trunk, and four legs in the SDK's order FR, FL, RR, RL, each
// <leg>_hip -> <leg>_thigh -> <leg>_calf on the revolute joints <leg>_hip_joint (x),
// <leg>_thigh_joint (y), <leg>_calf_joint (y), with the foot <leg>_foot a small mass on the fixed
// joint <leg>_foot_fixed.
//
// The dimensions and masses are plausible Go1-like values written for these tests, not copied from
// any published file. Two choices differ on purpose from what a published Go1 has, so that the
// tests can fail: the fixed joint floating_base is not the identity (a 1.2 cm / 2.5 cm offset and a
// small yaw), and the IMU is turned by 90 degrees about z with an anisotropic inertia, so that a
// missing shift or rotation of the merged frames and inertias shows.
//
// Every number is kept in UnitreeLikeNumbers and printed with 17 significant digits, so that a test
// can compute the expected kinematics and inertias from the same doubles by hand.
#pragma once

#include <array>
#include <cstdio>
#include <string>

namespace proprio::test {

struct UnitreeLikeNumbers {
  using V3 = std::array<double, 3>;
  /// Inertia about the CoM, URDF order ixx, ixy, ixz, iyy, iyz, izz [kg m^2].
  using I6 = std::array<double, 6>;

  // floating_base: base -> trunk.
  V3 floating_base_xyz{0.012, 0.0, 0.025};  ///< [m]
  V3 floating_base_rpy{0.0, 0.0, 0.03};     ///< [rad]
  // trunk.
  double trunk_mass = 5.204;              ///< [kg]
  V3 trunk_com{0.0112, 0.0042, -0.0005};  ///< [m], trunk frame
  I6 trunk_inertia{0.0168, -0.0002, 0.0003, 0.0565, 0.00004, 0.0647};
  // imu_joint: trunk -> imu_link.
  V3 imu_xyz{-0.0159, -0.0666, -0.0062};
  V3 imu_rpy{0.0, 0.0, 1.5707963267948966};
  double imu_mass = 0.08;
  V3 imu_com{0.004, 0.001, -0.002};  ///< imu_link frame
  I6 imu_inertia{4e-5, 0.0, 0.0, 1.5e-5, 0.0, 1e-5};
  // Legs: the hip joint at (+-hip_x, +-hip_y, 0) in the trunk (+ front / left), the thigh joint
  // (0, +-thigh_y, 0) in the hip, the calf joint (0, 0, -thigh_length) in the thigh, the foot
  // (0, 0, -calf_length) in the calf. CoM x of hip links mirrored front/rear, CoM y of every leg
  // link mirrored left/right.
  double hip_x = 0.1881, hip_y = 0.04675, thigh_y = 0.08, thigh_length = 0.213, calf_length = 0.213;
  double hip_mass = 0.680, thigh_mass = 1.009, calf_mass = 0.166, foot_mass = 0.06;
  V3 hip_com{-0.0033, 0.0005, 0.00003};  ///< for FL (front left)
  V3 thigh_com{-0.0031, -0.0199, -0.0292};
  V3 calf_com{0.0061, 0.0012, -0.1180};
  V3 foot_com{0.0, 0.0, 0.0};
  I6 hip_inertia{0.00047, -0.000009, -0.0000003, 0.00075, -0.0000002, 0.00047};
  I6 thigh_inertia{0.0054, 0.00001, -0.00034, 0.0055, -0.00006, 0.0011};
  I6 calf_inertia{0.0019, 0.0, -0.00003, 0.0019, 0.0, 0.00004};
  I6 foot_inertia{9.6e-6, 0.0, 0.0, 9.6e-6, 0.0, 9.6e-6};
  double foot_radius = 0.02;
};

/// Legs in the SDK's order with their signs: (name, front +1 / rear -1, left +1 / right -1).
struct UnitreeLikeLeg {
  const char* name;
  double sx;
  double sy;
};
inline constexpr std::array<UnitreeLikeLeg, 4> kUnitreeLikeLegs{
    {{"FR", 1.0, -1.0}, {"FL", 1.0, 1.0}, {"RR", -1.0, -1.0}, {"RL", -1.0, 1.0}}};

namespace detail {
inline std::string num(double v) {
  char buf[40];
  std::snprintf(buf, sizeof buf, "%.17g", v);
  return buf;
}
inline std::string v3(double a, double b, double c) { return num(a) + " " + num(b) + " " + num(c); }
inline std::string inertial(double mass, const std::array<double, 3>& com, const std::array<double, 6>& I) {
  return "<inertial><origin xyz=\"" + v3(com[0], com[1], com[2]) + "\" rpy=\"0 0 0\"/><mass value=\"" + num(mass) +
         "\"/><inertia ixx=\"" + num(I[0]) + "\" ixy=\"" + num(I[1]) + "\" ixz=\"" + num(I[2]) + "\" iyy=\"" + num(I[3]) +
         "\" iyz=\"" + num(I[4]) + "\" izz=\"" + num(I[5]) + "\"/></inertial>";
}
inline std::string joint(const std::string& name, const std::string& type, const std::string& parent,
                         const std::string& child, const std::string& xyz, const std::string& rpy,
                         const std::string& extra = "") {
  return "  <joint name=\"" + name + "\" type=\"" + type + "\"><parent link=\"" + parent + "\"/><child link=\"" + child +
         "\"/><origin xyz=\"" + xyz + "\" rpy=\"" + rpy + "\"/>" + extra + "</joint>\n";
}
}  // namespace detail

/// The URDF text of the robot (name "unitree_like").
inline std::string unitreeLikeUrdf(const UnitreeLikeNumbers& n = {}) {
  using detail::inertial;
  using detail::joint;
  using detail::v3;
  std::string x = "<?xml version=\"1.0\"?>\n<robot name=\"unitree_like\">\n";
  x += "  <link name=\"base\"/>\n";
  x += "  <link name=\"trunk\">" + inertial(n.trunk_mass, n.trunk_com, n.trunk_inertia) + "</link>\n";
  x += joint("floating_base", "fixed", "base", "trunk", v3(n.floating_base_xyz[0], n.floating_base_xyz[1], n.floating_base_xyz[2]),
             v3(n.floating_base_rpy[0], n.floating_base_rpy[1], n.floating_base_rpy[2]));
  x += "  <link name=\"imu_link\">" + inertial(n.imu_mass, n.imu_com, n.imu_inertia) + "</link>\n";
  x += joint("imu_joint", "fixed", "trunk", "imu_link", v3(n.imu_xyz[0], n.imu_xyz[1], n.imu_xyz[2]),
             v3(n.imu_rpy[0], n.imu_rpy[1], n.imu_rpy[2]));
  auto mirrored = [](const std::array<double, 3>& c, double sx, double sy) {
    return std::array<double, 3>{c[0] * sx, c[1] * sy, c[2]};
  };
  // Mirroring x flips the sign of the products of inertia ixy and ixz, mirroring y ixy and iyz.
  auto mirroredI = [](const std::array<double, 6>& I, double sx, double sy) {
    return std::array<double, 6>{I[0], I[1] * sx * sy, I[2] * sx, I[3], I[4] * sy, I[5]};
  };
  const std::string limits_hip = "<axis xyz=\"1 0 0\"/><limit lower=\"-0.86\" upper=\"0.86\" effort=\"23.7\" velocity=\"30.1\"/>";
  const std::string limits_thigh = "<axis xyz=\"0 1 0\"/><limit lower=\"-0.69\" upper=\"4.5\" effort=\"23.7\" velocity=\"30.1\"/>";
  const std::string limits_calf = "<axis xyz=\"0 1 0\"/><limit lower=\"-2.82\" upper=\"-0.89\" effort=\"35.5\" velocity=\"20.1\"/>";
  for (const auto& leg : kUnitreeLikeLegs) {
    const std::string p = leg.name;
    x += "  <link name=\"" + p + "_hip\">" +
         inertial(n.hip_mass, mirrored(n.hip_com, leg.sx, leg.sy), mirroredI(n.hip_inertia, leg.sx, leg.sy)) + "</link>\n";
    x += "  <link name=\"" + p + "_thigh\">" +
         inertial(n.thigh_mass, mirrored(n.thigh_com, 1.0, leg.sy), mirroredI(n.thigh_inertia, 1.0, leg.sy)) + "</link>\n";
    x += "  <link name=\"" + p + "_calf\">" +
         inertial(n.calf_mass, mirrored(n.calf_com, 1.0, leg.sy), mirroredI(n.calf_inertia, 1.0, leg.sy)) + "</link>\n";
    x += "  <link name=\"" + p + "_foot\">" + inertial(n.foot_mass, n.foot_com, n.foot_inertia) + "</link>\n";
    x += joint(p + "_hip_joint", "revolute", "trunk", p + "_hip", v3(leg.sx * n.hip_x, leg.sy * n.hip_y, 0.0), "0 0 0",
               limits_hip);
    x += joint(p + "_thigh_joint", "revolute", p + "_hip", p + "_thigh", v3(0.0, leg.sy * n.thigh_y, 0.0), "0 0 0",
               limits_thigh);
    x += joint(p + "_calf_joint", "revolute", p + "_thigh", p + "_calf", v3(0.0, 0.0, -n.thigh_length), "0 0 0",
               limits_calf);
    x += joint(p + "_foot_fixed", "fixed", p + "_calf", p + "_foot", v3(0.0, 0.0, -n.calf_length), "0 0 0");
  }
  x += "</robot>\n";
  return x;
}

/// A robot.yaml for the robot with the given base link, naming `urdf_file` (relative to it).
inline std::string unitreeLikeRobotYaml(const std::string& base_link, const std::string& urdf_file,
                                        const UnitreeLikeNumbers& n = {}) {
  std::string y = "name: unitree_like\nurdf: " + urdf_file + "\nbase_link: " + base_link + "\nlegs:\n";
  for (const auto& leg : kUnitreeLikeLegs)
    y += std::string("  - {name: ") + leg.name + ", foot_frame: " + leg.name + "_foot, foot_radius: " +
         detail::num(n.foot_radius) + "}\n";
  y += "imus:\n  - {name: imu, frame: imu_link}\n";
  y += "nominal_stance:\n";
  for (const auto& leg : kUnitreeLikeLegs) y += std::string("  ") + leg.name + ": [0.0, 0.9, -1.8]\n";
  return y;
}

}  // namespace proprio::test
