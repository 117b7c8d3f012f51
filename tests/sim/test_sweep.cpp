// The sweep (apps/scenario_sweep.sh, `./proprio.sh sweep`) on short logs, the way a user runs it:
// every scenario of both engines simulated by the `proprio` binary, every estimator run on each
// with its default options, and one table estimator x scenario x engine written as CSV, Markdown
// and a figure (issue 12, section 3).
#include <gtest/gtest.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <set>
#include <sstream>
#include <string>
#include <vector>

#include "run_command.hpp"

namespace fs = std::filesystem;

namespace {

std::vector<std::string> split(const std::string& s, char sep) {
  std::vector<std::string> out;
  std::string cur;
  for (char c : s) {
    if (c == sep) {
      out.push_back(cur);
      cur.clear();
    } else {
      cur += c;
    }
  }
  out.push_back(cur);
  return out;
}

std::string run(const std::string& cmd, int& code) { return proprio::test::runCommand(cmd, code); }

TEST(SimulateCli, ScenariosEnginesAndBadArgumentsLikeEveryCommand) {
  const std::string cli(PROPRIO_CLI);
  const fs::path dir = fs::temp_directory_path() / ("proprio_simcli_" + std::to_string(::getpid()));
  fs::remove_all(dir);
  fs::create_directories(dir);
  int code = -1;
  // --list-scenarios needs no --out; one line per scenario with its description.
  const std::string list = run(cli + " simulate --list-scenarios", code);
  EXPECT_EQ(code, 0) << list;
  EXPECT_NE(list.find("walk_foam"), std::string::npos);
  EXPECT_NE(list.find("foam_slow"), std::string::npos);
  // Bad input: exit code 2, the kind in the message, nothing written.
  for (const std::string& args : {std::string("--scenario mud"), std::string("--engine bullet --scenario rigid"),
                                  std::string("--scenario rigid --terrain soft"), std::string("--scenario rigid --motion yaw")}) {
    const std::string out = run(cli + " simulate " + args + " --duration 1 --out " + (dir / "bad").string(), code);
    EXPECT_EQ(code, 2) << args << ": " << out;
    EXPECT_NE(out.find("error [bad-option]"), std::string::npos) << args << ": " << out;
    EXPECT_FALSE(fs::exists(dir / "bad")) << args;
  }
  const std::string no_out = run(cli + " simulate --scenario rigid --duration 1", code);
  EXPECT_EQ(code, 2) << no_out;
  // A MuJoCo scenario log validates, and its meta.yaml names the engine and the scenario.
  const std::string ok = run(cli + " simulate --engine mujoco --scenario platform --duration 2 --out " + (dir / "ok").string(), code);
  ASSERT_EQ(code, 0) << ok;
  const std::string val = run(cli + " validate " + (dir / "ok").string(), code);
  EXPECT_EQ(code, 0) << val;
  std::ifstream meta(dir / "ok" / "meta.yaml");
  const std::string text{std::istreambuf_iterator<char>(meta), std::istreambuf_iterator<char>()};
  EXPECT_NE(text.find("\"engine\": \"mujoco\""), std::string::npos) << text;
  EXPECT_NE(text.find("\"scenario\": \"platform\""), std::string::npos) << text;
  EXPECT_NE(text.find("foot_segments:"), std::string::npos) << text;
  fs::remove_all(dir);
}

TEST(Sweep, EveryEstimatorOnEveryScenarioOfBothEnginesInOneTable) {
  const fs::path cli(PROPRIO_CLI);
  const fs::path build = cli.parent_path().parent_path();
  const fs::path out = fs::temp_directory_path() / ("proprio_sweep_" + std::to_string(::getpid()));
  fs::remove_all(out);
  int code = -1;
  const std::string log = run("PROPRIO_SWEEP_DURATION=8 PROPRIO_SWEEP_OUT=" + out.string() + " " +
                                  std::string(PROPRIO_SOURCE_DIR) + "/apps/scenario_sweep.sh " + build.string(),
                              code);
  ASSERT_EQ(code, 0) << log;
  // Every scenario the CLI lists.
  int list_code = -1;
  const std::string list = run(cli.string() + " simulate --list-scenarios", list_code);
  ASSERT_EQ(list_code, 0);
  std::set<std::string> scenarios;
  std::istringstream ls(list);
  for (std::string line; std::getline(ls, line);)
    if (!line.empty()) scenarios.insert(line.substr(0, line.find(' ')));
  ASSERT_GE(scenarios.size(), 10u);

  std::ifstream csv(out / "table.csv");
  ASSERT_TRUE(csv.good());
  std::string line;
  std::getline(csv, line);
  const std::vector<std::string> head = split(line, ',');
  ASSERT_EQ(head[0], "estimator");
  auto col = [&](const std::string& n) {
    for (std::size_t i = 0; i < head.size(); ++i)
      if (head[i] == n) return i;
    ADD_FAILURE() << "no column " << n;
    return std::size_t{0};
  };
  const std::size_t z = col("z_drift_m"), xy = col("xy_drift_m"), ate = col("ate_m"), roll = col("roll_rmse_deg"),
                    pitch = col("pitch_rmse_deg"), nees = col("nees_p_mean"), pct = col("drift_pct_distance");
  std::set<std::string> cases, estimators;
  std::size_t rows = 0;
  while (std::getline(csv, line)) {
    const std::vector<std::string> f = split(line, ',');
    ASSERT_EQ(f.size(), head.size()) << line;
    ++rows;
    estimators.insert(f[0]);
    cases.insert(f[1] + "/" + f[2]);
    EXPECT_TRUE(scenarios.count(f[1])) << f[1];
    for (std::size_t c : {z, xy, ate, roll, pitch}) {
      ASSERT_FALSE(f[c].empty()) << line;
      EXPECT_TRUE(std::isfinite(std::stod(f[c]))) << line;
    }
    // A covariance gives a NEES (the filters and the fixed-lag smoothers output one).
    if (f[0] == "filter" || f[0] == "smoother" || f[0] == "filter_terrain" || f[0] == "smoother_terrain") {
      EXPECT_FALSE(f[nees].empty()) << line;
    }
    // Drift % of distance only where the robot travelled (>= 1 m: the walking scenarios).
    const bool walks = f[1].rfind("walk", 0) == 0 || f[1] == "platform" || f[1] == "slope" || f[1] == "low_friction";
    EXPECT_EQ(f[pct].empty(), !walks) << line;
  }
  EXPECT_EQ(estimators, (std::set<std::string>{"batch", "batch_terrain", "filter", "filter_terrain", "smoother",
                                               "smoother_terrain"}));
  EXPECT_EQ(cases.size(), 2 * scenarios.size());
  EXPECT_EQ(rows, estimators.size() * cases.size());
  // The Markdown table has the same rows; the figure exists.
  std::ifstream md(out / "table.md");
  std::size_t md_rows = 0;
  while (std::getline(md, line)) md_rows += line.rfind("| ", 0) == 0 ? 1 : 0;
  EXPECT_EQ(md_rows, rows + 1);
  ASSERT_TRUE(fs::exists(out / "table.png"));
  EXPECT_GT(fs::file_size(out / "table.png"), 20000u);
  fs::remove_all(out);
}

}  // namespace
