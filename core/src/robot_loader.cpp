// The one file in proprio that includes urdfdom.
#include "proprio/core/robot_loader.hpp"

#include <urdf_parser/urdf_parser.h>

#include <algorithm>
#include <climits>
#include <cstdlib>
#include <fstream>
#include <sstream>
#include <string_view>

#include "proprio/core/error.hpp"
#include "proprio/core/yaml_util.hpp"

#ifndef PROPRIO_ROBOTS_DIR
#error "PROPRIO_ROBOTS_DIR must be defined by the build"
#endif

namespace proprio {

namespace {

Isometry3 toIsometry(const urdf::Pose& pose) {
  Isometry3 T = Isometry3::Identity();
  const Quat q(pose.rotation.w, pose.rotation.x, pose.rotation.y, pose.rotation.z);
  T.linear() = q.normalized().toRotationMatrix();
  T.translation() = Vec3(pose.position.x, pose.position.y, pose.position.z);
  return T;
}

RobotDescription fromUrdfModel(const urdf::ModelInterface& urdf, const std::string& source) {
  RobotDescription d;
  d.name = urdf.getName();
  std::vector<std::string> link_names;
  for (const auto& [name, link] : urdf.links_) link_names.push_back(name);
  std::sort(link_names.begin(), link_names.end());
  for (const auto& name : link_names) {
    const auto& link = urdf.links_.at(name);
    LinkDescription ld;
    ld.name = name;
    if (link->inertial) {
      const auto& in = *link->inertial;
      const Isometry3 T_link_inertial = toIsometry(in.origin);
      Mat3 I;
      I << in.ixx, in.ixy, in.ixz, in.ixy, in.iyy, in.iyz, in.ixz, in.iyz, in.izz;
      ld.inertia.mass = in.mass;
      ld.inertia.com = T_link_inertial.translation();
      ld.inertia.inertia_com = T_link_inertial.linear() * I * T_link_inertial.linear().transpose();
      if (in.mass < 0.0) throw InputError(ErrorKind::kBadRobot, source, 0, 0, "link '" + name + "' has negative mass");
    }
    d.links.push_back(ld);
  }
  std::vector<std::string> joint_names;
  for (const auto& [name, joint] : urdf.joints_) joint_names.push_back(name);
  std::sort(joint_names.begin(), joint_names.end());
  for (const auto& name : joint_names) {
    const auto& j = urdf.joints_.at(name);
    JointDescription jd;
    jd.name = name;
    jd.parent_link = j->parent_link_name;
    jd.child_link = j->child_link_name;
    jd.T_parent_child = toIsometry(j->parent_to_joint_origin_transform);
    jd.axis = Vec3(j->axis.x, j->axis.y, j->axis.z);
    switch (j->type) {
      case urdf::Joint::REVOLUTE: jd.type = JointType::kRevolute; break;
      case urdf::Joint::CONTINUOUS: jd.type = JointType::kContinuous; break;
      case urdf::Joint::FIXED: jd.type = JointType::kFixed; break;
      default:
        throw InputError(ErrorKind::kBadRobot, source, 0, 0,
                         "joint '" + name + "' has a type proprio does not model (only revolute, continuous and fixed)");
    }
    if (jd.type != JointType::kFixed) {
      if (jd.axis.norm() < 1e-12) throw InputError(ErrorKind::kBadRobot, source, 0, 0, "joint '" + name + "' has a zero axis");
      jd.axis.normalize();
    }
    if (j->limits) {
      jd.lower = j->limits->lower;
      jd.upper = j->limits->upper;
      jd.effort = j->limits->effort;
      jd.velocity = j->limits->velocity;
    }
    d.joints.push_back(jd);
  }
  return d;
}

// Offset of the first byte of `text` that is not part of well-formed UTF-8 (RFC 3629: no
// overlong forms, no surrogates, nothing above U+10FFFF) or is a NUL, or npos. XML is UTF-8
// without NULs; and TinyXML, which urdfdom parses with, steps over a truncated multi-byte
// sequence at the end of the text, past the string's terminator (a heap overflow read).
size_t firstBadUtf8(std::string_view text) {
  const auto* p = reinterpret_cast<const unsigned char*>(text.data());
  const size_t n = text.size();
  for (size_t i = 0; i < n;) {
    const unsigned c = p[i];
    if (c == 0) return i;
    if (c < 0x80) {
      ++i;
      continue;
    }
    size_t len = 0;
    unsigned lo = 0x80, hi = 0xBF;  // range of the second byte
    if (c >= 0xC2 && c <= 0xDF) len = 2;
    else if (c >= 0xE0 && c <= 0xEF) len = 3, lo = c == 0xE0 ? 0xA0 : 0x80, hi = c == 0xED ? 0x9F : 0xBF;
    else if (c >= 0xF0 && c <= 0xF4) len = 4, lo = c == 0xF0 ? 0x90 : 0x80, hi = c == 0xF4 ? 0x8F : 0xBF;
    else return i;
    if (n - i < len || p[i + 1] < lo || p[i + 1] > hi) return i;
    for (size_t k = 2; k < len; ++k)
      if (p[i + k] < 0x80 || p[i + k] > 0xBF) return i;
    i += len;
  }
  return std::string_view::npos;
}

}  // namespace

RobotDescription parseUrdfString(const std::string& xml, const std::string& source) {
  if (const size_t bad = firstBadUtf8(xml); bad != std::string_view::npos) {
    const size_t line_start = bad == 0 ? 0 : xml.rfind('\n', bad - 1) + 1;  // npos + 1 == 0
    const auto line = 1 + std::count(xml.begin(), xml.begin() + static_cast<std::ptrdiff_t>(bad), '\n');
    throw InputError(ErrorKind::kBadRobot, source, static_cast<int>(std::min<std::ptrdiff_t>(line, INT_MAX)),
                     static_cast<int>(std::min<size_t>(bad - line_start + 1, INT_MAX)),
                     "not UTF-8 text (byte " + std::to_string(bad) + "): a URDF is XML in UTF-8, without NUL bytes");
  }
  urdf::ModelInterfaceSharedPtr model = urdf::parseURDF(xml);
  if (!model)
    throw InputError(ErrorKind::kBadRobot, source, 0, 0, "not a valid URDF (urdfdom could not parse it)");
  // urdfdom's links own their child links and joints (shared_ptr), and a URDF whose joints loop
  // (a joint from a link to itself parses) makes a cycle that would outlive the model: cut the
  // tree's links when done (RobotModel::build then refuses the loop).
  struct CutTree {
    urdf::ModelInterface& m;
    ~CutTree() {
      for (auto& [name, link] : m.links_) {
        link->child_links.clear();
        link->child_joints.clear();
        link->parent_joint.reset();
      }
    }
  } cut{*model};
  return fromUrdfModel(*model, source);
}

RobotDescription parseUrdfFile(const std::filesystem::path& urdf) {
  std::ifstream in(urdf, std::ios::binary);
  if (!in) throw InputError(ErrorKind::kIo, urdf.string(), 0, 0, "cannot open URDF file");
  std::stringstream ss;
  ss << in.rdbuf();
  return parseUrdfString(ss.str(), urdf.string());
}

RobotConfig parseRobotConfig(const std::filesystem::path& robot_yaml, std::filesystem::path* urdf_out) {
  const std::string file = robot_yaml.string();
  const YAML::Node root = yaml::loadFile(robot_yaml);
  if (!root.IsMap()) throw yaml::errorAt(root, file, ErrorKind::kBadValue, "expected a map at the top level");
  yaml::rejectUnknownKeys(root, {"name", "urdf", "base_link", "legs", "imus", "nominal_stance"}, file, "the robot config");
  RobotConfig cfg;
  const YAML::Node urdf = yaml::require(root, "urdf", file);
  if (urdf_out != nullptr) *urdf_out = robot_yaml.parent_path() / yaml::as<std::string>(urdf, file, "urdf", "a path");
  cfg.base_link = yaml::as<std::string>(yaml::require(root, "base_link", file), file, "base_link", "a link name");
  const YAML::Node legs = yaml::require(root, "legs", file);
  if (!legs.IsSequence() || legs.size() == 0)
    throw yaml::errorAt(legs, file, ErrorKind::kBadValue, "'legs': expected a non-empty list");
  for (const auto& l : legs) {
    yaml::rejectUnknownKeys(l, {"name", "foot_frame", "foot_radius"}, file, "a leg");
    LegConfig lc;
    lc.name = yaml::as<std::string>(yaml::require(l, "name", file), file, "legs.name", "a string");
    lc.foot_frame = yaml::as<std::string>(yaml::require(l, "foot_frame", file), file, "legs.foot_frame", "a link name");
    if (l["foot_radius"]) lc.foot_radius = yaml::asFiniteDouble(l["foot_radius"], file, "legs.foot_radius");
    cfg.legs.push_back(lc);
  }
  if (const YAML::Node stance = root["nominal_stance"]) {
    if (!stance.IsMap()) throw yaml::errorAt(stance, file, ErrorKind::kBadValue, "'nominal_stance': expected a map leg -> angles");
    for (auto& lc : cfg.legs) {
      const YAML::Node q = stance[lc.name];
      if (!q) continue;
      if (!q.IsSequence()) throw yaml::errorAt(q, file, ErrorKind::kBadValue, "'nominal_stance." + lc.name + "': expected a list of angles");
      for (const auto& v : q) lc.nominal_q.push_back(yaml::asFiniteDouble(v, file, "nominal_stance." + lc.name));
    }
  }
  if (const YAML::Node imus = root["imus"]) {
    if (!imus.IsSequence()) throw yaml::errorAt(imus, file, ErrorKind::kBadValue, "'imus': expected a list");
    for (const auto& m : imus) {
      yaml::rejectUnknownKeys(m, {"name", "frame"}, file, "an IMU");
      ImuConfig ic;
      ic.name = yaml::as<std::string>(yaml::require(m, "name", file), file, "imus.name", "a string");
      ic.frame = yaml::as<std::string>(yaml::require(m, "frame", file), file, "imus.frame", "a link name");
      cfg.imus.push_back(ic);
    }
  }
  return cfg;
}

RobotModel loadRobot(const std::filesystem::path& robot_yaml) {
  std::filesystem::path urdf;
  const RobotConfig cfg = parseRobotConfig(robot_yaml, &urdf);
  return RobotModel::build(parseUrdfFile(urdf), cfg, urdf.string());
}

std::filesystem::path shippedRobotsDir() {
  if (const char* env = std::getenv("PROPRIO_ROBOTS_DIR"); env != nullptr && *env != '\0') return env;
  return PROPRIO_ROBOTS_DIR;
}

std::vector<std::string> shippedRobotNames() {
  std::vector<std::string> names;
  std::error_code ec;
  for (const auto& e : std::filesystem::directory_iterator(shippedRobotsDir(), ec))
    if (e.is_directory() && std::filesystem::exists(e.path() / "robot.yaml")) names.push_back(e.path().filename().string());
  std::sort(names.begin(), names.end());
  return names;
}

std::filesystem::path shippedRobotConfig(const std::string& name) {
  const auto names = shippedRobotNames();
  if (std::find(names.begin(), names.end(), name) == names.end()) {
    std::string known;
    for (const auto& n : names) known += (known.empty() ? "" : ", ") + n;
    throw InputError(ErrorKind::kBadValue, "<robot>", 0, 0, "unknown robot '" + name + "'; shipped robots: " + known);
  }
  return shippedRobotsDir() / name / "robot.yaml";
}

RobotModel loadShippedRobot(const std::string& name) { return loadRobot(shippedRobotConfig(name)); }

}  // namespace proprio
