// proprio import iit / export iit (datasets/IIT.md): the Vicon angle and frame conversion; a
// simulated log exported to the IIT DLS layout and imported back (values equal, proprio run on the
// result); malformed sensors.csv and vicon.csv (file:line:column, exit 2, nothing written, no
// staging path named); what export refuses; bad options.
#include <gtest/gtest.h>
#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <numbers>
#include <regex>
#include <sstream>
#include <string>
#include <vector>

#include "proprio/core/so3.hpp"
#include "proprio/datasets/iit.hpp"
#include "proprio/datasets/io.hpp"
#include "run_command.hpp"
#include "temp_dir.hpp"

namespace {

namespace fs = std::filesystem;
using proprio::Mat3;
using proprio::Quat;
using proprio::Vec3;
using proprio::test::runCommand;
using proprio::test::TempDir;

std::string cli(const std::string& args, int& code) { return runCommand(std::string(PROPRIO_CLI) + " " + args, code); }

std::string slurp(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}
void spit(const fs::path& p, const std::string& text) { std::ofstream(p, std::ios::binary) << text; }

std::vector<std::string> splitLines(const std::string& text) {
  std::vector<std::string> lines;
  std::stringstream ss(text);
  std::string l;
  while (std::getline(ss, l)) lines.push_back(l);
  return lines;
}
std::string joinLines(const std::vector<std::string>& lines) {
  std::string s;
  for (const auto& l : lines) s += l + "\n";
  return s;
}
std::vector<std::string> splitFields(const std::string& line) {
  std::vector<std::string> f;
  std::size_t b = 0;
  for (std::size_t e = line.find(','); ; e = line.find(',', b)) {
    f.push_back(line.substr(b, e == std::string::npos ? std::string::npos : e - b));
    if (e == std::string::npos) break;
    b = e + 1;
  }
  return f;
}
std::string joinFields(const std::vector<std::string>& f) {
  std::string s;
  for (std::size_t i = 0; i < f.size(); ++i) s += (i ? "," : "") + f[i];
  return s;
}
/// Field `index` (0-based) of 1-based line `line` replaced by `value`; *column gets its 1-based byte column.
std::string setField(const std::string& text, int line, std::size_t index, const std::string& value, int* column) {
  auto lines = splitLines(text);
  auto f = splitFields(lines.at(static_cast<std::size_t>(line - 1)));
  int col = 1;
  for (std::size_t i = 0; i < index; ++i) col += static_cast<int>(f[i].size()) + 1;
  *column = col;
  f.at(index) = value;
  lines[static_cast<std::size_t>(line - 1)] = joinFields(f);
  return joinLines(lines);
}
/// The CSV text without the column named `name`.
std::string dropColumn(const std::string& text, const std::string& name) {
  auto lines = splitLines(text);
  const auto head = splitFields(lines[0]);
  const auto it = std::find(head.begin(), head.end(), name);
  EXPECT_NE(it, head.end()) << name;
  const auto c = static_cast<std::size_t>(it - head.begin());
  for (auto& l : lines) {
    auto f = splitFields(l);
    f.erase(f.begin() + static_cast<std::ptrdiff_t>(c));
    l = joinFields(f);
  }
  return joinLines(lines);
}
std::size_t columnOf(const std::string& text, const std::string& name) {
  const auto head = splitFields(splitLines(text)[0]);
  return static_cast<std::size_t>(std::find(head.begin(), head.end(), name) - head.begin());
}

/// No folder at `out` and no staging folder beside it.
void expectNothingWritten(const fs::path& out) {
  EXPECT_FALSE(fs::exists(out)) << out;
  if (!fs::exists(out.parent_path())) return;
  for (const auto& e : fs::directory_iterator(out.parent_path()))
    EXPECT_NE(e.path().filename().string().rfind("." + out.filename().string(), 0), 0u) << e.path();
}
/// The output names no staging folder (".<out>...") and no temporary file (".part.").
void expectNoTemporaryPath(const std::string& log, const fs::path& out) {
  EXPECT_EQ(log.find("/." + out.filename().string()), std::string::npos) << log;
  EXPECT_EQ(log.find(".part."), std::string::npos) << log;
}

Mat3 R(const Quat& q) { return proprio::rotationFromQuaternion(q); }

// --- the Vicon conversion ----------------------------------------------------------------------

TEST(IitVicon, KnownAnglesAndPositions) {
  constexpr double d = std::numbers::pi / 180.0;
  Vec3 p;
  Quat q;
  const double yaw[6] = {30, 0, 0, 1000, 2000, 3000};  // about Vicon y (up): yaw about world z
  proprio::data::iitViconPose(yaw, p, q);
  EXPECT_LT((p - Vec3(1, -3, 2)).norm(), 1e-15);  // x forward, Vicon z = -world y, Vicon y up = world z
  EXPECT_LT((R(q) - Eigen::AngleAxisd(30 * d, Vec3::UnitZ()).toRotationMatrix()).norm(), 1e-15);
  const double roll[6] = {0, 10, 0, 0, 0, 0};  // about Vicon x = world x
  proprio::data::iitViconPose(roll, p, q);
  EXPECT_LT((R(q) - Eigen::AngleAxisd(10 * d, Vec3::UnitX()).toRotationMatrix()).norm(), 1e-15);
  const double pitch[6] = {0, 0, 20, 0, 0, 0};  // about Vicon z = world -y
  proprio::data::iitViconPose(pitch, p, q);
  EXPECT_LT((R(q) - Eigen::AngleAxisd(-20 * d, Vec3::UnitY()).toRotationMatrix()).norm(), 1e-15);
  // Intrinsic y, x, z: yaw first (outermost).
  const double all[6] = {30, 10, 20, 0, 0, 0};
  proprio::data::iitViconPose(all, p, q);
  const Mat3 want = Eigen::AngleAxisd(30 * d, Vec3::UnitZ()).toRotationMatrix() * Eigen::AngleAxisd(10 * d, Vec3::UnitX()).toRotationMatrix() *
                    Eigen::AngleAxisd(-20 * d, Vec3::UnitY()).toRotationMatrix();
  EXPECT_LT((R(q) - want).norm(), 1e-15);
}

TEST(IitVicon, RowOfAPoseGivesThePoseBack) {
  std::vector<Quat> qs = {Quat::Identity(), Quat(Eigen::AngleAxisd(std::numbers::pi, Vec3::UnitZ())),
                          Quat(Eigen::AngleAxisd(std::numbers::pi / 2, Vec3::UnitX())),   // roll 90°: the yxz singularity
                          Quat(Eigen::AngleAxisd(-std::numbers::pi / 2, Vec3::UnitX()) * Eigen::AngleAxisd(0.3, Vec3::UnitY()))};
  std::srand(7);
  for (int i = 0; i < 200; ++i) qs.push_back(Quat::UnitRandom());
  for (const Quat& q : qs) {
    const Vec3 p(0.123, -4.5, 0.61);
    double row[6];
    proprio::data::iitViconRow(p, q, row);
    for (int a = 0; a < 3; ++a) {
      EXPECT_GT(row[a], -180.0 - 1e-9);
      EXPECT_LE(row[a], 180.0 + 1e-9);
    }
    Vec3 p2;
    Quat q2;
    proprio::data::iitViconPose(row, p2, q2);
    EXPECT_LT((p2 - p).norm(), 1e-12);
    EXPECT_LT((R(q2) - R(q)).norm(), 1e-9) << q.coeffs().transpose();
  }
}

// --- through the CLI ---------------------------------------------------------------------------

/// One simulated 5 s log and its export, shared by the tests.
class IitCli : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    dir_ = fs::temp_directory_path() / ("proprio_iit_" + std::to_string(::getpid()));
    fs::remove_all(dir_);
    fs::create_directories(dir_);
    int code = -1;
    std::string log = cli("simulate --terrain rigid --duration 5 --seed 4 --out " + sim().string(), code);
    ASSERT_EQ(code, 0) << log;
    log = cli("export iit " + sim().string() + " --layout dls --out " + exported().string(), code);
    ASSERT_EQ(code, 0) << log;
    export_log_ = log;
  }
  static void TearDownTestSuite() { fs::remove_all(dir_); }
  static fs::path sim() { return dir_ / "sim"; }
  static fs::path exported() { return dir_ / "iit"; }

  /// A copy of the export with sensors.csv / vicon.csv replaced where given.
  fs::path variant(const std::string& name, const std::string* sensors, const std::string* vicon = nullptr, bool drop_vicon = false) {
    const fs::path d = tmp_.path() / name;
    fs::create_directories(d);
    spit(d / "sensors.csv", sensors ? *sensors : slurp(exported() / "sensors.csv"));
    if (!drop_vicon) spit(d / "vicon.csv", vicon ? *vicon : slurp(exported() / "vicon.csv"));
    return d;
  }

  static fs::path dir_;
  static std::string export_log_;
  TempDir tmp_;
};
fs::path IitCli::dir_;
std::string IitCli::export_log_;

