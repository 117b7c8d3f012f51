// parseImportMap: the YAML map of `proprio import bag` (datasets/bag/README.md, "Import a bag").
#include "proprio/bag/import_map.hpp"

#include <cmath>
#include <set>

#include "proprio/core/error.hpp"
#include "proprio/core/yaml_util.hpp"

namespace proprio::bag {

namespace fs = std::filesystem;

namespace {

MapPos posOf(const YAML::Node& node) {
  const YAML::Mark m = node.Mark();
  if (m.line < 0 || m.column < 0 || m.pos == -1) return {};
  return {m.line + 1, m.column + 1};
}

[[noreturn]] void failAt(const std::string& file, const MapPos& pos, ErrorKind kind, const std::string& msg) {
  throw InputError(kind, file, pos.line, pos.column, msg);
}

class Parser {
 public:
  explicit Parser(std::string file) : file_(std::move(file)) {}

  std::string string(const YAML::Node& n, const std::string& what) const {
    if (!n.IsScalar()) throw yaml::errorAt(n, file_, ErrorKind::kBadValue, "'" + what + "': expected a string");
    return n.Scalar();
  }
  double number(const YAML::Node& n, const std::string& what) const { return yaml::asFiniteDouble(n, file_, what); }
  int index(const YAML::Node& n, const std::string& what) const {
    const int v = yaml::as<int>(n, file_, what, "a non-negative integer");
    if (v < 0) throw yaml::errorAt(n, file_, ErrorKind::kBadValue, "'" + what + "': expected a non-negative integer");
    return v;
  }
  YAML::Node map(const YAML::Node& parent, const char* key, const std::string& what, bool required) const {
    YAML::Node n = parent[key];
    if (!n.IsDefined() || n.IsNull()) {
      if (required) throw yaml::errorAt(parent, file_, ErrorKind::kMissingKey, "missing key '" + what + "'");
      return YAML::Node();
    }
    if (!n.IsMap()) throw yaml::errorAt(n, file_, ErrorKind::kBadValue, "'" + what + "': expected a map");
    return n;
  }
  TimeSource time(const YAML::Node& n, const std::string& what) const {
    const std::string s = string(n, what);
    if (s == "header") return TimeSource::kHeader;
    if (s == "receive") return TimeSource::kReceive;
    throw yaml::errorAt(n, file_, ErrorKind::kBadValue, "'" + what + "': expected header or receive, got '" + s + "'");
  }
  VectorField vector(const YAML::Node& n, const std::string& what, std::size_t components) const {
    VectorField v;
    v.pos = posOf(n);
    if (n.IsScalar()) {
      v.paths.push_back(n.Scalar());
    } else if (n.IsSequence() && n.size() == components) {
      for (std::size_t i = 0; i < components; ++i) v.paths.push_back(string(n[i], what));
    } else {
      throw yaml::errorAt(n, file_, ErrorKind::kBadValue,
                          "'" + what + "': expected a field path or a list of " + std::to_string(components) + " field paths");
    }
    for (const auto& p : v.paths)
      if (p.empty()) throw yaml::errorAt(n, file_, ErrorKind::kBadValue, "'" + what + "': empty field path");
    return v;
  }
  void stream(const YAML::Node& n, const std::string& section, StreamMap& s, bool topic_required) const {
    s.pos = posOf(n);
    if (const YAML::Node t = n["topic"]; t.IsDefined()) {
      s.topic = string(t, section + ".topic");
      s.topic_pos = posOf(t);
    } else if (topic_required) {
      throw yaml::errorAt(n, file_, ErrorKind::kMissingKey, "missing key '" + section + ".topic'");
    }
    if (const YAML::Node t = n["time"]; t.IsDefined()) {
      s.time = time(t, section + ".time");
      s.time_pos = posOf(t);
    }
  }

