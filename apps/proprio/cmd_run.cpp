// proprio run --dataset DIR --estimator NAME|all --out OUT [--config FILE]
//
// Runs registered estimators (estimators.hpp) over a dataset and writes, per estimator, the folder
// OUT/<estimator>/ (trajectory.csv, trajectory.tum, legodom.csv, contacts.csv, metrics.json when
// the dataset has ground truth) and OUT/run.json {"dataset", "estimators", "config", "version"}.
// Every estimator runs and every folder is staged before anything is committed; a bad input leaves
// OUT as it was. Other estimators' folders in OUT are never touched; run.json keeps their entries.
#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <functional>
#include <future>
#include <memory>
#include <set>
#include <sstream>

#include "commands.hpp"
#include "estimators.hpp"
#include "proprio/core/atomic_output.hpp"
#include "proprio/core/error.hpp"
#include "proprio/core/yaml_util.hpp"
#include "proprio/datasets/io.hpp"
#include "proprio/datasets/outputs.hpp"
#if PROPRIO_HAVE_EVAL
#include "proprio/eval/evaluate.hpp"
#endif

namespace {

namespace fs = std::filesystem;
using nlohmann::json;
using proprio::ErrorKind;
using proprio::InputError;

struct RunArgs {
  std::string dataset;
  std::string estimator = "filter";
  std::string out;
  std::string config;
};

class ProgressBar {
 public:
  explicit ProgressBar(std::string label) : label_(std::move(label)), enabled_(proprio::cli::progressEnabled()) {}
  void operator()(double fraction) {
    if (!enabled_) return;
    const int pct = static_cast<int>(std::lround(100.0 * std::min(1.0, std::max(0.0, fraction))));
    if (pct == last_) return;
    last_ = pct;
    const int filled = pct * 30 / 100;
    std::fprintf(stderr, "\r%-10s [%s%s] %3d%%", label_.c_str(), std::string(static_cast<std::size_t>(filled), '#').c_str(),
                 std::string(static_cast<std::size_t>(30 - filled), ' ').c_str(), pct);
    std::fflush(stderr);
  }
  void done() {
    if (enabled_ && last_ >= 0) std::fprintf(stderr, "\r%-60s\r", "");
  }