TEST_F(IitCli, ExportWritesTheLayout) {
  const std::string sensors = slurp(exported() / "sensors.csv");
  const std::string head = splitLines(sensors)[0];
  std::string want = "time";
  for (const char* s : {"_q", "_qd_f"})
    for (const char* leg : {"LF", "RF", "LH", "RH"})
      for (const char* j : {"HAA", "HFE", "KFE"}) want += std::string(",") + leg + "_" + j + s;
  for (const char* leg : {"LF", "RF", "LH", "RH"}) want += std::string(",") + leg + "_HAA_forceMeasured";
  want += ",B2_Ad_A_r,B2_Ad_B_r,B2_Ad_G_r,B2_Xdd_r,B2_Ydd_r,B2_Zdd_r";  // the simulator's IMU is the KVH (IMU-2)
  for (const char* leg : {"LF", "RF", "LH", "RH"})
    for (const char* j : {"HFE", "KFE"}) want += std::string(",") + leg + "_" + j + "_tau";
  EXPECT_EQ(head, want);
  const proprio::data::Dataset ds = proprio::data::readDataset(sim());
  EXPECT_EQ(splitLines(sensors).size(), ds.imu.size() + 1);
  const auto vicon = splitLines(slurp(exported() / "vicon.csv"));
  ASSERT_TRUE(ds.groundtruth);
  EXPECT_EQ(vicon.size(), ds.groundtruth->size());  // no header
  EXPECT_EQ(splitFields(vicon[0]).size(), 6u);
  EXPECT_NE(export_log_.find("contacts.csv not exported"), std::string::npos) << export_log_;
  std::vector<std::string> files;
  for (const auto& e : fs::directory_iterator(exported())) files.push_back(e.path().filename().string());
  std::sort(files.begin(), files.end());
  EXPECT_EQ(files, (std::vector<std::string>{"sensors.csv", "vicon.csv"}));
}

