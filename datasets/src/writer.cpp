// Atomic writer of dataset format v1 (datasets/FORMAT.md).
#include <cmath>
#include <fstream>
#include <stdexcept>

#include "proprio/core/atomic_output.hpp"
#include "proprio/core/robot_loader.hpp"
#include "proprio/datasets/csv.hpp"
#include "proprio/datasets/io.hpp"

namespace proprio::data {

namespace fs = std::filesystem;

namespace {

/// Bytes reserved per CSV writer: one flush chunk plus room for the row that crosses it.
constexpr std::size_t kWriterReserve = (std::size_t{1} << 22) + (std::size_t{1} << 16);

/// YAML double-quoted scalar.
std::string quoted(const std::string& s) {
  std::string out = "\"";
  for (const char ch : s) {
    const auto c = static_cast<unsigned char>(ch);
    if (ch == '"' || ch == '\\') {
      out += '\\';
      out += ch;
    } else if (ch == '\n') {
      out += "\\n";
    } else if (ch == '\t') {
      out += "\\t";
    } else if (c < 0x20 || c == 0x7f) {
      char buf[8];
      std::snprintf(buf, sizeof buf, "\\x%02x", c);
      out += buf;
    } else {
      out += ch;
    }
  }
  return out + "\"";
}

std::string num(double v, const std::string& what) {
  if (!std::isfinite(v)) throw InputError(ErrorKind::kNonFinite, "meta.yaml", 0, 0, "refusing to write a non-finite " + what);
  std::string s;
  appendShortest(s, v);
  return s;
}

std::string metaYaml(const DatasetMeta& m) {
  std::string y;
  y += "# proprio dataset, format v1 (datasets/FORMAT.md)\n";
  y += "format_version: " + std::to_string(kFormatVersion) + "\n";
  if (!m.robot_config.empty())
    y += "robot: {config: " + quoted(m.robot_config) + "}\n";
  else
    y += "robot: {name: " + quoted(m.robot) + "}\n";
  // The quaternion that was read, while it still gives R_b_imu exactly (byte-identical rewrite);
  // otherwise the one of R_b_imu.
  const Quat q = rotationFromQuaternion(m.q_b_imu_as_read) == m.R_b_imu ? m.q_b_imu_as_read : quaternionFromRotation(m.R_b_imu);
  y += "imu:\n";
  y += "  name: " + quoted(m.imu_name) + "\n";
  y += "  position: [" + num(m.p_b_imu.x(), "imu position") + ", " + num(m.p_b_imu.y(), "imu position") + ", " +
       num(m.p_b_imu.z(), "imu position") + "]\n";
  y += "  rotation_wxyz: [" + num(q.w(), "imu rotation") + ", " + num(q.x(), "imu rotation") + ", " +
       num(q.y(), "imu rotation") + ", " + num(q.z(), "imu rotation") + "]\n";
  if (m.terrain != "rigid" && m.terrain != "soft" && m.terrain != "mixed")
    throw std::invalid_argument("writeDataset: terrain '" + m.terrain + "' is not rigid, soft or mixed");
  y += "terrain: " + m.terrain + "\n";
  // One segment as a flow map; the optional name, law and parameters only when given.
  auto segmentLine = [](const TerrainSegment& s, const TerrainSegment* prev) {
    if (s.label != "rigid" && s.label != "soft")
      throw std::invalid_argument("writeDataset: segment label '" + s.label + "' is not rigid or soft");
    if (!(s.t_end > s.t_begin) || (prev != nullptr && s.t_begin < prev->t_end))
      throw std::invalid_argument("writeDataset: segments must have t_begin < t_end, in time order, not overlapping");
    std::string line = "{t_begin: " + num(s.t_begin, "segment time") + ", t_end: " + num(s.t_end, "segment time") +
                       ", label: " + s.label;
    if (!s.name.empty()) line += ", name: " + quoted(s.name);
    if (!s.law.empty()) line += ", law: " + quoted(s.law);
    for (const auto& [k, v] : s.params) {
      bool known = false;
      for (const char* key : kTerrainParamKeys) known = known || k == key;
      if (!known) throw std::invalid_argument("writeDataset: unknown segment parameter '" + k + "'");
      line += ", " + k + ": " + num(v, "segment parameter " + k);
    }
    return line + "}";
  };
  if (!m.segments.empty()) {
    y += "segments:\n";
    for (std::size_t i = 0; i < m.segments.size(); ++i)
      y += "  - " + segmentLine(m.segments[i], i > 0 ? &m.segments[i - 1] : nullptr) + "\n";
  }
  if (!m.foot_segments.empty()) {
    y += "foot_segments:\n";
    for (const auto& [foot, list] : m.foot_segments) {
      if (list.empty()) throw std::invalid_argument("writeDataset: foot_segments of " + foot + " is empty");
      y += "  " + quoted(foot) + ":\n";
      for (std::size_t i = 0; i < list.size(); ++i) y += "    - " + segmentLine(list[i], i > 0 ? &list[i - 1] : nullptr) + "\n";
    }
  }
  y += "description: " + quoted(m.description) + "\n";
  if (!m.source.empty()) {
    y += "source:\n";
    for (const auto& [k, v] : m.source) y += "  " + quoted(k) + ": " + quoted(v) + "\n";
  }
  return y;
}

void checkSize(std::size_t got, std::size_t n, const std::string& what) {
  if (got != n)
    throw std::invalid_argument("writeDataset: " + what + " has " + std::to_string(got) + " entries, expected " + std::to_string(n));
}

void checkMatrix(const Eigen::Index rows, const Eigen::Index cols, Eigen::Index r, Eigen::Index c, const std::string& what) {
  if (rows != r || cols != c)
    throw std::invalid_argument("writeDataset: " + what + " is " + std::to_string(rows) + "x" + std::to_string(cols) +
                                ", expected " + std::to_string(r) + "x" + std::to_string(c));
}

/// Throws when t is not strictly increasing (the reader would reject the file).
void checkTime(const std::vector<double>& t, const std::string& file) {
  for (std::size_t k = 1; k < t.size(); ++k)
    if (!(t[k] > t[k - 1]))
      throw InputError(ErrorKind::kTimeNotIncreasing, file, static_cast<int>(k) + 2, 1,
                       "refusing to write: t does not increase at this row");
  if (t.empty()) throw InputError(ErrorKind::kEmptyFile, file, 2, 1, "refusing to write a stream without samples");
}

/// Streams a CsvWriter's text to a file in chunks, so that a long log never sits in memory as
/// one string.
class ChunkedFile {
 public:
  ChunkedFile(const fs::path& path, const std::string& display) : out_(path, std::ios::binary | std::ios::trunc), display_(display) {
    if (!out_) throw InputError(ErrorKind::kIo, display_, 0, 0, "cannot open for writing");
  }
  void maybeFlush(CsvWriter& w) {
    if (w.sizeBytes() >= kChunk) flush(w);
  }
  void finish(CsvWriter& w) {
    flush(w);
    out_.close();
    if (!out_) throw InputError(ErrorKind::kIo, display_, 0, 0, "write failed (disk full?)");
  }