  ImuMap imu(const YAML::Node& n) const {
    yaml::rejectUnknownKeys(n, {"topic", "time", "gyro", "acc", "gyro_scale", "acc_scale", "mount", "name", "position", "rotation_wxyz"},
                            file_, "imu");
    ImuMap m;
    stream(n, "imu", m, true);
    if (const YAML::Node v = n["gyro"]; v.IsDefined()) m.gyro = vector(v, "imu.gyro", 3);
    if (const YAML::Node v = n["acc"]; v.IsDefined()) m.acc = vector(v, "imu.acc", 3);
    if (const YAML::Node v = n["gyro_scale"]; v.IsDefined()) {
      m.gyro_scale = number(v, "imu.gyro_scale");
      m.gyro_scale_pos = posOf(v);
    }
    if (const YAML::Node v = n["acc_scale"]; v.IsDefined()) {
      m.acc_scale = number(v, "imu.acc_scale");
      m.acc_scale_pos = posOf(v);
    }
    if (const YAML::Node v = n["mount"]; v.IsDefined()) {
      m.mount = string(v, "imu.mount");
      m.mount_pos = posOf(v);
    }
    const YAML::Node pos = n["position"], rot = n["rotation_wxyz"];
    if (pos.IsDefined() != rot.IsDefined())
      throw yaml::errorAt(pos.IsDefined() ? pos : rot, file_, ErrorKind::kMissingKey,
                          "imu: 'position' and 'rotation_wxyz' come together (the IMU frame in the base frame)");
    if (pos.IsDefined()) {
      if (!m.mount.empty())
        throw yaml::errorAt(pos, file_, ErrorKind::kBadValue, "imu: give either 'mount' (an IMU of the robot config) or 'position' and 'rotation_wxyz', not both");
      double p[3];
      yaml::asVec3(pos, file_, "imu.position", p);
      m.position = Vec3(p[0], p[1], p[2]);
      m.position_pos = posOf(pos);
      if (!rot.IsSequence() || rot.size() != 4)
        throw yaml::errorAt(rot, file_, ErrorKind::kBadValue, "'imu.rotation_wxyz': expected a list of 4 numbers [w, x, y, z]");
      double q[4];
      for (std::size_t i = 0; i < 4; ++i) q[i] = number(rot[i], "imu.rotation_wxyz");
      const Quat quat(q[0], q[1], q[2], q[3]);
      if (std::abs(quat.norm() - 1.0) > 1e-3)
        throw yaml::errorAt(rot, file_, ErrorKind::kBadValue, "'imu.rotation_wxyz': expected a unit quaternion (|q| within 1e-3 of 1)");
      m.rotation_wxyz = quat.normalized();
      if (const YAML::Node v = n["name"]; v.IsDefined()) m.name = string(v, "imu.name");
    } else if (const YAML::Node v = n["name"]; v.IsDefined()) {
      throw yaml::errorAt(v, file_, ErrorKind::kBadValue, "imu.name goes with 'position' and 'rotation_wxyz' (with 'mount' the robot's IMU name is used)");
    }
    return m;
  }

  JointsMap joints(const YAML::Node& n) const {
    yaml::rejectUnknownKeys(n, {"topic", "time", "q", "qd", "tau", "names", "mapping"}, file_, "joints");
    JointsMap m;
    stream(n, "joints", m, true);
    auto field = [&](const char* key, std::string& out, MapPos& pos) {
      if (const YAML::Node v = n[key]; v.IsDefined()) {
        out = string(v, std::string("joints.") + key);
        pos = posOf(v);
      }
    };
    field("q", m.q, m.q_pos);
    field("qd", m.qd, m.qd_pos);
    field("tau", m.tau, m.tau_pos);
    field("names", m.names, m.names_pos);
    if (const YAML::Node list = n["mapping"]; list.IsDefined()) {
      if (!list.IsSequence())
        throw yaml::errorAt(list, file_, ErrorKind::kBadValue, "'joints.mapping': expected a list of {joint, source_name | source_index, sign, scale, offset, tau_scale}");
      m.mapping_pos = posOf(list);
      for (std::size_t k = 0; k < list.size(); ++k) {
        const YAML::Node e = list[k];
        if (!e.IsMap()) throw yaml::errorAt(e, file_, ErrorKind::kBadValue, "joints.mapping entry: expected a map {joint, ...}");
        yaml::rejectUnknownKeys(e, {"joint", "source_name", "source_index", "sign", "scale", "offset", "tau_scale"}, file_,
                                "a joints.mapping entry");
        JointSource s;
        s.pos = posOf(e);
        s.joint = string(yaml::require(e, "joint", file_), "joint");
        s.source_pos = s.pos;
        if (const YAML::Node v = e["source_name"]; v.IsDefined()) {
          s.source_name = string(v, "source_name");
          s.source_pos = posOf(v);
        }
        if (const YAML::Node v = e["source_index"]; v.IsDefined()) {
          s.source_index = index(v, "source_index");
          s.source_pos = posOf(v);
        }
        if (const YAML::Node v = e["sign"]; v.IsDefined()) s.sign = number(v, "sign");
        if (const YAML::Node v = e["scale"]; v.IsDefined()) s.scale = number(v, "scale");
        if (const YAML::Node v = e["offset"]; v.IsDefined()) s.offset = number(v, "offset");
        if (const YAML::Node v = e["tau_scale"]; v.IsDefined()) s.tau_scale = number(v, "tau_scale");
        m.mapping.push_back(std::move(s));
      }
    }
    return m;
  }

