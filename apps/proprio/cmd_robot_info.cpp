// proprio robot-info [--robot NAME | --config robot.yaml]: the base link, the links merged into
// each rigid body through fixed joints, legs, joints, IMUs, masses and the foot positions at the
// nominal stance.
#include <cstdio>
#include <iostream>

#include "commands.hpp"
#include "proprio/core/leg_kinematics.hpp"
#include "proprio/core/robot_loader.hpp"

namespace {

constexpr double kRadToDeg = 57.29577951308232;

/// "merged into BODY: link (fixed joint j), ..." for a body with merged links.
void printMerged(const std::string& body, const std::vector<proprio::MergedLink>& merged) {
  if (merged.empty()) return;
  std::string line = "  merged into " + body + ":";
  for (std::size_t k = 0; k < merged.size(); ++k)
    line += (k ? ", " : " ") + merged[k].link + " (fixed joint " + merged[k].fixed_joint + ")";
  std::printf("%s\n", line.c_str());
}

void printRobot(const proprio::RobotModel& m) {
  std::printf("robot %s: %d legs, %d actuated joints, total mass %.2f kg (base %.2f kg)\n", m.name().c_str(),
              m.numLegs(), m.numJoints(), m.totalMass(), m.baseInertia().mass);
  if (m.rootLink() == m.baseLink())
    std::printf("base link %s (the URDF root); frame b of every position below\n", m.baseLink().c_str());
  else
    std::printf("base link %s (below the URDF root %s through fixed joints); frame b of every position below\n",
                m.baseLink().c_str(), m.rootLink().c_str());
  std::printf("links joined by fixed joints are merged into one rigid body (masses and inertias combined):\n");
  printMerged(m.baseLink(), m.baseMerged());
  for (const auto& leg : m.legs())
    for (const auto& l : leg.links) printMerged(l.link_name, l.merged);
  std::printf("\njoints (log order)          lower [deg]  upper [deg]  effort [N m]\n");
  for (const auto& leg : m.legs()) {
    for (const auto& l : leg.links)
      std::printf("  %-4s %-22s %10.1f %12.1f %12.1f\n", leg.name.c_str(), l.joint_name.c_str(), l.lower * kRadToDeg,
                  l.upper * kRadToDeg, l.effort);
  }
  std::printf("\nIMUs              position in base [m]           rotation (roll pitch yaw) [deg]\n");
  for (const auto& imu : m.imus()) {
    const proprio::Vec3 rpy = proprio::rollPitchYawFromRotation(imu.R_b_imu) * kRadToDeg;
    std::printf("  %-12s (%7.4f, %7.4f, %7.4f)       (%7.1f, %6.1f, %6.1f)\n", imu.name.c_str(), imu.p_b_imu.x(),
                imu.p_b_imu.y(), imu.p_b_imu.z(), rpy.x(), rpy.y(), rpy.z());
  }
  std::printf("\nnominal stance     q [rad]                      p_b_foot [m]                 |det J|\n");
  for (const auto& leg : m.legs()) {
    const proprio::LegJacobian J = proprio::footJacobian(leg, leg.q_nominal);
    const proprio::Vec3 p = proprio::footPosition(leg, leg.q_nominal);
    std::string q;
    for (int i = 0; i < leg.dof; ++i) {
      char buf[32];
      std::snprintf(buf, sizeof buf, "%s%6.3f", i ? " " : "", leg.q_nominal[i]);
      q += buf;
    }
    const double detJ = leg.dof == 3 ? std::abs(proprio::Mat3(J).determinant()) : std::sqrt((J * J.transpose()).determinant());
    std::printf("  %-4s %-8s (%s)   (%7.4f, %7.4f, %7.4f)   %.4f\n", leg.name.c_str(), leg.foot_frame.c_str(), q.c_str(),
                p.x(), p.y(), p.z(), detJ);
  }
}

PROPRIO_COMMAND({"robot-info", "Print a robot's legs, joints, IMUs and nominal-stance foot positions", 10,
                 [](CLI::App& sub) {
                   auto robot = std::make_shared<std::string>("hyq");
                   auto config = std::make_shared<std::string>();
                   sub.add_option("--robot", *robot, "Shipped robot name")->capture_default_str();
                   sub.add_option("--config", *config, "A robot.yaml (overrides --robot)");
                   sub.callback([robot, config] {
                     const proprio::RobotModel m =
                         config->empty() ? proprio::loadShippedRobot(*robot) : proprio::loadRobot(*config);
                     printRobot(m);
                   });
                 }});

}  // namespace