TEST_F(IitCli, ImportGivesTheSameValuesAndRunWorks) {
  const fs::path out = tmp_.path() / "imported";
  int code = -1;
  std::string log = cli("import iit " + exported().string() + " --out " + out.string(), code);
  ASSERT_EQ(code, 0) << log;
  const proprio::data::Dataset a = proprio::data::readDataset(sim());
  const proprio::data::Dataset b = proprio::data::readDataset(out);
  // Sensors: shortest round-trip text both ways, so bit-identical.
  ASSERT_EQ(a.imu.size(), b.imu.size());
  EXPECT_EQ(a.imu.t, b.imu.t);
  for (std::size_t k = 0; k < a.imu.size(); ++k) {
    ASSERT_EQ(a.imu.gyro[k], b.imu.gyro[k]) << k;
    ASSERT_EQ(a.imu.acc[k], b.imu.acc[k]) << k;
  }
  EXPECT_EQ(a.joints.t, b.joints.t);
  EXPECT_EQ(a.joints.q, b.joints.q);
  EXPECT_EQ(a.joints.qd, b.joints.qd);
  EXPECT_EQ(a.joints.tau, b.joints.tau);
  // The IMU mount is the robot's KVH, as the simulator's.
  EXPECT_EQ(b.meta.imu_name, "kvh1775");
  EXPECT_LT((a.meta.R_b_imu - b.meta.R_b_imu).norm(), 1e-15);
  EXPECT_LT((a.meta.p_b_imu - b.meta.p_b_imu).norm(), 1e-15);
  // Ground truth: degrees and millimetres, rows on the 250 Hz grid from the first sensor time.
  ASSERT_TRUE(a.groundtruth && b.groundtruth);
  ASSERT_EQ(a.groundtruth->size(), b.groundtruth->size());
  EXPECT_FALSE(b.groundtruth->hasVelocity());
  for (std::size_t k = 0; k < a.groundtruth->size(); ++k) {
    ASSERT_NEAR(a.groundtruth->t[k], b.groundtruth->t[k], 1e-9) << k;
    ASSERT_LT((a.groundtruth->p_w_b[k] - b.groundtruth->p_w_b[k]).norm(), 1e-12) << k;
    ASSERT_LT((R(a.groundtruth->q_w_b[k]) - R(b.groundtruth->q_w_b[k])).norm(), 1e-12) << k;
  }
  EXPECT_FALSE(b.contacts);  // the layout has no contact columns
  EXPECT_NE(log.find("torque: HAA: <LEG>_HAA_forceMeasured"), std::string::npos) << log;

  // The imported folder validates and runs.
  log = cli("validate " + out.string(), code);
  EXPECT_EQ(code, 0) << log;
  const fs::path run = tmp_.path() / "run";
  log = cli("run --dataset " + out.string() + " --estimator filter --out " + run.string(), code);
  EXPECT_EQ(code, 0) << log;
  EXPECT_TRUE(fs::exists(run / "filter" / "trajectory.csv")) << log;

  // Exported again, the files are the same bytes.
  const fs::path again = tmp_.path() / "again";
  log = cli("export iit " + out.string() + " --layout dls --out " + again.string(), code);
  ASSERT_EQ(code, 0) << log;
  EXPECT_EQ(slurp(again / "sensors.csv"), slurp(exported() / "sensors.csv"));
  const auto v1 = splitLines(slurp(again / "vicon.csv")), v0 = splitLines(slurp(exported() / "vicon.csv"));
  EXPECT_EQ(v1.size(), v0.size());
}

TEST_F(IitCli, ImportWithoutViconAndWithTheOtherImu) {
  // Without vicon.csv: no ground truth.
  const fs::path d = variant("novicon", nullptr, nullptr, true);
  const fs::path out = tmp_.path() / "out";
  int code = -1;
  std::string log = cli("import iit " + d.string() + " --out " + out.string(), code);
  ASSERT_EQ(code, 0) << log;
  EXPECT_FALSE(proprio::data::readDataset(out).groundtruth);
  // --imu gx5 reads the B_* columns: absent here, so an error naming them.
  const fs::path out2 = tmp_.path() / "out2";
  log = cli("import iit " + d.string() + " --imu gx5 --out " + out2.string(), code);
  EXPECT_EQ(code, 2) << log;
  EXPECT_NE(log.find("sensors.csv:1:1: error [missing-column]: missing column 'B_Ad_A_r'"), std::string::npos) << log;
  expectNothingWritten(out2);
  // The same data under the B_* names imports with the gx5 mount.
  std::string s = slurp(exported() / "sensors.csv");
  const std::string head = splitLines(s)[0];
  std::string renamed = head;
  for (std::size_t p = renamed.find("B2_"); p != std::string::npos; p = renamed.find("B2_", p)) renamed.replace(p, 3, "B_");
  s.replace(0, head.size(), renamed);
  const fs::path g = variant("gx5", &s);
  log = cli("import iit " + g.string() + " --imu gx5 --out " + out2.string(), code);
  ASSERT_EQ(code, 0) << log;
  EXPECT_EQ(proprio::data::readDataset(out2).meta.imu_name, "gx5");
}

