// proprio::sweep and `proprio sweep` (docs/sweep.md): the FNV-1a hashes, the spec's validation
// with file:line:column, and the local backend end to end on short simulated logs: every row of
// the table equals a single `proprio run`, a rerun runs nothing, a deleted run folder is the only
// run redone, an extended grid runs only the new values, a sweep killed midway resumes with the
// missing runs only, a failed run is reported without
// stopping the others, spec errors exit 2 and write nothing; the slurm backend's dry run writes
// a batch script whose tasks, run by hand, complete the study.
#include <gtest/gtest.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <map>
#include <nlohmann/json.hpp>
#include <regex>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include "proprio/core/error.hpp"
#include "proprio/sweep/hash.hpp"
#include "proprio/sweep/results.hpp"
#include "proprio/sweep/study.hpp"
#include "run_command.hpp"
#include "temp_dir.hpp"

namespace fs = std::filesystem;
namespace sw = proprio::sweep;
using nlohmann::json;

namespace {

std::string slurp(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

std::string cli(const std::string& args, int& code) { return proprio::test::runCommand(std::string(PROPRIO_CLI) + " " + args, code); }

/// CSV rows as maps header -> field.
std::vector<std::map<std::string, std::string>> readCsv(const fs::path& p) {
  std::vector<std::map<std::string, std::string>> rows;
  std::istringstream in(slurp(p));
  std::string line;
  std::vector<std::string> header;
  // RFC 4180 fields: a quoted field may hold commas, a doubled quote is one quote.
  const auto split = [](const std::string& s) {
    std::vector<std::string> out;
    std::string cur;
    bool quoted = false;
    for (std::size_t i = 0; i < s.size(); ++i) {
      const char c = s[i];
      if (quoted && c == '"' && i + 1 < s.size() && s[i + 1] == '"') {
        cur += '"';
        ++i;
      } else if (c == '"') {
        quoted = !quoted;
      } else if (c == ',' && !quoted) {
        out.push_back(cur);
        cur.clear();
      } else {
        cur += c;
      }
    }
    out.push_back(cur);
    return out;
  };
  if (std::getline(in, line)) header = split(line);
  while (std::getline(in, line)) {
    const auto f = split(line);
    std::map<std::string, std::string> row;
    for (std::size_t i = 0; i < header.size() && i < f.size(); ++i) row[header[i]] = f[i];
    rows.push_back(row);
  }
  return rows;
}

/// The number after `label` in the sweep's summary line ("executed 3").
long countAfter(const std::string& out, const std::string& label) {
  std::smatch m;
  if (!std::regex_search(out, m, std::regex(label + " ([0-9]+)"))) return -1;
  return std::stol(m[1]);
}

// ------------------------------------------------------------------------------------------------
// Hashes
// ------------------------------------------------------------------------------------------------

TEST(SweepHash, Fnv1a64MatchesThePublishedTestVectors) {
  const auto h = [](const std::string& s) {
    sw::Fnv1a64 f;
    f.update(s);
    return f.value();
  };
  EXPECT_EQ(h(""), 0xcbf29ce484222325ULL);
  EXPECT_EQ(h("a"), 0xaf63dc4c8601ec8cULL);
  EXPECT_EQ(h("foobar"), 0x85944171f73967e8ULL);
  EXPECT_EQ(sw::hex64(0xaf63dc4c8601ec8cULL), "af63dc4c8601ec8c");
}

TEST(SweepHash, DatasetHashFollowsContentAndNamesNotTimesAndIsCached) {
  proprio::test::TempDir tmp;
  const fs::path d = tmp.path() / "ds";
  tmp.write("ds/imu.csv", "t,ax\n0,1\n");
  tmp.write("ds/sub/meta.yaml", "format_version: 1\n");
  const std::uint64_t h0 = sw::hashDataset(d);
  // The documented formula, by hand.
  sw::Fnv1a64 f;
  for (const auto& [rel, content] : std::vector<std::pair<std::string, std::string>>{{"imu.csv", "t,ax\n0,1\n"}, {"sub/meta.yaml", "format_version: 1\n"}}) {
    sw::Fnv1a64 fh;
    fh.update(content);
    f.update(rel);
    f.update(std::string_view("\0", 1));
    f.update(sw::hex64(fh.value()));
    f.update("\n");
  }
  EXPECT_EQ(h0, f.value());
  fs::last_write_time(d / "imu.csv", fs::last_write_time(d / "imu.csv") - std::chrono::hours(5));
  EXPECT_EQ(sw::hashDataset(d), h0);
  tmp.write("ds/.hidden", "x");
  tmp.write("ds/imu.csv.tmp.123.0", "partial");
  EXPECT_EQ(sw::hashDataset(d), h0);
  tmp.write("ds/imu.csv", "t,ax\n0,2\n");
  const std::uint64_t h1 = sw::hashDataset(d);
  EXPECT_NE(h1, h0);
  fs::rename(d / "imu.csv", d / "imu2.csv");
  EXPECT_NE(sw::hashDataset(d), h1);

  sw::HashCache cache(tmp.path() / "cache.json");
  const std::uint64_t c1 = sw::hashDataset(d, &cache);
  EXPECT_EQ(cache.misses(), 2u);
  cache.save();
  sw::HashCache again(tmp.path() / "cache.json");
  EXPECT_EQ(sw::hashDataset(d, &again), c1);
  EXPECT_EQ(again.hits(), 2u);
  EXPECT_EQ(again.misses(), 0u);
}

// ------------------------------------------------------------------------------------------------
// Spec
// ------------------------------------------------------------------------------------------------

class SweepSpec : public ::testing::Test {
 protected:
  void SetUp() override {
    ctx_.defaults = YAML::Load(
        "filter: {contact: {epsilon_fraction: 0.35, inertia: false}, gravity_w: [0, 0, -9.80665], init: {attitude: accelerometer}}\n"
        "smoother: {contact: {epsilon_fraction: 0.35}, window_s: 2}\n"
        "batch: {contact: {epsilon_fraction: 0.35}}\n");
    ctx_.scenarios = {"rigid", "foam"};
    ctx_.cache_dir = tmp_.path() / "cache";
    ctx_.version = "9.9";
    fs::create_directories(tmp_.path() / "logs" / "a");
    fs::create_directories(tmp_.path() / "logs" / "b");
  }
  fs::path spec(const std::string& text) { return tmp_.write("study.yaml", text); }
  /// Line and column (1-based) of the first occurrence of `needle` in `text`.
  static std::pair<int, int> at(const std::string& text, const std::string& needle) {
    const std::size_t pos = text.find(needle);
    EXPECT_NE(pos, std::string::npos) << needle;
    const std::string before = text.substr(0, pos);
    const int line = 1 + static_cast<int>(std::count(before.begin(), before.end(), '\n'));
    const std::size_t nl = before.rfind('\n');
    const int col = 1 + static_cast<int>(nl == std::string::npos ? pos : pos - nl - 1);
    return {line, col};
  }
  void expectError(const std::string& text, const std::string& needle, const std::string& message) {
    const fs::path p = spec(text);
    try {
      sw::loadStudy(p, ctx_);
      ADD_FAILURE() << "no error for:\n" << text;
    } catch (const proprio::InputError& e) {
      const auto [line, col] = at(text, needle);
      EXPECT_EQ(e.file(), p.string());
      EXPECT_EQ(e.line(), line) << e.what();
      EXPECT_EQ(e.column(), col) << e.what();
      EXPECT_NE(std::string(e.what()).find(message), std::string::npos) << e.what();
    }
  }
  proprio::test::TempDir tmp_;
  sw::StudyContext ctx_;
};

TEST_F(SweepSpec, GridTimesListAndStarKeysGiveEachEstimatorItsOwnCanonicalConfig) {
  const auto s = sw::loadStudy(spec("name: t\n"
                                    "datasets:\n"
                                    "  - {name: logs, glob: \"logs/*\"}\n"
                                    "  - {name: foam, simulate: {scenario: foam, duration_s: 5, seeds: [1, 2]}}\n"
                                    "estimators: [filter, smoother]\n"
                                    "list:\n"
                                    "  - {filter.contact.inertia: true}\n"
                                    "  - {smoother.window_s: 4.50, filter.gravity_w: [0, 0, -9.8]}\n"
                                    "grid:\n"
                                    "  \"*.contact.epsilon_fraction\": [0.2, 5e-1, 0.8]\n"
                                    "metrics: {z: \"overall.final_drift_m[2]\", w: run.wall_time_s}\n"
                                    "pareto: [w, z]\n"),
                               ctx_);
  ASSERT_EQ(s.datasets.size(), 4u);
  EXPECT_EQ(s.datasets[0].name, "logs/a");
  EXPECT_EQ(s.datasets[1].name, "logs/b");
  EXPECT_EQ(s.datasets[2].name, "foam/seed1");
  EXPECT_EQ(s.datasets[3].path.parent_path(), ctx_.cache_dir);
  EXPECT_NE(s.datasets[2].path, s.datasets[3].path);
  ASSERT_EQ(s.configurations.size(), 6u);  // 2 list entries x 3 grid values
  EXPECT_EQ(s.parameters, (std::vector<std::string>{"filter.contact.inertia", "smoother.window_s", "filter.gravity_w",
                                                     "*.contact.epsilon_fraction"}));
  const sw::Configuration& c = s.configurations[4];  // list entry 2, 0.5
  EXPECT_EQ(c.label(), "smoother.window_s=4.5, filter.gravity_w=[0, 0, -9.8], *.contact.epsilon_fraction=0.5");
  EXPECT_EQ(sw::configYaml(c, "filter"), "filter:\n  contact:\n    epsilon_fraction: 0.5\n  gravity_w: [0, 0, -9.8]\n");
  EXPECT_EQ(sw::configYaml(c, "smoother"), "smoother:\n  contact:\n    epsilon_fraction: 0.5\n  window_s: 4.5\n");
  EXPECT_EQ(sw::configYaml(s.configurations[0], "smoother"), "smoother:\n  contact:\n    epsilon_fraction: 0.2\n");
  // A row whose estimator ignores an override shares the run of the configuration without it.
  const auto plan = sw::planRuns(s, {"1", "2", "3", "4"}, "v");
  ASSERT_EQ(plan.size(), 4u * 6u * 2u);
  EXPECT_NE(plan[0].hash, plan[6].hash);  // filter: inertia true vs. the second entry
  const auto smoother = [&](std::size_t conf) { return plan[conf * 2 + 1]; };
  EXPECT_EQ(smoother(0).hash, sw::runHash("1", "smoother", sw::configYaml(s.configurations[0], "smoother"), "v"));
  EXPECT_NE(sw::runHash("1", "smoother", "", "v"), sw::runHash("1", "smoother", "", "w"));  // the version counts
  EXPECT_NE(sw::runHash("1", "smoother", "", "v"), sw::runHash("2", "smoother", "", "v"));  // the dataset counts
  const json m = json::parse(R"({"overall": {"final_drift_m": [1, 2, -0.25]}})");
  const json r = json::parse(R"({"wall_time_s": 1.5})");
  EXPECT_EQ(sw::extractMetric(s.metrics[0], m, r), -0.25);
  EXPECT_EQ(sw::extractMetric(s.metrics[1], m, r), 1.5);
  EXPECT_FALSE(sw::extractMetric(s.metrics[0], json::parse("{}"), r).has_value());
}

TEST_F(SweepSpec, ErrorsNameTheSpecLineAndColumn) {
  const std::string head = "datasets:\n  - {name: a, path: logs/a}\nestimators: [filter, smoother]\nmetrics: {z: overall.ate_m}\n";
  std::string t = head + "grid:\n  filter.contact.epsilon_fractio: [0.2]\n";
  expectError(t, "filter.contact.epsilon_fractio", "unknown option 'filter.contact.epsilon_fractio'");
  t = head + "grid:\n  filter.contact.inertia: [true, 3]\n";
  expectError(t, "3]", "expected true or false");
  t = head + "grid:\n  filter.contact: [1]\n";
  expectError(t, "filter.contact:", "is a section");
  t = head + "grid:\n  batch.contact.epsilon_fraction: [1]\n";
  expectError(t, "batch.contact", "the study does not run 'batch'");
  t = head + "grid:\n  \"*.window_s\": [oops]\n";
  expectError(t, "oops", "expected a number");
  t = head + "list:\n  - {filter.gravity_w: [0, 1]}\n";
  expectError(t, "[0, 1]", "expected a list of 3 values");
  t = "datasets:\n  - {name: a, path: logs/a}\nestimators: [filter, kalman]\nmetrics: {z: overall.ate_m}\n";
  expectError(t, "kalman", "unknown estimator 'kalman'");
  t = "datasets:\n  - {name: a, path: logs/nope}\nestimators: [filter]\nmetrics: {z: overall.ate_m}\n";
  expectError(t, "logs/nope", "no such folder");
  t = "datasets:\n  - {name: a, glob: \"logs/x*\"}\nestimators: [filter]\nmetrics: {z: overall.ate_m}\n";
  expectError(t, "\"logs/x*\"", "no folder matches");
  t = "datasets:\n  - {name: a, simulate: {scenario: moon}}\nestimators: [filter]\nmetrics: {z: overall.ate_m}\n";
  expectError(t, "moon", "unknown scenario 'moon'");
  t = "datasets:\n  - {name: a, path: logs/a}\nestimators: [filter]\nmetrics: {z: \"overall.final_drift_m[x]\"}\n";
  expectError(t, "\"overall.final_drift_m[x]", "bad index");
  t = "datasets:\n  - {name: a, path: logs/a}\nestimators: [filter]\nmetrics: {z: overall.ate_m}\npareto: [z, q]\n";
  expectError(t, "q]", "'q' is not one of the study's metrics");
  t = "datasets:\n  - {name: a, path: logs/a}\nestimators: [filter]\nmetrics: {z: overall.ate_m}\nrepeat: 3\n";
  expectError(t, "repeat", "unknown key 'repeat'");
  t = head + "grid:\n  \"*.contact.epsilon_fraction\": [0.2]\n  filter.contact.epsilon_fraction: [0.3]\n";
  expectError(t, "filter.contact.epsilon_fraction: [0.3]", "sets the option");
}

// ------------------------------------------------------------------------------------------------
// proprio sweep, end to end (local backend)
// ------------------------------------------------------------------------------------------------

class SweepCli : public ::testing::Test {
 protected:
  fs::path simulate(const std::string& name, const std::string& scenario, double duration, int seed) {
    const fs::path out = tmp_.path() / name;
    int code = 0;
    const std::string o = cli("simulate --scenario " + scenario + " --duration " + std::to_string(duration) + " --seed " +
                                  std::to_string(seed) + " --out " + out.string(),
                              code);
    EXPECT_EQ(code, 0) << o;
    return out;
  }
  std::string sweep(const fs::path& spec, const fs::path& out, const std::string& extra, int& code) {
    return cli("sweep --spec " + spec.string() + " --out " + out.string() + " " + extra, code);
  }
  proprio::test::TempDir tmp_;
};

TEST_F(SweepCli, RowsEqualSingleRunsARerunRunsNothingAndOnlyMissingRunsAreRedone) {
  const fs::path foam = simulate("foam", "foam", 5, 4);
  const std::string body =
      "name: threshold\n"
      "datasets:\n"
      "  - {name: rigid, simulate: {scenario: rigid, duration_s: 5, seed: 3}}\n"
      "  - {name: \"foam, \\\"soft\\\"\", path: " + foam.string() + "}\n"  // a comma and quotes: RFC 4180 in table.csv
      "estimators: [filter, filter_terrain]\n"
      "metrics:\n"
      "  z_drift_m: overall.final_drift_m[2]\n"
      "  xy_drift_m: overall.xy_drift_m\n"
      "  ate_m: overall.ate_m\n"
      "  samples: run.samples\n"
      "pareto: [xy_drift_m, z_drift_m]\n";
  const fs::path spec = tmp_.write("study.yaml", body + "grid:\n  \"*.contact.epsilon_fraction\": [0.2, 0.35, 0.5]\n");
  const fs::path study = tmp_.path() / "study";
  int code = -1;
  std::string out = sweep(spec, study, "--jobs 2", code);
  ASSERT_EQ(code, 0) << out;
  EXPECT_NE(out.find("12 rows (2 datasets x 3 configurations x 2 estimators), 12 distinct runs"), std::string::npos) << out;
  EXPECT_EQ(countAfter(out, "executed"), 12) << out;
  const auto rows = readCsv(study / "table.csv");
  ASSERT_EQ(rows.size(), 12u);

  // Every row equals a single `proprio run` with the same options.
  std::vector<fs::path> cached;
  for (const auto& e : fs::directory_iterator(study / "datasets")) cached.push_back(e.path());
  ASSERT_EQ(cached.size(), 1u);
  std::map<std::string, double> z_by;  // estimator/dataset/threshold -> z drift
  for (const auto& r : rows) {
    ASSERT_EQ(r.at("status"), "ok");
    const std::string est = r.at("estimator"), eps = r.at("*.contact.epsilon_fraction");
    const fs::path dataset = r.at("dataset") == "rigid" ? cached[0] : foam;
    const fs::path cfg = tmp_.write("single/" + r.at("run") + ".yaml", est + ":\n  contact:\n    epsilon_fraction: " + eps + "\n");
    const fs::path o = tmp_.path() / "single" / r.at("run");
    const std::string ro = cli("run --dataset " + dataset.string() + " --estimator " + est + " --config " + cfg.string() +
                                   " --out " + o.string(),
                               code);
    ASSERT_EQ(code, 0) << ro;
    const json m = json::parse(slurp(o / est / "metrics.json"));
    const json run = json::parse(slurp(o / "run.json"));
    EXPECT_EQ(std::strtod(r.at("z_drift_m").c_str(), nullptr), m["overall"]["final_drift_m"][2].get<double>()) << r.at("run");
    EXPECT_EQ(std::strtod(r.at("xy_drift_m").c_str(), nullptr), m["overall"]["xy_drift_m"].get<double>());
    EXPECT_EQ(std::strtod(r.at("ate_m").c_str(), nullptr), m["overall"]["ate_m"].get<double>());
    EXPECT_EQ(std::strtod(r.at("samples").c_str(), nullptr), run["estimators"][est]["samples"].get<double>());
    z_by[est + "/" + r.at("dataset") + "/" + eps] = m["overall"]["final_drift_m"][2].get<double>();
  }
  // The override reaches the estimator: the threshold changes the foam drift.
  const std::string foam_name = "foam, \"soft\"";  // read back whole from its quoted CSV field
  ASSERT_EQ(z_by.count("filter/" + foam_name + "/0.2"), 1u);
  EXPECT_NE(z_by["filter/" + foam_name + "/0.2"], z_by["filter/" + foam_name + "/0.5"]);
  EXPECT_NE(z_by["filter_terrain/" + foam_name + "/0.2"], z_by["filter_terrain/" + foam_name + "/0.5"]);
  const auto summary = readCsv(study / "summary.csv");
  EXPECT_EQ(summary.size(), 12u);  // 2 groups x 2 estimators x 3 thresholds, one log each
  if (fs::exists("/usr/bin/python3")) {
    EXPECT_TRUE(fs::exists(study / "figures" / "pareto_xy_drift_m_z_drift_m.png")) << out;
  }
  const std::string table = slurp(study / "table.csv");

  // A rerun runs nothing and writes the same table.
  out = sweep(spec, study, "--jobs 2 --no-figures", code);
  ASSERT_EQ(code, 0) << out;
  EXPECT_NE(out.find("12 complete before, executed 0 (0 ok, 0 failed)"), std::string::npos) << out;
  EXPECT_EQ(slurp(study / "table.csv"), table);

  // A deleted run folder is the only run redone; the table is the same again.
  fs::remove_all(study / "runs" / rows[5].at("run"));
  out = sweep(spec, study, "--jobs 2 --no-figures", code);
  ASSERT_EQ(code, 0) << out;
  EXPECT_EQ(countAfter(out, "executed"), 1) << out;
  EXPECT_EQ(slurp(study / "table.csv"), table);

  // An extended grid runs only the new value (2 datasets x 2 estimators).
  const fs::path spec2 = tmp_.write("study2.yaml", body + "grid:\n  \"*.contact.epsilon_fraction\": [0.2, 0.35, 0.5, 0.8]\n");
  out = sweep(spec2, study, "--jobs 2 --no-figures", code);
  ASSERT_EQ(code, 0) << out;
  EXPECT_EQ(countAfter(out, "executed"), 4) << out;
  EXPECT_EQ(readCsv(study / "table.csv").size(), 16u);
}

TEST_F(SweepCli, AFailedRunIsReportedAndDoesNotStopTheOthers) {
  const fs::path good = simulate("good", "rigid", 3, 1);
  const fs::path bad = tmp_.path() / "bad";
  fs::copy(good, bad, fs::copy_options::recursive);
  {  // imu.csv line 10: a field that is not a number
    std::string t = slurp(bad / "imu.csv");
    std::size_t pos = 0;
    for (int line = 1; line < 10; ++line) pos = t.find('\n', pos) + 1;
    t.replace(pos, t.find(',', pos) - pos, "abc");
    std::ofstream(bad / "imu.csv", std::ios::binary) << t;
  }
  const fs::path spec = tmp_.write("study.yaml",
                                   "datasets:\n  - {name: bad, path: " + bad.string() + "}\n  - {name: good, path: " + good.string() +
                                       "}\nestimators: [filter]\ngrid: {filter.contact.epsilon_fraction: [0.3, 0.4]}\n"
                                       "metrics: {z: \"overall.final_drift_m[2]\"}\n");
  const fs::path study = tmp_.path() / "study";
  int code = -1;
  std::string out = sweep(spec, study, "--jobs 2 --no-figures", code);
  EXPECT_EQ(code, 1) << out;
  EXPECT_NE(out.find("executed 4 (2 ok, 2 failed)"), std::string::npos) << out;
  const auto rows = readCsv(study / "table.csv");
  ASSERT_EQ(rows.size(), 4u);
  for (const auto& r : rows) {
    if (r.at("dataset") == "bad") {
      EXPECT_EQ(r.at("status"), "failed");
      EXPECT_EQ(r.at("z"), "");
      EXPECT_NE(out.find("failed: run " + r.at("run")), std::string::npos) << out;
      const std::string log = slurp(study / "failed" / (r.at("run") + ".log"));
      EXPECT_NE(log.find((bad / "imu.csv").string() + ":10:"), std::string::npos) << log;
      EXPECT_EQ(log.find(".tmp."), std::string::npos) << log;  // no temporary path named
    } else {
      EXPECT_EQ(r.at("status"), "ok");
      EXPECT_FALSE(r.at("z").empty());
    }
  }
  // A rerun retries only the failed runs.
  out = sweep(spec, study, "--jobs 2 --no-figures", code);
  EXPECT_EQ(code, 1) << out;
  EXPECT_NE(out.find("2 complete before, executed 2 (0 ok, 2 failed)"), std::string::npos) << out;
}

TEST_F(SweepCli, AKilledSweepResumesWithOnlyTheMissingRuns) {
  const fs::path log = simulate("log", "rigid", 3, 6);
  const fs::path spec = tmp_.write("study.yaml", "datasets:\n  - {name: a, path: " + log.string() +
                                                     "}\nestimators: [filter]\ngrid: {filter.contact.epsilon_fraction: [0.3, 0.4, 0.5, 0.6]}\n"
                                                     "metrics: {ate: overall.ate_m}\n");
  const fs::path study = tmp_.path() / "study";
  const std::string cmd = std::string(PROPRIO_CLI) + " sweep --jobs 1 --no-figures --spec " + spec.string() + " --out " + study.string();
  const pid_t pid = ::fork();
  ASSERT_GE(pid, 0);
  if (pid == 0) {
    ::execl("/bin/sh", "sh", "-c", ("exec " + cmd + " > /dev/null 2>&1").c_str(), static_cast<char*>(nullptr));
    ::_exit(127);
  }
  // SIGKILL as soon as the first run is complete.
  const auto runs = [&] {
    std::error_code ec;
    std::size_t n = 0;
    for (auto it = fs::directory_iterator(study / "runs", ec); !ec && it != fs::directory_iterator(); it.increment(ec)) ++n;
    return n;
  };
  for (int i = 0; i < 3000 && runs() == 0; ++i) std::this_thread::sleep_for(std::chrono::milliseconds(5));
  ::kill(pid, SIGKILL);
  int status = 0;
  ::waitpid(pid, &status, 0);
  std::this_thread::sleep_for(std::chrono::milliseconds(500));  // the orphaned `proprio run` ends
  const std::size_t complete = runs();
  ASSERT_GE(complete, 1u);
  int code = -1;
  const std::string out = sweep(spec, study, "--no-figures", code);
  ASSERT_EQ(code, 0) << out;
  EXPECT_EQ(countAfter(out, "executed"), static_cast<long>(4 - complete)) << out;
  EXPECT_EQ(runs(), 4u);
  for (const auto& r : readCsv(study / "table.csv")) EXPECT_EQ(r.at("status"), "ok");
  // What the killed sweep was making is gone.
  std::size_t staged = 0;
  for (const auto& host : fs::directory_iterator(study / "staging"))
    for ([[maybe_unused]] const auto& e : fs::directory_iterator(host.path())) ++staged;
  EXPECT_EQ(staged, 0u);
}

TEST_F(SweepCli, SpecErrorsExit2WithFileLineColumnAndWriteNothing) {
  fs::create_directories(tmp_.path() / "empty");
  const std::string head = "datasets:\n  - {name: a, path: empty}\nestimators: [filter]\nmetrics: {z: overall.ate_m}\n";
  const std::vector<std::pair<std::string, std::string>> cases = {
      {head + "grid:\n  filter.contact.epsilon_fractio: [0.2]\n", ":6:3: error"},
      {head + "grid:\n  filter.contact.epsilon_fraction: [0.2, abc]\n", ":6:42: error"},
      {"datasets:\n  - {name: a, path: empty}\nestimators: [filter, kalman]\nmetrics: {z: overall.ate_m}\n", ":3:22: error"},
      {"datasets: [\n", ""},  // a YAML syntax error: the parser's position
  };
  for (const auto& [text, where] : cases) {
    const fs::path spec = tmp_.write("bad.yaml", text);
    const fs::path study = tmp_.path() / "study";
    int code = -1;
    const std::string out = sweep(spec, study, "", code);
    EXPECT_EQ(code, 2) << text << out;
    if (where.empty()) {
      EXPECT_TRUE(std::regex_search(out, std::regex("^" + spec.string() + ":[1-9][0-9]*:[1-9][0-9]*: error"))) << out;
    } else {
      EXPECT_EQ(out.rfind(spec.string() + where, 0), 0u) << text << "\n" << out;
    }
    EXPECT_FALSE(fs::exists(study)) << text;
  }
  int code = -1;
  const std::string out = sweep(tmp_.write("ok.yaml", head), tmp_.path() / "study", "--backend pbs", code);
  EXPECT_EQ(code, 2) << out;
  EXPECT_FALSE(fs::exists(tmp_.path() / "study"));
}

TEST_F(SweepCli, SlurmDryRunWritesAnArrayScriptWhoseTasksCompleteTheStudy) {
  const fs::path log = simulate("log", "rigid", 3, 2);
  const fs::path spec = tmp_.write("study.yaml", "datasets:\n  - {name: a, path: " + log.string() +
                                                     "}\nestimators: [filter]\ngrid: {filter.contact.epsilon_fraction: [0.3, 0.4, 0.5]}\n"
                                                     "metrics: {z: \"overall.final_drift_m[2]\"}\n");
  const fs::path study = tmp_.path() / "study";
  int code = -1;
  std::string out = sweep(spec, study, "--backend slurm --dry-run --chunk 2 --sbatch-arg=--partition=cpu --no-figures", code);
  ASSERT_EQ(code, 0) << out;
  std::smatch m;
  ASSERT_TRUE(std::regex_search(out, m, std::regex("dry run: wrote (\\S+\\.sbatch)"))) << out;
  EXPECT_NE(out.find("0 complete before, scripted 3 (not run yet)"), std::string::npos) << out;
  const fs::path script = m[1].str();
  const std::string text = slurp(script);
  EXPECT_NE(text.find("#SBATCH --array=0-1\n"), std::string::npos) << text;  // 3 runs, 2 per task
  EXPECT_NE(text.find("#SBATCH --partition=cpu\n"), std::string::npos) << text;
  EXPECT_NE(text.find(" sweep-task --study "), std::string::npos) << text;
  for (const auto& r : readCsv(study / "table.csv")) EXPECT_EQ(r.at("status"), "missing");
  // The two array tasks, run by hand as Slurm would.
  for (int task = 0; task < 2; ++task) {
    const std::string o = proprio::test::runCommand("SLURM_ARRAY_TASK_ID=" + std::to_string(task) + " sh " + script.string(), code);
    EXPECT_EQ(code, 0) << o;
  }
  out = sweep(spec, study, "--no-figures", code);
  ASSERT_EQ(code, 0) << out;
  EXPECT_NE(out.find("3 complete before, executed 0"), std::string::npos) << out;
  for (const auto& r : readCsv(study / "table.csv")) EXPECT_EQ(r.at("status"), "ok");
}

}  // namespace
