// Strict reader of dataset format v1 (datasets/FORMAT.md).
#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>
#include <set>
#include <thread>


#include "io_util.hpp"
#include "proprio/core/robot_loader.hpp"
#include "proprio/core/yaml_util.hpp"
#include "proprio/datasets/csv.hpp"
#include "proprio/datasets/io.hpp"
#include "reader_detail.hpp"

namespace proprio::data {

namespace fs = std::filesystem;

namespace {

void rejectUnknownKeys(const YAML::Node& map, const std::string& file, const std::set<std::string>& known,
                       const std::string& where) {
  for (auto it = map.begin(); it != map.end(); ++it) {
    const std::string key = it->first.Scalar();
    if (!known.count(key)) {
      std::string list;
      for (const auto& k : known) list += (list.empty() ? "" : ", ") + k;
      throw yaml::errorAt(it->first, file, ErrorKind::kBadValue, "unknown key '" + key + "' in " + where + " (expected one of: " + list + ")");
    }
  }
}

std::string asString(const YAML::Node& node, const std::string& file, const std::string& what) {
  if (!node.IsScalar()) throw yaml::errorAt(node, file, ErrorKind::kBadValue, "'" + what + "': expected a string");
  return node.Scalar();
}

YAML::Node requireMap(const YAML::Node& parent, const std::string& key, const std::string& file) {
  YAML::Node n = yaml::require(parent, key, file);
  if (!n.IsMap()) throw yaml::errorAt(n, file, ErrorKind::kBadValue, "'" + key + "': expected a map");
  return n;
}

// A list of terrain segments (meta.yaml `segments` or one foot's list in `foot_segments`).
std::vector<TerrainSegment> readSegments(const YAML::Node& segs, const std::string& file, const std::string& what) {
  std::vector<TerrainSegment> out;
  if (!segs.IsSequence())
    throw yaml::errorAt(segs, file, ErrorKind::kBadValue, "'" + what + "': expected a list of {t_begin, t_end, label}");
  std::set<std::string> known = {"t_begin", "t_end", "label", "name", "law"};
  for (const char* k : kTerrainParamKeys) known.insert(k);
  for (std::size_t i = 0; i < segs.size(); ++i) {
    const YAML::Node s = segs[i];
    if (!s.IsMap()) throw yaml::errorAt(s, file, ErrorKind::kBadValue, "segment: expected a map {t_begin, t_end, label}");
    rejectUnknownKeys(s, file, known, "a segment");
    TerrainSegment seg;
    const YAML::Node tb = yaml::require(s, "t_begin", file);
    const YAML::Node te = yaml::require(s, "t_end", file);
    seg.t_begin = yaml::asFiniteDouble(tb, file, "t_begin");
    seg.t_end = yaml::asFiniteDouble(te, file, "t_end");
    const YAML::Node label = yaml::require(s, "label", file);
    seg.label = asString(label, file, "label");
    if (seg.label != "rigid" && seg.label != "soft")
      throw yaml::errorAt(label, file, ErrorKind::kBadValue, "unknown terrain label '" + seg.label + "' (expected rigid or soft)");
    if (!(seg.t_end > seg.t_begin))
      throw yaml::errorAt(te, file, ErrorKind::kBadValue, "segment ends before it begins (t_end must be > t_begin)");
    if (!out.empty() && seg.t_begin < out.back().t_end)
      throw yaml::errorAt(tb, file, ErrorKind::kBadValue, "segment overlaps the previous one or is out of time order");
    if (const YAML::Node n = s["name"]; n.IsDefined()) seg.name = asString(n, file, "name");
    if (const YAML::Node n = s["law"]; n.IsDefined()) seg.law = asString(n, file, "law");
    for (auto it = s.begin(); it != s.end(); ++it) {
      const std::string key = it->first.Scalar();
      for (const char* k : kTerrainParamKeys)
        if (key == k) seg.params.emplace_back(key, yaml::asFiniteDouble(it->second, file, key));
    }
    out.push_back(seg);
  }
  return out;
}

}  // namespace

namespace detail {

DatasetMeta readMeta(const fs::path& meta_path) {
  const std::string file = meta_path.string();
  if (!fs::exists(meta_path)) throw InputError(ErrorKind::kIo, file, 0, 0, "required file missing");
  const YAML::Node root = yaml::loadFile(meta_path);
  if (root.IsNull() || !root.IsDefined())
    throw InputError(ErrorKind::kEmptyFile, file, 1, 1, "empty meta.yaml: expected a map with format_version, robot, imu, terrain");
  if (!root.IsMap()) throw yaml::errorAt(root, file, ErrorKind::kBadValue, "expected a map with format_version, robot, imu, terrain");
  rejectUnknownKeys(root, file,
                    {"format_version", "robot", "imu", "terrain", "segments", "foot_segments", "description", "source"},
                    "meta.yaml");
  DatasetMeta meta;

  const YAML::Node ver = yaml::require(root, "format_version", file);
  meta.format_version = yaml::as<int>(ver, file, "format_version", "an integer");
  if (meta.format_version != kFormatVersion)
    throw yaml::errorAt(ver, file, ErrorKind::kUnsupportedVersion,
                        "format_version " + std::to_string(meta.format_version) + " is not supported (this build reads " +
                            std::to_string(kFormatVersion) + ")");

  const YAML::Node robot = requireMap(root, "robot", file);
  rejectUnknownKeys(robot, file, {"name", "config"}, "robot");
  const bool has_name = robot["name"].IsDefined(), has_config = robot["config"].IsDefined();
  if (has_name == has_config)
    throw yaml::errorAt(robot, file, ErrorKind::kBadValue, "robot: expected exactly one of 'name' (a shipped robot) or 'config' (a robot.yaml)");
  if (has_name) {
    meta.robot = asString(robot["name"], file, "robot.name");
    const auto names = shippedRobotNames();
    if (std::find(names.begin(), names.end(), meta.robot) == names.end()) {
      std::string known;
      for (const auto& n : names) known += (known.empty() ? "" : ", ") + n;
      throw yaml::errorAt(robot["name"], file, ErrorKind::kBadValue, "unknown robot '" + meta.robot + "' (shipped robots: " + known + ")");
    }
  } else {
    meta.robot_config = asString(robot["config"], file, "robot.config");
    meta.robot.clear();
    if (meta.robot_config.empty()) throw yaml::errorAt(robot["config"], file, ErrorKind::kBadValue, "robot.config: expected a path");
  }

  const YAML::Node imu = requireMap(root, "imu", file);
  rejectUnknownKeys(imu, file, {"name", "position", "rotation_wxyz"}, "imu");
  if (imu["name"].IsDefined()) meta.imu_name = asString(imu["name"], file, "imu.name");
  double p[3];
  yaml::asVec3(yaml::require(imu, "position", file), file, "imu.position", p);
  meta.p_b_imu = Vec3(p[0], p[1], p[2]);
  const YAML::Node rot = yaml::require(imu, "rotation_wxyz", file);
  if (!rot.IsSequence() || rot.size() != 4)
    throw yaml::errorAt(rot, file, ErrorKind::kBadValue, "'imu.rotation_wxyz': expected a list of 4 numbers [w, x, y, z]");
  double qv[4];
  for (std::size_t i = 0; i < 4; ++i) qv[i] = yaml::asFiniteDouble(rot[i], file, "imu.rotation_wxyz");
  Quat q(qv[0], qv[1], qv[2], qv[3]);
  if (!detail::normaliseQuaternion(q)) {
    char buf[160];
    std::snprintf(buf, sizeof buf, "imu.rotation_wxyz has norm %.9g: expected a unit quaternion (|q| within %g of 1)", q.norm(),
                  kQuatNormTolerance);
    throw yaml::errorAt(rot, file, ErrorKind::kBadValue, buf);
  }
  meta.R_b_imu = rotationFromQuaternion(q);
  meta.q_b_imu_as_read = q;

  const YAML::Node terrain = yaml::require(root, "terrain", file);
  meta.terrain = asString(terrain, file, "terrain");
  if (meta.terrain != "rigid" && meta.terrain != "soft" && meta.terrain != "mixed")
    throw yaml::errorAt(terrain, file, ErrorKind::kBadValue, "unknown terrain '" + meta.terrain + "' (expected rigid, soft or mixed)");

  if (const YAML::Node segs = root["segments"]; segs.IsDefined() && !segs.IsNull())
    meta.segments = readSegments(segs, file, "segments");
  if (const YAML::Node feet = root["foot_segments"]; feet.IsDefined() && !feet.IsNull()) {
    if (!feet.IsMap()) throw yaml::errorAt(feet, file, ErrorKind::kBadValue, "'foot_segments': expected a map foot -> list of segments");
    for (auto it = feet.begin(); it != feet.end(); ++it) {
      const std::string foot = asString(it->first, file, "foot_segments key");
      for (const auto& [f, list] : meta.foot_segments)
        if (f == foot) throw yaml::errorAt(it->first, file, ErrorKind::kBadValue, "foot '" + foot + "' given twice in foot_segments");
      meta.foot_segments.emplace_back(foot, readSegments(it->second, file, "foot_segments." + foot));
    }
  }

  if (const YAML::Node d = root["description"]; d.IsDefined() && !d.IsNull()) meta.description = asString(d, file, "description");

  if (const YAML::Node src = root["source"]; src.IsDefined() && !src.IsNull()) {
    if (!src.IsMap()) throw yaml::errorAt(src, file, ErrorKind::kBadValue, "'source': expected a map of strings");
    for (auto it = src.begin(); it != src.end(); ++it) {
      const std::string key = asString(it->first, file, "source key");
      meta.source.emplace_back(key, asString(it->second, file, "source." + key));
    }
  }
  return meta;
}

void checkFootSegments(const DatasetMeta& meta, const RobotModel& robot, const fs::path& meta_path) {
  for (const auto& [foot, list] : meta.foot_segments) {
    if (robot.legIndex(foot) >= 0) continue;
    // Only on error: parse again for the key's position.
    const YAML::Node feet = yaml::loadFile(meta_path)["foot_segments"];
    for (auto it = feet.begin(); it != feet.end(); ++it)
      if (it->first.Scalar() == foot)
        throw yaml::errorAt(it->first, meta_path.string(), ErrorKind::kBadValue,
                            "foot_segments: the robot has no leg named '" + foot + "'");
    throw InputError(ErrorKind::kBadValue, meta_path.string(), 0, 0, "foot_segments: the robot has no leg named '" + foot + "'");
  }
}

// Rows of storage for a whole-file parse: the file's line count, at least one. A file without
// data rows throws kEmptyFile in the parse, but the sinks handed to it are computed first, and a
// null pointer plus an offset (an empty vector's data() + column) is undefined behaviour.
static std::size_t rowsToAllocate(const CsvFile& csv, int threads) { return std::max<std::size_t>(csv.countLines(threads), 1); }

ImuColumns imuColumns(const CsvFile& csv) {
  HeaderSchema schema(csv);
  ImuColumns c;
  c.t = schema.require("t");
  c.gyro = schema.requireBlock({"gyro_x", "gyro_y", "gyro_z"});
  c.acc = schema.requireBlock({"acc_x", "acc_y", "acc_z"});
  schema.check("t,gyro_x,gyro_y,gyro_z,acc_x,acc_y,acc_z");
  return c;
}

std::vector<CsvFile::ColumnSink> imuSinks(const CsvFile& csv, const ImuColumns& c, double* t, Vec3* gyro, Vec3* acc) {
  std::vector<CsvFile::ColumnSink> sinks(static_cast<std::size_t>(csv.numColumns()));
  sinks[static_cast<std::size_t>(c.t)] = {t, 1};
  for (std::size_t i = 0; i < 3; ++i) {
    sinks[static_cast<std::size_t>(c.gyro[i])] = {vec3Data(gyro) + i, 3};
    sinks[static_cast<std::size_t>(c.acc[i])] = {vec3Data(acc) + i, 3};
  }
  return sinks;
}

void checkTimeUnit(const double* t, std::size_t n, const CsvFile& csv, int time_column) {
  n = std::min<std::size_t>(n, 1001);
  if (n < 2) return;
  std::vector<double> dt(n - 1);
  for (std::size_t k = 1; k < n; ++k) dt[k - 1] = t[k] - t[k - 1];
  std::nth_element(dt.begin(), dt.begin() + static_cast<std::ptrdiff_t>(dt.size() / 2), dt.end());
  const double step = dt[dt.size() / 2];
  if (step >= 1e-5 && step <= 1.0) return;
  std::string unit;
  if (step >= 1e4)
    unit = "the time stamps look like nanoseconds";
  else if (step >= 10.0)
    unit = "the time stamps look like microseconds";
  else if (step > 1.0)
    unit = "the time stamps look like milliseconds";
  else
    unit = "check the time unit";
  char buf[96];
  std::snprintf(buf, sizeof buf, "median time step %.6g over the first %zu rows: %.6g Hz", step, n, 1.0 / step);
  throw InputError(ErrorKind::kBadValue, csv.name(), 3, csv.headerPosition(time_column),
                   std::string(buf) + ", outside 1 Hz .. 100 kHz; " + unit + " (t is in seconds)");
}

ImuStream readImu(const fs::path& path, int threads) {
  CsvFile csv = CsvFile::open(path);
  const ImuColumns c = imuColumns(csv);
  ImuStream imu;
  const std::size_t n = rowsToAllocate(csv, threads);
  imu.t.resize(n);
  imu.gyro.resize(n);
  imu.acc.resize(n);
  csv.parseRowsInto(c.t, imuSinks(csv, c, imu.t.data(), imu.gyro.data(), imu.acc.data()), threads);
  checkTimeUnit(imu.t.data(), imu.t.size(), csv, c.t);
  return imu;
}

JointColumns jointColumns(const CsvFile& csv, const RobotModel& robot) {
  HeaderSchema schema(csv);
  JointColumns jc;
  const int t = jc.t = schema.require("t");
  const int nj = robot.numJoints();
  // Per model joint: column of .q, .qd, .tau (-1 absent) and the first column naming it.
  std::vector<std::array<int, 3>>& cols = jc.cols;
  cols.assign(static_cast<std::size_t>(nj), {-1, -1, -1});
  std::vector<int> first(static_cast<std::size_t>(nj), -1);
  for (int c = 0; c < csv.numColumns(); ++c) {
    if (c == t) continue;
    const std::string& name = csv.columns()[static_cast<std::size_t>(c)];
    const auto dot = name.rfind('.');
    const std::string joint = dot == std::string::npos ? std::string() : name.substr(0, dot);
    const std::string suffix = dot == std::string::npos ? std::string() : name.substr(dot + 1);
    const int which = suffix == "q" ? 0 : suffix == "qd" ? 1 : suffix == "tau" ? 2 : -1;
    if (joint.empty() || which < 0)
      throw csv.headerError(ErrorKind::kUnknownColumn, c, "unknown column '" + name + "' (expected t or <joint>.q, <joint>.qd, <joint>.tau)");
    const int j = robot.jointIndex(joint);
    if (j < 0)
      throw csv.headerError(ErrorKind::kUnknownJoint, c, "column '" + name + "': robot '" + robot.name() + "' has no joint '" + joint + "'");
    const auto ju = static_cast<std::size_t>(j);
    cols[ju][static_cast<std::size_t>(which)] = c;
    if (first[ju] < 0) first[ju] = c;
    schema.markUsed(c);
  }
  schema.check("");  // a missing 't'
  static const char* const kSuffix[3] = {".q", ".qd", ".tau"};
  // .tau is optional as a whole (a robot without joint torque sensing): every joint or none.
  jc.has_tau = false;
  for (const auto& cj : cols) jc.has_tau = jc.has_tau || cj[2] >= 0;
  for (int j = 0; j < nj; ++j) {
    const auto ju = static_cast<std::size_t>(j);
    const std::string& jn = robot.jointNames()[ju];
    if (first[ju] < 0)
      throw InputError(ErrorKind::kMissingJoint, csv.name(), 1, 1,
                       "robot '" + robot.name() + "' joint '" + jn + "' has no columns (expected " + jn + ".q," + jn + ".qd," + jn + ".tau)");
    for (std::size_t k = 0; k < 3; ++k)
      if (cols[ju][k] < 0 && (k < 2 || jc.has_tau))
        throw csv.headerError(ErrorKind::kMissingColumn, first[ju],
                              "joint '" + jn + "' lacks column '" + jn + kSuffix[k] + "'" +
                                  (k == 2 ? " (.tau columns are given for every joint or for none)" : ""));
  }
  return jc;
}

std::vector<CsvFile::ColumnSink> jointSinks(const CsvFile& csv, const JointColumns& jc, double* t, double* q, double* qd,
                                            double* tau) {
  // Column-major nj x n matrices: joint j of sample k at data[j + k * nj].
  const auto stride = jc.cols.size();
  std::vector<CsvFile::ColumnSink> sinks(static_cast<std::size_t>(csv.numColumns()));
  sinks[static_cast<std::size_t>(jc.t)] = {t, 1};
  for (std::size_t j = 0; j < jc.cols.size(); ++j) {
    const auto& cj = jc.cols[j];
    sinks[static_cast<std::size_t>(cj[0])] = {q + j, stride};
    sinks[static_cast<std::size_t>(cj[1])] = {qd + j, stride};
    if (cj[2] >= 0) sinks[static_cast<std::size_t>(cj[2])] = {tau + j, stride};
  }
  return sinks;
}

JointStream readJoints(const fs::path& path, const RobotModel& robot, int threads) {
  CsvFile csv = CsvFile::open(path);
  const JointColumns jc = jointColumns(csv, robot);
  const int nj = robot.numJoints();
  JointStream js;
  const std::size_t n = rowsToAllocate(csv, threads);
  js.t.resize(n);
  js.q.resize(nj, static_cast<Eigen::Index>(n));
  js.qd.resize(nj, static_cast<Eigen::Index>(n));
  js.tau.resize(nj, static_cast<Eigen::Index>(n));
  js.has_tau = jc.has_tau;
  if (!jc.has_tau) js.tau.setZero();
  csv.parseRowsInto(jc.t, jointSinks(csv, jc, js.t.data(), js.q.data(), js.qd.data(), js.tau.data()), threads);
  checkTimeUnit(js.t.data(), js.t.size(), csv, jc.t);
  return js;
}

GroundTruthColumns groundTruthColumns(const CsvFile& csv) {
  HeaderSchema schema(csv);
  GroundTruthColumns c;
  c.t = schema.require("t");
  c.p = schema.requireBlock({"px", "py", "pz"});
  c.q = {schema.require("qw"), schema.require("qx"), schema.require("qy"), schema.require("qz")};
  c.v = schema.optionalBlock({"vx", "vy", "vz"});
  schema.check("t,px,py,pz,qw,qx,qy,qz and optionally vx,vy,vz");
  return c;
}

std::vector<CsvFile::ColumnSink> groundTruthSinks(const CsvFile& csv, const GroundTruthColumns& c, double* t, Vec3* p,
                                                  Quat* q, Vec3* v) {
  std::vector<CsvFile::ColumnSink> sinks(static_cast<std::size_t>(csv.numColumns()));
  sinks[static_cast<std::size_t>(c.t)] = {t, 1};
  // Eigen stores a quaternion's coefficients as x, y, z, w.
  double* const qd = quatData(q);
  sinks[static_cast<std::size_t>(c.q[0])] = {qd + 3, 4};
  for (std::size_t i = 0; i < 3; ++i) {
    sinks[static_cast<std::size_t>(c.p[i])] = {vec3Data(p) + i, 3};
    sinks[static_cast<std::size_t>(c.q[i + 1])] = {qd + i, 4};
    if (c.hasVelocity()) sinks[static_cast<std::size_t>(c.v[i])] = {vec3Data(v) + i, 3};
  }
  return sinks;
}

GroundTruthStream readGroundTruth(const fs::path& path, int threads) {
  CsvFile csv = CsvFile::open(path);
  const GroundTruthColumns c = groundTruthColumns(csv);
  GroundTruthStream gt;
  const std::size_t n = rowsToAllocate(csv, threads);
  gt.t.resize(n);
  gt.p_w_b.resize(n);
  gt.q_w_b.resize(n);
  if (c.hasVelocity()) gt.v_w_b.resize(n);
  csv.parseRowsInto(c.t, groundTruthSinks(csv, c, gt.t.data(), gt.p_w_b.data(), gt.q_w_b.data(), gt.v_w_b.data()), threads);
  for (std::size_t r = 0; r < n; ++r) checkQuaternion(csv, r, c.q[0], gt.q_w_b[r]);
  return gt;
}

ContactColumns contactColumns(const CsvFile& csv, const RobotModel& robot) {
  HeaderSchema schema(csv);
  ContactColumns cc;
  const int t = cc.t = schema.require("t");
  const int nl = robot.numLegs();
  std::vector<std::array<int, 4>>& cols = cc.cols;
  cols.assign(static_cast<std::size_t>(nl), {-1, -1, -1, -1});
  std::vector<int> first(static_cast<std::size_t>(nl), -1);
  for (int c = 0; c < csv.numColumns(); ++c) {
    if (c == t) continue;
    const std::string& name = csv.columns()[static_cast<std::size_t>(c)];
    const auto dot = name.rfind('.');
    const std::string foot = dot == std::string::npos ? std::string() : name.substr(0, dot);
    const std::string suffix = dot == std::string::npos ? std::string() : name.substr(dot + 1);
    const int which = suffix == "contact" ? 0 : suffix == "fx" ? 1 : suffix == "fy" ? 2 : suffix == "fz" ? 3 : -1;
    const int leg = foot.empty() ? -1 : robot.legIndex(foot);
    if (which < 0 || leg < 0)
      throw csv.headerError(ErrorKind::kUnknownColumn, c,
                            "unknown column '" + name + "' (expected t or <leg>.contact, <leg>.fx, <leg>.fy, <leg>.fz for the legs of robot '" +
                                robot.name() + "')");
    const auto lu = static_cast<std::size_t>(leg);
    cols[lu][static_cast<std::size_t>(which)] = c;
    if (first[lu] < 0) first[lu] = c;
    schema.markUsed(c);
  }
  schema.check("");  // a missing 't'
  static const char* const kSuffix[4] = {".contact", ".fx", ".fy", ".fz"};
  for (int l = 0; l < nl; ++l) {
    const auto lu = static_cast<std::size_t>(l);
    const std::string& ln = robot.leg(l).name;
    if (first[lu] < 0)
      throw csv.missingColumn("leg '" + ln + "' has no columns (expected " + ln + ".contact," + ln + ".fx," + ln + ".fy," + ln + ".fz)");
    for (std::size_t k = 0; k < 4; ++k)
      if (cols[lu][k] < 0)
        throw csv.headerError(ErrorKind::kMissingColumn, first[lu], "leg '" + ln + "' lacks column '" + ln + kSuffix[k] + "'");
  }
  return cc;
}

std::vector<CsvFile::ColumnSink> contactSinks(const CsvFile& csv, const ContactColumns& cc, double* t, double* flags,
                                              double* force_w) {
  const std::size_t nl = cc.cols.size();
  std::vector<CsvFile::ColumnSink> sinks(static_cast<std::size_t>(csv.numColumns()));
  sinks[static_cast<std::size_t>(cc.t)] = {t, 1};
  for (std::size_t l = 0; l < nl; ++l) {
    const auto& cl = cc.cols[l];
    sinks[static_cast<std::size_t>(cl[0])] = {flags + l, nl};
    for (std::size_t i = 0; i < 3; ++i) sinks[static_cast<std::size_t>(cl[i + 1])] = {force_w + 3 * l + i, 3 * nl};
  }
  return sinks;
}

ContactStream readContacts(const fs::path& path, const RobotModel& robot, int threads) {
  CsvFile csv = CsvFile::open(path);
  const ContactColumns cc = contactColumns(csv, robot);
  const int nl = robot.numLegs();
  ContactStream cs;
  const std::size_t n = rowsToAllocate(csv, threads);
  const auto nn = static_cast<Eigen::Index>(n);
  for (const auto& leg : robot.legs()) cs.feet.push_back(leg.name);
  cs.t.resize(n);
  cs.contact.resize(nl, nn);
  cs.force_w.resize(3 * nl, nn);
  // Flags are parsed as numbers and then checked to be 0 or 1.
  std::vector<double> flags(n * static_cast<std::size_t>(nl));
  const auto nlu = static_cast<std::size_t>(nl);
  csv.parseRowsInto(cc.t, contactSinks(csv, cc, cs.t.data(), flags.data(), cs.force_w.data()), threads);
  for (Eigen::Index k = 0; k < nn; ++k) {
    const auto r = static_cast<std::size_t>(k);
    for (int l = 0; l < nl; ++l) cs.contact(l, k) = flagValue(csv, r, cc.cols[static_cast<std::size_t>(l)][0], flags[r * nlu + static_cast<std::size_t>(l)]);
  }
  return cs;
}

FeetColumns feetColumns(const CsvFile& csv, const RobotModel& robot) {
  HeaderSchema schema(csv);
  FeetColumns fc;
  const int t = fc.t = schema.require("t");
  const int nl = robot.numLegs();
  std::vector<int> force(static_cast<std::size_t>(nl), -1), contact(static_cast<std::size_t>(nl), -1);
  int first_force = -1, first_contact = -1;
  for (int c = 0; c < csv.numColumns(); ++c) {
    if (c == t) continue;
    const std::string& name = csv.columns()[static_cast<std::size_t>(c)];
    const auto dot = name.rfind('.');
    const std::string foot = dot == std::string::npos ? std::string() : name.substr(0, dot);
    const std::string suffix = dot == std::string::npos ? std::string() : name.substr(dot + 1);
    const int leg = foot.empty() ? -1 : robot.legIndex(foot);
    if ((suffix != "force" && suffix != "contact") || leg < 0)
      throw csv.headerError(ErrorKind::kUnknownColumn, c,
                            "unknown column '" + name + "' (expected t or <leg>.force, <leg>.contact for the legs of robot '" +
                                robot.name() + "')");
    const bool is_force = suffix == "force";
    (is_force ? force : contact)[static_cast<std::size_t>(leg)] = c;
    int& first = is_force ? first_force : first_contact;
    if (first < 0) first = c;
    schema.markUsed(c);
  }
  schema.check("");  // a missing 't'
  if (first_force < 0 && first_contact < 0)
    throw csv.missingColumn("no foot columns (expected <leg>.force or <leg>.contact for every leg of robot '" + robot.name() + "')");
  for (const bool is_force : {true, false}) {
    const std::vector<int>& cols = is_force ? force : contact;
    const int first = is_force ? first_force : first_contact;
    if (first < 0) continue;
    for (int l = 0; l < nl; ++l)
      if (cols[static_cast<std::size_t>(l)] < 0)
        throw csv.headerError(ErrorKind::kMissingColumn, first,
                              "leg '" + robot.leg(l).name + "' lacks column '" + robot.leg(l).name + (is_force ? ".force" : ".contact") +
                                  "' (each set of foot columns is given for every leg)");
    (is_force ? fc.force : fc.contact) = cols;
  }
  return fc;
}

std::vector<CsvFile::ColumnSink> feetSinks(const CsvFile& csv, const FeetColumns& fc, double* t, double* force,
                                           double* contact) {
  std::vector<CsvFile::ColumnSink> sinks(static_cast<std::size_t>(csv.numColumns()));
  sinks[static_cast<std::size_t>(fc.t)] = {t, 1};
  const std::size_t nl = std::max(fc.force.size(), fc.contact.size());
  for (std::size_t l = 0; l < fc.force.size(); ++l) sinks[static_cast<std::size_t>(fc.force[l])] = {force + l, nl};
  for (std::size_t l = 0; l < fc.contact.size(); ++l) sinks[static_cast<std::size_t>(fc.contact[l])] = {contact + l, nl};
  return sinks;
}

FeetStream readFeet(const fs::path& path, const RobotModel& robot, int threads) {
  CsvFile csv = CsvFile::open(path);
  const FeetColumns fc = feetColumns(csv, robot);
  const int nl = robot.numLegs();
  FeetStream out;
  const std::size_t n = rowsToAllocate(csv, threads);
  const auto nn = static_cast<Eigen::Index>(n);
  out.t.resize(n);
  out.has_force = fc.hasForce();
  out.has_contact = fc.hasContact();
  if (out.has_force) out.force.resize(nl, nn);
  if (out.has_contact) out.contact.resize(nl, nn);
  csv.parseRowsInto(fc.t, feetSinks(csv, fc, out.t.data(), out.force.data(), out.contact.data()), threads);
  for (Eigen::Index k = 0; k < nn && out.has_contact; ++k)
    for (int l = 0; l < nl; ++l)
      out.contact(l, k) = flagValue(csv, static_cast<std::size_t>(k), fc.contact[static_cast<std::size_t>(l)], out.contact(l, k));
  return out;
}

}  // namespace detail

namespace {

int parseThreads(int threads) {
  if (threads > 0) return threads;
  return static_cast<int>(std::clamp(std::thread::hardware_concurrency(), 1u, 4u));
}

}  // namespace

void detail::readHead(Dataset& ds, const fs::path& dir) {
  if (!fs::is_directory(dir)) throw InputError(ErrorKind::kIo, dir.string(), 0, 0, "not a dataset folder (expected a folder with meta.yaml, imu.csv, joints.csv)");
  ds.dir = dir;
  ds.meta = detail::readMeta(dir / "meta.yaml");
  ds.robot = loadRobotForMeta(ds.meta, dir);
  detail::checkFootSegments(ds.meta, *ds.robot, dir / "meta.yaml");
  if (!ds.meta.robot_config.empty()) ds.meta.robot = ds.robot->name();
  for (const char* f : {"imu.csv", "joints.csv"})
    if (!fs::exists(dir / f)) throw InputError(ErrorKind::kIo, (dir / f).string(), 0, 0, "required file missing");
}

Dataset readDataset(const fs::path& dir, int threads) {
  const int nt = parseThreads(threads);
  Dataset ds;
  detail::readHead(ds, dir);
  ds.imu = detail::readImu(dir / "imu.csv", nt);
  ds.joints = detail::readJoints(dir / "joints.csv", *ds.robot, nt);
  if (fs::exists(dir / "feet.csv")) ds.feet = detail::readFeet(dir / "feet.csv", *ds.robot, nt);
  if (fs::exists(dir / "groundtruth.csv")) ds.groundtruth = detail::readGroundTruth(dir / "groundtruth.csv", nt);
  if (fs::exists(dir / "contacts.csv")) ds.contacts = detail::readContacts(dir / "contacts.csv", *ds.robot, nt);
  return ds;
}

std::vector<InputError> validateDataset(const fs::path& dir) {
  std::vector<InputError> errors;
  if (!fs::is_directory(dir)) {
    errors.emplace_back(ErrorKind::kIo, dir.string(), 0, 0, "not a dataset folder (expected a folder with meta.yaml, imu.csv, joints.csv)");
    return errors;
  }
  auto attempt = [&](auto&& f) {
    try {
      f();
      return true;
    } catch (const InputError& e) {
      errors.push_back(e);
      return false;
    }
  };
  DatasetMeta meta;
  std::shared_ptr<const RobotModel> robot;
  if (attempt([&] { meta = detail::readMeta(dir / "meta.yaml"); })) attempt([&] { robot = loadRobotForMeta(meta, dir); });
  if (robot) attempt([&] { detail::checkFootSegments(meta, *robot, dir / "meta.yaml"); });
  for (const char* f : {"imu.csv", "joints.csv"})
    if (!fs::exists(dir / f)) errors.emplace_back(ErrorKind::kIo, (dir / f).string(), 0, 0, "required file missing");
  const int nt = parseThreads(0);
  if (fs::exists(dir / "imu.csv")) attempt([&] { detail::readImu(dir / "imu.csv", nt); });
  if (fs::exists(dir / "joints.csv") && robot) attempt([&] { detail::readJoints(dir / "joints.csv", *robot, nt); });
  if (fs::exists(dir / "feet.csv") && robot) attempt([&] { detail::readFeet(dir / "feet.csv", *robot, nt); });
  if (fs::exists(dir / "groundtruth.csv")) attempt([&] { detail::readGroundTruth(dir / "groundtruth.csv", nt); });
  if (fs::exists(dir / "contacts.csv") && robot) attempt([&] { detail::readContacts(dir / "contacts.csv", *robot, nt); });
  return errors;
}

}  // namespace proprio::data