/// The export rewritten with every column of the layout (hyq.md's 81, in its order: the times,
/// q, qd_f, forceMeasured, IMU-1 quaternion, gyro, accelerometer, IMU-2, encoders, IMU stamps),
/// filled from the export where it has the column, HFE/KFE cylinder forces and encoders made up,
/// and, when `with_tau`, proprio's tau columns after them.
std::string fullLayout(const std::string& exported_text, bool with_tau) {
  const auto lines = splitLines(exported_text);
  const auto head = splitFields(lines[0]);
  std::vector<std::string> cols{"time", "real_time", "TIME_MOTOR_r"};
  const char* legs[] = {"LF", "RF", "LH", "RH"};
  const char* jnts[] = {"HAA", "HFE", "KFE"};
  for (const char* s : {"_q", "_qd_f", "_forceMeasured"})
    for (const char* l : legs)
      for (const char* j : jnts) cols.push_back(std::string(l) + "_" + j + s);
  for (const char* c : {"B_Q_0_r", "B_Q_1_r", "B_Q_2_r", "B_Q_3_r", "B_Ad_A_r", "B_Ad_B_r", "B_Ad_G_r", "B_Xdd_r", "B_Ydd_r", "B_Zdd_r",
                        "B2_Ad_A_r", "B2_Ad_B_r", "B2_Ad_G_r", "B2_Xdd_r", "B2_Ydd_r", "B2_Zdd_r"})
    cols.emplace_back(c);
  for (const char* s : {"_rel_enc", "_abs_enc"})
    for (const char* l : legs)
      for (const char* j : jnts) cols.push_back(std::string(l) + "_" + j + s);
  cols.emplace_back("imu_time_stamp1");
  cols.emplace_back("imu_time_stamp2");
  EXPECT_EQ(cols.size(), 81u);
  if (with_tau)
    for (const auto& h : head)
      if (h.ends_with("_tau")) cols.push_back(h);
  std::string out = joinFields(cols) + "\n";
  for (std::size_t r = 1; r < lines.size(); ++r) {
    const auto f = splitFields(lines[r]);
    std::vector<std::string> row;
    for (const auto& c : cols) {
      const auto it = std::find(head.begin(), head.end(), c);
      if (it != head.end()) {
        row.push_back(f[static_cast<std::size_t>(it - head.begin())]);
      } else if (c.starts_with("B_Ad") || (c.starts_with("B_") && c.ends_with("dd_r"))) {
        const auto b2 = std::find(head.begin(), head.end(), "B2" + c.substr(1));  // the other IMU: the same values
        row.push_back(f[static_cast<std::size_t>(b2 - head.begin())]);
      } else if (c == "real_time" || c == "TIME_MOTOR_r" || c.starts_with("imu_time_stamp")) {
        row.push_back(f[0]);
      } else if (c == "B_Q_0_r") {
        row.push_back("1");
      } else {
        row.push_back(std::to_string(1000 + r % 7));  // cylinder forces [N], encoder counts, quaternion x, y, z
      }
    }
    out += joinFields(row) + "\n";
  }
  return out;
}

TEST_F(IitCli, TheFullLayoutImportsOnlyWithTorques) {
  const std::string s = slurp(exported() / "sensors.csv");
  const std::string full = fullLayout(s, true), full_no_tau = fullLayout(s, false);
  const fs::path with = variant("with_tau", &full);
  const fs::path out = tmp_.path() / "out";
  int code = -1;
  std::string log = cli("import iit " + with.string() + " --out " + out.string(), code);
  ASSERT_EQ(code, 0) << log;
  const proprio::data::Dataset a = proprio::data::readDataset(sim());
  const proprio::data::Dataset b = proprio::data::readDataset(out);
  EXPECT_EQ(a.joints.q, b.joints.q);
  EXPECT_EQ(a.joints.tau, b.joints.tau);  // not the made-up cylinder forces
  ASSERT_EQ(a.imu.size(), b.imu.size());
  for (std::size_t k = 0; k < a.imu.size(); ++k) ASSERT_EQ(a.imu.acc[k], b.imu.acc[k]) << k;
  // As the DLS dataset publishes it (no _tau): refused, naming all eight HFE/KFE torques.
  const fs::path without = variant("without_tau", &full_no_tau);
  const fs::path out2 = tmp_.path() / "out2";
  log = cli("import iit " + without.string() + " --out " + out2.string(), code);
  EXPECT_EQ(code, 2) << log;
  EXPECT_NE(log.find("sensors.csv:1:1: error [missing-column]: no joint torque for LF_HFE_tau, LF_KFE_tau, RF_HFE_tau, RF_KFE_tau, "
                     "LH_HFE_tau, LH_KFE_tau, RH_HFE_tau, RH_KFE_tau: "),
            std::string::npos)
      << log;
  expectNothingWritten(out2);
}

struct ErrorCase {
  std::string name;
  std::string sensors;  // empty: the export's
  std::string vicon;    // empty: the export's
  std::vector<std::string> texts;
  std::string extra = {};
};

