// `proprio import bag` and proprio::bag::importBag on bags written by make_bags.py: a simulated
// log through a bag and back, renamed/reordered/signed/scaled joints, duplicates, stamps out of
// order, header vs receive time, gaps, ground truth of three types, the Cerberus-style Go1 map
// with foot forces, a LowState-style bag by index; the shipped maps; every error with exit code 2,
// its message and no output folder.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <regex>

#include "bag_files.hpp"
#include "proprio/bag/import.hpp"
#include "proprio/bag/import_map.hpp"
#include "proprio/core/robot_loader.hpp"
#include "proprio/datasets/csv.hpp"
#include "proprio/datasets/io.hpp"
#include "run_command.hpp"
#include "temp_dir.hpp"

namespace {

namespace fs = std::filesystem;
using json = nlohmann::json;
using proprio::test::bagPath;
using proprio::test::runCommand;
using proprio::test::TempDir;

const std::string kMaps = std::string(PROPRIO_SOURCE_DIR) + "/datasets/bag/maps";

const json& importExpected() {
  static const json j = json::parse(proprio::test::readBytes(bagPath("import_expected.json")));
  return j;
}

std::string cli(const std::string& args, int& code) { return runCommand(std::string(PROPRIO_CLI) + " " + args, code); }

std::string importCmd(const std::string& bag, const fs::path& map, const fs::path& out, const std::string& extra = {}) {
  return "import bag " + bag + " --map " + map.string() + " --out " + out.string() + (extra.empty() ? "" : " " + extra);
}

/// No output folder and no staging folder left beside it.
void expectNothingWritten(const fs::path& out) {
  EXPECT_FALSE(fs::exists(out)) << out;
  if (!fs::exists(out.parent_path())) return;
  for (const auto& e : fs::directory_iterator(out.parent_path())) {
    EXPECT_EQ(e.path().filename().string().rfind("." + out.filename().string(), 0), std::string::npos) << e.path();
  }
}

/// HyQ with Unitree's joint and leg names (HyQ's URDF renamed: a test robot, not a Go1 model), legs
/// in the order FL, FR, RL, RR (not the SDK's), one IMU named `imu`.
fs::path writeGo1NamedRobot(const TempDir& dir) {
  std::string urdf = proprio::test::readBytes(std::string(PROPRIO_SOURCE_DIR) + "/datasets/robots/hyq/hyq.urdf");
  const std::vector<std::pair<std::string, std::string>> legs = {{"lf", "FL"}, {"rf", "FR"}, {"lh", "RL"}, {"rh", "RR"}};
  const std::vector<std::pair<std::string, std::string>> joints = {{"haa", "hip"}, {"hfe", "thigh"}, {"kfe", "calf"}};
  for (const auto& [hl, ul] : legs)
    for (const auto& [hj, uj] : joints) {
      const std::string from = "\"" + hl + "_" + hj + "_joint\"", to = "\"" + ul + "_" + uj + "_joint\"";
      for (std::size_t p = urdf.find(from); p != std::string::npos; p = urdf.find(from, p)) urdf.replace(p, from.size(), to);
    }
  dir.write("go1/robot.urdf", urdf);
  return dir.write("go1/robot.yaml",
                   "name: go1_named_hyq\nurdf: robot.urdf\nbase_link: trunk\nlegs:\n"
                   "  - {name: FL, foot_frame: lf_foot, foot_radius: 0.02}\n"
                   "  - {name: FR, foot_frame: rf_foot, foot_radius: 0.02}\n"
                   "  - {name: RL, foot_frame: lh_foot, foot_radius: 0.02}\n"
                   "  - {name: RR, foot_frame: rh_foot, foot_radius: 0.02}\n"
                   "imus:\n  - {name: imu, frame: imu_gx5}\n");
}

/// The mixed bag's map: HyQ; LF joints renamed, signed, scaled, offset (make_bags.py MIXED_SOURCES).
std::string mixedMap(const std::string& extra = "groundtruth: {topic: /mocap}\n", const std::string& time = "header") {
  std::string m = "robot: {name: hyq}\ntime: " + time + "\nimu: {topic: /imu, mount: kvh1775}\njoints:\n  topic: /joint_states\n  mapping:\n";
  m += "    - {joint: lf_haa_joint, source_name: LF_HAA, sign: -1}\n";
  m += "    - {joint: lf_hfe_joint, source_name: LF_HFE, scale: 2, offset: 0.1}\n";
  m += "    - {joint: lf_kfe_joint, source_name: LF_KFE, sign: -1, scale: 0.5, offset: -0.2, tau_scale: 4}\n";
  for (const char* j : {"rh_kfe_joint", "rh_hfe_joint", "rh_haa_joint", "lh_kfe_joint", "lh_hfe_joint", "lh_haa_joint", "rf_kfe_joint",
                        "rf_hfe_joint", "rf_haa_joint"})
    m += std::string("    - {joint: ") + j + "}\n";
  return m + extra;
}

/// Rows [t, values...] of a stream compared with the expected rows, each value within tol.
void expectRows(const std::vector<std::vector<double>>& got, const json& want, double tol, const std::string& what) {
  ASSERT_EQ(got.size(), want.size()) << what;
  for (std::size_t k = 0; k < got.size(); ++k) {
    ASSERT_EQ(got[k].size(), want[k].size()) << what << " row " << k;
    for (std::size_t c = 0; c < got[k].size(); ++c)
      ASSERT_NEAR(got[k][c], want[k][c].get<double>(), tol) << what << " row " << k << " column " << c;
  }
}

std::vector<std::vector<double>> imuRows(const proprio::data::Dataset& ds) {
  std::vector<std::vector<double>> rows;
  for (std::size_t k = 0; k < ds.imu.size(); ++k)
    rows.push_back({ds.imu.t[k], ds.imu.gyro[k].x(), ds.imu.gyro[k].y(), ds.imu.gyro[k].z(), ds.imu.acc[k].x(), ds.imu.acc[k].y(),
                    ds.imu.acc[k].z()});
  return rows;
}

/// [t, q..., qd..., tau...] with the joints in the order of `names`.
std::vector<std::vector<double>> jointRows(const proprio::data::Dataset& ds, const json& names) {
  std::vector<std::vector<double>> rows;
  for (std::size_t k = 0; k < ds.joints.size(); ++k) {
    std::vector<double> r{ds.joints.t[k]};
    for (const auto* m : {&ds.joints.q, &ds.joints.qd, &ds.joints.tau})
      for (const auto& n : names) {
        const int j = ds.robot->jointIndex(n.get<std::string>());
        EXPECT_GE(j, 0) << n;
        r.push_back((*m)(j, static_cast<Eigen::Index>(k)));
      }
    rows.push_back(r);
  }
  return rows;
}

json readJson(const fs::path& p) { return json::parse(proprio::test::readBytes(p.string())); }

const json& streamOf(const json& report, const std::string& file) {
  for (const auto& s : report["streams"])
    if (s["file"] == file) return s;
  static const json none;
  ADD_FAILURE() << "no stream " << file << " in " << report.dump();
  return none;
}

// --- the maps -------------------------------------------------------------------------------

TEST(BagImportMap, ShippedMapsParse) {
  const auto plain = proprio::bag::parseImportMap(kMaps + "/imu_jointstate.yaml");
  EXPECT_EQ(plain.robot.name, "hyq");
  EXPECT_EQ(plain.imu.topic, "/imu");
  EXPECT_EQ(plain.imu.mount, "kvh1775");
  EXPECT_EQ(plain.joints.topic, "/joint_states");
  EXPECT_TRUE(plain.joints.mapping.empty());
  EXPECT_EQ(plain.time, proprio::bag::TimeSource::kHeader);

  const auto go1 = proprio::bag::parseImportMap(kMaps + "/go1_cerberus.yaml");
  EXPECT_TRUE(go1.robot.name.empty());
  EXPECT_EQ(go1.robot.config, fs::path(kMaps) / "go1/robot.yaml");  // relative to the map's folder
  ASSERT_EQ(go1.joints.mapping.size(), 12u);
  EXPECT_EQ(go1.joints.mapping[0].joint, "FR_hip_joint");
  EXPECT_EQ(go1.joints.mapping[0].source_index, 0);
  EXPECT_EQ(go1.joints.mapping[11].joint, "RL_calf_joint");
  EXPECT_EQ(go1.joints.mapping[11].source_index, 11);
  ASSERT_TRUE(go1.feet.has_value());
  EXPECT_EQ(go1.feet->force, "effort[{i}]");
  ASSERT_EQ(go1.feet->legs.size(), 4u);
  EXPECT_EQ(go1.feet->legs[3].leg, "RL");
  EXPECT_EQ(go1.feet->legs[3].source_index, 15);
}

TEST(BagImportMap, KeysAndValues) {
  const auto m = proprio::bag::parseImportMapString(
      "robot: {config: r/robot.yaml}\ntime: receive\nt_origin: 12.5\ngap_factor: 3\nterrain: soft\ndescription: d\n"
      "imu: {topic: /low, gyro: [a.x, a.y, a.z], acc: imu.acc, gyro_scale: 0.5, acc_scale: 9.80665,\n"
      "      position: [0.1, 0, 0.2], rotation_wxyz: [1, 0, 0, 0], name: bmi}\n"
      "joints: {topic: /low, time: header, q: 'm[{i}].q', qd: 'm[{i}].dq', tau: 'm[{i}].t',\n"
      "         mapping: [{joint: a, source_index: 3, sign: -1, scale: 2, offset: 0.5, tau_scale: 3}, {joint: b, source_name: B}]}\n"
      "groundtruth: {topic: /gt, position: p, orientation: [q.w, q.x, q.y, q.z]}\n"
      "feet: {force: 'f[{i}]', legs: [{leg: L, source_index: 1, scale: 2}, {leg: R, force: g}]}\n",
      "m.yaml", "/base");
  EXPECT_EQ(m.robot.config, fs::path("/base/r/robot.yaml"));
  EXPECT_EQ(m.time, proprio::bag::TimeSource::kReceive);
  ASSERT_TRUE(m.t_origin.has_value());
  EXPECT_EQ(*m.t_origin, 12.5);
  EXPECT_EQ(m.gap_factor, 3.0);
  EXPECT_EQ(m.terrain, "soft");
  EXPECT_EQ(m.imu.gyro.paths, (std::vector<std::string>{"a.x", "a.y", "a.z"}));
  EXPECT_EQ(m.imu.acc.paths, (std::vector<std::string>{"imu.acc"}));
  EXPECT_EQ(m.imu.acc_scale, 9.80665);
  ASSERT_TRUE(m.imu.position.has_value());
  EXPECT_EQ(m.imu.name, "bmi");
  ASSERT_TRUE(m.joints.time.has_value());
  EXPECT_EQ(*m.joints.time, proprio::bag::TimeSource::kHeader);
  ASSERT_EQ(m.joints.mapping.size(), 2u);
  EXPECT_EQ(m.joints.mapping[0].sign, -1.0);
  EXPECT_EQ(m.joints.mapping[0].tau_scale, 3.0);
  EXPECT_EQ(m.joints.mapping[1].source_name, "B");
  ASSERT_TRUE(m.groundtruth.has_value());
  EXPECT_EQ(m.groundtruth->orientation.paths.size(), 4u);
  ASSERT_TRUE(m.feet.has_value());
  EXPECT_EQ(m.feet->legs[1].force, "g");
}

// Every parse error is at its line and column.
TEST(BagImportMap, ErrorsAtLineAndColumn) {
  struct Case {
    std::string yaml, kind, text;
    int line, column;
  };
  const std::string head = "robot: {name: hyq}\n";
  const std::vector<Case> cases = {
      {head + "imu: {topic: /imu, scal: 2}\njoints: {topic: /j}\n", "bad-value", "unknown key 'scal' in imu", 2, 20},
      {head + "imu: {topic: /imu}\njoints: {topic: /j}\ntimes: header\n", "bad-value", "unknown key 'times' in the import map", 4, 1},
      {head + "imu: {topic: /imu}\njoints:\n  topic: /j\n  mapping:\n    - {joint: a, sing: -1}\n", "bad-value",
       "unknown key 'sing' in a joints.mapping entry", 6, 18},
      {"imu: {topic: /imu}\njoints: {topic: /j}\n", "missing-key", "missing key 'robot'", 1, 1},
      {head + "imu: {mount: x}\njoints: {topic: /j}\n", "missing-key", "missing key 'imu.topic'", 2, 6},
      {head + "imu: {topic: /imu}\n", "missing-key", "missing key 'joints'", 1, 1},
      {head + "imu: {topic: /imu, gyro_scale: fast}\njoints: {topic: /j}\n", "bad-value", "'imu.gyro_scale': expected a number", 2, 32},
      {head + "imu: {topic: /imu}\njoints: {topic: /j, mapping: {a: 1}}\n", "bad-value", "'joints.mapping': expected a list", 3, 30},
      {head + "imu: {topic: /imu}\njoints: {topic: /j, mapping: [{joint: a, sign: 2}]}\n", "bad-value", "sign must be 1 or -1", 3, 31},
      {head + "imu: {topic: /imu}\njoints: {topic: /j, q: 'motorState[0].q'}\n", "bad-value", "has no {i}", 3, 24},
      {head + "time: later\nimu: {topic: /imu}\njoints: {topic: /j}\n", "bad-value", "expected header or receive", 2, 7},
      {head + "imu: {topic: /imu, gyro: [a, b]}\njoints: {topic: /j}\n", "bad-value", "a list of 3 field paths", 2, 26},
      {head + "imu: {topic: /imu}\njoints: {topic: /j}\nfeet: {legs: [{leg: L, source_index: 1}]}\n", "missing-key",
       "needs the template feet.force", 4, 15},
      {head + "imu: [\n", "bad-yaml", "", 2, 1},
  };
  for (const auto& c : cases) {
    try {
      proprio::bag::parseImportMapString(c.yaml, "m.yaml", "/");
      ADD_FAILURE() << "no error for:\n" << c.yaml;
    } catch (const proprio::InputError& e) {
      EXPECT_EQ(proprio::errorKindName(e.kind()), c.kind) << e.what();
      EXPECT_NE(e.message().find(c.text), std::string::npos) << e.what();
      if (c.kind != "bad-yaml") {
        EXPECT_EQ(e.line(), c.line) << e.what();
        EXPECT_EQ(e.column(), c.column) << e.what();
      }
      EXPECT_EQ(e.file(), "m.yaml");
    }
  }
}

// --- importing ------------------------------------------------------------------------------

// A simulated log written into a bag by python3-rosbag and imported with the shipped plain map
// gives back imu.csv and joints.csv (float64 fields: the same values; t through nanoseconds), and
// `proprio run` works on the imported folder.
TEST(BagImport, SimulatedLogRoundTripsThroughABag) {
  const TempDir dir;
  int code = -1;
  const fs::path sim = dir.path() / "sim", bag = dir.path() / "sim.bag", out = dir.path() / "imported";
  std::string log = cli("simulate --duration 3 --seed 7 --out " + sim.string(), code);
  ASSERT_EQ(code, 0) << log;
  ASSERT_EQ(std::system(("/usr/bin/python3 " + std::string(PROPRIO_MAKE_BAGS) + " dataset " + sim.string() + " " + bag.string()).c_str()), 0);
  log = cli(importCmd(bag.string(), kMaps + "/imu_jointstate.yaml", out), code);
  ASSERT_EQ(code, 0) << log;
  EXPECT_NE(log.find("wrote " + out.string()), std::string::npos) << log;

  const auto a = proprio::data::readDataset(sim), b = proprio::data::readDataset(out);
  ASSERT_EQ(a.imu.size(), b.imu.size());
  for (std::size_t k = 0; k < a.imu.size(); ++k) {
    ASSERT_NEAR(a.imu.t[k], b.imu.t[k], 1e-9) << k;
    ASSERT_EQ(a.imu.gyro[k], b.imu.gyro[k]) << k;
    ASSERT_EQ(a.imu.acc[k], b.imu.acc[k]) << k;
  }
  ASSERT_EQ(a.joints.size(), b.joints.size());
  for (std::size_t k = 0; k < a.joints.size(); ++k) ASSERT_NEAR(a.joints.t[k], b.joints.t[k], 1e-9) << k;
  EXPECT_EQ(a.joints.q, b.joints.q);
  EXPECT_EQ(a.joints.qd, b.joints.qd);
  EXPECT_EQ(a.joints.tau, b.joints.tau);
  EXPECT_EQ(b.meta.robot, "hyq");
  EXPECT_EQ(b.meta.imu_name, "kvh1775");
  EXPECT_TRUE(b.meta.p_b_imu.isApprox(a.meta.p_b_imu, 1e-12));
  EXPECT_TRUE(b.meta.R_b_imu.isApprox(a.meta.R_b_imu, 1e-12));
  EXPECT_FALSE(b.groundtruth.has_value());
  EXPECT_FALSE(fs::exists(out / "feet.csv"));

  const json report = readJson(out / "import.json");
  EXPECT_EQ(report["t_origin_ns"], 1700000000LL * 1000000000LL);
  EXPECT_EQ(streamOf(report, "imu.csv")["rows"], a.imu.size());
  EXPECT_EQ(streamOf(report, "imu.csv")["duplicates"], 0);
  EXPECT_EQ(streamOf(report, "joints.csv")["topic"], "/joint_states");
  EXPECT_EQ(streamOf(report, "joints.csv")["type"], "sensor_msgs/JointState");

  log = cli("validate " + out.string(), code);
  EXPECT_EQ(code, 0) << log;
  log = cli("run --dataset " + out.string() + " --estimator filter --out " + (dir.path() / "run").string(), code);
  EXPECT_EQ(code, 0) << log;
  EXPECT_TRUE(fs::exists(dir.path() / "run" / "filter" / "trajectory.csv")) << log;
}

// Renamed, reordered, signed, scaled and offset joints map back to the robot's; a joint the
// robot lacks is ignored; the first of two messages with one stamp is kept, messages received
// out of stamp order are sorted; the gap is reported.
TEST(BagImport, MixedBagWithHeaderTime) {
  const TempDir dir;
  const fs::path map = dir.write("mixed.yaml", mixedMap()), out = dir.path() / "out";
  int code = -1;
  const std::string log = cli(importCmd(bagPath("import_mixed.bag"), map, out), code);
  ASSERT_EQ(code, 0) << log;
  const auto ds = proprio::data::readDataset(out);
  const json& want = importExpected();
  expectRows(imuRows(ds), want["mixed_imu_header"], 1e-12, "imu");
  expectRows(jointRows(ds, want["hyq_joints"]), want["mixed_joints"], 1e-12, "joints");
  ASSERT_TRUE(ds.groundtruth.has_value());
  std::vector<std::vector<double>> gt;
  for (std::size_t k = 0; k < ds.groundtruth->size(); ++k) {
    const auto& p = ds.groundtruth->p_w_b[k];
    const auto& q = ds.groundtruth->q_w_b[k];
    gt.push_back({ds.groundtruth->t[k], p.x(), p.y(), p.z(), q.w(), q.x(), q.y(), q.z()});
  }
  expectRows(gt, want["mixed_groundtruth"], 1e-12, "groundtruth");

  const json report = readJson(out / "import.json");
  const json& imu = streamOf(report, "imu.csv");
  EXPECT_EQ(imu["messages"], 56);
  EXPECT_EQ(imu["rows"], 55);
  EXPECT_EQ(imu["duplicates"], 1);
  EXPECT_EQ(imu["out_of_order"], 1);
  EXPECT_EQ(imu["time"], "header");
  EXPECT_NEAR(imu["rate_hz"].get<double>(), 100.0, 1e-6);
  EXPECT_NEAR(imu["t_first"].get<double>(), 0.25, 1e-12);
  ASSERT_EQ(imu["gaps"].size(), 1u);
  EXPECT_NEAR(imu["gaps"][0]["t"].get<double>(), 0.25 + 0.29, 1e-9);
  EXPECT_NEAR(imu["gaps"][0]["length_s"].get<double>(), 0.06, 1e-9);
  EXPECT_EQ(streamOf(report, "joints.csv")["duplicates"], 0);
  EXPECT_EQ(streamOf(report, "groundtruth.csv")["type"], "geometry_msgs/PoseStamped");
  // The printed report has the same counts.
  EXPECT_TRUE(std::regex_search(log, std::regex("imu\\.csv +/imu +header +56 +55 +1 +1 +100\\.0"))) << log;
  EXPECT_NE(log.find("gap in imu.csv: 0.060000 s after t = 0.540000 s"), std::string::npos) << log;
}

// With time: receive the receive times are the stamps: the duplicate is a sample of its own and
// nothing is out of order.
TEST(BagImport, ReceiveTime) {
  const TempDir dir;
  const fs::path map = dir.write("mixed.yaml", mixedMap("", "receive")), out = dir.path() / "out";
  int code = -1;
  const std::string log = cli(importCmd(bagPath("import_mixed.bag"), map, out), code);
  ASSERT_EQ(code, 0) << log;
  const auto ds = proprio::data::readDataset(out);
  expectRows(imuRows(ds), importExpected()["mixed_imu_receive"], 1e-12, "imu");
  const json imu = streamOf(readJson(out / "import.json"), "imu.csv");
  EXPECT_EQ(imu["rows"], 56);
  EXPECT_EQ(imu["duplicates"], 0);
  EXPECT_EQ(imu["out_of_order"], 0);
  EXPECT_EQ(imu["time"], "receive");
  // A stream may override the map's time: joints by header, imu by receive.
  const fs::path map2 = dir.write("mixed2.yaml", std::regex_replace(mixedMap("", "receive"), std::regex("topic: /joint_states"),
                                                                    "topic: /joint_states\n  time: header"));
  const fs::path out2 = dir.path() / "out2";
  ASSERT_EQ((cli(importCmd(bagPath("import_mixed.bag"), map2, out2), code), code), 0);
  const auto ds2 = proprio::data::readDataset(out2);
  expectRows(jointRows(ds2, importExpected()["hyq_joints"]), importExpected()["mixed_joints"], 1e-12, "joints");
}

// Ground truth from geometry_msgs/TransformStamped and nav_msgs/Odometry by their defaults, and
// from explicit paths; the library API gives the same dataset the CLI writes.
TEST(BagImport, GroundTruthTypes) {
  const TempDir dir;
  const proprio::bag::BagReader bag(bagPath("import_mixed.bag"));
  for (const std::string gt : {"{topic: /gt_tf}", "{topic: /gt_odom}",
                               "{topic: /gt_odom, position: [pose.pose.position.x, pose.pose.position.y, pose.pose.position.z], "
                               "orientation: pose.pose.orientation}"}) {
    const auto map = proprio::bag::parseImportMapString(mixedMap("groundtruth: " + gt + "\n"), "m.yaml", dir.path());
    const auto r = proprio::bag::importBag(bag, map);
    ASSERT_TRUE(r.dataset.groundtruth.has_value()) << gt;
    const auto& want = importExpected()["mixed_groundtruth"];
    ASSERT_EQ(r.dataset.groundtruth->size(), want.size()) << gt;
    for (std::size_t k = 0; k < want.size(); ++k) {
      EXPECT_NEAR(r.dataset.groundtruth->p_w_b[k].x(), want[k][1].get<double>(), 1e-12) << gt;
      EXPECT_NEAR(r.dataset.groundtruth->q_w_b[k].w(), want[k][4].get<double>(), 1e-12) << gt;
      EXPECT_NEAR(r.dataset.groundtruth->q_w_b[k].z(), want[k][7].get<double>(), 1e-12) << gt;
    }
  }
}

// The shipped Cerberus-style Go1 map: joints by index in the Unitree SDK order into a robot whose
// legs are in another order, foot forces from effort[12..15] into feet.csv.
TEST(BagImport, Go1CerberusMapWithFootForces) {
  const TempDir dir;
  const fs::path robot = writeGo1NamedRobot(dir), out = dir.path() / "out";
  int code = -1;
  const std::string log = cli(importCmd(bagPath("import_cerberus.bag"), kMaps + "/go1_cerberus.yaml", out, "--robot " + robot.string()), code);
  ASSERT_EQ(code, 0) << log;
  const auto ds = proprio::data::readDataset(out);
  const json& want = importExpected();
  expectRows(imuRows(ds), want["go1_imu"], 1e-12, "imu");
  expectRows(jointRows(ds, want["go1_joints"]), want["go1_joints_rows"], 1e-12, "joints");
  EXPECT_EQ(ds.meta.imu_name, "imu");
  EXPECT_EQ(ds.meta.robot_config, "go1/robot.yaml");  // copied into the dataset
  EXPECT_TRUE(fs::exists(out / "go1" / "robot.urdf"));

  // feet.csv: t, then <leg>.force in the robot's leg order (FL, FR, RL, RR).
  auto feet = proprio::data::CsvFile::open(out / "feet.csv");
  EXPECT_EQ(feet.columns(), (std::vector<std::string>{"t", "FL.force", "FR.force", "RL.force", "RR.force"}));
  feet.parseRows(0);
  const json& rows = want["go1_feet_rows"];  // t, FR, FL, RR, RL
  ASSERT_EQ(feet.rows(), rows.size());
  for (std::size_t k = 0; k < rows.size(); ++k) {
    EXPECT_NEAR(feet.value(k, 0), rows[k][0].get<double>(), 1e-12);
    EXPECT_EQ(feet.value(k, 1), rows[k][2].get<double>());  // FL
    EXPECT_EQ(feet.value(k, 2), rows[k][1].get<double>());  // FR
    EXPECT_EQ(feet.value(k, 3), rows[k][4].get<double>());  // RL
    EXPECT_EQ(feet.value(k, 4), rows[k][3].get<double>());  // RR
  }
  EXPECT_EQ(streamOf(readJson(out / "import.json"), "feet.csv")["topic"], "/joint_states");
  const std::string validate = cli("validate " + out.string(), code);
  EXPECT_EQ(code, 0) << validate;
}

// A Unitree-like LowState (make_bags.py's custom type): IMU from float32 arrays, joints by index
// through motorState[{i}], feet from footForce[k]; values as the bag's float32 / int16 hold them.
TEST(BagImport, LowStateByIndex) {
  const TempDir dir;
  writeGo1NamedRobot(dir);
  std::string map = "robot: {config: go1/robot.yaml}\n"
                    "imu: {topic: /low_state, gyro: imu.gyroscope, acc: imu.accelerometer, acc_scale: 2}\n"
                    "joints:\n  topic: /low_state\n  q: 'motorState[{i}].q'\n  qd: 'motorState[{i}].dq'\n  tau: 'motorState[{i}].tauEst'\n"
                    "  mapping:\n";
  const std::vector<std::string> sdk = {"FR_hip_joint", "FR_thigh_joint", "FR_calf_joint", "FL_hip_joint", "FL_thigh_joint", "FL_calf_joint",
                                        "RR_hip_joint", "RR_thigh_joint", "RR_calf_joint", "RL_hip_joint", "RL_thigh_joint", "RL_calf_joint"};
  for (std::size_t i = 0; i < sdk.size(); ++i) map += "    - {joint: " + sdk[i] + ", source_index: " + std::to_string(i + 2) + "}\n";
  map += "feet:\n  legs:\n    - {leg: FR, force: 'footForce[0]'}\n    - {leg: FL, force: 'footForce[1]'}\n"
         "    - {leg: RR, force: 'footForce[2]', scale: 0.5}\n    - {leg: RL, force: 'footForce[3]'}\n";
  const fs::path map_path = dir.write("low.yaml", map), out = dir.path() / "out";
  int code = -1;
  const std::string log = cli(importCmd(bagPath("basic_lz4.bag"), map_path, out), code);
  ASSERT_EQ(code, 0) << log;
  const auto ds = proprio::data::readDataset(out);
  const json expected = json::parse(proprio::test::readBytes(bagPath("expected.json")));
  std::vector<json> low;
  for (const auto& m : expected)
    if (m["topic"] == "/low_state") low.push_back(m["fields"]);
  ASSERT_EQ(ds.imu.size(), low.size());
  ASSERT_EQ(ds.joints.size(), low.size());
  auto feet = proprio::data::CsvFile::open(out / "feet.csv");
  feet.parseRows(0);
  ASSERT_EQ(feet.rows(), low.size());
  for (std::size_t k = 0; k < low.size(); ++k) {
    const json& f = low[k];
    const double t = f["header.stamp"][0].get<double>() - 1700000000.0 + 1e-9 * f["header.stamp"][1].get<double>();
    EXPECT_NEAR(ds.imu.t[k], t, 1e-9);
    for (int c = 0; c < 3; ++c) {
      EXPECT_EQ(ds.imu.gyro[k][c], f["imu.gyroscope[" + std::to_string(c) + "]"].get<double>());
      EXPECT_EQ(ds.imu.acc[k][c], 2.0 * f["imu.accelerometer[" + std::to_string(c) + "]"].get<double>());
    }
    for (std::size_t i = 0; i < sdk.size(); ++i) {
      const int j = ds.robot->jointIndex(sdk[i]);
      const std::string m = "motorState[" + std::to_string(i + 2) + "].";
      EXPECT_EQ(ds.joints.q(j, static_cast<Eigen::Index>(k)), f[m + "q"].get<double>());
      EXPECT_EQ(ds.joints.qd(j, static_cast<Eigen::Index>(k)), f[m + "dq"].get<double>());
      EXPECT_EQ(ds.joints.tau(j, static_cast<Eigen::Index>(k)), f[m + "tauEst"].get<double>());
    }
    EXPECT_EQ(feet.value(k, feet.columnIndex("FR.force")), f["footForce[0]"].get<double>());
    EXPECT_EQ(feet.value(k, feet.columnIndex("RR.force")), 0.5 * f["footForce[2]"].get<double>());
    EXPECT_EQ(feet.value(k, feet.columnIndex("RL.force")), f["footForce[3]"].get<double>());
  }
  EXPECT_EQ(streamOf(readJson(out / "import.json"), "joints.csv")["type"], "unitree_legged_msgs/LowState");
}

// An existing output folder is replaced as a whole; an existing file is refused.
TEST(BagImport, OutputReplacedOrRefused) {
  const TempDir dir;
  const fs::path map = dir.write("mixed.yaml", mixedMap("")), out = dir.path() / "out";
  dir.write("out/stale.txt", "old");
  int code = -1;
  std::string log = cli(importCmd(bagPath("import_mixed.bag"), map, out), code);
  ASSERT_EQ(code, 0) << log;
  EXPECT_FALSE(fs::exists(out / "stale.txt"));
  EXPECT_TRUE(fs::exists(out / "import.json"));
  const fs::path file = dir.write("file_out", "x");
  log = cli(importCmd(bagPath("import_mixed.bag"), map, file), code);
  EXPECT_EQ(code, 2) << log;
  EXPECT_NE(log.find("exists and is not a folder"), std::string::npos) << log;
}

// --- errors: exit code 2, the message, nothing written ---------------------------------------

struct ErrorCase {
  std::string name;
  std::string bag;
  std::string map;
  std::vector<std::string> texts;  ///< in the output
  std::string extra = {};
};

TEST(BagImportErrors, ExitTwoWithMessageAndNoOutput) {
  const TempDir dir;
  const std::string mixed = bagPath("import_mixed.bag");
  const std::string bytes = proprio::test::readBytes(mixed);
  const std::string cut = dir.write("cut.bag", bytes.substr(0, bytes.size() / 2)).string();
  const std::string text = dir.write("notes.bag", "not a bag\n").string();
  const std::string plain = "robot: {name: hyq}\nimu: {topic: /imu, mount: kvh1775}\njoints: {topic: /joint_states}\n";
  const std::vector<ErrorCase> cases = {
      {"topic absent", mixed, "robot: {name: hyq}\nimu: {topic: /imu_data, mount: kvh1775}\njoints: {topic: /joint_states}\n",
       {"m.yaml:2:14: error [bad-value]: imu.topic: '/imu_data' is not in import_mixed.bag; its topics: ", "/imu (sensor_msgs/Imu)",
        "/joint_states (sensor_msgs/JointState)", "/mocap (geometry_msgs/PoseStamped)"}},
      {"field absent", mixed, "robot: {name: hyq}\nimu: {topic: /imu, mount: kvh1775, gyro: angular_velocty}\njoints: {topic: /joint_states}\n",
       {"m.yaml:2:42: error [bad-field-path]: imu.gyro: field 'angular_velocty' of /imu (sensor_msgs/Imu) message 1",
        "sensor_msgs/Imu has no field 'angular_velocty' (fields: header, orientation, orientation_covariance, angular_velocity"}},
      {"joint name absent", mixed, plain,
       {"m.yaml:3:9: error [unknown-joint]: joints: joint name 'lf_haa_joint' (for robot joint 'lf_haa_joint') is not in 'name' of "
        "/joint_states (sensor_msgs/JointState) message 1",
        "its names: rh_kfe_joint, LF_KFE, extra_joint"}},
      {"unknown map key", mixed, "robot: {name: hyq}\nimu: {topic: /imu, mount: kvh1775}\njoints: {topic: /joint_states, maping: []}\n",
       {"m.yaml:3:32: error [bad-value]: unknown key 'maping' in joints"}},
      {"truncated bag", cut, mixedMap(""), {"cut.bag:", "error [truncated]"}},
      {"not a bag", text, mixedMap(""), {"notes.bag:", "error [not-a-bag]"}},
      {"no torque field", bagPath("basic_none.bag"),
       "robot: {config: go1/robot.yaml}\nimu: {topic: /imu, mount: imu}\njoints: {topic: /low_state, q: 'motorState[{i}].q', qd: "
       "'motorState[{i}].dq'}\n",
       {"m.yaml:3:9: error [missing-key]: joints.tau: /low_state is a unitree_legged_msgs/LowState, not a sensor_msgs/JointState",
        "joints.csv requires tau for every joint (datasets/FORMAT.md): the map needs a torque field"}},
      {"empty effort", mixed, std::regex_replace(mixedMap(""), std::regex("topic: /joint_states"), "topic: /joint_states_no_effort"),
       {"error [bad-field-path]: joints.tau of joint", "field 'effort[", "out of range",
        "joints.csv requires a torque for every joint, datasets/FORMAT.md"}},
      {"non-finite", mixed, std::regex_replace(mixedMap(""), std::regex("topic: /imu,"), "topic: /imu_nan,"),
       {"import_mixed.bag: error [non-finite]: imu: /imu_nan (sensor_msgs/Imu) message 4 (receive time 1700000000.280005000): "
        "field 'angular_velocity.y' is nan"}},
      {"zero stamp", mixed, std::regex_replace(mixedMap(""), std::regex("topic: /imu,"), "topic: /imu_unstamped,"),
       {"error [bad-value]: imu: /imu_unstamped (sensor_msgs/Imu) message 1", "header.stamp is 0", "use time: receive"}},
      {"unknown robot joint", mixed, std::regex_replace(mixedMap(""), std::regex("joint: rf_haa_joint"), "joint: rf_hax_joint"),
       {"error [unknown-joint]: joints.mapping: the robot has no joint 'rf_hax_joint' (its joints: lf_haa_joint"}},
      {"robot joint not mapped", mixed, std::regex_replace(mixedMap(""), std::regex("    - \\{joint: rf_haa_joint\\}\n"), ""),
       {"m.yaml:7:5: error [missing-joint]: joints.mapping: robot joints without a source: rf_haa_joint"}},
      {"unknown robot", mixed, std::regex_replace(mixedMap(""), std::regex("name: hyq"), "name: hyx"),
       {"m.yaml:1:15: error [bad-value]: unknown robot 'hyx' (shipped robots: hyq"}},
      {"unknown imu mount", mixed, std::regex_replace(mixedMap(""), std::regex("mount: kvh1775"), "mount: kvh"),
       {"error [bad-value]: imu.mount: the robot has no IMU 'kvh' (its IMUs: kvh1775, gx5)"}},
      {"no imu mount", mixed, std::regex_replace(mixedMap(""), std::regex(", mount: kvh1775"), ""),
       {"error [missing-key]: imu: give 'mount' (an IMU of the robot config: kvh1775, gx5)"}},
      {"--robot neither a name nor a file", mixed, mixedMap(""), {"nope.yaml: error [io]: --robot: neither a shipped robot (hyq) nor an existing robot.yaml"},
       "--robot nope.yaml"},
      {"foot field index out of range", bagPath("basic_none.bag"),
       "robot: {config: go1/robot.yaml}\nimu: {topic: /imu}\njoints: {topic: /joint_states}\nfeet:\n  topic: /low_state\n  time: header\n"
       "  legs: [{leg: FR, force: 'footForce[0]'}, {leg: FL, force: 'footForce[1]'}, {leg: RR, force: 'footForce[9]'}, "
       "{leg: RL, force: 'footForce[3]'}]\n",
       {"m.yaml:7:78: error [bad-field-path]: feet.legs 'RR': field 'footForce[9]' of /low_state (unitree_legged_msgs/LowState)",
        "out of range"}},
  };
  writeGo1NamedRobot(dir);
  for (const auto& c : cases) {
    SCOPED_TRACE(c.name);
    const fs::path map = dir.write("m.yaml", c.map), out = dir.path() / "sub" / "out";
    int code = -1;
    // Run from the temporary folder so that the map is m.yaml in messages.
    const std::string log = runCommand("cd " + dir.path().string() + " && " + PROPRIO_CLI + " " + importCmd(c.bag, "m.yaml", out, c.extra), code);
    EXPECT_EQ(code, 2) << log;
    for (const auto& t : c.texts) EXPECT_NE(log.find(t), std::string::npos) << "want: " << t << "\ngot: " << log;
    EXPECT_EQ(log.find(".tmp."), std::string::npos) << log;
    expectNothingWritten(out);
  }
}

}  // namespace
