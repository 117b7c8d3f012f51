// Strict reader of dataset format v1 (datasets/FORMAT.md).
#include <algorithm>
#include <array>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <set>
#include <thread>

#include <sys/resource.h>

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

ImuStream readImu(const fs::path& path, int threads) {
  CsvFile csv = CsvFile::open(path);
  HeaderSchema schema(csv);
  const int t = schema.require("t");
  const auto g = schema.requireBlock({"gyro_x", "gyro_y", "gyro_z"});
  const auto a = schema.requireBlock({"acc_x", "acc_y", "acc_z"});
  schema.check("t,gyro_x,gyro_y,gyro_z,acc_x,acc_y,acc_z");
  ImuStream imu;
  const std::size_t n = csv.countLines(threads);
  imu.t.resize(n);
  imu.gyro.resize(n);
  imu.acc.resize(n);
  std::vector<CsvFile::ColumnSink> sinks(static_cast<std::size_t>(csv.numColumns()));
  sinks[static_cast<std::size_t>(t)] = {imu.t.data(), 1};
  for (std::size_t i = 0; i < 3; ++i) {
    sinks[static_cast<std::size_t>(g[i])] = {vec3Data(imu.gyro) + i, 3};
    sinks[static_cast<std::size_t>(a[i])] = {vec3Data(imu.acc) + i, 3};
  }
  csv.parseRowsInto(t, sinks, threads);
  return imu;
}

JointsFile openJoints(const fs::path& path, const RobotModel& robot, JointStream& js, int threads) {
  CsvFile csv = CsvFile::open(path);
  HeaderSchema schema(csv);
  const int t = schema.require("t");
  const int nj = robot.numJoints();
  // Per model joint: column of .q, .qd, .tau (-1 absent) and the first column naming it.
  std::vector<std::array<int, 3>> cols(static_cast<std::size_t>(nj), {-1, -1, -1});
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
  for (int j = 0; j < nj; ++j) {
    const auto ju = static_cast<std::size_t>(j);
    const std::string& jn = robot.jointNames()[ju];
    if (first[ju] < 0)
      throw InputError(ErrorKind::kMissingJoint, csv.name(), 1, 1,
                       "robot '" + robot.name() + "' joint '" + jn + "' has no columns (expected " + jn + ".q," + jn + ".qd," + jn + ".tau)");
    for (std::size_t k = 0; k < 3; ++k)
      if (cols[ju][k] < 0)
        throw csv.headerError(ErrorKind::kMissingColumn, first[ju], "joint '" + jn + "' lacks column '" + jn + kSuffix[k] + "'");
  }
  const std::size_t n = csv.countLines(threads);
  js.t.resize(n);
  js.q.resize(nj, static_cast<Eigen::Index>(n));
  js.qd.resize(nj, static_cast<Eigen::Index>(n));
  js.tau.resize(nj, static_cast<Eigen::Index>(n));
  // Column-major nj x n matrices: joint j of sample k at data[j + k * nj].
  const auto stride = static_cast<std::size_t>(nj);
  std::vector<CsvFile::ColumnSink> sinks(static_cast<std::size_t>(csv.numColumns()));
  sinks[static_cast<std::size_t>(t)] = {js.t.data(), 1};
  for (int j = 0; j < nj; ++j) {
    const auto& cj = cols[static_cast<std::size_t>(j)];
    sinks[static_cast<std::size_t>(cj[0])] = {js.q.data() + j, stride};
    sinks[static_cast<std::size_t>(cj[1])] = {js.qd.data() + j, stride};
    sinks[static_cast<std::size_t>(cj[2])] = {js.tau.data() + j, stride};
  }
  return {std::move(csv), t, std::move(sinks)};
}

JointStream readJoints(const fs::path& path, const RobotModel& robot, int threads) {
  JointStream js;
  JointsFile f = openJoints(path, robot, js, threads);
  f.csv.parseRowsInto(f.t_col, f.sinks, threads);
  return js;
}