 private:
  std::string label_;
  bool enabled_;
  int last_ = -1;
};

std::vector<proprio::cli::Estimator> selectEstimators(const std::string& which) {
  const auto all = proprio::cli::registeredEstimators();
  if (which == "all") return all;
  std::vector<proprio::cli::Estimator> chosen;
  std::set<std::string> seen;
  std::stringstream ss(which);
  std::string name;
  while (std::getline(ss, name, ',')) {
    bool found = false;
    for (const auto& e : all)
      if (e.name == name) {
        if (seen.insert(name).second) chosen.push_back(e);
        found = true;
      }
    if (!found) {
      std::string names;
      for (const auto& e : all) names += (names.empty() ? "" : ", ") + e.name;
      throw InputError(ErrorKind::kBadOption, "--estimator", 0, 0,
                       "unknown estimator '" + name + "' (registered: " + names + ", or all)");
    }
  }
  return chosen;
}

// The configuration file: a map whose top-level keys are estimator names.
YAML::Node loadConfig(const std::string& file) {
  if (file.empty()) return YAML::Node();
  YAML::Node root = proprio::yaml::loadFile(file);
  if (root.IsNull()) return YAML::Node();
  if (!root.IsMap())
    throw proprio::yaml::errorAt(root, file, ErrorKind::kBadValue, "expected a map of estimator sections (filter:, ...)");
  const auto all = proprio::cli::registeredEstimators();
  for (auto it = root.begin(); it != root.end(); ++it) {
    const std::string key = it->first.as<std::string>();
    bool known = false;
    std::string names;
    for (const auto& e : all) {
      known = known || e.name == key;
      names += (names.empty() ? "" : ", ") + e.name;
    }
    if (!known)
      throw proprio::yaml::errorAt(it->first, file, ErrorKind::kBadValue,
                                   "unknown section '" + key + "' (expected one of: " + names + ")");
  }
  return root;
}

json readExistingRunJson(const fs::path& out, const std::string& dataset_abs) {
  const fs::path p = out / "run.json";
  if (!fs::exists(p)) return json::object();
  std::ifstream in(p);
  json j;
  try {
    j = json::parse(in);
  } catch (const json::exception& e) {
    throw InputError(ErrorKind::kBadValue, p.string(), 0, 0, std::string("not valid JSON: ") + e.what());
  }
  if (!j.is_object()) throw InputError(ErrorKind::kBadValue, p.string(), 0, 0, "expected a JSON object");
  if (j.contains("dataset") && j["dataset"].is_string() && j["dataset"].get<std::string>() != dataset_abs)
    throw InputError(ErrorKind::kBadValue, p.string(), 0, 0,
                     "OUT holds a run of another dataset (" + j["dataset"].get<std::string>() +
                         "); choose another --out");
  return j;
}

// A metric as text: a number, or the numbers of an array joined by '/', or '-' when absent/null.
std::string fmtOrDash(const json& j, const char* key, double scale, const char* fmt) {
  if (!j.is_object() || !j.contains(key)) return "-";
  const json& v = j[key];
  std::string out;
  const auto one = [&](const json& x) {
    if (!x.is_number()) return std::string("-");
    char buf[64];
    std::snprintf(buf, sizeof buf, fmt, x.get<double>() * scale);
    return std::string(buf);
  };
  if (!v.is_array()) return one(v);
  for (const auto& x : v) out += (out.empty() ? "" : "/") + one(x);
  return out.empty() ? "-" : out;
}

struct Result {
  proprio::cli::Estimator estimator;
  proprio::cli::EstimatorOutput output;
  json used_config;
  json metrics;  // null without ground truth
  double wall_s = 0.0;     // the estimator itself
  double metrics_s = 0.0;  // evaluateRun
  double write_s = 0.0;    // staging the output files
  std::unique_ptr<proprio::StagedDirectory> staged;
};

void runCommand(const RunArgs& args) {
  const auto estimators = selectEstimators(args.estimator);
  const YAML::Node config = loadConfig(args.config);
  const fs::path out = args.out;
  using Clock = std::chrono::steady_clock;
  const auto seconds = [](Clock::time_point a) { return std::chrono::duration<double>(Clock::now() - a).count(); };
  const auto t_read = Clock::now();
  const proprio::data::Dataset dataset = proprio::data::readDataset(args.dataset);
  const double read_s = seconds(t_read);
  const std::string dataset_abs = fs::absolute(args.dataset).lexically_normal().string();
  json run = readExistingRunJson(out, dataset_abs);
  const double log_s =
      dataset.imu.size() > 1 ? dataset.imu.t.back() - dataset.imu.t.front() : 0.0;

  std::vector<Result> results;
  for (const auto& e : estimators) {
    Result r;
    r.estimator = e;
    const YAML::Node section = config.IsDefined() && config.IsMap() ? config[e.name] : YAML::Node();
    ProgressBar bar(e.name);
    const auto t0 = Clock::now();
    r.output = e.run(dataset, section, args.config, r.used_config, [&bar](double f) { bar(f); });
    r.wall_s = seconds(t0);
    bar.done();
    r.output.trajectory.estimator = e.name;
    if (r.output.trajectory.size() == 0)
      throw InputError(ErrorKind::kEmptyFile, args.dataset, 0, 0, "estimator '" + e.name + "' produced no samples");
    const auto t_metrics = Clock::now();
#if PROPRIO_HAVE_EVAL
    if (dataset.groundtruth)
      r.metrics = proprio::eval::evaluateRun(dataset, r.output.trajectory,
                                             r.output.contacts ? &*r.output.contacts : nullptr);
#endif
    r.metrics_s = seconds(t_metrics);
    // Stage the estimator's folder; committed only when every estimator has succeeded.
    const auto t_write = Clock::now();
    r.staged = std::make_unique<proprio::StagedDirectory>(out / e.name);
    const fs::path& dir = r.staged->path();
    // The files are independent: format and write them concurrently (the trajectory is ~60 % of
    // the bytes). An exception in any of them propagates and the staged folder is discarded.
    std::vector<std::function<void()>> jobs;
    jobs.emplace_back([&] { proprio::data::writeTrajectoryCsv(r.output.trajectory, dir / "trajectory.csv"); });
    jobs.emplace_back([&] {
      proprio::data::writeTrajectoryTum(r.output.trajectory, dir / "trajectory.tum");
      if (!r.metrics.is_null()) proprio::writeFileAtomic(dir / "metrics.json", r.metrics.dump(2) + "\n");
    });
    if (r.output.legodom)
      jobs.emplace_back([&] { proprio::data::writeLegOdometryCsv(*r.output.legodom, dir / "legodom.csv"); });
    if (r.output.contacts)
      jobs.emplace_back([&] { proprio::data::writeContactsCsv(*r.output.contacts, dir / "contacts.csv"); });
    std::vector<std::future<void>> pending;
    for (std::size_t j = 1; j < jobs.size(); ++j) pending.push_back(std::async(std::launch::async, jobs[j]));
    std::exception_ptr first_error;
    try {
      jobs[0]();
    } catch (...) {
      first_error = std::current_exception();
    }
    for (auto& p : pending) {
      try {
        p.get();
      } catch (...) {
        if (!first_error) first_error = std::current_exception();
      }
    }
    if (first_error) std::rethrow_exception(first_error);
    r.write_s = seconds(t_write);
    results.push_back(std::move(r));
  }

  // run.json: merge with the entries of estimators run earlier into the same OUT.
  run["dataset"] = dataset_abs;
  run["version"] = PROPRIO_VERSION;
  if (!run.contains("estimators") || !run["estimators"].is_object()) run["estimators"] = json::object();
  if (!run.contains("config") || !run["config"].is_object()) run["config"] = json::object();
  for (const auto& r : results) {
    json entry = {{"description", r.estimator.description},
                  {"samples", r.output.trajectory.size()},
                  {"wall_time_s", r.wall_s},
                  {"config_file", args.config.empty() ? json(nullptr) : json(fs::absolute(args.config).string())},
                  {"stats", r.output.stats}};
    run["estimators"][r.estimator.name] = entry;
    run["config"][r.estimator.name] = r.used_config;
  }
  for (auto& r : results) r.staged->commit();
  proprio::writeFileAtomic(out / "run.json", run.dump(2) + "\n");

  // One-screen summary.
  std::printf("proprio run: %s (%s, %.1f s of log, %zu IMU samples; read in %.3f s)\n", dataset_abs.c_str(),
              dataset.meta.terrain.c_str(), log_s, dataset.imu.size(), read_s);
  for (const auto& r : results) {
    const auto& st = r.output.stats;
    const double rate = r.wall_s > 0.0 ? log_s / r.wall_s : 0.0;
    std::printf("\n  %-9s %zu samples in %.3f s (%.0fx real time, %.2f us/sample); metrics %.3f s, writing %.3f s\n",
                r.estimator.name.c_str(), r.output.trajectory.size(), r.wall_s, rate,
                1e6 * r.wall_s / static_cast<double>(std::max<std::size_t>(1, r.output.trajectory.size())), r.metrics_s,
                r.write_s);
    if (st.contains("rejected_measurements"))
      std::printf("            rejected measurements: %lld", st["rejected_measurements"].get<long long>());
    if (st.contains("legodom_missing"))
      std::printf(" (no leg odometry on %lld samples)", st["legodom_missing"].get<long long>());
    if (st.contains("rejected_measurements")) std::printf("\n");
    if (!r.metrics.is_null() && r.metrics.contains("overall")) {
      const json& o = r.metrics["overall"];
      std::string drift = "-";
      if (o.contains("final_drift_m") && o["final_drift_m"].is_array() && o["final_drift_m"].size() == 3) {
        char buf[96];
        std::snprintf(buf, sizeof buf, "(%.3f, %.3f, %.3f) m", o["final_drift_m"][0].get<double>(),
                      o["final_drift_m"][1].get<double>(), o["final_drift_m"][2].get<double>());
        drift = buf;
      }
      std::printf("            final drift x,y,z %s; z drift %s m/min; ATE %s m; roll/pitch RMSE %s deg\n",
                  drift.c_str(), fmtOrDash(o, "z_drift_rate_m_per_min", 1.0, "%.3f").c_str(),
                  fmtOrDash(o, "ate_m", 1.0, "%.3f").c_str(), fmtOrDash(o, "roll_pitch_rmse_deg", 1.0, "%.3f").c_str());
    } else if (!dataset.groundtruth) {
      std::printf("            (no ground truth: no metrics.json)\n");
    }
    std::printf("            wrote %s/\n", (out / r.estimator.name).string().c_str());
  }
  std::printf("\n  wrote %s\n", (out / "run.json").string().c_str());
}

PROPRIO_COMMAND({"run", "Run estimators over a dataset and write their trajectories, contacts and metrics", 40,
                 [](CLI::App& sub) {
                   auto args = std::make_shared<RunArgs>();
                   sub.add_option("--dataset", args->dataset, "Dataset folder (format v1)")->required();
                   sub.add_option("--estimator", args->estimator,
                                  "Registered estimator name(s), comma separated, or all")
                       ->capture_default_str();
                   sub.add_option("--out", args->out, "Run folder: OUT/<estimator>/ and OUT/run.json")->required();
                   sub.add_option("--config", args->config,
                                  "Configuration YAML with one section per estimator (see `proprio config --print-defaults`)");
                   sub.callback([args] { runCommand(*args); });
                 }});

}  // namespace
