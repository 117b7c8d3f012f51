// The IIT DLS layout (iit.hpp, datasets/IIT.md): readIit and writeIit.
#include "proprio/datasets/iit.hpp"

#include <algorithm>
#include <cctype>
#include <array>
#include <charconv>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <functional>
#include <numbers>
#include <sstream>
#include <string_view>

#include "io_util.hpp"
#include "proprio/core/atomic_output.hpp"
#include "proprio/core/error.hpp"
#include "proprio/core/robot_loader.hpp"
#include "proprio/datasets/csv.hpp"
#include "reader_detail.hpp"

namespace proprio::data {

namespace fs = std::filesystem;

namespace {

constexpr int kLayoutJoints = 12;
constexpr double kGravity = 9.80665;

std::string join(const std::vector<std::string>& v, const char* sep = ", ") {
  std::string s;
  for (const auto& x : v) s += (s.empty() ? "" : sep) + x;
  return s;
}

/// Layout joint k (0..11, leg-major: LF_HAA, LF_HFE, ..., RH_KFE) as `<LEG>_<JNT>`.
std::string layoutJoint(int k) { return std::string(kIitLegs[k / 3]) + "_" + kIitJoints[k % 3]; }
bool isHaa(int k) { return k % 3 == 0; }

/// The robot joint `<leg>_<jnt>_joint` of layout joint k.
std::string robotJoint(int k) {
  std::string s = layoutJoint(k) + "_joint";
  std::transform(s.begin(), s.end(), s.begin(), [](unsigned char c) { return static_cast<char>(std::tolower(c)); });
  return s;
}

/// Per layout joint, its index in the robot's joint vector; InputError(kBadRobot) unless the robot
/// has exactly HyQ's twelve joints.
std::array<int, kLayoutJoints> jointMap(const RobotModel& robot, const std::string& who) {
  std::array<int, kLayoutJoints> map{};
  std::vector<std::string> missing;
  for (int k = 0; k < kLayoutJoints; ++k) {
    map[static_cast<std::size_t>(k)] = robot.jointIndex(robotJoint(k));
    if (map[static_cast<std::size_t>(k)] < 0) missing.push_back(robotJoint(k));
  }
  if (!missing.empty() || robot.numJoints() != kLayoutJoints)
    throw InputError(ErrorKind::kBadRobot, who, 0, 0,
                     "robot '" + robot.name() + "' does not have HyQ's twelve joints <leg>_<haa|hfe|kfe>_joint (the IIT DLS layout's)" +
                         (missing.empty() ? std::string(": it has ") + std::to_string(robot.numJoints()) + " joints"
                                          : ": it lacks " + join(missing)));
  return map;
}

/// The IMU columns of the layout: IMU-1 (MEMS, gx5) B_*, IMU-2 (KVH 1775) B2_*.
struct ImuColumnNames {
  std::array<std::string, 3> gyro, acc;
};
std::string imuPrefix(const std::string& imu) { return imu == "gx5" ? "B_" : "B2_"; }
ImuColumnNames imuColumnNames(const std::string& imu) {
  const std::string p = imuPrefix(imu);
  return {{p + "Ad_A_r", p + "Ad_B_r", p + "Ad_G_r"}, {p + "Xdd_r", p + "Ydd_r", p + "Zdd_r"}};
}
bool isLayoutImu(const std::string& imu) { return imu == "kvh1775" || imu == "gx5"; }

/// Every column of the layout's sensors.csv (hyq.md's 81, in its order).
const std::vector<std::string>& layoutColumns() {
  static const std::vector<std::string> cols = [] {
    std::vector<std::string> c{"time", "real_time", "TIME_MOTOR_r"};
    for (const char* suffix : {"_q", "_qd_f", "_forceMeasured"})
      for (int k = 0; k < kLayoutJoints; ++k) c.push_back(layoutJoint(k) + suffix);
    for (const char* q : {"B_Q_0_r", "B_Q_1_r", "B_Q_2_r", "B_Q_3_r"}) c.emplace_back(q);
    for (const char* imu : {"gx5", "kvh1775"}) {
      const ImuColumnNames n = imuColumnNames(imu);
      c.insert(c.end(), n.gyro.begin(), n.gyro.end());
      c.insert(c.end(), n.acc.begin(), n.acc.end());
    }
    for (const char* suffix : {"_rel_enc", "_abs_enc"})
      for (int k = 0; k < kLayoutJoints; ++k) c.push_back(layoutJoint(k) + suffix);
    c.emplace_back("imu_time_stamp1");
    c.emplace_back("imu_time_stamp2");
    return c;
  }();
  return cols;
}

bool parsesAsNumber(std::string_view s) {
  double v = 0.0;
  const auto r = std::from_chars(s.data(), s.data() + s.size(), v);
  return r.ec == std::errc() && r.ptr == s.data() + s.size() && !s.empty();
}

/// The first line of a file (without a UTF-8 byte-order mark and the line end); kIo when unreadable.
std::string firstLine(const fs::path& path, std::string* bom = nullptr) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw InputError(ErrorKind::kIo, path.string(), 0, 0, "cannot open for reading");
  std::string line;
  std::getline(in, line);
  if (line.rfind("\xEF\xBB\xBF", 0) == 0) {
    line.erase(0, 3);
    if (bom != nullptr) *bom = "\xEF\xBB\xBF";
  }
  if (!line.empty() && line.back() == '\r') line.pop_back();
  return line;
}

std::string slurp(const fs::path& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw InputError(ErrorKind::kIo, path.string(), 0, 0, "cannot open for reading");
  std::ostringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

Mat3 rotX(double a) {
  const double c = std::cos(a), s = std::sin(a);
  Mat3 R;
  R << 1, 0, 0, 0, c, -s, 0, s, c;
  return R;
}
Mat3 rotY(double a) {
  const double c = std::cos(a), s = std::sin(a);
  Mat3 R;
  R << c, 0, s, 0, 1, 0, -s, 0, c;
  return R;
}
Mat3 rotZ(double a) {
  const double c = std::cos(a), s = std::sin(a);
  Mat3 R;
  R << c, -s, 0, s, c, 0, 0, 0, 1;
  return R;
}
/// Rx(+90°), exactly: the Vicon frame (y up) in proprio's world (z up).
Mat3 worldFromVicon() {
  Mat3 R;
  R << 1, 0, 0, 0, 0, -1, 0, 1, 0;
  return R;
}

constexpr double kDeg = std::numbers::pi / 180.0;

/// The shipped robot `name`, or InputError(kBadOption) listing the shipped robots.
std::shared_ptr<const RobotModel> shippedRobot(const std::string& name) {
  const auto names = shippedRobotNames();
  if (std::find(names.begin(), names.end(), name) == names.end())
    throw InputError(ErrorKind::kBadOption, "--robot", 0, 0, "'" + name + "' is not a shipped robot (" + join(names) + ")");
  return std::make_shared<const RobotModel>(loadShippedRobot(name));
}

/// vicon.csv (no header, six numbers per row) parsed as a CSV file with a header of our own;
/// errors report the file's own lines and columns.
CsvFile readViconCsv(const fs::path& path) {
  std::string bom;
  const std::string first = firstLine(path, &bom);
  std::string text = slurp(path);
  const std::string display = path.string();
  if (text.empty()) throw InputError(ErrorKind::kEmptyFile, display, 1, 1, "empty file: expected rows of six numbers (no header)");
  text.erase(0, bom.size());
  const std::string header = "rot_y_deg,rot_x_deg,rot_z_deg,x_mm,y_mm,z_mm\n";
  try {
    CsvFile csv = CsvFile::fromString(header + text, display);
    csv.parseRows(-1);
    return csv;
  } catch (const InputError& e) {
    if (e.line() < 2) throw;
    const int line = e.line() - 1;
    const int column = e.column() + (line == 1 ? static_cast<int>(bom.size()) : 0);
    std::string message = e.message();
    if (line == 1 && !first.empty() && !parsesAsNumber(first.substr(0, first.find(','))))
      message += " (vicon.csv has no header: every line is six numbers, Euler angles yxz [deg] then x, y, z [mm])";
    throw InputError(e.kind(), display, line, column, message);
  }
}

/// InputError at joints.csv unless the IMU and the joints have the same time stamps.
void requireSameTimes(const Dataset& ds, const char* layout_file) {
  const ImuStream& imu = ds.imu;
  const JointStream& joints = ds.joints;
  const fs::path joints_file = ds.dir / "joints.csv";
  if (imu.size() == 0) throw InputError(ErrorKind::kEmptyFile, (ds.dir / "imu.csv").string(), 0, 0, "no IMU samples");
  for (std::size_t k = 0; k < std::max(imu.size(), joints.size()); ++k) {
    if (k >= imu.size() || k >= joints.size() || imu.t[k] != joints.t[k]) {
      auto at = [k](const std::vector<double>& t) {
        if (k >= t.size()) return std::string("no row");
        char b[40];
        std::snprintf(b, sizeof b, "t = %.9g s", t[k]);
        return std::string(b);
      };
      const std::string what = "row " + std::to_string(k + 1) + ": imu.csv has " + at(imu.t) + ", joints.csv " + at(joints.t);
      const bool in_joints = k < joints.size();
      throw InputError(ErrorKind::kBadValue, joints_file.string(), in_joints ? static_cast<int>(k) + 2 : 0, in_joints ? 1 : 0,
                       what + ": " + layout_file + " has one time column, so the IMU and the joints must be sampled at the same "
                                                   "time stamps (resample the log first)");
    }
  }
}

}  // namespace

void IitImportOptions::validate() const {
  if (!isLayoutImu(imu))
    throw InputError(ErrorKind::kBadOption, "--imu", 0, 0, "'" + imu + "': expected kvh1775 (IMU-2, columns B2_*) or gx5 (IMU-1, columns B_*)");
  if (terrain != "rigid" && terrain != "soft" && terrain != "mixed")
    throw InputError(ErrorKind::kBadOption, "--terrain", 0, 0, "'" + terrain + "': expected rigid, soft or mixed");
  if (!std::isfinite(vicon_rate_hz) || vicon_rate_hz <= 0.0)
    throw InputError(ErrorKind::kBadOption, "--vicon-rate", 0, 0, "expected a finite rate > 0 [Hz]");
  if (!std::isfinite(vicon_offset_s)) throw InputError(ErrorKind::kBadOption, "--vicon-offset", 0, 0, "expected a finite time [s]");
}

void IitExportOptions::validate() const {
  if (!std::isfinite(vicon_rate_hz) || vicon_rate_hz <= 0.0)
    throw InputError(ErrorKind::kBadOption, "--vicon-rate", 0, 0, "expected a finite rate > 0 [Hz]");
}

void iitViconPose(const double row[6], Vec3& p_w_b, Quat& q_w_b) {
  const Mat3 W = worldFromVicon();
  const Mat3 M = rotY(row[0] * kDeg) * rotX(row[1] * kDeg) * rotZ(row[2] * kDeg);
  q_w_b = quaternionFromRotation(W * M * W.transpose());
  p_w_b = Vec3(row[3], -row[5], row[4]) / 1000.0;
}

void iitViconRow(const Vec3& p_w_b, const Quat& q_w_b, double row[6]) {
  const Mat3 W = worldFromVicon();
  const Mat3 M = W.transpose() * rotationFromQuaternion(q_w_b) * W;  // = Ry(a) Rx(b) Rz(c)
  const double cb = std::hypot(M(1, 0), M(1, 1));
  const double b = std::atan2(-M(1, 2), cb);
  double a = 0.0, c = 0.0;
  if (cb > 1e-12) {
    a = std::atan2(M(0, 2), M(2, 2));
    c = std::atan2(M(1, 0), M(1, 1));
  } else {  // b = ±90°: only a ± c is defined; take a = 0, M = Rx(b) Rz(c)
    c = std::atan2(-M(0, 1), M(0, 0));
  }
  row[0] = a / kDeg;
  row[1] = b / kDeg;
  row[2] = c / kDeg;
  row[3] = 1000.0 * p_w_b.x();
  row[4] = 1000.0 * p_w_b.z();
  row[5] = -1000.0 * p_w_b.y();
}

Dataset readIit(const fs::path& dir, const IitImportOptions& o) {
  o.validate();
  const std::shared_ptr<const RobotModel> robot = shippedRobot(o.robot);
  const std::array<int, kLayoutJoints> jmap = jointMap(*robot, "--robot");
  const ImuMount* mount = robot->imu(o.imu);
  if (mount == nullptr)
    throw InputError(ErrorKind::kBadRobot, "--robot", 0, 0, "robot '" + robot->name() + "' has no IMU '" + o.imu + "'");
  if (!fs::is_directory(dir))
    throw InputError(ErrorKind::kIo, dir.string(), 0, 0, "not a folder (a DLS sequence folder holds sensors.csv and optionally vicon.csv)");
  const fs::path sensors_path = dir / "sensors.csv";
  if (!fs::is_regular_file(sensors_path))
    throw InputError(ErrorKind::kIo, sensors_path.string(), 0, 0, "no such file (a DLS sequence folder holds sensors.csv and optionally vicon.csv)");

  // proprio reads sensors.csv by its column names: a file without a header is refused.
  {
    const std::string first = firstLine(sensors_path);
    if (!first.empty() && parsesAsNumber(first.substr(0, first.find(','))))
      throw InputError(ErrorKind::kMissingColumn, sensors_path.string(), 1, 1,
                       "the first line is numbers, not a header: proprio reads sensors.csv by its column names "
                       "(time, <LEG>_<JNT>_q, ...; datasets/IIT.md), so that the leg and IMU order cannot be mistaken");
  }
  CsvFile csv = CsvFile::open(sensors_path);

  // Header: what is used, what the layout has besides, and the torques.
  detail::HeaderSchema schema(csv);
  const int t_col = schema.require("time");
  std::array<int, kLayoutJoints> q_col{}, qd_col{}, tau_col{};
  std::vector<std::string> tau_source(kLayoutJoints);
  std::vector<std::string> no_torque;
  for (int k = 0; k < kLayoutJoints; ++k) {
    const auto i = static_cast<std::size_t>(k);
    const std::string j = layoutJoint(k);
    q_col[i] = schema.require(j + "_q");
    qd_col[i] = schema.require(j + "_qd_f");
    const int fm = schema.optional(j + "_forceMeasured");
    const int tau = schema.optional(j + "_tau");
    tau_col[i] = tau >= 0 ? tau : (isHaa(k) ? fm : -1);
    tau_source[i] = tau >= 0 ? j + "_tau" : j + "_forceMeasured";
    if (tau_col[i] < 0) no_torque.push_back(isHaa(k) ? j + "_forceMeasured or " + j + "_tau" : j + "_tau");
  }
  const ImuColumnNames imu_names = imuColumnNames(o.imu);
  const std::array<int, 3> gyro_col = schema.requireBlock(imu_names.gyro);
  const std::array<int, 3> acc_col = schema.requireBlock(imu_names.acc);
  for (const auto& c : layoutColumns()) schema.optional(c);
  schema.check("a column of the DLS sensors.csv (datasets/IIT.md) or <LEG>_<JNT>_tau");
  if (!no_torque.empty())
    throw csv.missingColumn(
        "no joint torque for " + join(no_torque) +
        ": the layout's HFE/KFE _forceMeasured is the hydraulic cylinder force [N], not a torque (its lever arm depends on "
        "the joint angle and is not known to proprio), so the torques [N m] must come as <LEG>_<JNT>_tau columns. Without "
        "torques proprio needs foot forces or contact flags (contact.source foot_force or given), which this layout does not "
        "have either; nothing was written");

  // Rows: straight into the streams; the columns not used go to a scratch value each.
  const std::size_t n = csv.countLines();
  Dataset ds;
  ds.robot = robot;
  const auto nj = static_cast<std::size_t>(robot->numJoints());
  ImuStream& imu = ds.imu;
  JointStream& joints = ds.joints;
  imu.t.resize(n);
  imu.gyro.resize(n);
  imu.acc.resize(n);
  joints.q.resize(static_cast<Eigen::Index>(nj), static_cast<Eigen::Index>(n));
  joints.qd.resize(static_cast<Eigen::Index>(nj), static_cast<Eigen::Index>(n));
  joints.tau.resize(static_cast<Eigen::Index>(nj), static_cast<Eigen::Index>(n));
  std::vector<double> scratch(static_cast<std::size_t>(csv.numColumns()), 0.0);
  std::vector<CsvFile::ColumnSink> sinks(static_cast<std::size_t>(csv.numColumns()));
  for (std::size_t c = 0; c < sinks.size(); ++c) sinks[c] = {&scratch[c], 0};
  sinks[static_cast<std::size_t>(t_col)] = {imu.t.data(), 1};
  for (int k = 0; k < kLayoutJoints; ++k) {
    const auto i = static_cast<std::size_t>(k);
    const auto row = static_cast<std::size_t>(jmap[i]);
    sinks[static_cast<std::size_t>(q_col[i])] = {joints.q.data() + row, nj};
    sinks[static_cast<std::size_t>(qd_col[i])] = {joints.qd.data() + row, nj};
    sinks[static_cast<std::size_t>(tau_col[i])] = {joints.tau.data() + row, nj};
  }
  for (std::size_t a = 0; a < 3; ++a) {
    sinks[static_cast<std::size_t>(gyro_col[a])] = {detail::vec3Data(imu.gyro.data()) + a, 3};
    sinks[static_cast<std::size_t>(acc_col[a])] = {detail::vec3Data(imu.acc.data()) + a, 3};
  }
  csv.parseRowsInto(t_col, sinks, 1);
  detail::checkTimeUnit(imu.t.data(), n, csv, t_col);
  joints.t = imu.t;

  // The accelerometer must read gravity on average (units, columns).
  Vec3 mean = Vec3::Zero();
  for (const Vec3& a : imu.acc) mean += a;
  mean /= static_cast<double>(n);
  if (!(std::abs(mean.norm() - kGravity) <= 0.2 * kGravity)) {
    char buf[160];
    std::snprintf(buf, sizeof buf, "the accelerometer %s,%s,%s averages to |a| = %.4g m/s^2 over the log, not about %.4g",
                  imu_names.acc[0].c_str(), imu_names.acc[1].c_str(), imu_names.acc[2].c_str(), mean.norm(), kGravity);
    throw csv.headerError(ErrorKind::kBadValue, acc_col[0],
                          std::string(buf) + ": expected the specific force in m/s^2 of a robot on the ground (a unit in g, "
                                             "the wrong columns or a log in free fall?)");
  }

  // Ground truth from vicon.csv, on the time grid its rate and offset give.
  const fs::path vicon_path = dir / "vicon.csv";
  const bool have_vicon = fs::exists(vicon_path);
  if (have_vicon) {
    const CsvFile vicon = readViconCsv(vicon_path);
    GroundTruthStream gt;
    const std::size_t m = vicon.rows();
    gt.t.resize(m);
    gt.p_w_b.resize(m);
    gt.q_w_b.resize(m);
    const double t0 = imu.t.front() + o.vicon_offset_s;
    for (std::size_t k = 0; k < m; ++k) {
      gt.t[k] = t0 + static_cast<double>(k) / o.vicon_rate_hz;
      double row[6];
      for (int c = 0; c < 6; ++c) row[c] = vicon.value(k, c);
      iitViconPose(row, gt.p_w_b[k], gt.q_w_b[k]);
    }
    ds.groundtruth = std::move(gt);
  }

  DatasetMeta& meta = ds.meta;
  meta.robot = o.robot;
  meta.imu_name = mount->name;
  meta.p_b_imu = mount->p_b_imu;
  meta.R_b_imu = mount->R_b_imu;
  meta.q_b_imu_as_read = quaternionFromRotation(mount->R_b_imu);
  meta.terrain = o.terrain;
  meta.description = "imported from the IIT DLS layout (" + sensors_path.string() + ")";
  bool haa_fm = false, tau_ext = false;
  for (int k = 0; k < kLayoutJoints; ++k)
    (tau_source[static_cast<std::size_t>(k)].ends_with("_tau") ? tau_ext : haa_fm) = true;
  std::string torque = haa_fm && tau_ext ? "HAA: <LEG>_HAA_forceMeasured [N m] where no _tau; <LEG>_<JNT>_tau [N m] otherwise"
                                         : "<LEG>_<JNT>_tau [N m]";
  meta.source = {{"generator", "proprio import iit"},
                 {"sensors", sensors_path.string()},
                 {"imu", o.imu + " (sensors.csv " + imuPrefix(o.imu) + "Ad_*_r gyro, " + imuPrefix(o.imu) + "*dd_r accelerometer)"},
                 {"torque", torque}};
  if (have_vicon) {
    auto num = [](double v) {
      std::string s;
      appendShortest(s, v);
      return s;
    };
    const std::string rule = vicon_path.string() + ": row k at t = " + num(imu.t.front()) + " + " + num(o.vicon_offset_s) + " + k / " +
                             num(o.vicon_rate_hz) + " Hz (no time column); Euler yxz [deg], mm, y up";
    meta.source.emplace_back("groundtruth", rule);
  } else {
    meta.source.emplace_back("groundtruth", "none (no vicon.csv)");
  }
  return ds;
}

std::vector<std::string> writeIit(const Dataset& ds, const fs::path& dir, const IitExportOptions& o) {
  o.validate();
  const fs::path meta_file = ds.dir / "meta.yaml";
  const std::shared_ptr<const RobotModel> robot = ds.robot ? ds.robot : loadRobotForMeta(ds.meta, ds.dir);
  const std::array<int, kLayoutJoints> jmap = jointMap(*robot, meta_file.string());

  // The IMU: one of the log's two, at its mount.
  const std::string& imu_name = ds.meta.imu_name;
  if (!isLayoutImu(imu_name))
    throw InputError(ErrorKind::kBadValue, meta_file.string(), 0, 0,
                     "imu.name '" + imu_name + "' is neither of the DLS log's IMUs (kvh1775: columns B2_*, gx5: columns B_*)");
  const ImuMount* mount = robot->imu(imu_name);
  if (mount == nullptr || (mount->R_b_imu - ds.meta.R_b_imu).norm() > 1e-9 || (mount->p_b_imu - ds.meta.p_b_imu).norm() > 1e-9)
    throw InputError(ErrorKind::kBadValue, meta_file.string(), 0, 0,
                     "the IMU '" + imu_name + "' is not at the robot's " + imu_name +
                         " mount (imu.position, imu.rotation_wxyz): the IIT tools assume the physical mount, and moving IMU "
                         "readings to another point is not exact");

  // One time column for the IMU and the joints.
  requireSameTimes(ds, "sensors.csv");
  const ImuStream& imu = ds.imu;
  const JointStream& joints = ds.joints;
  // Ground truth on the grid vicon.csv implies.
  const std::optional<GroundTruthStream>& gt = ds.groundtruth;
  if (gt) {
    for (std::size_t k = 0; k < gt->size(); ++k) {
      const double expected = imu.t.front() + static_cast<double>(k) / o.vicon_rate_hz;
      if (!(std::abs(gt->t[k] - expected) <= 1e-6)) {
        char buf[200];
        std::snprintf(buf, sizeof buf, "t = %.9g s, expected %.9g s (the first sensor time + %zu / %g Hz)", gt->t[k], expected, k,
                      o.vicon_rate_hz);
        throw InputError(ErrorKind::kBadValue, (ds.dir / "groundtruth.csv").string(), static_cast<int>(k) + 2, 1,
                         std::string(buf) + ": vicon.csv has no time column, so the ground truth must be sampled at --vicon-rate from "
                                            "the first sensor sample on, without gaps");
      }
    }
  }

  std::vector<std::string> notes;
  const ImuColumnNames imu_cols = imuColumnNames(imu_name);
  std::vector<std::string> header{"time"};
  for (const char* suffix : {"_q", "_qd_f"})
    for (int k = 0; k < kLayoutJoints; ++k) header.push_back(layoutJoint(k) + suffix);
  for (int k = 0; k < kLayoutJoints; k += 3) header.push_back(layoutJoint(k) + "_forceMeasured");
  header.insert(header.end(), imu_cols.gyro.begin(), imu_cols.gyro.end());
  header.insert(header.end(), imu_cols.acc.begin(), imu_cols.acc.end());
  for (int k = 0; k < kLayoutJoints; ++k)
    if (!isHaa(k)) header.push_back(layoutJoint(k) + "_tau");

  if (fs::exists(dir) && !fs::is_directory(dir))
    throw InputError(ErrorKind::kIo, dir.string(), 0, 0, "exists and is not a folder: proprio export iit writes a folder");
  StagedDirectory staged(dir);
  {
    CsvWriter w((dir / "sensors.csv").string(), imu.size() * 400);
    w.header(header);
    for (std::size_t r = 0; r < imu.size(); ++r) {
      const auto c = static_cast<Eigen::Index>(r);
      w.field(imu.t[r]);
      for (int k = 0; k < kLayoutJoints; ++k) w.field(joints.q(jmap[static_cast<std::size_t>(k)], c));
      for (int k = 0; k < kLayoutJoints; ++k) w.field(joints.qd(jmap[static_cast<std::size_t>(k)], c));
      for (int k = 0; k < kLayoutJoints; k += 3) w.field(joints.tau(jmap[static_cast<std::size_t>(k)], c));
      for (int a = 0; a < 3; ++a) w.field(imu.gyro[r][a]);
      for (int a = 0; a < 3; ++a) w.field(imu.acc[r][a]);
      for (int k = 0; k < kLayoutJoints; ++k)
        if (!isHaa(k)) w.field(joints.tau(jmap[static_cast<std::size_t>(k)], c));
      w.endRow();
    }
    detail::AtomicFileWriter f(staged.path() / "sensors.csv", dir / "sensors.csv");
    f.commit(w);
  }
  if (gt) {
    CsvWriter w((dir / "vicon.csv").string(), gt->size() * 120);
    for (std::size_t k = 0; k < gt->size(); ++k) {
      double row[6];
      iitViconRow(gt->p_w_b[k], gt->q_w_b[k], row);
      for (double v : row) w.field(v);
      w.endRow();
    }
    detail::AtomicFileWriter f(staged.path() / "vicon.csv", dir / "vicon.csv");
    f.commit(w);
    if (gt->hasVelocity()) notes.push_back("groundtruth.csv velocity not exported (vicon.csv has the pose only)");
  } else {
    notes.push_back("no groundtruth.csv: no vicon.csv");
  }
  staged.commit();
  notes.push_back("HFE/KFE torques written as <LEG>_<JNT>_tau [N m] (proprio's columns), not as _forceMeasured (the cylinder "
                  "force [N], whose lever arm proprio does not know)");
  notes.push_back("not written (proprio has no such data): real_time, TIME_MOTOR_r, the other IMU, the IMU-1 quaternion B_Q_*, "
                  "the encoder counts _rel_enc/_abs_enc, imu_time_stamp1/2");
  if (ds.contacts) notes.push_back("contacts.csv not exported: the DLS layout has no contact columns");
  return notes;
}

// --- the benchmark layout (iit-DLSLab/state_estimation_benchmark) -----------------------------

namespace {

constexpr int kBenchSensorCols = 35;
constexpr int kBenchGtCols = 11;

/// The benchmark's sensor_data.csv columns (the names of proprio's header line; their reader
/// reads by position).
const std::vector<std::string>& benchSensorColumns() {
  static const std::vector<std::string> cols = [] {
    std::vector<std::string> c{"timestamp", "imu_wx", "imu_wy", "imu_wz", "imu_ax", "imu_ay", "imu_az"};
    for (const char* pre : {"q_", "dq_"})
      for (int k = 0; k < kLayoutJoints; ++k) c.push_back(pre + layoutJoint(k));
    for (const char* leg : kIitLegs) c.push_back(std::string("contact_") + leg);
    return c;
  }();
  return cols;
}
const std::vector<std::string>& benchGtColumns() {
  static const std::vector<std::string> cols{"timestamp", "px", "py", "pz", "qx", "qy", "qz", "qw", "vx", "vy", "vz"};
  return cols;
}

/// A benchmark CSV file (optional header line, `columns.size()` numbers per row) parsed with
/// proprio's CSV rules and `timestamp` strictly increasing; errors at the file's own lines and
/// columns. *had_header tells whether line 1 was a header (skipped, as their reader does).
CsvFile readBenchCsv(const fs::path& path, const std::vector<std::string>& columns, bool* had_header) {
  std::string bom;
  const std::string first = firstLine(path, &bom);
  std::string text = slurp(path);
  const std::string display = path.string();
  if (text.empty()) throw InputError(ErrorKind::kEmptyFile, display, 1, 1, "empty file: expected rows of " + std::to_string(columns.size()) + " numbers");
  text.erase(0, bom.size());
  // A header: a first line with a field that is not a number (their reader: a line with letters).
  bool header = false;
  int nfields = 1;
  {
    std::size_t b = 0;
    for (;;) {
      const std::size_t e = first.find(',', b);
      std::string_view f(first.data() + b, (e == std::string::npos ? first.size() : e) - b);
      while (!f.empty() && (f.front() == ' ' || f.front() == '\t')) f.remove_prefix(1);
      while (!f.empty() && (f.back() == ' ' || f.back() == '\t')) f.remove_suffix(1);
      if (!parsesAsNumber(f)) header = true;
      if (e == std::string::npos) break;
      ++nfields;
      b = e + 1;
    }
  }
  *had_header = header;
  std::string names;
  for (const auto& c : columns) names += (names.empty() ? "" : ",") + c;
  if (header) {
    if (nfields != static_cast<int>(columns.size()))
      throw InputError(ErrorKind::kFieldCount, display, 1, 1,
                       "the header line has " + std::to_string(nfields) + " fields, expected " + std::to_string(columns.size()) + " (" +
                           names + ")");
    const std::size_t nl = text.find('\n');
    text = names + (nl == std::string::npos ? std::string("\n") : text.substr(nl));
    CsvFile csv = CsvFile::fromString(std::move(text), display);
    csv.parseRows(0);
    return csv;
  }
  try {
    CsvFile csv = CsvFile::fromString(names + "\n" + text, display);
    csv.parseRows(0);
    return csv;
  } catch (const InputError& e) {
    if (e.line() < 2) throw;
    const int line = e.line() - 1;
    const int column = e.column() + (line == 1 ? static_cast<int>(bom.size()) : 0);
    throw InputError(e.kind(), display, line, column, e.message());
  }
}

/// The 1-based byte column of field `field` (0-based) on 1-based line `line` of `path`.
int fieldColumn(const fs::path& path, int line, int field) {
  std::ifstream in(path, std::ios::binary);
  std::string l;
  for (int i = 0; i < line && std::getline(in, l); ++i) {
  }
  int col = 1 + (line == 1 && l.rfind("\xEF\xBB\xBF", 0) == 0 ? 3 : 0);
  for (std::size_t i = static_cast<std::size_t>(col - 1); i < l.size() && field > 0; ++i, ++col)
    if (l[i] == ',') --field;
  return field == 0 ? col : 1;
}

/// The robot leg holding joint index j.
int legOfJoint(const RobotModel& robot, int j) {
  for (int l = 0; l < robot.numLegs(); ++l)
    if (j >= robot.leg(l).first_joint && j < robot.leg(l).first_joint + robot.leg(l).dof) return l;
  return -1;
}

/// Per layout leg (LF, RF, LH, RH), the robot leg of its HAA joint.
std::array<int, 4> legMap(const RobotModel& robot, const std::array<int, kLayoutJoints>& jmap, const std::string& who) {
  std::array<int, 4> legs{};
  for (int l = 0; l < 4; ++l) {
    legs[static_cast<std::size_t>(l)] = legOfJoint(robot, jmap[static_cast<std::size_t>(3 * l)]);
    if (legs[static_cast<std::size_t>(l)] < 0)
      throw InputError(ErrorKind::kBadRobot, who, 0, 0, "robot '" + robot.name() + "': joint " + robotJoint(3 * l) + " is on no leg");
  }
  return legs;
}


}  // namespace

IitLayout detectIitLayout(const fs::path& dir) {
  if (!fs::is_directory(dir))
    throw InputError(ErrorKind::kIo, dir.string(), 0, 0,
                     "not a folder (an IIT folder holds sensor_data.csv (the benchmark layout) or sensors.csv (the DLS layout))");
  const bool bench = fs::exists(dir / "sensor_data.csv"), dls = fs::exists(dir / "sensors.csv");
  if (bench && dls)
    throw InputError(ErrorKind::kIo, dir.string(), 0, 0,
                     "holds both sensor_data.csv (the benchmark layout) and sensors.csv (the DLS layout): which one to import is ambiguous");
  if (bench) return IitLayout::kBenchmark;
  if (dls) return IitLayout::kDls;
  throw InputError(ErrorKind::kIo, (dir / "sensors.csv").string(), 0, 0,
                   "no such file (an IIT folder holds sensor_data.csv (the benchmark layout) or sensors.csv and optionally vicon.csv "
                   "(the DLS layout))");
}

void IitBenchmarkImportOptions::validate() const {
  if (terrain != "rigid" && terrain != "soft" && terrain != "mixed")
    throw InputError(ErrorKind::kBadOption, "--terrain", 0, 0, "'" + terrain + "': expected rigid, soft or mixed");
  if (gt_velocity != "none" && gt_velocity != "world" && gt_velocity != "body")
    throw InputError(ErrorKind::kBadOption, "--gt-velocity", 0, 0, "'" + gt_velocity + "': expected none, world or body");
}

Dataset readIitBenchmark(const fs::path& dir, const IitBenchmarkImportOptions& o) {
  o.validate();
  const std::shared_ptr<const RobotModel> robot = shippedRobot(o.robot);
  const std::array<int, kLayoutJoints> jmap = jointMap(*robot, "--robot");
  const std::array<int, 4> lmap = legMap(*robot, jmap, "--robot");
  const ImuMount* mount = nullptr;
  if (!o.imu.empty()) {
    mount = robot->imu(o.imu);
    if (mount == nullptr)
      throw InputError(ErrorKind::kBadRobot, "--imu", 0, 0, "robot '" + robot->name() + "' has no IMU '" + o.imu + "'");
  }
  if (!fs::is_directory(dir)) throw InputError(ErrorKind::kIo, dir.string(), 0, 0, "not a folder (a benchmark folder holds sensor_data.csv)");
  const fs::path sensors_path = dir / "sensor_data.csv";
  if (!fs::is_regular_file(sensors_path)) throw InputError(ErrorKind::kIo, sensors_path.string(), 0, 0, "no such file");

  bool sensors_header = false;
  const CsvFile csv = readBenchCsv(sensors_path, benchSensorColumns(), &sensors_header);
  const std::size_t n = csv.rows();
  if (n == 0) throw InputError(ErrorKind::kEmptyFile, sensors_path.string(), 1, 1, "no data rows");
  Dataset ds;
  ds.robot = robot;
  const auto nj = static_cast<Eigen::Index>(robot->numJoints());
  const auto nn = static_cast<Eigen::Index>(n);
  ImuStream& imu = ds.imu;
  JointStream& joints = ds.joints;
  imu.t.resize(n);
  imu.gyro.resize(n);
  imu.acc.resize(n);
  joints.q = Eigen::MatrixXd::Zero(nj, nn);
  joints.qd = Eigen::MatrixXd::Zero(nj, nn);
  joints.tau = Eigen::MatrixXd::Zero(nj, nn);
  joints.has_tau = false;
  FeetStream feet;
  feet.has_contact = true;
  feet.contact = Eigen::MatrixXd::Zero(robot->numLegs(), nn);
  for (std::size_t r = 0; r < n; ++r) {
    const auto c = static_cast<Eigen::Index>(r);
    imu.t[r] = csv.value(r, 0);
    imu.gyro[r] = Vec3(csv.value(r, 1), csv.value(r, 2), csv.value(r, 3));
    imu.acc[r] = Vec3(csv.value(r, 4), csv.value(r, 5), csv.value(r, 6));
    for (int k = 0; k < kLayoutJoints; ++k) {
      const int j = jmap[static_cast<std::size_t>(k)];
      joints.q(j, c) = csv.value(r, 7 + k);
      joints.qd(j, c) = csv.value(r, 19 + k);
    }
    for (int l = 0; l < 4; ++l) feet.contact(lmap[static_cast<std::size_t>(l)], c) = csv.value(r, 31 + l) > 0.5 ? 1.0 : 0.0;
  }
  {
    // The unit check names the file's own line: the parsed text has a header line either way.
    const int shift = sensors_header ? 0 : 1;
    try {
      detail::checkTimeUnit(imu.t.data(), n, csv, 0);
    } catch (const InputError& e) {
      throw InputError(e.kind(), e.file(), e.line() - shift, e.column(), e.message());
    }
  }
  joints.t = imu.t;
  feet.t = imu.t;
  ds.feet = std::move(feet);

  const fs::path gt_path = dir / "groundtruth.csv";
  const bool have_gt = fs::exists(gt_path);
  bool gt_header = false;
  if (have_gt) {
    const CsvFile g = readBenchCsv(gt_path, benchGtColumns(), &gt_header);
    const int shift = gt_header ? 0 : 1;
    const std::size_t m = g.rows();
    GroundTruthStream gt;
    gt.t.resize(m);
    gt.p_w_b.resize(m);
    gt.q_w_b.resize(m);
    if (o.gt_velocity != "none") gt.v_w_b.resize(m);
    for (std::size_t k = 0; k < m; ++k) {
      gt.t[k] = g.value(k, 0);
      gt.p_w_b[k] = Vec3(g.value(k, 1), g.value(k, 2), g.value(k, 3));
      Quat q(g.value(k, 7), g.value(k, 4), g.value(k, 5), g.value(k, 6));  // w, x, y, z
      const double norm = q.norm();
      if (!(std::abs(norm - 1.0) <= 1e-3)) {
        const int line = g.lineOfRow(k) - shift;
        char buf[120];
        std::snprintf(buf, sizeof buf, "the quaternion qx, qy, qz, qw has norm %.6g, expected 1 (within 1e-3)", norm);
        throw InputError(ErrorKind::kBadValue, gt_path.string(), line, fieldColumn(gt_path, line, 4), buf);
      }
      q.normalize();
      gt.q_w_b[k] = q;
      if (o.gt_velocity != "none") {
        const Vec3 v(g.value(k, 8), g.value(k, 9), g.value(k, 10));
        gt.v_w_b[k] = o.gt_velocity == "world" ? v : Vec3(rotationFromQuaternion(q) * v);
      }
    }
    if (m > 0) {
      try {
        detail::checkTimeUnit(gt.t.data(), m, g, 0);
      } catch (const InputError& e) {
        throw InputError(e.kind(), e.file(), e.line() - shift, e.column(), e.message());
      }
    }
    ds.groundtruth = std::move(gt);
  }

  DatasetMeta& meta = ds.meta;
  meta.robot = o.robot;
  if (mount != nullptr) {
    meta.imu_name = mount->name;
    meta.p_b_imu = mount->p_b_imu;
    meta.R_b_imu = mount->R_b_imu;
    meta.q_b_imu_as_read = quaternionFromRotation(mount->R_b_imu);
  } else {
    meta.imu_name = "base";
  }
  meta.terrain = o.terrain;
  meta.description = "imported from the IIT state-estimation benchmark layout (" + sensors_path.string() + ")";
  meta.source = {{"generator", "proprio import iit"},
                 {"layout", "IIT DLS state-estimation benchmark (sensor_data.csv, groundtruth.csv)"},
                 {"sensors", sensors_path.string() + (sensors_header ? " (header line skipped)" : " (no header line)")},
                 {"imu", mount != nullptr ? "at the robot's " + mount->name + " mount (--imu)"
                                          : std::string("assumed in the base frame (identity rotation, zero offset; --imu NAME for a robot's mount)")},
                 {"torque", "none (the layout has no torques; joints.csv without .tau)"},
                 {"contact", "feet.csv <leg>.contact from the layout's contact flags (a value > 0.5 is contact)"}};
  if (have_gt)
    meta.source.emplace_back("groundtruth", gt_path.string() + ": pose; velocity " +
                                                (o.gt_velocity == "none" ? std::string("not imported (its frame is not documented; --gt-velocity world|body)")
                                                                         : "taken as in the " + o.gt_velocity + " frame (--gt-velocity)"));
  else
    meta.source.emplace_back("groundtruth", "none (no groundtruth.csv)");
  return ds;
}

std::vector<std::string> writeIitBenchmark(const Dataset& ds, const fs::path& dir) {
  const fs::path meta_file = ds.dir / "meta.yaml";
  const std::shared_ptr<const RobotModel> robot = ds.robot ? ds.robot : loadRobotForMeta(ds.meta, ds.dir);
  const std::array<int, kLayoutJoints> jmap = jointMap(*robot, meta_file.string());
  const std::array<int, 4> lmap = legMap(*robot, jmap, meta_file.string());
  requireSameTimes(ds, "sensor_data.csv");
  const ImuStream& imu = ds.imu;
  const JointStream& joints = ds.joints;
  std::vector<std::string> notes;

  // Contact flags per IMU row: feet.csv's .contact, else contacts.csv (truth); the latest row at
  // or before the row's time.
  const std::vector<double>* ct = nullptr;
  std::function<double(int, std::size_t)> flag;
  fs::path contact_file;
  if (ds.feet && ds.feet->has_contact) {
    ct = &ds.feet->t;
    flag = [&ds](int leg, std::size_t k) { return ds.feet->contact(leg, static_cast<Eigen::Index>(k)); };
    contact_file = ds.dir / "feet.csv";
    notes.push_back("contact flags from feet.csv <leg>.contact");
  } else if (ds.contacts) {
    ct = &ds.contacts->t;
    flag = [&ds](int leg, std::size_t k) { return static_cast<double>(ds.contacts->contact(leg, static_cast<Eigen::Index>(k))); };
    contact_file = ds.dir / "contacts.csv";
    notes.push_back("contact flags from contacts.csv (the true contacts: the dataset has no feet.csv <leg>.contact)");
  } else {
    throw InputError(ErrorKind::kIo, (ds.dir / "feet.csv").string(), 0, 0,
                     "no contact flags: the benchmark's sensor_data.csv needs one per leg and row, from feet.csv <leg>.contact or "
                     "contacts.csv, and the dataset has neither");
  }
  if (ct->empty() || (*ct)[0] > imu.t.front())
    throw InputError(ErrorKind::kBadValue, contact_file.string(), ct->empty() ? 0 : 2, ct->empty() ? 0 : 1,
                     "no contact flag at or before the first IMU time: every row of sensor_data.csv needs one");

  if (fs::exists(dir) && !fs::is_directory(dir))
    throw InputError(ErrorKind::kIo, dir.string(), 0, 0, "exists and is not a folder: proprio export iit writes a folder");
  StagedDirectory staged(dir);
  {
    CsvWriter w((dir / "sensor_data.csv").string(), imu.size() * 420);
    w.header(benchSensorColumns());
    std::size_t k = 0;
    for (std::size_t r = 0; r < imu.size(); ++r) {
      const auto c = static_cast<Eigen::Index>(r);
      while (k + 1 < ct->size() && (*ct)[k + 1] <= imu.t[r]) ++k;
      w.field(imu.t[r]);
      for (int a = 0; a < 3; ++a) w.field(imu.gyro[r][a]);
      for (int a = 0; a < 3; ++a) w.field(imu.acc[r][a]);
      for (int q = 0; q < kLayoutJoints; ++q) w.field(joints.q(jmap[static_cast<std::size_t>(q)], c));
      for (int q = 0; q < kLayoutJoints; ++q) w.field(joints.qd(jmap[static_cast<std::size_t>(q)], c));
      for (int l = 0; l < 4; ++l) w.field(static_cast<long long>(flag(lmap[static_cast<std::size_t>(l)], k) > 0.5 ? 1 : 0));
      w.endRow();
    }
    detail::AtomicFileWriter f(staged.path() / "sensor_data.csv", dir / "sensor_data.csv");
    f.commit(w);
  }
  const std::optional<GroundTruthStream>& gt = ds.groundtruth;
  if (gt && gt->hasVelocity()) {
    CsvWriter w((dir / "groundtruth.csv").string(), gt->size() * 220);
    w.header(benchGtColumns());
    for (std::size_t k = 0; k < gt->size(); ++k) {
      w.field(gt->t[k]);
      for (int a = 0; a < 3; ++a) w.field(gt->p_w_b[k][a]);
      const Quat& q = gt->q_w_b[k];
      for (double v : {q.x(), q.y(), q.z(), q.w()}) w.field(v);
      for (int a = 0; a < 3; ++a) w.field(gt->v_w_b[k][a]);
      w.endRow();
    }
    detail::AtomicFileWriter f(staged.path() / "groundtruth.csv", dir / "groundtruth.csv");
    f.commit(w);
    notes.push_back("groundtruth.csv velocity in the world frame");
  } else if (gt) {
    notes.push_back("no groundtruth.csv: the ground truth has no velocity, which the layout's groundtruth.csv requires");
  } else {
    notes.push_back("no groundtruth.csv: the dataset has no ground truth");
  }
  staged.commit();
  if (joints.has_tau) notes.push_back("joint torques not exported: the layout has no torque columns");
  if (ds.feet && ds.feet->has_force) notes.push_back("feet.csv <leg>.force not exported: the layout has no foot force columns");
  return notes;
}

}  // namespace proprio::data
