// proprio run --dataset DIR --estimator NAME|all --out OUT [--config FILE]
//
// Runs registered estimators (estimators.hpp) over a dataset and writes, per estimator, the folder
// OUT/<estimator>/ (trajectory.csv, trajectory.tum, legodom.csv, contacts.csv, metrics.json when
// the dataset has ground truth) and OUT/run.json {"dataset", "estimators", "config", "version"}.
// Every estimator runs and every folder is staged before anything is committed; a bad input leaves
// OUT as it was. Other estimators' folders in OUT are never touched; run.json keeps their entries.
//
// Stages (RunCommand): read the inputs (the estimators chosen, the configuration, meta.yaml and the
// robot, an existing run.json); run each estimator into its staged folder, with its metrics; commit
// (run.json and the folders); print the summary.
//
// Memory does not grow with the log for a causal estimator (the batch smoother keeps its whole
// problem): the dataset is streamed (data::SensorStream parses imu.csv and joints.csv a chunk at a
// time on background threads), the estimates become rows of a bounded set of blocks
// (data::EstimateFileSink) that the writer's threads format into the files and hand, in order, to
// the metrics (eval::RunEvaluator, which pulls groundtruth.csv and contacts.csv as far as the rows
// reach). The writer runs at the lowest priority on the time the estimator and the readers leave;
// when every block is in use the estimator formats pieces itself. Every file's bytes depend only
// on the data, never on thread timing, and the error reported for a bad input is the one a
// sequential run reports: the dataset's in file order, then run.json's, then the estimator's, then
// the metrics', then the files' in order. `--timings` prints the time of every stage.
#include <sys/resource.h>

#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <memory>
#include <optional>
#include <set>
#include <sstream>

#include "commands.hpp"
#include "estimators.hpp"
#include "proprio/legged/motion_monitor.hpp"
#include "proprio/legged/sensor_monitor.hpp"
#include "proprio/core/atomic_output.hpp"
#include "proprio/core/error.hpp"
#include "proprio/core/yaml_util.hpp"
#include "proprio/datasets/output_writer.hpp"
#include "proprio/datasets/stream.hpp"
#if PROPRIO_HAVE_EVAL
#include "proprio/eval/evaluate.hpp"
#endif