  GroundTruthMap groundtruth(const YAML::Node& n) const {
    yaml::rejectUnknownKeys(n, {"topic", "time", "position", "orientation"}, file_, "groundtruth");
    GroundTruthMap m;
    stream(n, "groundtruth", m, true);
    if (const YAML::Node v = n["position"]; v.IsDefined()) m.position = vector(v, "groundtruth.position", 3);
    if (const YAML::Node v = n["orientation"]; v.IsDefined()) m.orientation = vector(v, "groundtruth.orientation", 4);
    return m;
  }

  FeetMap feet(const YAML::Node& n) const {
    yaml::rejectUnknownKeys(n, {"topic", "time", "force", "legs"}, file_, "feet");
    FeetMap m;
    stream(n, "feet", m, false);
    if (const YAML::Node v = n["force"]; v.IsDefined()) {
      m.force = string(v, "feet.force");
      m.force_pos = posOf(v);
    }
    const YAML::Node list = yaml::require(n, "legs", file_);
    if (!list.IsSequence())
      throw yaml::errorAt(list, file_, ErrorKind::kBadValue, "'feet.legs': expected a list of {leg, force | source_index, scale}");
    m.legs_pos = posOf(list);
    for (std::size_t k = 0; k < list.size(); ++k) {
      const YAML::Node e = list[k];
      if (!e.IsMap()) throw yaml::errorAt(e, file_, ErrorKind::kBadValue, "feet.legs entry: expected a map {leg, ...}");
      yaml::rejectUnknownKeys(e, {"leg", "force", "source_index", "scale"}, file_, "a feet.legs entry");
      FootSource s;
      s.pos = posOf(e);
      s.leg = string(yaml::require(e, "leg", file_), "leg");
      if (const YAML::Node v = e["force"]; v.IsDefined()) s.force = string(v, "force");
      if (const YAML::Node v = e["source_index"]; v.IsDefined()) s.source_index = index(v, "source_index");
      if (const YAML::Node v = e["scale"]; v.IsDefined()) s.scale = number(v, "scale");
      m.legs.push_back(std::move(s));
    }
    return m;
  }