GroundTruthStream readGroundTruth(const fs::path& path, int threads) {
  CsvFile csv = CsvFile::open(path);
  HeaderSchema schema(csv);
  const int t = schema.require("t");
  const auto p = schema.requireBlock({"px", "py", "pz"});
  const std::array<int, 4> q{schema.require("qw"), schema.require("qx"), schema.require("qy"), schema.require("qz")};
  const auto v = schema.optionalBlock({"vx", "vy", "vz"});
  schema.check("t,px,py,pz,qw,qx,qy,qz and optionally vx,vy,vz");
  GroundTruthStream gt;
  const std::size_t n = csv.countLines(threads);
  gt.t.resize(n);
  gt.p_w_b.resize(n);
  gt.q_w_b.resize(n);
  if (v[0] >= 0) gt.v_w_b.resize(n);
  std::vector<CsvFile::ColumnSink> sinks(static_cast<std::size_t>(csv.numColumns()));
  sinks[static_cast<std::size_t>(t)] = {gt.t.data(), 1};
  // Eigen stores a quaternion's coefficients as x, y, z, w.
  double* const qd = quatData(gt.q_w_b);
  sinks[static_cast<std::size_t>(q[0])] = {qd + 3, 4};
  for (std::size_t i = 0; i < 3; ++i) {
    sinks[static_cast<std::size_t>(p[i])] = {vec3Data(gt.p_w_b) + i, 3};
    sinks[static_cast<std::size_t>(q[i + 1])] = {qd + i, 4};
    if (v[0] >= 0) sinks[static_cast<std::size_t>(v[i])] = {vec3Data(gt.v_w_b) + i, 3};
  }
  csv.parseRowsInto(t, sinks, threads);
  for (std::size_t r = 0; r < n; ++r) checkQuaternion(csv, r, q[0], gt.q_w_b[r]);
  return gt;
}

ContactStream readContacts(const fs::path& path, const RobotModel& robot, int threads) {
  CsvFile csv = CsvFile::open(path);
  HeaderSchema schema(csv);
  const int t = schema.require("t");
  const int nl = robot.numLegs();
  std::vector<std::array<int, 4>> cols(static_cast<std::size_t>(nl), {-1, -1, -1, -1});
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
  ContactStream cs;
  const std::size_t n = csv.countLines(threads);
  const auto nn = static_cast<Eigen::Index>(n);
  for (const auto& leg : robot.legs()) cs.feet.push_back(leg.name);
  cs.t.resize(n);
  cs.contact.resize(nl, nn);
  cs.force_w.resize(3 * nl, nn);
  // Flags are parsed as numbers and then checked to be 0 or 1.
  std::vector<double> flags(n * static_cast<std::size_t>(nl));
  const auto nlu = static_cast<std::size_t>(nl);
  std::vector<CsvFile::ColumnSink> sinks(static_cast<std::size_t>(csv.numColumns()));
  sinks[static_cast<std::size_t>(t)] = {cs.t.data(), 1};
  for (int l = 0; l < nl; ++l) {
    const auto& cl = cols[static_cast<std::size_t>(l)];
    sinks[static_cast<std::size_t>(cl[0])] = {flags.data() + l, nlu};
    for (int i = 0; i < 3; ++i) sinks[static_cast<std::size_t>(cl[static_cast<std::size_t>(i + 1)])] = {cs.force_w.data() + 3 * l + i, 3 * nlu};
  }
  csv.parseRowsInto(t, sinks, threads);
  for (Eigen::Index k = 0; k < nn; ++k) {
    const auto r = static_cast<std::size_t>(k);
    for (int l = 0; l < nl; ++l) cs.contact(l, k) = flagValue(csv, r, cols[static_cast<std::size_t>(l)][0], flags[r * nlu + static_cast<std::size_t>(l)]);
  }
  return cs;
}

}  // namespace detail

namespace {

int parseThreads(int threads) {
  if (threads > 0) return threads;
  return static_cast<int>(std::clamp(std::thread::hardware_concurrency(), 1u, 4u));
}

/// meta.yaml, the robot and the existence of the required files: what comes before the CSVs.
void readHead(Dataset& ds, const fs::path& dir) {
  if (!fs::is_directory(dir)) throw InputError(ErrorKind::kIo, dir.string(), 0, 0, "not a dataset folder (expected a folder with meta.yaml, imu.csv, joints.csv)");
  ds.dir = dir;
  ds.meta = detail::readMeta(dir / "meta.yaml");
  ds.robot = loadRobotForMeta(ds.meta, dir);
  detail::checkFootSegments(ds.meta, *ds.robot, dir / "meta.yaml");
  if (!ds.meta.robot_config.empty()) ds.meta.robot = ds.robot->name();
  for (const char* f : {"imu.csv", "joints.csv"})
    if (!fs::exists(dir / f)) throw InputError(ErrorKind::kIo, (dir / f).string(), 0, 0, "required file missing");
}

}  // namespace

