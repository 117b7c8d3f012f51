// Runs the real `proprio` binary the way a user does and checks what the brief promises of every
// command: exit code 0 / 2, `file:line:column` in the message, and no partial output on failure.
#include <gtest/gtest.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cstdio>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>

#include "proprio/datasets/outputs.hpp"
#include "unitree_like_urdf.hpp"

namespace fs = std::filesystem;

namespace {

struct Result {
  int code = -1;
  std::string output;  // stdout and stderr together
};

Result runCli(const std::string& args) {
  const std::string cmd = std::string(PROPRIO_CLI) + " " + args + " 2>&1";
  Result r;
  FILE* pipe = ::popen(cmd.c_str(), "r");
  if (pipe == nullptr) return r;
  char buf[4096];
  while (std::fgets(buf, sizeof buf, pipe) != nullptr) r.output += buf;
  const int status = ::pclose(pipe);
  r.code = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  return r;
}

class CliTest : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::temp_directory_path() / ("proprio_cli_" + std::to_string(::getpid()) + "_" +
                                        ::testing::UnitTest::GetInstance()->current_test_info()->name());
    fs::remove_all(dir_);
    fs::create_directories(dir_);
  }
  void TearDown() override { fs::remove_all(dir_); }

  /// A small simulated dataset (rigid, 4 s), written by the CLI itself.
  fs::path simulated(const std::string& name) {
    const fs::path out = dir_ / name;
    const Result r = runCli("simulate --terrain rigid --duration 4 --seed 3 --out " + out.string());
    EXPECT_EQ(r.code, 0) << r.output;
    return out;
  }

  /// The text with fields [first, last) of every line left out (0-based).
  static std::string withoutFields(const std::string& text, char sep, std::size_t first, std::size_t last) {
    std::string out;
    std::stringstream lines(text);
    std::string line;
    while (std::getline(lines, line)) {
      std::size_t field = 0;
      for (char c : line) {
        if (c == sep) ++field;
        if (field < first || field >= last) out += c;
      }
      out += '\n';
    }
    return out;
  }

  static std::string slurp(const fs::path& p) {
    std::ifstream in(p, std::ios::binary);
    std::stringstream ss;
    ss << in.rdbuf();
    return ss.str();
  }

  /// Replaces field `index` of 1-based line `line` of a CSV file by `text`; returns its column.
  static std::size_t setField(const fs::path& p, int line, std::size_t index, const std::string& text) {
    std::string t = slurp(p);
    std::size_t pos = 0;
    for (int l = 1; l < line; ++l) pos = t.find('\n', pos) + 1;
    std::size_t b = pos;
    for (std::size_t i = 0; i < index; ++i) b = t.find(',', b) + 1;
    const std::size_t e = t.find_first_of(",\n", b);
    t.replace(b, e - b, text);
    std::ofstream(p, std::ios::binary | std::ios::trunc) << t;
    return b - pos + 1;
  }

  static std::size_t entries(const fs::path& p) {
    std::size_t n = 0;
    for ([[maybe_unused]] const auto& e : fs::directory_iterator(p)) ++n;
    return n;
  }

  fs::path dir_;
};

