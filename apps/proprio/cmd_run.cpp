// proprio run --dataset DIR --estimator NAME|all --out OUT [--config FILE]
//
// Runs registered estimators (estimators.hpp) over a dataset and writes, per estimator, the folder
// OUT/<estimator>/ (trajectory.csv, trajectory.tum, legodom.csv, contacts.csv, metrics.json when
// the dataset has ground truth) and OUT/run.json {"dataset", "estimators", "config", "version"}.
// Every estimator runs and every folder is staged before anything is committed; a bad input leaves
// OUT as it was. Other estimators' folders in OUT are never touched; run.json keeps their entries.
//
// Pipeline (what runs at the same time): the sensor streams (imu.csv, joints.csv) are parsed on
// every core; the estimators start as soon as they are in memory while groundtruth.csv and
// contacts.csv are parsed on a background thread; an estimator's output files are formatted and
// written each on its own thread while its metrics are computed. Every file's bytes depend only on
// the data, never on thread timing, and the error reported for a bad input is the one a sequential
// run reports (the dataset's, in file order, then run.json's, then the estimator's).
// `--timings` prints the wall time of every stage and the process CPU time.
#include <sys/resource.h>

#include <atomic>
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
#include <thread>
#include <tuple>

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
  bool timings = false;
};

/// User + system CPU time so far of the process (RUSAGE_SELF) or of the calling thread [s].
double cpuSeconds(int who = RUSAGE_SELF) {
  rusage u{};
  ::getrusage(who, &u);
  return static_cast<double>(u.ru_utime.tv_sec + u.ru_stime.tv_sec) +
         1e-6 * static_cast<double>(u.ru_utime.tv_usec + u.ru_stime.tv_usec);
}

/// Runs jobs on a pool of one thread per core (the calling thread included), each thread taking
/// the next job of the list when it is free (list them longest first), waits for all of them and
/// rethrows the exception of the first failed job in `report_order` (job indices), so that the
/// error does not depend on timing. Each job's wall and CPU time (of its thread) go to wall[i],
/// cpu[i].
void runJobs(const std::vector<std::function<void()>>& jobs, const std::vector<std::size_t>& report_order,
             std::vector<double>& wall, std::vector<double>& cpu) {
  using Clock = std::chrono::steady_clock;
  wall.assign(jobs.size(), 0.0);
  cpu.assign(jobs.size(), 0.0);
  std::vector<std::exception_ptr> errors(jobs.size());
  std::atomic<std::size_t> next{0};
  const auto worker = [&] {
    for (std::size_t j = next++; j < jobs.size(); j = next++) {
      const auto t0 = Clock::now();
      const double c0 = cpuSeconds(RUSAGE_THREAD);
      try {
        jobs[j]();
      } catch (...) {
        errors[j] = std::current_exception();
      }
      wall[j] = std::chrono::duration<double>(Clock::now() - t0).count();
      cpu[j] = cpuSeconds(RUSAGE_THREAD) - c0;
    }
  };
  const std::size_t threads = std::min<std::size_t>(jobs.size(), std::max(1u, std::thread::hardware_concurrency()));
  std::vector<std::future<void>> pending;
  for (std::size_t i = 1; i < threads; ++i) {
    try {
      pending.push_back(std::async(std::launch::async, worker));
    } catch (const std::system_error&) {
      break;  // no thread to spare: the calling thread does the rest
    }
  }
  worker();
  for (auto& p : pending) p.wait();
  for (const std::size_t j : report_order)
    if (errors.at(j)) std::rethrow_exception(errors[j]);
}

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
  double metrics_s = 0.0;  // evaluateRun (concurrent with the writing)
  double write_s = 0.0;    // metrics and output files, start to last
  double cpu_s = 0.0;      // the estimator's thread
  std::vector<std::tuple<std::string, double, double>> job_s;  // each output job: wall, CPU
  std::unique_ptr<proprio::StagedDirectory> staged;
};