TEST_F(IitCli, MalformedFilesGiveFileLineColumnExitTwoAndNoOutput) {
  const std::string s = slurp(exported() / "sensors.csv");
  const std::string v = slurp(exported() / "vicon.csv");
  int col_bad = 0, col_time = 0, col_vicon = 0;
  const std::string bad_number = setField(s, 5, columnOf(s, "RF_HFE_q"), "0.3x", &col_bad);
  const std::string t_repeat = setField(s, 10, 0, splitFields(splitLines(s)[8])[0], &col_time);
  const std::string vicon_bad = setField(v, 3, 4, "abc", &col_vicon);
  std::string no_tau = s;
  for (const char* c : {"LF_HFE_tau", "RH_KFE_tau"}) no_tau = dropColumn(no_tau, c);
  std::string in_g = s;  // accelerometer in g: every acc field / 9.81
  {
    auto lines = splitLines(s);
    const std::size_t a0 = columnOf(s, "B2_Xdd_r");
    for (std::size_t l = 1; l < lines.size(); ++l) {
      auto f = splitFields(lines[l]);
      for (std::size_t c = a0; c < a0 + 3; ++c) f[c] = std::to_string(std::stod(f[c]) / 9.81);
      lines[l] = joinFields(f);
    }
    in_g = joinLines(lines);
  }
  std::string headerless = s.substr(s.find('\n') + 1);
  std::string unknown = s;
  unknown.replace(unknown.find("LH_KFE_qd_f"), 11, "LH_KFE_qdf_");
  std::string short_vicon = v;
  short_vicon.replace(short_vicon.find('\n'), 1, ",1\n");  // line 1 with seven fields

  const std::string vicon_t = std::to_string(col_vicon);
  const std::vector<ErrorCase> cases = {
      {"missing column", dropColumn(s, "LF_KFE_qd_f"), "", {"sensors.csv:1:1: error [missing-column]: missing column 'LF_KFE_qd_f'"}},
      {"unknown column", unknown, "", {"sensors.csv:1:" + std::to_string(s.find("LH_KFE_qd_f") + 1) + ": error [unknown-column]: unknown column 'LH_KFE_qdf_'"}},
      {"bad number", bad_number, "", {"sensors.csv:5:" + std::to_string(col_bad) + ": error [bad-number]: '0.3x' in column 'RF_HFE_q'"}},
      {"time not increasing", t_repeat, "", {"sensors.csv:10:1: error [time-not-increasing]"}},
      {"no torques", no_tau, "",
       {"sensors.csv:1:1: error [missing-column]: no joint torque for LF_HFE_tau, RH_KFE_tau",
        "cylinder force [N], not a torque", "contact.source foot_force or given", "nothing was written"}},
      {"no header", headerless, "", {"sensors.csv:1:1: error [missing-column]: the first line is numbers, not a header"}},
      {"accelerometer in g", in_g, "", {"sensors.csv:1:", "error [bad-value]: the accelerometer B2_Xdd_r,B2_Ydd_r,B2_Zdd_r averages to |a| = "}},
      {"vicon bad number", "", vicon_bad, {"vicon.csv:3:" + vicon_t + ": error [bad-number]: 'abc'"}},
      {"vicon field count", "", short_vicon, {"vicon.csv:1:", "error [field-count]"}},
      {"vicon empty", "", "", {"vicon.csv:1:1: error [empty-file]"}},
      {"unknown imu", "", "", {"--imu: error [bad-option]: 'kvh': expected kvh1775"}, "--imu kvh"},
      {"unknown terrain", "", "", {"--terrain: error [bad-option]"}, "--terrain lava"},
      {"bad vicon rate", "", "", {"--vicon-rate: error [bad-option]"}, "--vicon-rate 0"},
      {"unknown robot", "", "", {"--robot: error [bad-option]: 'hyx' is not a shipped robot"}, "--robot hyx"},
  };
  for (const auto& c : cases) {
    SCOPED_TRACE(c.name);
    const fs::path d = tmp_.path() / "in";
    fs::remove_all(d);
    fs::create_directories(d);
    spit(d / "sensors.csv", c.sensors.empty() ? s : c.sensors);
    spit(d / "vicon.csv", c.name == "vicon empty" ? std::string() : (c.vicon.empty() ? v : c.vicon));
    const fs::path out = tmp_.path() / "sub" / "out";
    int code = -1;
    // Run from the temporary folder so that the files are in/sensors.csv in messages.
    const std::string log = runCommand("cd " + tmp_.path().string() + " && " + PROPRIO_CLI + " import iit in --out " + out.string() +
                                           (c.extra.empty() ? "" : " " + c.extra),
                                       code);
    EXPECT_EQ(code, 2) << log;
    for (const auto& t : c.texts) EXPECT_NE(log.find(t), std::string::npos) << "want: " << t << "\ngot: " << log;
    expectNoTemporaryPath(log, out);
    expectNothingWritten(out);
  }
  // A missing sensors.csv, a missing folder.
  int code = -1;
  const fs::path out = tmp_.path() / "out";
  std::string log = cli("import iit " + (tmp_.path() / "nothing").string() + " --out " + out.string(), code);
  EXPECT_EQ(code, 2) << log;
  EXPECT_NE(log.find("error [io]: not a folder"), std::string::npos) << log;
  fs::create_directories(tmp_.path() / "empty");
  log = cli("import iit " + (tmp_.path() / "empty").string() + " --out " + out.string(), code);
  EXPECT_EQ(code, 2) << log;
  EXPECT_NE(log.find("sensors.csv: error [io]: no such file"), std::string::npos) << log;
  expectNothingWritten(out);
}