TEST_F(CliTest, RobotInfoPrintsTheHyqTable) {
  const Result r = runCli("robot-info --robot hyq");
  ASSERT_EQ(r.code, 0) << r.output;
  EXPECT_NE(r.output.find("4 legs, 12 actuated joints"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("lf_foot"), std::string::npos);
}

TEST_F(CliTest, RobotInfoShowsTheBaseAndTheMergedLinks) {
  // A published-style description: trunk below a massless root `base` through a fixed joint.
  std::ofstream(dir_ / "robot.urdf") << proprio::test::unitreeLikeUrdf();
  std::ofstream(dir_ / "trunk.yaml") << proprio::test::unitreeLikeRobotYaml("trunk", "robot.urdf");
  std::ofstream(dir_ / "base.yaml") << proprio::test::unitreeLikeRobotYaml("base", "robot.urdf");
  Result r = runCli("robot-info --config " + (dir_ / "trunk.yaml").string());
  ASSERT_EQ(r.code, 0) << r.output;
  EXPECT_NE(r.output.find("4 legs, 12 actuated joints"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("base link trunk (below the URDF root base through fixed joints)"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("merged into trunk: base (fixed joint floating_base), imu_link (fixed joint imu_joint)\n"),
            std::string::npos)
      << r.output;
  for (const char* leg : {"FR", "FL", "RR", "RL"}) {
    const std::string l = leg;
    EXPECT_NE(r.output.find("merged into " + l + "_calf: " + l + "_foot (fixed joint " + l + "_foot_fixed)\n"),
              std::string::npos)
        << r.output;
  }
  r = runCli("robot-info --config " + (dir_ / "base.yaml").string());
  ASSERT_EQ(r.code, 0) << r.output;
  EXPECT_NE(r.output.find("base link base (the URDF root)"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("merged into base: imu_link (fixed joint imu_joint), trunk (fixed joint floating_base)\n"),
            std::string::npos)
      << r.output;
  // A base the URDF lacks: exit 2, the URDF named.
  std::ofstream(dir_ / "torso.yaml") << proprio::test::unitreeLikeRobotYaml("torso", "robot.urdf");
  r = runCli("robot-info --config " + (dir_ / "torso.yaml").string());
  EXPECT_EQ(r.code, 2) << r.output;
  EXPECT_NE(r.output.find((dir_ / "robot.urdf").string()), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("base link 'torso' is not in the URDF"), std::string::npos) << r.output;
}

TEST_F(CliTest, UnknownRobotIsBadInput) {
  const Result r = runCli("robot-info --robot nosuchrobot");
  EXPECT_EQ(r.code, 2) << r.output;
  EXPECT_NE(r.output.find("unknown robot"), std::string::npos) << r.output;
}

TEST_F(CliTest, ValidateGoodAndCorruptedDataset) {
  const fs::path ds = simulated("ds");
  Result r = runCli("validate " + ds.string());
  ASSERT_EQ(r.code, 0) << r.output;

  // Corrupt one number in imu.csv, line 3, first field of the gyro.
  const fs::path imu = ds / "imu.csv";
  std::ifstream in(imu);
  std::stringstream ss;
  ss << in.rdbuf();
  std::string text = ss.str();
  std::size_t pos = 0;
  for (int line = 1; line < 3; ++line) pos = text.find('\n', pos) + 1;
  const std::size_t comma = text.find(',', pos);
  text.replace(comma + 1, text.find(',', comma + 1) - comma - 1, "abc");
  {
    std::ofstream o(imu, std::ios::trunc);
    o << text;
  }
  const std::size_t column = comma + 2 - pos;
  r = runCli("validate " + ds.string());
  EXPECT_EQ(r.code, 2) << r.output;
  const std::string where = "imu.csv:3:" + std::to_string(column);
  EXPECT_NE(r.output.find(where), std::string::npos) << "expected '" << where << "' in:\n" << r.output;
}

TEST_F(CliTest, RunOnBadDatasetWritesNothing) {
  const fs::path ds = simulated("ds");
  {
    std::ofstream o(ds / "joints.csv", std::ios::app);
    o << "1e9,1,2\n";  // truncated last line
  }
  const fs::path out = dir_ / "run";
  const Result r = runCli("run --dataset " + ds.string() + " --estimator filter --out " + out.string());
  EXPECT_EQ(r.code, 2) << r.output;
  EXPECT_NE(r.output.find("joints.csv:"), std::string::npos) << r.output;
  EXPECT_FALSE(fs::exists(out)) << "a failed run left " << out;
  EXPECT_EQ(entries(dir_), 1u) << "a failed run left temporary files beside its output";
}

TEST_F(CliTest, RunWithBadConfigIsBadInputWithPosition) {
  const fs::path ds = simulated("ds");
  const fs::path cfg = dir_ / "bad.yaml";
  {
    std::ofstream o(cfg);
    o << "filter:\n  no_such_option: 3\n";
  }
  const fs::path out = dir_ / "run";
  const Result r =
      runCli("run --dataset " + ds.string() + " --estimator filter --config " + cfg.string() + " --out " + out.string());
  EXPECT_EQ(r.code, 2) << r.output;
  EXPECT_NE(r.output.find("bad.yaml:2:"), std::string::npos) << r.output;
  EXPECT_FALSE(fs::exists(out));
  // The estimator's folder is staged inside OUT while it runs: the folders made for a nested OUT
  // go too.
  const Result nested = runCli("run --dataset " + ds.string() + " --estimator filter --config " + cfg.string() +
                               " --out " + (dir_ / "a" / "b" / "run").string());
  EXPECT_EQ(nested.code, 2) << nested.output;
  EXPECT_FALSE(fs::exists(dir_ / "a"));
}

TEST_F(CliTest, SimulateRejectsBadArgumentsWithoutOutput) {
  const fs::path out = dir_ / "sim";
  Result r = runCli("simulate --terrain lava --duration 2 --out " + out.string());
  EXPECT_EQ(r.code, 2) << r.output;
  r = runCli("simulate --terrain rigid --duration -1 --out " + out.string());
  EXPECT_EQ(r.code, 2) << r.output;
  EXPECT_FALSE(fs::exists(out));
  EXPECT_EQ(entries(dir_), 0u);
}

TEST_F(CliTest, RunFilterWritesEveryFileAndMetrics) {
  const fs::path ds = simulated("ds");
  const fs::path out = dir_ / "run";
  const Result r = runCli("run --dataset " + ds.string() + " --estimator filter --out " + out.string());
  ASSERT_EQ(r.code, 0) << r.output;
  for (const char* f : {"trajectory.csv", "trajectory.tum", "legodom.csv", "contacts.csv", "metrics.json"})
    EXPECT_TRUE(fs::exists(out / "filter" / f)) << f;
  EXPECT_TRUE(fs::exists(out / "run.json"));
}

/// Median of secant_stiffness_npm over the stances of terrain.csv with at least 10 samples that
/// touched down after t_min; every row's leg is one of `legs`, its times ordered within the log.
static double medianSecantStiffness(const fs::path& terrain_csv, double t_min, double t_end,
                                    const std::vector<std::string>& legs, std::size_t* rows) {
  std::ifstream in(terrain_csv);
  std::string line;
  std::getline(in, line);
  EXPECT_EQ(line, "leg,id,t_touchdown,t_liftoff,foothold_x,foothold_y,foothold_z,var_foothold_z,stiffness,damping,"
                  "mean_load_n,secant_stiffness_npm,max_sinkage_m,samples");
  std::vector<double> k;
  *rows = 0;
  while (std::getline(in, line)) {
    std::vector<std::string> f;
    std::stringstream ss(line);
    for (std::string x; std::getline(ss, x, ',');) f.push_back(x);
    if (f.size() != 14u) {
      ADD_FAILURE() << line;
      continue;
    }
    ++*rows;
    EXPECT_NE(std::find(legs.begin(), legs.end(), f[0]), legs.end()) << line;
    const double t0 = std::stod(f[2]), t1 = std::stod(f[3]);
    EXPECT_LE(0.0, t0) << line;
    EXPECT_LE(t0, t1) << line;
    EXPECT_LE(t1, t_end + 1e-9) << line;
    if (t0 >= t_min && std::stoi(f[13]) >= 10) k.push_back(std::stod(f[11]));
  }
  if (k.empty()) return 0.0;
  std::nth_element(k.begin(), k.begin() + static_cast<std::ptrdiff_t>(k.size() / 2), k.end());
  return k[k.size() / 2];
}

TEST_F(CliTest, TerrainEstimatorsWriteTheGroundTheyStoodOn) {
  // 6 s of rigid ground and of foam (meta.yaml: secant stiffness ~4 kN/m at the stance load);
  // the terrain-aware estimators write terrain.csv, the plain filter does not.
  const std::vector<std::string> legs{"LF", "RF", "LH", "RH"};
  double median[2] = {0.0, 0.0};
  const char* scenarios[2] = {"rigid", "foam"};
  for (int i = 0; i < 2; ++i) {
    const fs::path ds = dir_ / scenarios[i];
    Result r = runCli(std::string("simulate --scenario ") + scenarios[i] + " --duration 6 --seed 2 --out " + ds.string());
    ASSERT_EQ(r.code, 0) << r.output;
    const fs::path out = dir_ / ("run_" + std::string(scenarios[i]));
    r = runCli("run --dataset " + ds.string() + " --estimator filter,filter_terrain,smoother_terrain --out " + out.string());
    ASSERT_EQ(r.code, 0) << r.output;
    EXPECT_FALSE(fs::exists(out / "filter" / "terrain.csv"));
    for (const char* est : {"filter_terrain", "smoother_terrain"}) {
      std::size_t rows = 0;
      const double k = medianSecantStiffness(out / est / "terrain.csv", 2.0, 6.0, legs, &rows);
      EXPECT_GE(rows, 24u) << est;  // a trot at 1.4 Hz: 5.6 stances per second of log, less the start
      if (std::string(est) == "smoother_terrain") median[i] = k;
      std::printf("%s %s: %zu stances, median secant stiffness %.0f N/m\n", scenarios[i], est, rows, k);
    }
  }
  EXPECT_GE(median[0], 10.0 * median[1]) << "rigid " << median[0] << " N/m, foam " << median[1] << " N/m";
  EXPECT_GT(median[1], 1500.0);
  EXPECT_LT(median[1], 10000.0);
}

TEST_F(CliTest, RunOnBadEvaluationStreamsWritesNothing) {
  // groundtruth.csv and contacts.csv are read while the estimator runs: their errors still give
  // file:line:column, exit code 2 and no output (nor temporaries).
  for (const char* file : {"groundtruth.csv", "contacts.csv"}) {
    SCOPED_TRACE(file);
    const fs::path ds = simulated(std::string("ds_") + file);
    const std::size_t column = setField(ds / file, 4, 2, "1e999");
    const fs::path out = dir_ / (std::string("run_") + file);
    const Result r = runCli("run --dataset " + ds.string() + " --estimator filter --out " + out.string());
    EXPECT_EQ(r.code, 2) << r.output;
    const std::string where = std::string(file) + ":4:" + std::to_string(column) + ": error [bad-number]";
    EXPECT_NE(r.output.find(where), std::string::npos) << "expected '" << where << "' in:\n" << r.output;
    EXPECT_FALSE(fs::exists(out)) << "a failed run left " << out;
    fs::remove_all(ds);
  }
  EXPECT_EQ(entries(dir_), 0u) << "a failed run left temporary files";
}

TEST_F(CliTest, RunReportsDatasetErrorsBeforeRunJsonAndOptionErrors) {
  // The dataset's errors come first (as when everything was read before the estimator ran), even
  // though ground truth is read beside it; then a bad run.json; then the estimator's options.
  const fs::path ds = simulated("ds");
  setField(ds / "groundtruth.csv", 3, 1, "x");
  const fs::path out = dir_ / "run";
  fs::create_directories(out);
  std::ofstream(out / "run.json") << "{not json";
  const fs::path cfg = dir_ / "bad.yaml";
  std::ofstream(cfg) << "filter:\n  no_such_option: 3\n";
  Result r = runCli("run --dataset " + ds.string() + " --estimator filter --config " + cfg.string() + " --out " + out.string());
  EXPECT_EQ(r.code, 2) << r.output;
  EXPECT_NE(r.output.find("groundtruth.csv:3:"), std::string::npos) << r.output;
  EXPECT_EQ(r.output.find("run.json"), std::string::npos) << r.output;
  fs::remove_all(ds);
  const fs::path ds2 = simulated("ds2");
  r = runCli("run --dataset " + ds2.string() + " --estimator filter --config " + cfg.string() + " --out " + out.string());
  EXPECT_EQ(r.code, 2) << r.output;
  EXPECT_NE(r.output.find("run.json"), std::string::npos) << r.output;
  fs::remove(out / "run.json");
  r = runCli("run --dataset " + ds2.string() + " --estimator filter --config " + cfg.string() + " --out " + out.string());
  EXPECT_EQ(r.code, 2) << r.output;
  EXPECT_NE(r.output.find("bad.yaml:2:"), std::string::npos) << r.output;
  EXPECT_EQ(entries(out), 0u) << "a failed run left files in OUT";
}

TEST_F(CliTest, RunOutputDoesNotDependOnThreadTiming) {
  // Files are formatted and written concurrently: two runs give byte-identical files.
  const fs::path ds = simulated("ds");
  const fs::path a = dir_ / "a", b = dir_ / "b";
  Result r = runCli("run --dataset " + ds.string() + " --estimator filter --out " + a.string() + " --timings");
  ASSERT_EQ(r.code, 0) << r.output;
  EXPECT_NE(r.output.find("timings [s]"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("trajectory.csv"), std::string::npos) << r.output;
  r = runCli("run --dataset " + ds.string() + " --estimator filter --out " + b.string());
  ASSERT_EQ(r.code, 0) << r.output;
  for (const char* f : {"trajectory.csv", "trajectory.tum", "legodom.csv", "contacts.csv", "metrics.json"}) {
    SCOPED_TRACE(f);
    const std::string ta = slurp(a / "filter" / f);
    EXPECT_GT(ta.size(), 100u);
    EXPECT_EQ(ta, slurp(b / "filter" / f));
  }
}

TEST_F(CliTest, RunFilesWrittenInPiecesEqualTheOneShotWriters) {
  // `proprio run` writes a file in pieces of 4096 rows while the estimator runs (the filter) or
  // after it (the smoother): 12 s of log are 3 pieces. Read back and written again at once, each
  // file gives the same bytes (the writers' documented round trip), with one row per sample;
  // except the quaternions, which the reader normalises (their last digit may move).
  const fs::path ds = dir_ / "ds12";
  Result r = runCli("simulate --terrain rigid --duration 12 --seed 4 --out " + ds.string());
  ASSERT_EQ(r.code, 0) << r.output;
  const fs::path out = dir_ / "out";
  r = runCli("run --dataset " + ds.string() + " --estimator filter,smoother --out " + out.string());
  ASSERT_EQ(r.code, 0) << r.output;
  namespace pd = proprio::data;
  const fs::path again = dir_ / "again";
  for (const char* est : {"filter", "smoother"}) {
    SCOPED_TRACE(est);
    const fs::path d = out / est;
    const pd::Trajectory tr = pd::readTrajectoryCsv(d / "trajectory.csv");
    EXPECT_EQ(tr.size(), 12001u);
    pd::writeTrajectoryCsv(tr, again / "trajectory.csv");
    EXPECT_EQ(withoutFields(slurp(again / "trajectory.csv"), ',', 4, 8), withoutFields(slurp(d / "trajectory.csv"), ',', 4, 8));
    pd::writeTrajectoryTum(tr, again / "trajectory.tum");
    EXPECT_EQ(withoutFields(slurp(again / "trajectory.tum"), ' ', 4, 8), withoutFields(slurp(d / "trajectory.tum"), ' ', 4, 8));
    const pd::ContactEstimates c = pd::readContactsCsv(d / "contacts.csv");
    EXPECT_EQ(c.size(), tr.size());
    pd::writeContactsCsv(c, again / "contacts.csv");
    EXPECT_EQ(slurp(again / "contacts.csv"), slurp(d / "contacts.csv"));
    const pd::LegOdometryLog lo = pd::readLegOdometryCsv(d / "legodom.csv");
    EXPECT_EQ(lo.size(), tr.size());
    pd::writeLegOdometryCsv(lo, again / "legodom.csv");
    EXPECT_EQ(slurp(again / "legodom.csv"), slurp(d / "legodom.csv"));
  }
}

}  // namespace