Dataset readDataset(const fs::path& dir, int threads) {
  const int nt = parseThreads(threads);
  Dataset ds;
  readHead(ds, dir);
  ds.imu = detail::readImu(dir / "imu.csv", nt);
  ds.joints = detail::readJoints(dir / "joints.csv", *ds.robot, nt);
  if (fs::exists(dir / "groundtruth.csv")) ds.groundtruth = detail::readGroundTruth(dir / "groundtruth.csv", nt);
  if (fs::exists(dir / "contacts.csv")) ds.contacts = detail::readContacts(dir / "contacts.csv", *ds.robot, nt);
  return ds;
}

namespace {

/// CPU time (user + system) of the process (RUSAGE_SELF) or of the calling thread [s].
double cpuSeconds(int who) {
  rusage u{};
  ::getrusage(who, &u);
  return static_cast<double>(u.ru_utime.tv_sec + u.ru_stime.tv_sec) +
         1e-6 * static_cast<double>(u.ru_utime.tv_usec + u.ru_stime.tv_usec);
}

/// Runs f and appends its wall and CPU time (of the process or of this thread) to `out`.
template <typename F>
void timed(std::vector<DatasetLoader::FileTiming>& out, const char* file, int who, F&& f) {
  const auto t0 = std::chrono::steady_clock::now();
  const double c0 = cpuSeconds(who);
  f();
  out.push_back({file, std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count(), cpuSeconds(who) - c0});
}

}  // namespace

DatasetLoader::DatasetLoader(const fs::path& dir, int threads) {
  const int nt = parseThreads(threads);
  readHead(ds_, dir);
  // Nothing else runs in the process meanwhile, so its CPU time is the parse's (all threads).
  timed(timings_, "imu.csv", RUSAGE_SELF, [&] { ds_.imu = detail::readImu(dir / "imu.csv", nt); });
  // joints.csv: the header now (its errors come before any estimator runs), the rows in the
  // background, in order, each block published as it is final. SensorPlayback needs the last time
  // stamp up front: from the last line, parsed alone.
  detail::JointsFile joints = detail::openJoints(dir / "joints.csv", *ds_.robot, ds_.joints, nt);
  const std::optional<double> t_last = joints.csv.lastLineValue(joints.t_col);
  std::shared_ptr<StreamProgress> progress;
  if (t_last) {
    progress = std::make_shared<StreamProgress>(*t_last);
    ds_.joints_progress = progress;
  } else {
    // A broken last line: read it all now, which throws the file's first error.
    timed(timings_, "joints.csv", RUSAGE_SELF, [&] { joints.csv.parseRowsInto(joints.t_col, joints.sinks, nt); });
  }
  const bool with_gt = fs::exists(dir / "groundtruth.csv");
  const bool with_contacts = fs::exists(dir / "contacts.csv");
  if (!progress && !with_gt && !with_contacts) return;
  // One thread: the caller's estimator has the other core.
  eval_ = std::async(std::launch::async, [dir, robot = ds_.robot, joints = std::move(joints), progress, with_gt, with_contacts]() mutable {
    EvalStreams e;
    if (progress) {
      try {
        timed(e.timings, "joints.csv", RUSAGE_THREAD, [&] {
          joints.csv.parseRowsInOrder(joints.t_col, joints.sinks, [&](std::size_t rows) { progress->publish(rows); });
        });
      } catch (...) {
        progress->close();  // a waiting SensorPlayback ends
        throw;
      }
      progress->close();
    }
    if (with_gt)
      timed(e.timings, "groundtruth.csv", RUSAGE_THREAD,
            [&] { e.groundtruth = detail::readGroundTruth(dir / "groundtruth.csv", 1); });
    if (with_contacts)
      timed(e.timings, "contacts.csv", RUSAGE_THREAD, [&] { e.contacts = detail::readContacts(dir / "contacts.csv", *robot, 1); });
    return e;
  });
}

DatasetLoader::~DatasetLoader() {
  if (eval_.valid()) eval_.wait();
}

const Dataset& DatasetLoader::finish() {
  if (eval_.valid()) {
    EvalStreams e = eval_.get();  // rethrows the first error of joints.csv, groundtruth.csv, contacts.csv
    ds_.joints_progress.reset();
    ds_.groundtruth = std::move(e.groundtruth);
    ds_.contacts = std::move(e.contacts);
    timings_.insert(timings_.end(), e.timings.begin(), e.timings.end());
  }
  return ds_;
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
  if (fs::exists(dir / "groundtruth.csv")) attempt([&] { detail::readGroundTruth(dir / "groundtruth.csv", nt); });
  if (fs::exists(dir / "contacts.csv") && robot) attempt([&] { detail::readContacts(dir / "contacts.csv", *robot, nt); });
  return errors;
}

}  // namespace proprio::data
