// Sensor faults x estimators (issue: reliability): a simulated 20 s trot (home engine on rigid
// ground, MuJoCo on foam) with one fault at 10 s,
// written by `proprio faults`, re-estimated by `proprio run --estimator all`. For every fault and
// every estimator: the run succeeds (the writers refuse any non-finite value, so every output is
// finite), the holes are counted and warned about in run.json, and the errors that can recover
// do: velocity and tilt RMS over [end + 4, end + 5] s of the fault are within twice their level
// over the 5 s before it (plus a floor: 0.02 m/s, 0.05 deg); a fault over the whole log (a sensor
// range the motion exceeds) is compared with the run without it over [14, 15] s. The faults the
// sensor monitor (legged/sensor_monitor.hpp) or the estimators detect are counted in run.json and
// warned about. Position does not recover (what was
// lost in a hole is lost): the z error the fault added (change of the z error from before the
// fault to 4 s after it, minus the same change without the fault, in mm) is printed, not
// bounded. The table printed is the README's.
#include <gtest/gtest.h>
#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <map>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "../common/run_command.hpp"
#include "proprio/datasets/io.hpp"
#include "proprio/datasets/outputs.hpp"
#include "proprio/eval/association.hpp"

namespace fs = std::filesystem;

namespace {

using proprio::test::runCommand;
const std::string kCli = PROPRIO_CLI;
const std::vector<std::string> kEstimators = {"filter", "filter_terrain", "smoother", "smoother_terrain", "batch",
                                              "batch_terrain"};
constexpr double kFaultT = 10.0;  // [s] from the log's start

struct FaultCase {
  std::string name;
  std::string yaml;       // one entry of the spec's list
  double end_s;           // end of the fault [s from the start]
  const char* counted;    // the run.json statistic that must be > 0 (nullptr: none)
};

const std::vector<FaultCase>& cases() {
  static const std::vector<FaultCase> c = {
      {"imu_gap_0.1s", "{kind: imu_gap, t: 10, duration: 0.1}", 10.1, "time_gaps"},
      {"imu_gap_2s", "{kind: imu_gap, t: 10, duration: 2}", 12.0, "time_gaps"},
      {"joint_gap_0.5s", "{kind: joint_gap, t: 10, duration: 0.5}", 10.5, "joint_gap_samples"},
      {"clock_jump_1s", "{kind: clock_jump, t: 10, jump: 1}", 11.0, "time_gaps"},
      {"stuck_encoder_1s", "{kind: stuck_encoder, t: 10, duration: 1, joint: lf_kfe_joint}", 11.0, "stuck_encoders"},
      {"encoder_spike", "{kind: encoder_spike, t: 10, joint: lf_kfe_joint, value: 0.5}", 10.0, "encoder_spikes"},
      {"dead_torque_1s", "{kind: dead_torque, t: 10, duration: 1, joint: all}", 11.0, "dead_torques"},
      // The trot in place turns at about 1e-3 rad/s: a range of 5e-4 rad/s clips most readings.
      {"gyro_saturation_1s", "{kind: gyro_saturation, t: 10, duration: 1, value: 0.0005}", 11.0, nullptr},
      {"acc_saturation_1s", "{kind: acc_saturation, t: 10, duration: 1, value: 10.5}", 11.0, nullptr},
      // A sensor whose range the trot exceeds, the whole log (the monitor sees it sit at its range).
      {"acc_range_10.5", "{kind: acc_saturation, t: 0, duration: 100, value: 10.5}", 0.0, "imu_saturations"},
  };
  return c;
}

/// Recoveries not met today, printed NOT and asserted not met (so that a fix shows): an
/// accelerometer clipped at 10.5 m/s^2 for the whole log (every stance impact clips) biases the
/// terrain-aware variants' velocity on the home engine (filter_terrain 0.19 m/s RMS against 0.013,
/// smoother_terrain 0.046): the clipped samples carry no flag, so they enter at full weight.
bool knownUnmet(const std::string& key) {
  static const std::vector<std::string> list = {"home_rigid/acc_range_10.5/filter_terrain",
                                                "home_rigid/acc_range_10.5/smoother_terrain"};
  return std::find(list.begin(), list.end(), key) != list.end();
}

struct Errors {
  double v_pre = 0, v_post = 0, tilt_pre = 0, tilt_post = 0;  // RMS [m/s], [deg]
  double dz_fault = 0;  // z error change across the fault [m]
};

double tiltDeg(const proprio::Quat& a, const proprio::Quat& b) {
  const proprio::Vec3 za = a * proprio::Vec3::UnitZ(), zb = b * proprio::Vec3::UnitZ();
  return std::atan2(za.cross(zb).norm(), za.dot(zb)) * 180.0 / M_PI;
}

Errors errorsOf(const proprio::data::GroundTruthStream& gt, const fs::path& trajectory, double t_begin, double t_end) {
  const auto est = proprio::data::readTrajectoryCsv(trajectory);
  const auto a = proprio::eval::associate(gt, est, 0.05);
  Errors e;
  double sv0 = 0, st0 = 0, sv1 = 0, st1 = 0;
  int n0 = 0, n1 = 0;
  double ez_before = NAN, ez_after = NAN;
  for (std::size_t k = 0; k < a.size(); ++k) {
    const double t = a.t[k] - gt.t.front();
    const double ev = (a.v_est[k] - a.v_gt[k]).norm(), et = tiltDeg(a.q_est[k], a.q_gt[k]);
    const double ez = a.p_est[k].z() - a.p_gt[k].z();
    if (t >= t_begin - 5.0 && t < t_begin) {
      sv0 += ev * ev;
      st0 += et * et;
      ++n0;
      ez_before = ez;
    }
    if (t >= t_end + 4.0 && t < t_end + 5.0) {
      sv1 += ev * ev;
      st1 += et * et;
      ++n1;
      if (std::isnan(ez_after)) ez_after = ez;
    }
  }
  if (n0 > 0 && n1 > 0) {
    e.v_pre = std::sqrt(sv0 / n0);
    e.tilt_pre = std::sqrt(st0 / n0);
    e.v_post = std::sqrt(sv1 / n1);
    e.tilt_post = std::sqrt(st1 / n1);
    e.dz_fault = ez_after - ez_before;
  } else {
    e.v_post = e.tilt_post = INFINITY;
  }
  return e;
}

struct LogCase {
  std::string engine, terrain;
};

class Faults : public ::testing::TestWithParam<LogCase> {};

TEST_P(Faults, EveryEstimatorSurvivesEveryFaultAndRecovers) {
  const LogCase& lc = GetParam();
  const fs::path base =
      fs::temp_directory_path() / ("proprio_faults_" + lc.engine + "_" + lc.terrain + "_" + std::to_string(::getpid()));
  fs::remove_all(base);
  fs::create_directories(base);
  int code = 0;
  const std::string log = (base / "log").string();
  std::string out = runCommand(
      kCli + " simulate --engine " + lc.engine + " --terrain " + lc.terrain + " --duration 20 --seed 3 --out " + log, code);
  ASSERT_EQ(code, 0) << out;
  const proprio::data::Dataset clean = proprio::data::readDataset(log);
  out = runCommand(kCli + " run --dataset " + log + " --estimator all --out " + (base / "clean").string(), code);
  ASSERT_EQ(code, 0) << out;
  {
    // No fault, no warning (the monitor's rules do not fire on a healthy log).
    std::ifstream rj(base / "clean" / "run.json");
    const nlohmann::json run = nlohmann::json::parse(rj);
    EXPECT_TRUE(run["dataset_warnings"].empty()) << run["dataset_warnings"].dump();
    for (const std::string& e : kEstimators) EXPECT_TRUE(run["estimators"][e]["warnings"].empty()) << e << ": " << run["estimators"][e]["warnings"].dump();
  }

  std::printf("\n%s engine, %s ground, trotting in place:\n| fault | %s |\n|---|", lc.engine.c_str(), lc.terrain.c_str(),
              "filter | filter_terrain | smoother | smoother_terrain | batch | batch_terrain");
  for (std::size_t i = 0; i < kEstimators.size(); ++i) std::printf("---|");
  std::printf("\n");
  for (const FaultCase& fc : cases()) {
    const fs::path dir = base / fc.name;
    {
      std::ofstream spec(base / (fc.name + ".yaml"));
      spec << "faults:\n  - " << fc.yaml << "\n";
    }
    out = runCommand(kCli + " faults --spec " + (base / (fc.name + ".yaml")).string() + " " + log + " " +
                         (dir / "data").string(),
                     code);
    ASSERT_EQ(code, 0) << fc.name << ": " << out;
    out = runCommand(kCli + " run --dataset " + (dir / "data").string() + " --estimator all --out " + (dir / "run").string(),
                     code);
    ASSERT_EQ(code, 0) << fc.name << ": every output finite (the writers refuse non-finite values): " << out;
    std::ifstream rj(dir / "run" / "run.json");
    const nlohmann::json run = nlohmann::json::parse(rj);
    const proprio::data::Dataset faulty = proprio::data::readDataset(dir / "data");
    std::printf("| %s |", fc.name.c_str());
    for (const std::string& e : kEstimators) {
      const nlohmann::json& entry = run["estimators"][e];
      if (fc.counted != nullptr) {
        EXPECT_GT(entry["stats"].value(fc.counted, 0.0), 0.0) << fc.name << " / " << e << ": " << fc.counted;
        EXPECT_FALSE(entry["warnings"].empty()) << fc.name << " / " << e << ": a warning in run.json";
      }
      const bool whole_log = fc.end_s <= 0.0;  // no before and after: against the run without the fault
      const Errors r = whole_log ? errorsOf(*faulty.groundtruth, dir / "run" / e / "trajectory.csv", 15.0, 10.0)
                                 : errorsOf(*faulty.groundtruth, dir / "run" / e / "trajectory.csv", kFaultT, fc.end_s);
      const Errors c0 = errorsOf(*clean.groundtruth, base / "clean" / e / "trajectory.csv", 15.0, 10.0);
      const double v_ref = whole_log ? c0.v_post : r.v_pre, t_ref = whole_log ? c0.tilt_post : r.tilt_pre;
      const bool v_ok = r.v_post <= 2.0 * v_ref + 0.02;
      const bool t_ok = r.tilt_post <= 2.0 * t_ref + 0.05;
      const std::string key = lc.engine + "_" + lc.terrain + "/" + fc.name + "/" + e;
      if (knownUnmet(key)) {
        EXPECT_FALSE(v_ok && t_ok) << key << " is listed as not met but is met now";
      } else {
        EXPECT_TRUE(v_ok) << key << ": velocity RMS " << r.v_post << " m/s after, " << v_ref << " before";
        EXPECT_TRUE(t_ok) << key << ": tilt RMS " << r.tilt_post << " deg after, " << t_ref << " before";
      }
      // The z error the fault added: across the same window, against the run without it.
      const Errors c = whole_log ? c0 : errorsOf(*clean.groundtruth, base / "clean" / e / "trajectory.csv", kFaultT, fc.end_s);
      std::printf(" %s %+.0f |", v_ok && t_ok ? "ok" : "NOT", 1e3 * (r.dz_fault - c.dz_fault));
    }
    std::printf("\n");
  }
  fs::remove_all(base);
}

// Physical events (sim/events.hpp, SIMULATION.md §12), simulated with their ground truth: a push
// (both engines) and a slipping foot (home engine), at 10 s of a 20 s trot in place. Same checks
// as the sensor faults: every estimator's run succeeds (every output finite), the slip is counted
// (slip_episodes) and warned about, and velocity and tilt RMS over [end + 4, end + 5] s are
// within twice their level over the 5 s before (plus the same floors). Printed per cell: ok/NOT
// and the velocity RMS after over before.
struct EventCase {
  std::string name;
  std::string home, mujoco;  // `proprio simulate --event` spec per engine ("": not on that engine)
  double end_s;              // end of the event [s from the start] (slip: its touchdown is within a gait cycle)
  const char* counted_home;  // the run.json statistic that must be > 0 (nullptr: none)
  const char* counted_mujoco;
  double min_flight_s = 0.0;  // > 0: flight_time_s in run.json must reach it where counted (every estimator)
};

// Magnitudes: what each engine's trot controller takes back. The home engine takes 0.5 m/s along
// x; 0.5 m/s sideways takes its point feet beyond the legs' reach (joint-limit samples, joint
// readings out of range), 0.3 m/s does not. MuJoCo's HyQ on foam sways sideways for about 7 s
// after 0.3 m/s (0.17 m peak to peak) and falls 9 s after 0.5 m/s; 0.2 m/s sways 0.05 m.
// A hop (1 m/s up over 50 ms) lifts every foot off the home engine's rigid ground for about
// 0.15 s (the stance legs push their feet down, a longer flight is not reached); on MuJoCo's
// foam the feet stay in contact (the foam follows them up): no flight there, the vertical push alone.
// A lift (a hoist, 0.5 s hold): the controller keeps stepping and its swing feet reach down to
// their footholds, so the flight is shorter than the hold, not the 0.5 s of issue 15
// (sim/test_events). Home: 0.05 m, no foot in contact for 0.17 s in the truth, counted 0.14 s;
// from 0.1 m its point feet go beyond the legs' range (joint-limit samples, joint readings out
// of range and rejected, the estimators drift by metres). MuJoCo on foam: 0.3 m (the legs'
// reach; 0.066 s at 0.25 m), 0.26 s in the truth; the estimators count 0.10 s (filter, smoother,
// batch) or none (the terrain variants): not asserted. MuJoCo's slip: LF on a patch of friction
// 0.01 for 0.25 s from its touchdown; the foot slides a few mm, under the slip detector's
// threshold: not counted.
const std::vector<EventCase>& eventCases() {
  static const std::vector<EventCase> c = {
      {"push_x", "push:t=10,dv=0.5,0,0", "push:t=10,dv=0.2,0,0", 10.02, nullptr, nullptr},
      {"push_y", "push:t=10,dv=0,0.3,0", "push:t=10,dv=0,0.2,0", 10.02, nullptr, nullptr},
      {"hop", "push:t=10,dv=0,0,1,duration=0.05", "push:t=10,dv=0,0,1,duration=0.05", 10.2, "flight_phases", nullptr},
      {"slip_LF", "slip:t=10,leg=LF,distance=0.1,0,duration=0.25", "slip:t=10,leg=LF,friction=0.01,duration=0.25", 11.0,
       "slip_episodes", nullptr},
      {"lift", "lift:t=10,duration=0.5,height=0.05", "lift:t=10,duration=0.5,height=0.3", 11.0, "flight_phases", nullptr,
       0.1},
  };
  return c;
}

/// Not met today, printed NOT and asserted not met: after a push on MuJoCo's foam the robot sways
/// sideways for seconds, and the plain filter's attitude (the accelerometer as the gravity
/// direction, eq. 5-6) takes the sway's acceleration for tilt and its bias estimate runs to
/// 0.02 rad/s: tilt RMS 0.44 / 0.46 deg over [14, 15] s against 0.16 before (filter and
/// filter_terrain share the attitude). The smoothers are not affected. The filter's existing
/// option nlo.remove_legodom_acceleration: true (off by default) takes it to 0.17 deg.
bool knownUnmetEvent(const std::string& key) {
  static const std::vector<std::string> list = {"mujoco_soft/push_x/filter", "mujoco_soft/push_x/filter_terrain",
                                                "mujoco_soft/push_y/filter", "mujoco_soft/push_y/filter_terrain"};
  return std::find(list.begin(), list.end(), key) != list.end();
}

TEST_P(Faults, EveryEstimatorSurvivesEveryPhysicalEventAndRecovers) {
  const LogCase& lc = GetParam();
  const fs::path base = fs::temp_directory_path() /
                        ("proprio_events_" + lc.engine + "_" + lc.terrain + "_" + std::to_string(::getpid()));
  fs::remove_all(base);
  fs::create_directories(base);
  std::printf("\n%s engine, %s ground, trotting in place, physical events:\n| event | %s |\n|---|", lc.engine.c_str(),
              lc.terrain.c_str(), "filter | filter_terrain | smoother | smoother_terrain | batch | batch_terrain");
  for (std::size_t i = 0; i < kEstimators.size(); ++i) std::printf("---|");
  std::printf("\n");
  for (const EventCase& ec : eventCases()) {
    const bool home = lc.engine == "home";
    const std::string& spec = home ? ec.home : ec.mujoco;
    const char* counted = home ? ec.counted_home : ec.counted_mujoco;
    if (spec.empty()) continue;
    const fs::path dir = base / ec.name;
    int code = 0;
    std::string out = runCommand(kCli + " simulate --engine " + lc.engine + " --terrain " + lc.terrain +
                                     " --duration 20 --seed 3 --event " + spec + " --out " + (dir / "data").string(),
                                 code);
    ASSERT_EQ(code, 0) << ec.name << ": " << out;
    out = runCommand(kCli + " run --dataset " + (dir / "data").string() + " --estimator all --out " + (dir / "run").string(),
                     code);
    ASSERT_EQ(code, 0) << ec.name << ": every output finite (the writers refuse non-finite values): " << out;
    std::ifstream rj(dir / "run" / "run.json");
    const nlohmann::json run = nlohmann::json::parse(rj);
    const proprio::data::Dataset data = proprio::data::readDataset(dir / "data");
    std::printf("| %s `%s` |", ec.name.c_str(), spec.c_str());
    for (const std::string& e : kEstimators) {
      const nlohmann::json& entry = run["estimators"][e];
      if (counted != nullptr) {
        EXPECT_GT(entry["stats"].value(counted, 0.0), 0.0) << ec.name << " / " << e << ": " << counted;
        EXPECT_FALSE(entry["warnings"].empty()) << ec.name << " / " << e << ": a warning in run.json";
      }
      if (counted != nullptr && ec.min_flight_s > 0.0) {
        EXPECT_GE(entry["stats"].value("flight_time_s", 0.0), ec.min_flight_s) << ec.name << " / " << e << ": flight_time_s";
      }
      const Errors r = errorsOf(*data.groundtruth, dir / "run" / e / "trajectory.csv", kFaultT, ec.end_s);
      const bool v_ok = r.v_post <= 2.0 * r.v_pre + 0.02;
      const bool t_ok = r.tilt_post <= 2.0 * r.tilt_pre + 0.05;
      const std::string key = lc.engine + "_" + lc.terrain + "/" + ec.name + "/" + e;
      if (knownUnmetEvent(key)) {
        EXPECT_FALSE(v_ok && t_ok) << key << " is listed as not met but is met now";
      } else {
        EXPECT_TRUE(v_ok) << key << ": velocity RMS " << r.v_post << " m/s after, " << r.v_pre << " before";
        EXPECT_TRUE(t_ok) << key << ": tilt RMS " << r.tilt_post << " deg after, " << r.tilt_pre << " before";
      }
      std::printf(" %s %.1fx |", v_ok && t_ok ? "ok" : "NOT", r.v_post / r.v_pre);
    }
    std::printf("\n");
  }
  fs::remove_all(base);
}

// A bad spec is an error at its line and column (exit 2, nothing written); a joints.csv that
// ends early is said, with the spans, in the summary and run.json.
TEST(FaultsCli, BadSpecsAndEarlyEndingStreams) {
  const fs::path base = fs::temp_directory_path() / ("proprio_faults_cli_" + std::to_string(::getpid()));
  fs::remove_all(base);
  fs::create_directories(base);
  int code = 0;
  const std::string log = (base / "log").string();
  std::string out = runCommand(kCli + " simulate --duration 6 --seed 3 --out " + log, code);
  ASSERT_EQ(code, 0) << out;
  const auto spec = [&](const std::string& name, const std::string& text) {
    std::ofstream(base / name) << text;
    return (base / name).string();
  };
  const struct {
    std::string text, expected;
  } bad[] = {
      {"faults:\n  - {kind: imu_gpa, t: 1}\n", ":2:12: error [bad-value]: unknown fault kind 'imu_gpa'"},
      {"faults:\n  - {kind: imu_gap, t: 1}\n", ":2:5: error [missing-key]"},
      {"faults:\n  - {kind: imu_gap, t: 1, duration: -2}\n", "'duration' must be > 0"},
      {"faults:\n  - {kind: stuck_encoder, t: 1, duration: 1, joint: knee}\n", "unknown joint 'knee'"},
      {"faults:\n  - {kind: imu_gap, t: 100, duration: 1}\n", "starts after the log's end"},
      {"faults:\n  - {kind: clock_jump, t: 1, jump: 1, duration: 2}\n", "'duration' does not apply to clock_jump"},
  };
  int i = 0;
  for (const auto& b : bad) {
    const std::string dst = (base / ("bad" + std::to_string(i))).string();
    out = runCommand(kCli + " faults --spec " + spec("bad" + std::to_string(i++) + ".yaml", b.text) + " " + log + " " + dst + " 2>&1",
                     code);
    EXPECT_EQ(code, 2) << out;
    EXPECT_NE(out.find(b.expected), std::string::npos) << out;
    EXPECT_FALSE(fs::exists(dst)) << out;
    EXPECT_EQ(out.find(".tmp."), std::string::npos) << out;
  }
  // joints.csv cut at 2 s of 6: the run covers 0..2 s and says so.
  const std::string cut = (base / "cut").string();
  fs::copy(log, cut, fs::copy_options::recursive);
  {
    std::ifstream in(base / "log" / "joints.csv");
    std::ofstream o(base / "cut" / "joints.csv");
    std::string line;
    std::getline(in, line);
    o << line << "\n";
    while (std::getline(in, line) && std::stod(line.substr(0, line.find(','))) <= 2.0) o << line << "\n";
  }
  out = runCommand(kCli + " run --dataset " + cut + " --out " + (base / "run").string(), code);
  ASSERT_EQ(code, 0) << out;
  EXPECT_NE(out.find("warning: joints.csv ends at 2.000 s, 4.000 s before imu.csv (6.000 s): the estimators ran over 0.000 .. 2.000 s"),
            std::string::npos)
      << out;
  std::ifstream rj(base / "run" / "run.json");
  const nlohmann::json run = nlohmann::json::parse(rj);
  ASSERT_EQ(run["dataset_warnings"].size(), 1u) << run.dump(2);
  fs::remove_all(base);
}

INSTANTIATE_TEST_SUITE_P(Logs, Faults, ::testing::Values(LogCase{"home", "rigid"}, LogCase{"mujoco", "soft"}),
                         [](const ::testing::TestParamInfo<LogCase>& p) { return p.param.engine + "_" + p.param.terrain; });

}  // namespace