  ImportMap root(const YAML::Node& root, const fs::path& base_dir) const {
    if (!root.IsDefined() || root.IsNull())
      throw InputError(ErrorKind::kEmptyFile, file_, 1, 1, "empty import map: expected a map with robot, imu, joints");
    if (!root.IsMap()) throw yaml::errorAt(root, file_, ErrorKind::kBadValue, "expected a map with robot, imu, joints");
    yaml::rejectUnknownKeys(root, {"robot", "time", "t_origin", "gap_factor", "terrain", "description", "imu", "joints", "groundtruth", "feet"},
                            file_, "the import map");
    ImportMap m;
    m.file = file_;
    const YAML::Node robot = map(root, "robot", "robot", true);
    yaml::rejectUnknownKeys(robot, {"name", "config"}, file_, "robot");
    m.robot.pos = posOf(robot);
    const bool has_name = robot["name"].IsDefined(), has_config = robot["config"].IsDefined();
    if (has_name == has_config)
      throw yaml::errorAt(robot, file_, ErrorKind::kBadValue, "robot: expected exactly one of 'name' (a shipped robot) or 'config' (a robot.yaml)");
    if (has_name) {
      m.robot.name = string(robot["name"], "robot.name");
      m.robot.pos = posOf(robot["name"]);
    } else {
      const fs::path p = string(robot["config"], "robot.config");
      if (p.empty()) throw yaml::errorAt(robot["config"], file_, ErrorKind::kBadValue, "robot.config: expected a path");
      m.robot.config = p.is_absolute() ? p : base_dir / p;
      m.robot.pos = posOf(robot["config"]);
    }
    if (const YAML::Node v = root["time"]; v.IsDefined()) {
      m.time = time(v, "time");
      m.time_pos = posOf(v);
    }
    if (const YAML::Node v = root["t_origin"]; v.IsDefined()) {
      if (!(v.IsScalar() && v.Scalar() == "auto")) m.t_origin = yaml::asFiniteDouble(v, file_, "t_origin");
    }
    if (const YAML::Node v = root["gap_factor"]; v.IsDefined()) {
      m.gap_factor = number(v, "gap_factor");
      m.gap_factor_pos = posOf(v);
    }
    if (const YAML::Node v = root["terrain"]; v.IsDefined()) {
      m.terrain = string(v, "terrain");
      m.terrain_pos = posOf(v);
    }
    if (const YAML::Node v = root["description"]; v.IsDefined()) m.description = string(v, "description");
    m.imu = imu(map(root, "imu", "imu", true));
    m.joints = joints(map(root, "joints", "joints", true));
    if (const YAML::Node v = map(root, "groundtruth", "groundtruth", false); v.IsMap()) m.groundtruth = groundtruth(v);
    if (const YAML::Node v = map(root, "feet", "feet", false); v.IsMap()) m.feet = feet(v);
    m.validate();
    return m;
  }

