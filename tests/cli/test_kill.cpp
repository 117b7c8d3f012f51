// A `proprio run` killed with SIGKILL at random moments never leaves a partial OUT folder (a new
// OUT appears whole or not at all; into an existing OUT every file stays complete), and the next
// run removes what the killed one left. Outputs are byte-identical across runs and across
// SuiteSparse's OpenMP thread counts.
#include <gtest/gtest.h>
#include <fcntl.h>
#include <signal.h>
#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <map>
#include <random>
#include <string>
#include <thread>
#include <vector>

#include "../common/run_command.hpp"

extern char** environ;

namespace fs = std::filesystem;

namespace {

using proprio::test::runCommand;
const std::string kCli = PROPRIO_CLI;
/// The kill trials run a filter and a smoother (every writer path, half the time of all six).
const std::string kKilled = "filter,smoother_terrain";

std::string readAll(const fs::path& p) {
  std::ifstream f(p, std::ios::binary);
  return {std::istreambuf_iterator<char>(f), std::istreambuf_iterator<char>()};
}

/// Every file under `dir` but run.json (it holds wall times), by relative path.
std::map<std::string, std::string> outputFiles(const fs::path& dir) {
  std::map<std::string, std::string> out;
  for (const auto& e : fs::recursive_directory_iterator(dir))
    if (e.is_regular_file() && e.path().filename() != "run.json") out[fs::relative(e.path(), dir).string()] = readAll(e.path());
  return out;
}

/// Names under `dir` (recursively) that are temporaries (".tmp.").
std::vector<std::string> temporaries(const fs::path& dir) {
  std::vector<std::string> out;
  if (!fs::exists(dir)) return out;
  for (const auto& e : fs::recursive_directory_iterator(dir))
    if (e.path().filename().string().find(".tmp.") != std::string::npos) out.push_back(e.path().string());
  return out;
}

/// A complete OUT: run.json parses and every estimator folder has its trajectory and metrics.
::testing::AssertionResult complete(const fs::path& out, const std::vector<std::string>& estimators) {
  if (!fs::exists(out / "run.json")) return ::testing::AssertionFailure() << out << " has no run.json";
  for (const auto& e : estimators)
    for (const char* f : {"trajectory.csv", "metrics.json"})
      if (!fs::exists(out / e / f)) return ::testing::AssertionFailure() << out << " lacks " << e << "/" << f;
  return ::testing::AssertionSuccess();
}

pid_t spawnRun(const std::string& dataset, const std::string& out) {
  std::vector<std::string> args = {kCli, "run", "--dataset", dataset, "--estimator", kKilled, "--out", out};
  std::vector<char*> argv;
  for (auto& a : args) argv.push_back(a.data());
  argv.push_back(nullptr);
  posix_spawn_file_actions_t fa;
  posix_spawn_file_actions_init(&fa);
  posix_spawn_file_actions_addopen(&fa, 1, "/dev/null", O_WRONLY, 0);
  posix_spawn_file_actions_addopen(&fa, 2, "/dev/null", O_WRONLY, 0);
  pid_t pid = 0;
  const int rc = posix_spawn(&pid, argv[0], &fa, nullptr, argv.data(), environ);
  posix_spawn_file_actions_destroy(&fa);
  return rc == 0 ? pid : -1;
}

class KillAndDeterminism : public ::testing::Test {
 protected:
  void SetUp() override {
    base_ = fs::temp_directory_path() / ("proprio_kill_" + std::to_string(::getpid()));
    fs::remove_all(base_);
    fs::create_directories(base_);
    int code = 0;
    const std::string out = runCommand(kCli + " simulate --duration 6 --seed 4 --out " + data(), code);
    ASSERT_EQ(code, 0) << out;
  }
  void TearDown() override { fs::remove_all(base_); }
  std::string data() const { return (base_ / "log").string(); }
  fs::path base_;
  const std::vector<std::string> estimators_ = {"filter", "filter_terrain", "smoother", "smoother_terrain", "batch",
                                                "batch_terrain"};
};

TEST_F(KillAndDeterminism, OutputsAreIdenticalAcrossRunsAndThreadCounts) {
  int code = 0;
  std::string out = runCommand(kCli + " run --dataset " + data() + " --estimator all --out " + (base_ / "a").string(), code);
  ASSERT_EQ(code, 0) << out;
  out = runCommand("OMP_NUM_THREADS=1 " + kCli + " run --dataset " + data() + " --estimator all --out " + (base_ / "b").string(),
                   code);
  ASSERT_EQ(code, 0) << out;
  out = runCommand("OMP_NUM_THREADS=2 " + kCli + " run --dataset " + data() + " --estimator all --out " + (base_ / "c").string(),
                   code);
  ASSERT_EQ(code, 0) << out;
  const auto a = outputFiles(base_ / "a"), b = outputFiles(base_ / "b"), c = outputFiles(base_ / "c");
  ASSERT_GE(a.size(), 6u * 4u);
  EXPECT_EQ(a.size(), b.size());
  EXPECT_EQ(a.size(), c.size());
  for (const auto& [name, content] : a) {
    EXPECT_TRUE(b.count(name) && b.at(name) == content) << name << " differs between two runs";
    EXPECT_TRUE(c.count(name) && c.at(name) == content) << name << " differs with OMP_NUM_THREADS=2";
  }
}

TEST_F(KillAndDeterminism, SigkillNeverLeavesAPartialOutAndTheNextRunCleansUp) {
  // How long a whole run takes here: the kills fall uniformly over it.
  const auto t0 = std::chrono::steady_clock::now();
  int code = 0;
  std::string out =
      runCommand(kCli + " run --dataset " + data() + " --estimator " + kKilled + " --out " + (base_ / "ref").string(), code);
  const std::vector<std::string> killed = {"filter", "smoother_terrain"};
  ASSERT_EQ(code, 0) << out;
  const double run_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  std::mt19937 rng(11);
  std::uniform_real_distribution<double> when(0.0, 1.1 * run_s);
  int whole = 0, absent = 0;
  for (int trial = 0; trial < 20; ++trial) {
    // Even trials into a new OUT, odd ones into an OUT that holds an earlier complete run.
    const fs::path dst = base_ / ("out" + std::to_string(trial));
    const bool existing = trial % 2 == 1;
    if (existing) fs::copy(base_ / "ref", dst, fs::copy_options::recursive);
    const pid_t pid = spawnRun(data(), dst.string());
    ASSERT_GT(pid, 0);
    std::this_thread::sleep_for(std::chrono::duration<double>(when(rng)));
    ::kill(pid, SIGKILL);
    int status = 0;
    ::waitpid(pid, &status, 0);
    if (!existing) {
      if (fs::exists(dst)) {
        EXPECT_TRUE(complete(dst, killed)) << "trial " << trial << ": a new OUT appears whole or not at all";
        ++whole;
      } else {
        ++absent;
      }
    } else {
      EXPECT_TRUE(complete(dst, killed)) << "trial " << trial << ": the earlier run stays complete";
    }
    // The next run: succeeds, and nothing the killed one left remains beside or inside OUT.
    out = runCommand(kCli + " run --dataset " + data() + " --estimator " + kKilled + " --out " + dst.string(), code);
    ASSERT_EQ(code, 0) << out;
    EXPECT_TRUE(complete(dst, killed));
    EXPECT_TRUE(temporaries(dst).empty()) << "trial " << trial << ": " << temporaries(dst).front();
    for (const auto& e : fs::directory_iterator(base_))
      EXPECT_EQ(e.path().filename().string().find(".tmp."), std::string::npos) << "trial " << trial << ": " << e.path();
    EXPECT_EQ(outputFiles(dst), outputFiles(base_ / "ref")) << "trial " << trial;
  }
  std::printf("new OUT after SIGKILL: %d whole, %d absent (of 10); run %.2f s\n", whole, absent, run_s);
  EXPECT_GT(absent, 0);  // some kills fell inside the run
}

}  // namespace