namespace {

/// The faults an estimator's statistics report, as one sentence each (summary and run.json).
std::vector<std::string> warningsOf(const nlohmann::json& st) {
  std::vector<std::string> out;
  const auto num = [&](const char* key) { return st.contains(key) && st[key].is_number() ? st[key].get<double>() : 0.0; };
  char buf[256];
  if (const double n = num("time_gaps"); n > 0) {
    std::snprintf(buf, sizeof buf, "%.0f hole%s in the IMU stream (%.3f s in total, the longest %.3f s) held across, not integrated",
                  n, n == 1 ? "" : "s", num("gap_time_s"), num("longest_gap_s"));
    out.emplace_back(buf);
  }
  if (const double n = num("joint_gap_samples"); n > 0) {
    std::snprintf(buf, sizeof buf, "%.0f samples inside holes of the joint stream: no contact or leg odometry from them", n);
    out.emplace_back(buf);
  }
  if (const double n = num("imu_saturations"); n > 0) {
    std::snprintf(buf, sizeof buf, "%.0f episode%s of a gyro or accelerometer axis stuck at its extreme (saturated)", n,
                  n == 1 ? "" : "s");
    out.emplace_back(buf);
  }
  if (const double n = num("dead_torques"); n > 0) {
    std::snprintf(buf, sizeof buf, "%.0f episode%s of a joint torque reading exactly 0 (a dead channel)", n, n == 1 ? "" : "s");
    out.emplace_back(buf);
  }
  if (const double n = num("encoder_spikes"); n > 0) {
    std::snprintf(buf, sizeof buf, "%.0f joint angle step%s faster than any actuator (encoder spikes)", n, n == 1 ? "" : "s");
    out.emplace_back(buf);
  }
  if (const double n = num("stuck_encoders"); n > 0) {
    std::snprintf(buf, sizeof buf, "%.0f episode%s of a joint angle frozen while its leg moves (a stuck encoder)", n,
                  n == 1 ? "" : "s");
    out.emplace_back(buf);
  }
  if (const double n = num("flight_phases"); n > 0) {
    std::snprintf(buf, sizeof buf, "%.0f flight phase%s (no foot in contact, %.3f s in total): no leg odometry, IMU prediction only",
                  n, n == 1 ? "" : "s", num("flight_time_s"));
    out.emplace_back(buf);
  }
  if (const double n = num("slip_episodes"); n > 0) {
    std::snprintf(buf, sizeof buf, "%.0f episode%s of a stance foot slipping (%.0f samples with the stance feet moving in the world)",
                  n, n == 1 ? "" : "s", num("slip_samples"));
    out.emplace_back(buf);
  }
  if (const double n = num("rejected_samples"); n > 0) {
    std::snprintf(buf, sizeof buf, "%.0f samples rejected (non-finite or out-of-range values, or time not increasing)", n);
    out.emplace_back(buf);
  }
  return out;
}


namespace fs = std::filesystem;
using nlohmann::json;
using proprio::ErrorKind;
using proprio::InputError;
using Clock = std::chrono::steady_clock;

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

double secondsSince(Clock::time_point a) { return std::chrono::duration<double>(Clock::now() - a).count(); }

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

// The streams the estimator's contact source needs (contact.source): torque needs joints.csv's
// .tau columns, foot_force feet.csv's <leg>.force, given feet.csv's <leg>.contact. A missing one is
// an input error naming the file and the option that would work with what the dataset has.
void checkContactInputs(const proprio::data::DatasetHead& head, proprio::legged::ContactSource source) {
  using proprio::legged::ContactSource;
  const std::string joints = (head.dir / "joints.csv").string();
  const std::string feet = (head.dir / "feet.csv").string();
  if (source != ContactSource::kTorque && head.feet_error) std::rethrow_exception(head.feet_error);
  std::vector<std::string> options;
  if (head.joints_have_tau) options.push_back("contact.source: torque (joints.csv has .tau)");
  if (head.feet_have_force) options.push_back("contact.source: foot_force (feet.csv has <leg>.force)");
  if (head.feet_have_contact) options.push_back("contact.source: given (feet.csv has <leg>.contact)");
  std::string alternatives;
  for (std::size_t i = 0; i < options.size(); ++i) alternatives += (i == 0 ? "" : " or ") + options[i];
  if (alternatives.empty()) alternatives = "nothing in this dataset gives contact";
  const std::string use = "; use " + alternatives;
  const std::string opt = std::string("contact.source: ") + proprio::legged::toString(source);
  switch (source) {
    case ContactSource::kTorque:
      if (!head.joints_have_tau)
        throw InputError(ErrorKind::kMissingColumn, joints, 1, 1,
                         "joints.csv has no .tau columns: " + opt + " needs them" +
                             (options.empty() ? std::string("; add feet.csv with <leg>.force or <leg>.contact and use contact.source: foot_force or given")
                                              : use));
      return;
    case ContactSource::kFootForce:
    case ContactSource::kGiven: {
      const bool force = source == ContactSource::kFootForce;
      if (!head.has_feet)
        throw InputError(ErrorKind::kIo, feet, 0, 0,
                         std::string("required file missing: ") + opt + " needs feet.csv (t and " + (force ? "<leg>.force" : "<leg>.contact") +
                             " for every leg)" + (options.empty() ? std::string() : use));
      if (force ? !head.feet_have_force : !head.feet_have_contact)
        throw InputError(ErrorKind::kMissingColumn, feet, 1, 1,
                         std::string("feet.csv has no ") + (force ? "<leg>.force" : "<leg>.contact") + " columns: " + opt + " needs them" + use);
      return;
    }
  }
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

/// OUT and its missing parents, removed again (when empty) unless the run commits: a failed run
/// leaves no folder behind.
struct RemoveIfCreated {
  std::vector<fs::path> created;  ///< innermost first
  bool keep = false;
  explicit RemoveIfCreated(const fs::path& out) {
    for (fs::path d = fs::absolute(out).lexically_normal(); !d.empty() && !fs::exists(d); d = d.parent_path()) {
      created.push_back(d);
      if (d == d.parent_path()) break;
    }
  }
  ~RemoveIfCreated() {
    std::error_code ec;
    if (!keep)
      for (const auto& d : created) fs::remove(d, ec);  // only an empty folder
  }
  RemoveIfCreated(const RemoveIfCreated&) = delete;
  RemoveIfCreated& operator=(const RemoveIfCreated&) = delete;
};

/// What one estimator's run produced, for run.json, the summary and the timings.
struct EstimatorRun {
  proprio::cli::Estimator estimator;
  json used_config;
  json stats = json::object();
  json metrics;  // null without ground truth
  std::size_t samples = 0;
  double wall_s = 0.0;    ///< the estimator, the dataset streamed through it
  double cpu_s = 0.0;     ///< the estimator's thread
  double finish_s = 0.0;  ///< the rest of the files and the metrics, after the estimator
  std::vector<proprio::data::FileTiming> reads;                 ///< each input file's parse
  std::vector<proprio::data::OutputWriter::Timing> writes;      ///< each output's formatting
  std::unique_ptr<proprio::StagedDirectory> staged;
};

class RunCommand {
 public:
  explicit RunCommand(RunArgs args) : args_(std::move(args)) {}

  void run() {
    t_start_ = Clock::now();
    readInputs();
    for (const auto& e : estimators_) runs_.push_back(runEstimator(e));
    if (estimators_.empty()) checkDataset();
    commit();
    printSummary();
  }

 private:
  // --------------------------------------------------------------------------------------------
  // Stage 1: the inputs. Errors: the options, the configuration, meta.yaml and the robot; an
  // existing run.json's error waits until the dataset's CSV files have been seen.
  // --------------------------------------------------------------------------------------------
  void readInputs() {
    estimators_ = selectEstimators(args_.estimator);
    config_ = loadConfig(args_.config);
    out_ = args_.out;
    const auto t = Clock::now();
    head_ = proprio::data::readDatasetHead(args_.dataset);
    head_s_ = secondsSince(t);
    dataset_abs_ = fs::absolute(args_.dataset).lexically_normal().string();
    try {
      run_json_ = readExistingRunJson(out_, dataset_abs_);
    } catch (...) {
      run_json_error_ = std::current_exception();
    }
    // A new OUT is built whole under a temporary name beside it and renamed into place at the end
    // (a run killed at any moment leaves no OUT); into an existing OUT each estimator's folder is
    // staged inside it and renamed, then run.json replaced (every file there stays complete). A
    // failed run removes the folders it created for OUT; what a killed run left is removed by the
    // next (StagedDirectory).
    out_guard_.emplace(out_);
    if (!fs::exists(out_)) whole_.emplace(out_);
    root_ = whole_ ? whole_->path() : out_;
  }

  // --------------------------------------------------------------------------------------------
  // Stage 2: one estimator, the dataset streamed through it into its staged folder, its metrics
  // computed from the rows as they come. Errors in the order of a sequential run: the dataset's
  // (every file read to its end), run.json's, the estimator's, the metrics', the files'.
  // --------------------------------------------------------------------------------------------
  EstimatorRun runEstimator(const proprio::cli::Estimator& e) {
    namespace data = proprio::data;
    EstimatorRun r;
    r.estimator = e;
    const YAML::Node section = config_.IsDefined() && config_.IsMap() ? config_[e.name] : YAML::Node();
    // The folder is staged first: its files are written while the estimator runs. It is
    // committed only when every estimator has succeeded; an error anywhere discards it.
    r.staged = std::make_unique<proprio::StagedDirectory>(root_ / e.name);
    const fs::path final_dir = out_ / e.name;

    // Readers first (destroyed last: the writer's threads use the evaluation readers).
    data::SensorStream sensors(head_);
    std::optional<data::GroundTruthReader> gt;
    std::optional<data::ContactTruthReader> contacts;
    if (head_.has_groundtruth) gt.emplace(head_);
    if (head_.has_contacts) contacts.emplace(head_);
#if PROPRIO_HAVE_EVAL
    std::optional<proprio::eval::RunEvaluator> evaluator;
    if (gt)
      evaluator.emplace(head_.meta, *gt, contacts ? &*contacts : nullptr, e.name, (head_.dir / "groundtruth.csv").string(),
                        proprio::eval::EvalOptions{}, r.staged->path(), (final_dir / "metrics.json").string());
#endif
    auto sink = std::make_unique<data::EstimateFileSink>(r.staged->path(), final_dir);
    bool with_metrics = false;  ///< the writer's consumer 0
#if PROPRIO_HAVE_EVAL
    with_metrics = evaluator.has_value();
    if (evaluator)
      sink->addConsumer(
          [&evaluator](const data::OutputBlock& b) {
            evaluator->addTrajectory(b.trajectory, 0, b.rows);
            evaluator->addContacts(b.contacts, 0, b.rows);
          },
          [&evaluator, &r] { r.metrics = evaluator->finish(); });
#endif

    ProgressBar bar(e.name);
    const auto t0 = Clock::now();
    const double c0 = cpuSeconds(RUSAGE_THREAD);
    std::exception_ptr estimator_error;
    try {
      const std::unique_ptr<proprio::legged::Estimator> est = e.make(head_, section, args_.config, r.used_config);
      checkContactInputs(head_, est->contactSource());
      proprio::legged::LeggedSample sample(head_.robot->numJoints());
      std::vector<int> joint_leg(static_cast<std::size_t>(head_.robot->numJoints()), -1);
      for (int l = 0; l < head_.robot->numLegs(); ++l) {
        const proprio::Leg& leg = head_.robot->legs()[static_cast<std::size_t>(l)];
        for (int i = 0; i < leg.dof; ++i) joint_leg[static_cast<std::size_t>(leg.first_joint + i)] = l;
      }
      proprio::legged::SensorMonitor monitor(head_.robot->numJoints(), std::move(joint_leg));
      // Flight and slip from each accepted sample's causal estimate (the batch smoother streams a
      // causal window too), checked when the next sample is asked for.
      proprio::legged::MotionMonitor motion(*head_.robot, head_.meta.R_b_imu);
      std::size_t k = 0;
      const auto next = [&](proprio::legged::LeggedSample& s) {
        if (k > 0 && est->estimate().t == s.t) motion.update(est->estimate(), s);
        if (!sensors.next(s)) return false;
        if (s.valid(head_.robot->numJoints())) monitor.update(s);
        if (++k % 2048 == 0) bar(sensors.progress());
        return true;
      };
      proprio::legged::runEstimator(*est, sample, next, *sink);
      r.stats = proprio::cli::statisticsJson(*est);
      const proprio::legged::SensorHealth& h = monitor.health();
      r.stats["imu_saturations"] = h.imu_saturations;
      r.stats["dead_torques"] = h.dead_torques;
      r.stats["encoder_spikes"] = h.encoder_spikes;
      r.stats["stuck_encoders"] = h.stuck_encoders;
      const proprio::legged::MotionHealth& mh = motion.health();
      r.stats["flight_phases"] = mh.flight_phases;
      r.stats["flight_time_s"] = mh.flight_time_s;
      r.stats["slip_episodes"] = mh.slip_episodes;
      r.stats["slip_samples"] = mh.slip_samples;
    } catch (...) {
      estimator_error = std::current_exception();
    }
    r.wall_s = secondsSince(t0);
    r.cpu_s = cpuSeconds(RUSAGE_THREAD) - c0;
    bar.done();

    // The rest of the files and the metrics (the writer's threads), unless the estimator failed.
    const auto t1 = Clock::now();
    std::exception_ptr files_error;
    if (!estimator_error) {
      try {
        sink->finish();
      } catch (...) {
        files_error = std::current_exception();
      }
    }
    std::exception_ptr metrics_error;
    if (proprio::data::OutputWriter* w = sink->writer()) {
      if (with_metrics) metrics_error = w->consumerError(0);
      r.writes = w->timings();
    }
    r.samples = sink->rows();
    sink.reset();  // its threads stop before the readers go
    r.finish_s = secondsSince(t1);

    // The dataset's errors first: every file read to its end, in file order.
    finishReading(sensors, gt ? &*gt : nullptr, contacts ? &*contacts : nullptr, r);
    if (run_json_error_) std::rethrow_exception(run_json_error_);
    if (estimator_error) std::rethrow_exception(estimator_error);
    if (r.samples == 0)
      throw InputError(ErrorKind::kEmptyFile, args_.dataset, 0, 0, "estimator '" + e.name + "' produced no samples");
    if (metrics_error) std::rethrow_exception(metrics_error);
    if (files_error) std::rethrow_exception(files_error);
    if (!r.metrics.is_null())
      proprio::writeFileAtomic(r.staged->path() / "metrics.json", r.metrics.dump(2) + "\n");
    return r;
  }

  /// Reads what is left of every dataset file and throws the first error in readDataset's order;
  /// the log's span and every file's parse time for the summary.
  void finishReading(proprio::data::SensorStream& sensors, proprio::data::GroundTruthReader* gt,
                     proprio::data::ContactTruthReader* contacts, EstimatorRun& r) {
    sensors.finish();
    if (gt) gt->finish();
    if (contacts) contacts->finish();
    if (imu_rows_ == 0) {
      imu_rows_ = sensors.imuRows();
      log_s_ = imu_rows_ > 1 ? sensors.imuLastTime() - sensors.imuFirstTime() : 0.0;
      spanWarnings(sensors);
    }
    r.reads = sensors.timings();
    if (gt) r.reads.push_back(gt->timing());
    if (contacts) r.reads.push_back(contacts->timing());
  }

  /// A stream that starts late or ends early limits the run to the span both cover: said, with
  /// the spans (differences up to kSpanSlack_s are a logger's normal start-up).
  void spanWarnings(const proprio::data::SensorStream& sensors) {
    if (sensors.imuRows() == 0 || sensors.jointRows() == 0) return;
    constexpr double kSpanSlack_s = 0.1;
    const double i0 = sensors.imuFirstTime(), i1 = sensors.imuLastTime();
    const double j0 = sensors.jointFirstTime(), j1 = sensors.jointLastTime();
    const double b = std::max(i0, j0), e = std::min(i1, j1);
    char buf[320];
    const auto say = [&](const char* file, const char* what, double t, double by, const char* other, double t_other) {
      std::snprintf(buf, sizeof buf,
                    "%s %s at %.3f s, %.3f s %s %s (%.3f s): the estimators ran over %.3f .. %.3f s, the span both cover",
                    file, what, t, by, std::string(what) == "starts" ? "after" : "before", other, t_other, b, e);
      dataset_warnings_.emplace_back(buf);
    };
    if (j0 - i0 > kSpanSlack_s) say("joints.csv", "starts", j0, j0 - i0, "imu.csv", i0);
    if (i0 - j0 > kSpanSlack_s) say("imu.csv", "starts", i0, i0 - j0, "joints.csv", j0);
    if (i1 - j1 > kSpanSlack_s) say("joints.csv", "ends", j1, i1 - j1, "imu.csv", i1);
    if (j1 - i1 > kSpanSlack_s) say("imu.csv", "ends", i1, j1 - i1, "joints.csv", j1);
  }

  /// No estimator: still report a bad dataset (and run.json).
  void checkDataset() {
    proprio::data::SensorStream sensors(head_);
    std::optional<proprio::data::GroundTruthReader> gt;
    std::optional<proprio::data::ContactTruthReader> contacts;
    if (head_.has_groundtruth) gt.emplace(head_);
    if (head_.has_contacts) contacts.emplace(head_);
    EstimatorRun r;
    finishReading(sensors, gt ? &*gt : nullptr, contacts ? &*contacts : nullptr, r);
    if (run_json_error_) std::rethrow_exception(run_json_error_);
  }

  // --------------------------------------------------------------------------------------------
  // Stage 3: commit. run.json merges with the entries of estimators run earlier into OUT.
  // --------------------------------------------------------------------------------------------
  void commit() {
    json& run = run_json_;
    run["dataset"] = dataset_abs_;
    run["dataset_warnings"] = dataset_warnings_;
    run["version"] = PROPRIO_VERSION;
    if (!run.contains("estimators") || !run["estimators"].is_object()) run["estimators"] = json::object();
    if (!run.contains("config") || !run["config"].is_object()) run["config"] = json::object();
    for (const auto& r : runs_) {
      json entry = {{"description", r.estimator.description},
                    {"samples", r.samples},
                    {"wall_time_s", r.wall_s},
                    {"config_file", args_.config.empty() ? json(nullptr) : json(fs::absolute(args_.config).string())},
                    {"stats", r.stats},
                    {"warnings", warningsOf(r.stats)}};
      run["estimators"][r.estimator.name] = entry;
      run["config"][r.estimator.name] = r.used_config;
    }
    out_guard_->keep = true;
    const auto t = Clock::now();
    for (auto& r : runs_) r.staged->commit();
    proprio::writeFileAtomic(root_ / "run.json", run.dump(2) + "\n");
    if (whole_) whole_->commit();
    commit_s_ = secondsSince(t);
  }

  // --------------------------------------------------------------------------------------------
  // Stage 4: the one-screen summary (and --timings).
  // --------------------------------------------------------------------------------------------
  void printSummary() const {
    std::printf("proprio run: %s (%s, %.1f s of log, %zu IMU samples)\n", dataset_abs_.c_str(), head_.meta.terrain.c_str(),
                log_s_, imu_rows_);
    for (const std::string& w : dataset_warnings_) std::printf("  warning: %s\n", w.c_str());
    for (const auto& r : runs_) {
      const auto& st = r.stats;
      const double rate = r.wall_s > 0.0 ? log_s_ / r.wall_s : 0.0;
      std::printf("\n  %-9s %zu samples in %.3f s (%.0fx real time, %.2f us/sample); metrics and rest of files %.3f s\n",
                  r.estimator.name.c_str(), r.samples, r.wall_s, rate,
                  1e6 * r.wall_s / static_cast<double>(std::max<std::size_t>(1, r.samples)), r.finish_s);
      if (st.contains("rejected_measurements"))
        std::printf("            rejected measurements: %lld", st["rejected_measurements"].get<long long>());
      if (st.contains("legodom_missing"))
        std::printf(" (no leg odometry on %lld samples)", st["legodom_missing"].get<long long>());
      if (st.contains("rejected_measurements")) std::printf("\n");
      for (const std::string& w : warningsOf(st)) std::printf("            warning: %s\n", w.c_str());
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
      } else if (!head_.has_groundtruth) {
        std::printf("            (no ground truth: no metrics.json)\n");
      }
      std::printf("            wrote %s/\n", (out_ / r.estimator.name).string().c_str());
    }
    std::printf("\n  wrote %s\n", (out_ / "run.json").string().c_str());
    if (!args_.timings) return;
    std::printf("\n  timings [s]                             wall     CPU\n");
    std::printf("    meta.yaml and robot                 %7.3f\n", head_s_);
    for (const auto& r : runs_) {
      std::printf("    %-9s estimator                 %7.3f %7.3f  (the dataset streamed through it)\n",
                  r.estimator.name.c_str(), r.wall_s, r.cpu_s);
      for (const auto& f : r.reads) std::printf("      %-33s %7.3f %7.3f  (parsing)\n", f.file.c_str(), f.wall_s, f.cpu_s);
      std::printf("    %-9s metrics and rest of files %7.3f          (files written while it runs)\n",
                  r.estimator.name.c_str(), r.finish_s);
      for (const auto& w : r.writes) {
        const std::string what = w.what.rfind("consumer", 0) == 0 ? std::string("metrics") : w.what;
        std::printf("      %-33s %7s %7.3f\n", what.c_str(), "-", w.cpu_s);
      }
    }
    std::printf("    commit and run.json                 %7.3f\n", commit_s_);
    std::printf("    total                               %7.3f %7.3f\n", secondsSince(t_start_), cpuSeconds());
  }

  RunArgs args_;
  Clock::time_point t_start_;
  std::vector<proprio::cli::Estimator> estimators_;
  YAML::Node config_;
  fs::path out_;
  proprio::data::DatasetHead head_;
  double head_s_ = 0.0;
  std::string dataset_abs_;
  json run_json_;
  std::exception_ptr run_json_error_;
  std::optional<RemoveIfCreated> out_guard_;
  std::optional<proprio::StagedDirectory> whole_;  ///< a new OUT, staged whole
  fs::path root_;  ///< where OUT's content is written: OUT, or whole_'s staging folder
  std::vector<EstimatorRun> runs_;
  std::size_t imu_rows_ = 0;
  std::vector<std::string> dataset_warnings_;
  double log_s_ = 0.0;
  double commit_s_ = 0.0;
};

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
                   sub.callback([args] { RunCommand(*args).run(); });
                 }});

}  // namespace