TEST_F(IitCli, ExportRefusesWhatTheLayoutCannotCarry) {
  struct Case {
    std::string name, file, from, to;
    std::vector<std::string> texts;
  };
  const std::string joints = slurp(sim() / "joints.csv");
  const std::string gt = slurp(sim() / "groundtruth.csv");
  const std::string meta = slurp(sim() / "meta.yaml");
  auto withoutLine = [](const std::string& text, int line) {
    auto lines = splitLines(text);
    lines.erase(lines.begin() + line - 1);
    return joinLines(lines);
  };
  const std::vector<std::pair<std::string, std::pair<std::string, std::string>>> edits = {
      {"joints at other times", {"joints.csv", withoutLine(joints, 20)}},
      {"ground truth gap", {"groundtruth.csv", withoutLine(gt, 30)}},
      {"imu elsewhere", {"meta.yaml", std::regex_replace(meta, std::regex("position: \\[[^,]*,"), "position: [0.1,")}},
      {"imu renamed", {"meta.yaml", std::regex_replace(meta, std::regex("name: \"?kvh1775\"?"), "name: other_imu")}},
  };
  const std::vector<std::vector<std::string>> texts = {
      {"joints.csv:20:1: error [bad-value]: row 19: imu.csv has t = ", "sensors.csv has one time column"},
      {"groundtruth.csv:30:1: error [bad-value]: t = ", "vicon.csv has no time column"},
      {"meta.yaml: error [bad-value]: the IMU 'kvh1775' is not at the robot's kvh1775 mount"},
      {"meta.yaml: error [bad-value]: imu.name 'other_imu' is neither of the DLS log's IMUs"},
  };
  for (std::size_t i = 0; i < edits.size(); ++i) {
    SCOPED_TRACE(edits[i].first);
    const fs::path d = tmp_.path() / "ds";
    fs::remove_all(d);
    fs::copy(sim(), d, fs::copy_options::recursive);
    spit(d / edits[i].second.first, edits[i].second.second);
    int code = -1;
    std::string log = cli("validate " + d.string(), code);
    ASSERT_EQ(code, 0) << log;  // a valid dataset, only not exportable
    const fs::path out = tmp_.path() / "sub" / "out";
    log = cli("export iit " + d.string() + " --layout dls --out " + out.string(), code);
    EXPECT_EQ(code, 2) << log;
    for (const auto& t : texts[i]) EXPECT_NE(log.find(t), std::string::npos) << "want: " << t << "\ngot: " << log;
    expectNoTemporaryPath(log, out);
    expectNothingWritten(out);
  }
  // Ground truth at another rate exports with that rate.
  const fs::path out = tmp_.path() / "out";
  int code = -1;
  std::string log = cli("export iit " + sim().string() + " --layout dls --vicon-rate 200 --out " + out.string(), code);
  EXPECT_EQ(code, 2) << log;
  EXPECT_NE(log.find("groundtruth.csv:3:1: error [bad-value]"), std::string::npos) << log;
  expectNothingWritten(out);
  // An existing file at --out.
  spit(out, "x");
  log = cli("export iit " + sim().string() + " --layout dls --out " + out.string(), code);
  EXPECT_EQ(code, 2) << log;
  EXPECT_NE(log.find("exists and is not a folder"), std::string::npos) << log;
}

// --- the state-estimation benchmark layout ------------------------------------------------------

/// One simulated 2 s log exported to the benchmark layout, shared by the tests.
class IitBench : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    dir_ = fs::temp_directory_path() / ("proprio_iitb_" + std::to_string(::getpid()));
    fs::remove_all(dir_);
    fs::create_directories(dir_);
    int code = -1;
    std::string log = cli("simulate --terrain rigid --duration 2 --seed 3 --out " + sim().string(), code);
    ASSERT_EQ(code, 0) << log;
    log = cli("export iit " + sim().string() + " --out " + exported().string(), code);
    ASSERT_EQ(code, 0) << log;
    export_log_ = log;
  }
  static void TearDownTestSuite() { fs::remove_all(dir_); }
  static fs::path sim() { return dir_ / "sim"; }
  static fs::path exported() { return dir_ / "bench"; }
  static fs::path dir_;
  static std::string export_log_;
  TempDir tmp_;
};
fs::path IitBench::dir_;
std::string IitBench::export_log_;

void expectSameSensors(const proprio::data::Dataset& a, const proprio::data::Dataset& b) {
  ASSERT_EQ(a.imu.size(), b.imu.size());
  EXPECT_EQ(a.imu.t, b.imu.t);
  for (std::size_t k = 0; k < a.imu.size(); ++k) {
    ASSERT_EQ(a.imu.gyro[k], b.imu.gyro[k]) << k;
    ASSERT_EQ(a.imu.acc[k], b.imu.acc[k]) << k;
  }
  EXPECT_EQ(a.joints.t, b.joints.t);
  EXPECT_EQ(a.joints.q, b.joints.q);
  EXPECT_EQ(a.joints.qd, b.joints.qd);
  EXPECT_FALSE(b.joints.has_tau);
  ASSERT_TRUE(a.feet && b.feet);
  ASSERT_TRUE(b.feet->has_contact);
  EXPECT_FALSE(b.feet->has_force);
  EXPECT_EQ(a.feet->t, b.feet->t);
  EXPECT_EQ(a.feet->contact, b.feet->contact);
}

TEST_F(IitBench, ExportWritesTheLayout) {
  const auto lines = splitLines(slurp(exported() / "sensor_data.csv"));
  std::string want = "timestamp,imu_wx,imu_wy,imu_wz,imu_ax,imu_ay,imu_az";
  for (const char* p : {"q_", "dq_"})
    for (const char* leg : {"LF", "RF", "LH", "RH"})
      for (const char* j : {"HAA", "HFE", "KFE"}) want += std::string(",") + p + leg + "_" + j;
  want += ",contact_LF,contact_RF,contact_LH,contact_RH";
  EXPECT_EQ(lines.at(0), want);
  const proprio::data::Dataset ds = proprio::data::readDataset(sim());
  ASSERT_EQ(lines.size(), ds.imu.size() + 1);
  EXPECT_EQ(splitFields(lines[1]).size(), 35u);
  const auto gt = splitLines(slurp(exported() / "groundtruth.csv"));
  EXPECT_EQ(gt.at(0), "timestamp,px,py,pz,qx,qy,qz,qw,vx,vy,vz");
  ASSERT_TRUE(ds.groundtruth);
  EXPECT_EQ(gt.size(), ds.groundtruth->size() + 1);
  EXPECT_NE(export_log_.find("contact flags from feet.csv"), std::string::npos) << export_log_;
}