 private:
  static constexpr std::size_t kChunk = std::size_t{1} << 22;
  void flush(CsvWriter& w) {
    const std::string_view s = w.str();
    out_.write(s.data(), static_cast<std::streamsize>(s.size()));
    if (!out_) throw InputError(ErrorKind::kIo, display_, 0, 0, "write failed (disk full?)");
    w.clear();
  }
  std::ofstream out_;
  std::string display_;
};

void put(CsvWriter& w, const Vec3& v) {
  w.field(v.x());
  w.field(v.y());
  w.field(v.z());
}

void imuCsv(const ImuStream& imu, const std::string& file, const fs::path& out_path) {
  const std::size_t n = imu.size();
  checkSize(imu.gyro.size(), n, "imu.gyro");
  checkSize(imu.acc.size(), n, "imu.acc");
  checkTime(imu.t, file);
  CsvWriter w(file, kWriterReserve);
  ChunkedFile sink(out_path, file);
  w.header({"t", "gyro_x", "gyro_y", "gyro_z", "acc_x", "acc_y", "acc_z"});
  for (std::size_t k = 0; k < n; ++k) {
    w.field(imu.t[k]);
    put(w, imu.gyro[k]);
    put(w, imu.acc[k]);
    w.endRow();
    sink.maybeFlush(w);
  }
  sink.finish(w);
}

void jointsCsv(const JointStream& js, const RobotModel& robot, const std::string& file, const fs::path& out_path) {
  const auto n = static_cast<Eigen::Index>(js.size());
  const int nj = robot.numJoints();
  checkMatrix(js.q.rows(), js.q.cols(), nj, n, "joints.q");
  checkMatrix(js.qd.rows(), js.qd.cols(), nj, n, "joints.qd");
  if (js.has_tau) checkMatrix(js.tau.rows(), js.tau.cols(), nj, n, "joints.tau");
  checkTime(js.t, file);
  std::vector<std::string> cols{"t"};
  for (const auto& j : robot.jointNames()) {
    cols.push_back(j + ".q");
    cols.push_back(j + ".qd");
    if (js.has_tau) cols.push_back(j + ".tau");
  }
  CsvWriter w(file, kWriterReserve);
  ChunkedFile sink(out_path, file);
  w.header(cols);
  for (Eigen::Index k = 0; k < n; ++k) {
    w.field(js.t[static_cast<std::size_t>(k)]);
    const double* q = js.q.col(k).data();
    const double* qd = js.qd.col(k).data();
    const double* tau = js.has_tau ? js.tau.col(k).data() : nullptr;
    for (int j = 0; j < nj; ++j) {
      w.field(q[j]);
      w.field(qd[j]);
      if (tau) w.field(tau[j]);
    }
    w.endRow();
    sink.maybeFlush(w);
  }
  sink.finish(w);
}

void groundTruthCsv(const GroundTruthStream& gt, const std::string& file, const fs::path& out_path) {
  const std::size_t n = gt.size();
  checkSize(gt.p_w_b.size(), n, "groundtruth.p_w_b");
  checkSize(gt.q_w_b.size(), n, "groundtruth.q_w_b");
  if (gt.hasVelocity()) checkSize(gt.v_w_b.size(), n, "groundtruth.v_w_b");
  checkTime(gt.t, file);
  std::vector<std::string> cols{"t", "px", "py", "pz", "qw", "qx", "qy", "qz"};
  if (gt.hasVelocity()) cols.insert(cols.end(), {"vx", "vy", "vz"});
  CsvWriter w(file, kWriterReserve);
  ChunkedFile sink(out_path, file);
  w.header(cols);
  for (std::size_t k = 0; k < n; ++k) {
    w.field(gt.t[k]);
    put(w, gt.p_w_b[k]);
    w.field(gt.q_w_b[k].w());
    w.field(gt.q_w_b[k].x());
    w.field(gt.q_w_b[k].y());
    w.field(gt.q_w_b[k].z());
    if (gt.hasVelocity()) put(w, gt.v_w_b[k]);
    w.endRow();
    sink.maybeFlush(w);
  }
  sink.finish(w);
}

void contactsCsv(const ContactStream& cs, const RobotModel& robot, const std::string& file, const fs::path& out_path) {
  const auto n = static_cast<Eigen::Index>(cs.size());
  const int nl = robot.numLegs();
  checkMatrix(cs.contact.rows(), cs.contact.cols(), nl, n, "contacts.contact");
  checkMatrix(cs.force_w.rows(), cs.force_w.cols(), 3 * nl, n, "contacts.force_w");
  if (!cs.feet.empty()) {
    checkSize(cs.feet.size(), static_cast<std::size_t>(nl), "contacts.feet");
    for (int l = 0; l < nl; ++l)
      if (cs.feet[static_cast<std::size_t>(l)] != robot.leg(l).name)
        throw std::invalid_argument("writeDataset: contacts.feet must be the robot's legs in model order");
  }
  checkTime(cs.t, file);
  std::vector<std::string> cols{"t"};
  for (const auto& leg : robot.legs())
    for (const char* s : {".contact", ".fx", ".fy", ".fz"}) cols.push_back(leg.name + s);
  CsvWriter w(file, kWriterReserve);
  ChunkedFile sink(out_path, file);
  w.header(cols);
  for (Eigen::Index k = 0; k < n; ++k) {
    w.field(cs.t[static_cast<std::size_t>(k)]);
    for (int l = 0; l < nl; ++l) {
      w.field(static_cast<long long>(cs.contact(l, k) != 0 ? 1 : 0));
      for (int i = 0; i < 3; ++i) w.field(cs.force_w(3 * l + i, k));
    }
    w.endRow();
    sink.maybeFlush(w);
  }
  sink.finish(w);
}

void feetCsv(const FeetStream& ft, const RobotModel& robot, const std::string& file, const fs::path& out_path) {
  const auto n = static_cast<Eigen::Index>(ft.size());
  const int nl = robot.numLegs();
  if (!ft.has_force && !ft.has_contact) throw std::invalid_argument("writeDataset: feet has neither force nor contact");
  if (ft.has_force) checkMatrix(ft.force.rows(), ft.force.cols(), nl, n, "feet.force");
  if (ft.has_contact) checkMatrix(ft.contact.rows(), ft.contact.cols(), nl, n, "feet.contact");
  checkTime(ft.t, file);
  std::vector<std::string> cols{"t"};
  for (const auto& leg : robot.legs()) {
    if (ft.has_force) cols.push_back(leg.name + ".force");
    if (ft.has_contact) cols.push_back(leg.name + ".contact");
  }
  CsvWriter w(file, kWriterReserve);
  ChunkedFile sink(out_path, file);
  w.header(cols);
  for (Eigen::Index k = 0; k < n; ++k) {
    w.field(ft.t[static_cast<std::size_t>(k)]);
    for (int l = 0; l < nl; ++l) {
      if (ft.has_force) w.field(ft.force(l, k));
      if (ft.has_contact) w.field(static_cast<long long>(ft.contact(l, k) >= 0.5 ? 1 : 0));
    }
    w.endRow();
    sink.maybeFlush(w);
  }
  sink.finish(w);
}

/// Copies a dataset-relative robot config (and its URDF) from the source dataset into the
/// staging folder, so the written dataset is self-contained.
void copyRobotConfig(const Dataset& ds, const fs::path& staging) {
  const fs::path rel = ds.meta.robot_config;
  if (ds.dir.empty() || rel.is_absolute()) return;
  for (const auto& part : rel)
    if (part == "..") return;  // outside the dataset: referenced, not copied
  const fs::path src_yaml = ds.dir / rel;
  if (!fs::exists(src_yaml)) return;
  fs::path urdf;
  parseRobotConfig(src_yaml, &urdf);
  const fs::path src_dir = src_yaml.parent_path();
  const fs::path urdf_rel = urdf.lexically_relative(src_dir);
  const fs::path dst_yaml = staging / rel;
  fs::create_directories(dst_yaml.parent_path());
  fs::copy_file(src_yaml, dst_yaml, fs::copy_options::overwrite_existing);
  if (!urdf_rel.empty() && *urdf_rel.begin() != "..") {
    fs::create_directories((dst_yaml.parent_path() / urdf_rel).parent_path());
    fs::copy_file(urdf, dst_yaml.parent_path() / urdf_rel, fs::copy_options::overwrite_existing);
  } else {
    throw std::invalid_argument("writeDataset: the robot config's URDF " + urdf.string() +
                                " is outside the config's folder; cannot make the dataset self-contained");
  }
}

}  // namespace

void writeDataset(const Dataset& ds, const fs::path& dir) { writeDataset(ds, dir, {}); }

void writeDataset(const Dataset& ds, const fs::path& dir, const std::vector<ExtraFile>& extra_files) {
  std::shared_ptr<const RobotModel> robot = ds.robot;
  if (!robot) robot = loadRobotForMeta(ds.meta, ds.dir.empty() ? dir : ds.dir);
  for (const auto& f : extra_files) {
    const fs::path rel = f.name;
    bool inside = !f.name.empty() && rel.is_relative();
    for (const auto& part : rel) inside = inside && part != "..";
    if (!inside) throw std::invalid_argument("writeDataset: extra file '" + f.name + "' is not a path inside the dataset folder");
  }
  // Everything goes into the staging folder, which is removed unless every file is complete.
  const fs::path target = dir;
  const std::string meta = metaYaml(ds.meta);
  StagedDirectory staged(target);
  const fs::path& st = staged.path();
  // A failure names the file at the target, not in the staging folder.
  auto writeWhole = [&](const std::string& name, std::string_view content) {
    try {
      writeFileAtomic(st / name, content);
    } catch (const InputError& e) {
      throw InputError(e.kind(), (target / name).string(), 0, 0, e.message());
    }
  };
  writeWhole("meta.yaml", meta);
  imuCsv(ds.imu, (target / "imu.csv").string(), st / "imu.csv");
  jointsCsv(ds.joints, *robot, (target / "joints.csv").string(), st / "joints.csv");
  if (ds.groundtruth) groundTruthCsv(*ds.groundtruth, (target / "groundtruth.csv").string(), st / "groundtruth.csv");
  if (ds.contacts) contactsCsv(*ds.contacts, *robot, (target / "contacts.csv").string(), st / "contacts.csv");
  if (ds.feet) feetCsv(*ds.feet, *robot, (target / "feet.csv").string(), st / "feet.csv");
  if (!ds.meta.robot_config.empty()) {
    try {
      copyRobotConfig(ds, st);
    } catch (const fs::filesystem_error& e) {
      throw InputError(ErrorKind::kIo, (target / ds.meta.robot_config).string(), 0, 0,
                       "cannot copy the robot config into the dataset: " + e.code().message());
    }
  }
  for (const auto& f : extra_files) writeWhole(f.name, f.content);
  staged.commit();
}

}  // namespace proprio::data