 private:
  std::string file_;
};

void checkTemplate(const std::string& file, const std::string& tmpl, const MapPos& pos, const std::string& what) {
  if (!tmpl.empty() && tmpl.find("{i}") == std::string::npos)
    failAt(file, pos, ErrorKind::kBadValue,
           "'" + what + "': '" + tmpl + "' has no {i}: the template's {i} stands for each joint's index (e.g. 'motorState[{i}].q')");
}

}  // namespace

void ImportMap::validate() const {
  const std::string f = fileName();
  if (robot.name.empty() == robot.config.empty())
    failAt(f, robot.pos, ErrorKind::kBadValue, "robot: expected exactly one of a name (a shipped robot) or a config (a robot.yaml)");
  if (!(gap_factor > 1.0) || !std::isfinite(gap_factor))
    failAt(f, gap_factor_pos, ErrorKind::kBadValue, "gap_factor must be a finite number > 1 (a gap is a step longer than gap_factor x the median step)");
  if (terrain != "rigid" && terrain != "soft" && terrain != "mixed")
    failAt(f, terrain_pos, ErrorKind::kBadValue, "unknown terrain '" + terrain + "' (expected rigid, soft or mixed)");
  auto topic = [&](const StreamMap& s, const char* what) {
    if (s.topic.empty()) failAt(f, s.pos, ErrorKind::kMissingKey, std::string(what) + ": the topic is missing");
  };
  topic(imu, "imu");
  topic(joints, "joints");
  if (groundtruth) topic(*groundtruth, "groundtruth");
  auto nonzero = [&](double v, const MapPos& pos, const std::string& what) {
    if (!std::isfinite(v) || v == 0.0) failAt(f, pos, ErrorKind::kBadValue, "'" + what + "' must be a finite non-zero number");
  };
  nonzero(imu.gyro_scale, imu.gyro_scale_pos, "imu.gyro_scale");
  nonzero(imu.acc_scale, imu.acc_scale_pos, "imu.acc_scale");
  auto components = [&](const VectorField& v, std::size_t n, const std::string& what) {
    if (!v.paths.empty() && v.paths.size() != 1 && v.paths.size() != n)
      failAt(f, v.pos, ErrorKind::kBadValue, "'" + what + "': expected one field path or " + std::to_string(n));
  };
  components(imu.gyro, 3, "imu.gyro");
  components(imu.acc, 3, "imu.acc");
  if (groundtruth) {
    components(groundtruth->position, 3, "groundtruth.position");
    components(groundtruth->orientation, 4, "groundtruth.orientation");
  }
  if (imu.position && (!imu.position->allFinite() || !imu.rotation_wxyz || std::abs(imu.rotation_wxyz->norm() - 1.0) > 1e-3))
    failAt(f, imu.position_pos, ErrorKind::kBadValue, "imu: position must be finite and rotation_wxyz a unit quaternion");

  checkTemplate(f, joints.q, joints.q_pos, "joints.q");
  checkTemplate(f, joints.qd, joints.qd_pos, "joints.qd");
  checkTemplate(f, joints.tau, joints.tau_pos, "joints.tau");
  if (joints.names.empty()) failAt(f, joints.names_pos, ErrorKind::kBadValue, "'joints.names': expected a field path");
  std::set<std::string> seen;
  for (const JointSource& s : joints.mapping) {
    if (s.joint.empty()) failAt(f, s.pos, ErrorKind::kBadValue, "joints.mapping: an entry without a joint name");
    if (!seen.insert(s.joint).second)
      failAt(f, s.pos, ErrorKind::kBadValue, "joints.mapping: joint '" + s.joint + "' is mapped twice");
    if (!s.source_name.empty() && s.source_index >= 0)
      failAt(f, s.source_pos, ErrorKind::kBadValue, "joints.mapping '" + s.joint + "': give source_name or source_index, not both");
    if (s.sign != 1.0 && s.sign != -1.0)
      failAt(f, s.pos, ErrorKind::kBadValue, "joints.mapping '" + s.joint + "': sign must be 1 or -1");
    nonzero(s.scale, s.pos, "joints.mapping '" + s.joint + "' scale");
    nonzero(s.tau_scale, s.pos, "joints.mapping '" + s.joint + "' tau_scale");
    if (!std::isfinite(s.offset)) failAt(f, s.pos, ErrorKind::kBadValue, "joints.mapping '" + s.joint + "': offset must be finite");
  }
  if (feet) {
    std::set<std::string> legs;
    if (feet->legs.empty()) failAt(f, feet->legs_pos, ErrorKind::kBadValue, "feet.legs: expected one entry per robot leg");
    for (const FootSource& s : feet->legs) {
      if (s.leg.empty()) failAt(f, s.pos, ErrorKind::kBadValue, "feet.legs: an entry without a leg name");
      if (!legs.insert(s.leg).second) failAt(f, s.pos, ErrorKind::kBadValue, "feet.legs: leg '" + s.leg + "' is given twice");
      if (s.force.empty() == (s.source_index < 0))
        failAt(f, s.pos, ErrorKind::kBadValue, "feet.legs '" + s.leg + "': give force (a field path) or source_index (with feet.force), one of them");
      if (s.source_index >= 0) {
        if (feet->force.empty())
          failAt(f, s.pos, ErrorKind::kMissingKey, "feet.legs '" + s.leg + "': source_index needs the template feet.force (e.g. 'effort[{i}]')");
        checkTemplate(f, feet->force, feet->force_pos, "feet.force");
      }
      nonzero(s.scale, s.pos, "feet.legs '" + s.leg + "' scale");
    }
  }
}

ImportMap parseImportMapString(const std::string& yaml_text, const std::string& file, const fs::path& base_dir) {
  YAML::Node root;
  try {
    root = YAML::Load(yaml_text);
  } catch (const YAML::ParserException& e) {
    throw InputError(ErrorKind::kBadYaml, file, e.mark.line + 1, e.mark.column + 1, e.msg);
  }
  return Parser(file).root(root, base_dir);
}

ImportMap parseImportMap(const fs::path& path) {
  const YAML::Node root = yaml::loadFile(path);
  return Parser(path.string()).root(root, path.parent_path());
}

}  // namespace proprio::bag