TEST_F(IitBench, RoundTripAndRunWithGivenContacts) {
  const fs::path out = tmp_.path() / "imported";
  int code = -1;
  std::string log = cli("import iit " + exported().string() + " --imu kvh1775 --gt-velocity world --out " + out.string(), code);
  ASSERT_EQ(code, 0) << log;
  EXPECT_NE(log.find("contact.source: given"), std::string::npos) << log;
  const proprio::data::Dataset a = proprio::data::readDataset(sim());
  const proprio::data::Dataset b = proprio::data::readDataset(out);
  expectSameSensors(a, b);
  EXPECT_EQ(b.meta.imu_name, "kvh1775");
  EXPECT_LT((a.meta.R_b_imu - b.meta.R_b_imu).norm(), 1e-15);
  ASSERT_TRUE(a.groundtruth && b.groundtruth);
  ASSERT_EQ(a.groundtruth->size(), b.groundtruth->size());
  ASSERT_TRUE(b.groundtruth->hasVelocity());
  for (std::size_t k = 0; k < a.groundtruth->size(); ++k) {
    ASSERT_EQ(a.groundtruth->t[k], b.groundtruth->t[k]) << k;
    ASSERT_LT((a.groundtruth->p_w_b[k] - b.groundtruth->p_w_b[k]).norm(), 1e-12) << k;
    ASSERT_LT((R(a.groundtruth->q_w_b[k]) - R(b.groundtruth->q_w_b[k])).norm(), 1e-12) << k;
    ASSERT_LT((a.groundtruth->v_w_b[k] - b.groundtruth->v_w_b[k]).norm(), 1e-12) << k;
  }
  // Default: velocity not imported, IMU in the base frame.
  const fs::path out2 = tmp_.path() / "imported2";
  log = cli("import iit " + exported().string() + " --out " + out2.string(), code);
  ASSERT_EQ(code, 0) << log;
  const proprio::data::Dataset c = proprio::data::readDataset(out2);
  ASSERT_TRUE(c.groundtruth);
  EXPECT_FALSE(c.groundtruth->hasVelocity());
  EXPECT_EQ(c.meta.R_b_imu, Mat3::Identity());
  EXPECT_EQ(c.meta.p_b_imu, Vec3::Zero());
  // --gt-velocity body: v_w = R_w_b v.
  const fs::path out3 = tmp_.path() / "imported3";
  log = cli("import iit " + exported().string() + " --gt-velocity body --out " + out3.string(), code);
  ASSERT_EQ(code, 0) << log;
  const proprio::data::Dataset d = proprio::data::readDataset(out3);
  for (std::size_t k = 0; k < a.groundtruth->size(); k += 97)
    ASSERT_LT((d.groundtruth->v_w_b[k] - R(a.groundtruth->q_w_b[k]) * a.groundtruth->v_w_b[k]).norm(), 1e-12) << k;

  // proprio run with the given contacts.
  const fs::path cfg = tmp_.path() / "given.yaml";
  spit(cfg, "filter:\n  contact:\n    source: given\n");
  log = cli("validate " + out.string(), code);
  EXPECT_EQ(code, 0) << log;
  const fs::path run = tmp_.path() / "run";
  log = cli("run --dataset " + out.string() + " --estimator filter --config " + cfg.string() + " --out " + run.string(), code);
  EXPECT_EQ(code, 0) << log;
  EXPECT_TRUE(fs::exists(run / "filter" / "trajectory.csv")) << log;

  // Exported again: the same bytes.
  const fs::path again = tmp_.path() / "again";
  log = cli("export iit " + out.string() + " --out " + again.string(), code);
  ASSERT_EQ(code, 0) << log;
  EXPECT_EQ(slurp(again / "sensor_data.csv"), slurp(exported() / "sensor_data.csv"));
}

TEST_F(IitBench, HeaderlessInputAndFlagsAboveHalf) {
  // Without header lines, flags written as 0.9 / 0.1: the same dataset.
  auto lines = splitLines(slurp(exported() / "sensor_data.csv"));
  lines.erase(lines.begin());
  for (auto& l : lines) {
    auto f = splitFields(l);
    for (std::size_t c = 31; c < 35; ++c) f[c] = f[c] == "1" ? "0.9" : "0.1";
    l = joinFields(f);
  }
  auto gt = splitLines(slurp(exported() / "groundtruth.csv"));
  gt.erase(gt.begin());
  const fs::path d = tmp_.path() / "in";
  fs::create_directories(d);
  spit(d / "sensor_data.csv", joinLines(lines));
  spit(d / "groundtruth.csv", joinLines(gt));
  const fs::path out = tmp_.path() / "out";
  int code = -1;
  const std::string log = cli("import iit " + d.string() + " --imu kvh1775 --out " + out.string(), code);
  ASSERT_EQ(code, 0) << log;
  EXPECT_NE(log.find("(no header line)"), std::string::npos) << log;
  expectSameSensors(proprio::data::readDataset(sim()), proprio::data::readDataset(out));
}