void runCommand(const RunArgs& args) {
  using Clock = std::chrono::steady_clock;
  const auto t_start = Clock::now();
  const auto seconds = [](Clock::time_point a) { return std::chrono::duration<double>(Clock::now() - a).count(); };
  const auto estimators = selectEstimators(args.estimator);
  const YAML::Node config = loadConfig(args.config);
  const fs::path out = args.out;
  const auto t_read = Clock::now();
  proprio::data::DatasetLoader loader(args.dataset);
  const proprio::data::Dataset& dataset = loader.dataset();
  const double read_s = seconds(t_read);
  const std::string dataset_abs = fs::absolute(args.dataset).lexically_normal().string();
  // run.json is checked now; its error waits until the dataset's own errors have been seen.
  json run;
  std::exception_ptr run_json_error;
  try {
    run = readExistingRunJson(out, dataset_abs);
  } catch (...) {
    run_json_error = std::current_exception();
  }
  bool finished = false;
  double wait_eval_s = 0.0;
  const auto finishReading = [&] {
    if (finished) return;
    finished = true;
    const auto t = Clock::now();
    loader.finish();
    wait_eval_s = seconds(t);
    if (run_json_error) std::rethrow_exception(run_json_error);
  };
  const double log_s =
      dataset.imu.size() > 1 ? dataset.imu.t.back() - dataset.imu.t.front() : 0.0;

  std::vector<Result> results;
  for (const auto& e : estimators) {
    Result r;
    r.estimator = e;
    const YAML::Node section = config.IsDefined() && config.IsMap() ? config[e.name] : YAML::Node();
    ProgressBar bar(e.name);
    const auto t0 = Clock::now();
    const double c0 = cpuSeconds(RUSAGE_THREAD);
    try {
      // The estimators use the sensor streams only (estimators.hpp); ground truth and contacts
      // may still be being read.
      r.output = e.run(dataset, section, args.config, r.used_config, [&bar](double f) { bar(f); });
    } catch (...) {
      finishReading();  // an error of the dataset or run.json comes first
      throw;
    }
    r.wall_s = seconds(t0);
    r.cpu_s = cpuSeconds(RUSAGE_THREAD) - c0;
    bar.done();
    finishReading();
    r.output.trajectory.estimator = e.name;
    if (r.output.trajectory.size() == 0)
      throw InputError(ErrorKind::kEmptyFile, args.dataset, 0, 0, "estimator '" + e.name + "' produced no samples");
    // Stage the estimator's folder; committed only when every estimator has succeeded. The
    // metrics and the files are independent: computed and written concurrently (the trajectory
    // is ~60 % of the bytes). An error in any of them propagates and the staged folder is
    // discarded.
    const auto t_write = Clock::now();
    r.staged = std::make_unique<proprio::StagedDirectory>(out / e.name);
    const fs::path& dir = r.staged->path();
    // Longest first (about 0.26, 0.15, 0.11, 0.11, 0.06 s of CPU for a 300 s log), so that the
    // two cores finish together.
    std::vector<std::function<void()>> jobs;
    std::vector<std::string> names;
    names.emplace_back("trajectory.csv");
    jobs.emplace_back([&] { proprio::data::writeTrajectoryCsv(r.output.trajectory, dir / "trajectory.csv"); });
    names.emplace_back("metrics.json");
    jobs.emplace_back([&] {
      const auto t_metrics = Clock::now();
#if PROPRIO_HAVE_EVAL
      if (dataset.groundtruth)
        r.metrics = proprio::eval::evaluateRun(dataset, r.output.trajectory,
                                               r.output.contacts ? &*r.output.contacts : nullptr);
#endif
      r.metrics_s = seconds(t_metrics);
      if (!r.metrics.is_null()) proprio::writeFileAtomic(dir / "metrics.json", r.metrics.dump(2) + "\n");
    });
    names.emplace_back("trajectory.tum");
    jobs.emplace_back([&] { proprio::data::writeTrajectoryTum(r.output.trajectory, dir / "trajectory.tum"); });
    if (r.output.legodom) {
      names.emplace_back("legodom.csv");
      jobs.emplace_back([&] { proprio::data::writeLegOdometryCsv(*r.output.legodom, dir / "legodom.csv"); });
    }
    if (r.output.contacts) {
      names.emplace_back("contacts.csv");
      jobs.emplace_back([&] { proprio::data::writeContactsCsv(*r.output.contacts, dir / "contacts.csv"); });
    }
    // Errors are reported as a sequential run would meet them: the metrics' first, then the
    // files' in the order above.
    std::vector<std::size_t> report_order{1, 0};
    for (std::size_t j = 2; j < jobs.size(); ++j) report_order.push_back(j);
    std::vector<double> job_wall, job_cpu;
    runJobs(jobs, report_order, job_wall, job_cpu);
    for (std::size_t j = 0; j < jobs.size(); ++j) r.job_s.emplace_back(names[j], job_wall[j], job_cpu[j]);
    r.write_s = seconds(t_write);
    results.push_back(std::move(r));
  }
  finishReading();  // (no estimator ran: still report a bad dataset)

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
  const auto t_commit = Clock::now();
  for (auto& r : results) r.staged->commit();
  proprio::writeFileAtomic(out / "run.json", run.dump(2) + "\n");
  const double commit_s = seconds(t_commit);

  // One-screen summary.
  std::printf("proprio run: %s (%s, %.1f s of log, %zu IMU samples; sensor streams read in %.3f s)\n", dataset_abs.c_str(),
              dataset.meta.terrain.c_str(), log_s, dataset.imu.size(), read_s);
  for (const auto& r : results) {
    const auto& st = r.output.stats;
    const double rate = r.wall_s > 0.0 ? log_s / r.wall_s : 0.0;
    std::printf("\n  %-9s %zu samples in %.3f s (%.0fx real time, %.2f us/sample); metrics %.3f s, metrics and writing %.3f s\n",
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
  if (args.timings) {
    std::printf("\n  timings [s]                             wall     CPU\n");
    std::printf("    meta, robot, sensor streams         %7.3f\n", read_s);
    for (const auto& f : loader.timings()) std::printf("      %-33s %7.3f %7.3f\n", f.file.c_str(), f.wall_s, f.cpu_s);
    std::printf("    wait for ground truth and contacts  %7.3f          (read beside the first estimator)\n", wait_eval_s);
    for (const auto& r : results) {
      std::printf("    %-9s estimator                 %7.3f %7.3f\n", r.estimator.name.c_str(), r.wall_s, r.cpu_s);
      std::printf("    %-9s metrics and files         %7.3f          (concurrent; metrics %.3f)\n", r.estimator.name.c_str(),
                  r.write_s, r.metrics_s);
      for (const auto& [file, w, c] : r.job_s) std::printf("      %-33s %7.3f %7.3f\n", file.c_str(), w, c);
    }
    std::printf("    commit and run.json                 %7.3f\n", commit_s);
    std::printf("    total                               %7.3f %7.3f\n", seconds(t_start), cpuSeconds());
  }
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
                   sub.add_flag("--timings", args->timings, "Print the wall time of every stage and the CPU time");
                   sub.callback([args] { runCommand(*args); });
                 }});

}  // namespace