TEST_F(IitBench, MalformedFilesGiveFileLineColumnExitTwoAndNoOutput) {
  const std::string s = slurp(exported() / "sensor_data.csv");
  const std::string g = slurp(exported() / "groundtruth.csv");
  const std::string headerless = s.substr(s.find('\n') + 1);
  int col = 0, col_t = 0, col_hl = 0, col_q = 0;
  const std::string bad_number = setField(s, 6, 9, "0.1y", &col);
  const std::string t_repeat = setField(s, 8, 0, splitFields(splitLines(s)[6])[0], &col_t);
  const std::string hl_bad = setField(headerless, 4, 33, "nope", &col_hl);
  std::string bad_quat = setField(g, 5, 7, "3", &col_q);  // qw = 3
  bad_quat = setField(bad_quat, 5, 4, splitFields(splitLines(g)[4])[4], &col_q);  // the error is at qx
  int dummy = 0;
  const std::string t_us = [&] {  // microseconds
    auto ls = splitLines(s);
    for (std::size_t l = 1; l < ls.size(); ++l) {
      auto f = splitFields(ls[l]);
      f[0] = std::to_string(std::stod(f[0]) * 1e6);
      ls[l] = joinFields(f);
    }
    return joinLines(ls);
  }();
  (void)dummy;
  std::string short_row = s;
  {
    auto ls = splitLines(s);
    ls[11] = ls[11].substr(0, ls[11].rfind(','));  // 34 fields on line 12
    short_row = joinLines(ls);
  }
  std::string short_header = s;
  short_header.erase(0, short_header.find(',') + 1);  // header with 34 fields
  const std::vector<ErrorCase> cases = {
      {"bad number", bad_number, "", {"sensor_data.csv:6:" + std::to_string(col) + ": error [bad-number]: '0.1y'"}},
      {"time not increasing", t_repeat, "", {"sensor_data.csv:8:1: error [time-not-increasing]"}},
      {"headerless bad number", hl_bad, "", {"sensor_data.csv:4:" + std::to_string(col_hl) + ": error [bad-number]: 'nope'"}},
      {"field count", short_row, "", {"sensor_data.csv:12:", "error [field-count]"}},
      {"header field count", short_header, "", {"sensor_data.csv:1:1: error [field-count]: the header line has 34 fields, expected 35"}},
      {"microseconds", t_us, "", {"sensor_data.csv:3:1: error [bad-value]"}},
      {"quaternion", "", bad_quat, {"groundtruth.csv:5:" + std::to_string(col_q) + ": error [bad-value]: the quaternion qx, qy, qz, qw has norm"}},
      {"gt velocity", "", "", {"--gt-velocity: error [bad-option]: 'up'"}, "--gt-velocity up"},
      {"vicon option", "", "", {"--vicon-rate: error [bad-option]: only for the DLS layout"}, "--vicon-rate 100"},
      {"unknown robot", "", "", {"--robot: error [bad-option]: 'hyx' is not a shipped robot"}, "--robot hyx"},
      {"unknown imu", "", "", {"--imu: error [bad-robot]: robot 'hyq' has no IMU 'kvh'"}, "--imu kvh"},
  };
  for (const auto& c : cases) {
    SCOPED_TRACE(c.name);
    const fs::path d = tmp_.path() / "in";
    fs::remove_all(d);
    fs::create_directories(d);
    spit(d / "sensor_data.csv", c.sensors.empty() ? s : c.sensors);
    spit(d / "groundtruth.csv", c.vicon.empty() ? g : c.vicon);
    const fs::path out = tmp_.path() / "sub" / "out";
    int code = -1;
    const std::string log = runCommand("cd " + tmp_.path().string() + " && " + PROPRIO_CLI + " import iit in --out " + out.string() +
                                           (c.extra.empty() ? "" : " " + c.extra),
                                       code);
    EXPECT_EQ(code, 2) << log;
    for (const auto& t : c.texts) EXPECT_NE(log.find(t), std::string::npos) << "want: " << t << "\ngot: " << log;
    expectNoTemporaryPath(log, out);
    expectNothingWritten(out);
  }
}

TEST_F(IitBench, ExportRefusesALogWithoutContactFlags) {
  proprio::data::Dataset ds = proprio::data::readDataset(sim());
  ds.feet.reset();
  ds.contacts.reset();
  const fs::path d = tmp_.path() / "noflags";
  proprio::data::writeDataset(ds, d);
  const fs::path out = tmp_.path() / "sub" / "out";
  int code = -1;
  std::string log = cli("export iit " + d.string() + " --out " + out.string(), code);
  EXPECT_EQ(code, 2) << log;
  EXPECT_NE(log.find("feet.csv: error [io]: no contact flags"), std::string::npos) << log;
  expectNoTemporaryPath(log, out);
  expectNothingWritten(out);
  // Without feet.csv but with contacts.csv: the true flags.
  ds = proprio::data::readDataset(sim());
  ds.feet.reset();
  const fs::path d2 = tmp_.path() / "truth";
  proprio::data::writeDataset(ds, d2);
  log = cli("export iit " + d2.string() + " --out " + out.string(), code);
  ASSERT_EQ(code, 0) << log;
  EXPECT_NE(log.find("contact flags from contacts.csv"), std::string::npos) << log;
  log = cli("export iit " + d2.string() + " --layout xyz --out " + (tmp_.path() / "o2").string(), code);
  EXPECT_EQ(code, 2) << log;
  EXPECT_NE(log.find("--layout: error [bad-option]"), std::string::npos) << log;
}

}  // namespace
