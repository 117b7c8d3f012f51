// proprio run --dataset DIR --estimator NAME|all --out OUT [--config FILE]
//
// Runs registered estimators (estimators.hpp) over a dataset and writes, per estimator, the folder
// OUT/<estimator>/ (trajectory.csv, trajectory.tum, legodom.csv, contacts.csv, metrics.json when
// the dataset has ground truth) and OUT/run.json {"dataset", "estimators", "config", "version"}.
// Every estimator runs and every folder is staged before anything is committed; a bad input leaves
// OUT as it was. Other estimators' folders in OUT are never touched; run.json keeps their entries.
//
// Pipeline (what runs at the same time): imu.csv is parsed on every core; the estimator starts
// as soon as it is in memory, while a background thread parses joints.csv just ahead of it, then
// groundtruth.csv and contacts.csv. An estimator that publishes its rows through the output
// channel (the filter) has its files formatted, in pieces of rows, by a writer thread at the
// lowest priority on the time left idle (StreamedOutputs); after the estimator, the metrics are
// computed beside the writer thread and the pieces left are formatted on both. Every file's bytes
// depend only on the data, never on thread timing, and the error reported for a bad input is the
// one a sequential run reports (the dataset's, in file order, then run.json's, then the
// estimator's, then the metrics', then the files' in order).
// `--timings` prints the wall time of every stage and the process CPU time.
#include <sys/resource.h>
#include <unistd.h>

#include <atomic>
#include <condition_variable>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <functional>
#include <future>
#include <limits>
#include <map>
#include <memory>
#include <mutex>
#include <set>
#include <sstream>
#include <thread>
#include <tuple>

#include "commands.hpp"
#include "estimators.hpp"
#include "proprio/core/atomic_output.hpp"
#include "proprio/core/error.hpp"
#include "proprio/core/yaml_util.hpp"
#include "proprio/datasets/csv.hpp"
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

/// An estimator's output files, formatted while it runs: the OutputChannel of estimators.hpp.
/// The estimator fills storage() and publishes how many rows are final. Each file is cut into
/// pieces of kPieceRows rows that any thread may format (into its own buffer) and that are
/// written to the file in order. A writer thread at the lowest priority formats the pieces
/// published so far, trajectory.csv first, on the time the estimator and the parsing of the
/// sensor streams leave idle; after the estimator, finish() stops it after its current piece (at
/// the lowest priority it could be starved by other work) and formats the rest on the calling
/// thread and a helper thread at normal priority, then closes the files. A file's bytes are those
/// of writing all rows at once; the error reported for a file is the one of its first failing
/// piece (for formatting errors, which depend on the data only), and finish() reports the files'
/// errors in file order.
class StreamedOutputs final : public proprio::cli::OutputChannel {
 public:
  StreamedOutputs(fs::path dir, std::shared_ptr<const proprio::data::StreamProgress> joints)
      : dir_(std::move(dir)), joints_(std::move(joints)) {
    try {
      writer_ = std::thread([this] { writerLoop(); });
    } catch (const std::system_error&) {
      // no thread to spare: finish() formats everything
    }
  }
  ~StreamedOutputs() override { stopWriter(); }
  StreamedOutputs(const StreamedOutputs&) = delete;
  StreamedOutputs& operator=(const StreamedOutputs&) = delete;

  proprio::cli::EstimatorOutput& storage() override { return rows_; }

  /// The first publication with rows opens the files (their headers come from the blocks).
  void publish(std::size_t rows, bool last) override {
    {
      std::lock_guard<std::mutex> lk(m_);
      if (lanes_.empty() && rows > 0) openLanes();
      published_ = rows;
      last_ = last_ || last;
    }
    cv_.notify_all();
  }

  /// Rows an estimator returned instead of using the channel (the smoothers): all its rows.
  void take(proprio::cli::EstimatorOutput&& rows) {
    if (rows.trajectory.size() == 0) return;
    {
      std::lock_guard<std::mutex> lk(m_);
      if (!lanes_.empty() || published_ > 0)
        throw std::logic_error("an estimator both published rows to the output channel and returned rows");
    }
    const std::size_t n = rows.trajectory.size();
    rows_.trajectory = std::move(rows.trajectory);
    rows_.contacts = std::move(rows.contacts);
    rows_.legodom = std::move(rows.legodom);
    publish(n, true);
  }

  /// Rows published in all (after the last publication).
  std::size_t rows() const {
    std::lock_guard<std::mutex> lk(m_);
    return published_;
  }

  /// Formats the rest (this thread and the writer thread), closes every file and rethrows the
  /// first error in file order. Each file's formatting and writing CPU time (all threads) goes
  /// to `timings` (wall time -1: the file has none of its own).
  void finish(std::vector<std::tuple<std::string, double, double>>& timings) {
    publish(rows(), true);
    stopWriter();  // after its current piece
    std::thread helper;
    try {
      helper = std::thread([this] { drain(); });
    } catch (const std::system_error&) {
      // no thread to spare: this thread formats the rest alone
    }
    drain();
    if (helper.joinable()) helper.join();
    for (auto& lane : lanes_) {
      if (!lane->error) {
        try {
          if (lane->written != lane->pieces)
            throw std::logic_error(lane->file + ": " + std::to_string(lane->pieces - lane->written) + " pieces not written");
          lane->commit();
        } catch (...) {
          lane->error = std::current_exception();
        }
      }
      timings.emplace_back(lane->file, -1.0, lane->cpu_s);  // formatted on both threads: no wall time of its own
    }
    for (const auto& lane : lanes_)
      if (lane->error) std::rethrow_exception(lane->error);
    if (writer_error_) std::rethrow_exception(writer_error_);
  }

 private:
  using Output = proprio::cli::EstimatorOutput;
  using Piece = std::unique_ptr<proprio::data::CsvWriter>;
  static constexpr std::size_t kPieceRows = 4096;

  struct Lane {
    std::string file;
    int header_lines = 0;
    std::function<Piece()> new_piece;
    std::function<void(proprio::data::CsvWriter&, std::size_t, std::size_t)> format;  ///< rows [b, e) of rows_
    std::function<void(const proprio::data::CsvWriter&)> write;
    std::function<void()> commit;
    // Under `m`:
    std::mutex m;
    std::size_t claimed = 0;             ///< pieces handed out for formatting
    std::map<std::size_t, Piece> ready;  ///< formatted pieces waiting for their turn
    std::size_t written = 0;             ///< pieces written to the file
    std::size_t pieces = 0;              ///< pieces in all (known once the last rows are published)
    bool writing = false;                ///< a thread is writing pieces
    std::vector<Piece> spare;            ///< written pieces, for reuse
    std::exception_ptr error;            ///< of the first failing piece
    std::size_t error_piece = std::numeric_limits<std::size_t>::max();
    double cpu_s = 0.0;
  };

  template <class Rows>
  void addLane(const std::string& file, const Rows& rows, int header_lines, bool tum = false) {
    auto lane = std::make_unique<Lane>();
    lane->file = file;
    lane->header_lines = header_lines;
    lane->spare.reserve(8);
    try {
      auto stream = std::make_shared<proprio::data::OutputFileStream<Rows>>(dir_ / file, rows, tum);
      lane->new_piece = [stream] { return stream->pieceWriter(); };
      lane->format = [stream, &rows](proprio::data::CsvWriter& w, std::size_t b, std::size_t e) { stream->format(w, rows, b, e); };
      lane->write = [stream](const proprio::data::CsvWriter& w) { stream->write(w); };
      lane->commit = [stream] { stream->commit(); };
    } catch (...) {
      lane->error = std::current_exception();
      lane->error_piece = 0;
    }
    lanes_.push_back(std::move(lane));
  }

  void openLanes() {
    addLane(std::string("trajectory.csv"), rows_.trajectory, 1);
    addLane(std::string("trajectory.tum"), rows_.trajectory, 0, /*tum=*/true);
    if (rows_.legodom) addLane(std::string("legodom.csv"), *rows_.legodom, 1);
    if (rows_.contacts) addLane(std::string("contacts.csv"), *rows_.contacts, 1);
  }

  static void fail(Lane& lane, std::size_t piece, std::exception_ptr e) {
    if (piece < lane.error_piece) {
      lane.error = std::move(e);
      lane.error_piece = piece;
    }
  }

  /// Formats one published piece (of the first file that has one) and writes the pieces whose
  /// turn has come. False when there is no piece to format; `seen`: the rows published then.
  bool step(std::size_t* seen = nullptr) {
    std::size_t published = 0;
    bool last = false;
    std::size_t n = 0;
    {
      std::lock_guard<std::mutex> lk(m_);
      published = published_;
      last = last_;
      n = lanes_.size();
    }
    if (seen) *seen = published;
    const std::size_t complete = published / kPieceRows;  // pieces whose rows are all published
    const std::size_t available = last ? (published + kPieceRows - 1) / kPieceRows : complete;
    for (std::size_t i = 0; i < n; ++i) {
      Lane& lane = *lanes_[i];
      std::unique_lock<std::mutex> lk(lane.m);
      if (last) lane.pieces = available;
      if (lane.error || lane.claimed >= available) continue;
      const std::size_t j = lane.claimed++;
      Piece piece;
      if (!lane.spare.empty()) {
        piece = std::move(lane.spare.back());
        lane.spare.pop_back();
      }
      lk.unlock();
      const double c0 = cpuSeconds(RUSAGE_THREAD);
      std::exception_ptr error;
      try {
        if (!piece) piece = lane.new_piece();
        const std::size_t b = j * kPieceRows;
        piece->restartAt(lane.header_lines + static_cast<int>(b) + 1);
        lane.format(*piece, b, std::min(published, b + kPieceRows));
      } catch (...) {
        error = std::current_exception();
      }
      lk.lock();
      if (!error) {
        try {
          lane.ready.emplace(j, std::move(piece));
        } catch (...) {
          error = std::current_exception();
        }
      }
      if (error) fail(lane, j, error);
      // Write the pieces whose turn has come, unless another thread is at it (it will see them).
      while (!lane.writing && !lane.error) {
        auto it = lane.ready.find(lane.written);
        if (it == lane.ready.end()) break;
        Piece w = std::move(it->second);
        lane.ready.erase(it);
        lane.writing = true;
        lk.unlock();
        std::exception_ptr write_error;
        try {
          lane.write(*w);
        } catch (...) {
          write_error = std::current_exception();
        }
        lk.lock();
        lane.writing = false;
        if (write_error) {
          fail(lane, lane.written, write_error);
        } else {
          ++lane.written;
          if (lane.spare.size() < lane.spare.capacity()) lane.spare.push_back(std::move(w));  // never allocates
        }
      }
      lane.cpu_s += cpuSeconds(RUSAGE_THREAD) - c0;
      return true;
    }
    return false;
  }

  void writerLoop() {
    // Formatting must not slow the estimator or the parsing of joints.csv, which the estimator
    // waits for: the writer thread runs at the lowest priority (Linux: per thread), so that it
    // takes only the time they leave idle, and waits for joints.csv where it cannot lower it.
    if (::setpriority(PRIO_PROCESS, static_cast<id_t>(::gettid()), 19) != 0 && joints_)
      joints_->waitFor(std::numeric_limits<std::size_t>::max());
    try {
      std::size_t seen = 0;
      for (;;) {
        while (!stop_.load(std::memory_order_relaxed) && step(&seen)) {
        }
        std::unique_lock<std::mutex> lk(m_);
        if (stop_) return;  // finish() does what is left
        cv_.wait(lk, [&] { return stop_ || published_ / kPieceRows > seen / kPieceRows; });
      }
    } catch (...) {
      writer_error_ = std::current_exception();  // reported by finish()
    }
  }

  /// Stops the writer thread after the piece it is on and waits for it.
  void stopWriter() {
    {
      std::lock_guard<std::mutex> lk(m_);
      stop_ = true;
    }
    cv_.notify_all();
    if (writer_.joinable()) writer_.join();
  }

  /// Formats and writes pieces until none is left (after the last publication).
  void drain() {
    while (step()) {
    }
  }

  fs::path dir_;
  std::shared_ptr<const proprio::data::StreamProgress> joints_;
  Output rows_;
  mutable std::mutex m_;
  std::condition_variable cv_;
  std::vector<std::unique_ptr<Lane>> lanes_;  ///< filled once, under m_, with the first rows; only read after
  std::size_t published_ = 0;
  bool last_ = false;
  std::atomic<bool> stop_{false};  ///< written under m_ (for the cv), read without it between pieces
  std::thread writer_;
  std::exception_ptr writer_error_;  ///< what escaped the writer thread (read after it is joined)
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

  // The estimators' folders are staged inside OUT while they run: a failed run removes again the
  // folders it created for OUT (those left empty).
  struct RemoveIfCreated {
    std::vector<fs::path> created;  ///< OUT and its missing parents, innermost first
    bool keep = false;
    ~RemoveIfCreated() {
      std::error_code ec;
      if (!keep)
        for (const auto& d : created) fs::remove(d, ec);  // only an empty folder
    }
  } out_guard;
  for (fs::path d = fs::absolute(out).lexically_normal(); !d.empty() && !fs::exists(d); d = d.parent_path()) {
    out_guard.created.push_back(d);
    if (d == d.parent_path()) break;
  }
  std::vector<Result> results;
  for (const auto& e : estimators) {
    Result r;
    r.estimator = e;
    const YAML::Node section = config.IsDefined() && config.IsMap() ? config[e.name] : YAML::Node();
    ProgressBar bar(e.name);
    // The folder is staged first: its files are written while the estimator runs. It is
    // committed only when every estimator has succeeded; an error anywhere discards it.
    r.staged = std::make_unique<proprio::StagedDirectory>(out / e.name);
    const auto t0 = Clock::now();
    const double c0 = cpuSeconds(RUSAGE_THREAD);
    StreamedOutputs files(r.staged->path(), dataset.joints_progress);
    try {
      // The estimators use the sensor streams only (estimators.hpp); ground truth and contacts
      // may still be being read.
      r.output = e.run(dataset, section, args.config, r.used_config, [&bar](double f) { bar(f); }, &files);
    } catch (...) {
      finishReading();  // an error of the dataset or run.json comes first
      throw;
    }
    r.wall_s = seconds(t0);
    r.cpu_s = cpuSeconds(RUSAGE_THREAD) - c0;
    bar.done();
    const auto t_write = Clock::now();
    files.take(std::move(r.output));  // rows returned rather than published (the smoothers)
    finishReading();
    proprio::cli::EstimatorOutput& rows = files.storage();
    rows.trajectory.estimator = e.name;
    if (files.rows() == 0)
      throw InputError(ErrorKind::kEmptyFile, args.dataset, 0, 0, "estimator '" + e.name + "' produced no samples");
    // The metrics while the writer thread formats the files, then the rest of the files on both
    // threads; when the estimator wrote fewer rows than it had room for, the rows are trimmed
    // first, after the files. Errors as a sequential run meets them: the metrics' first, then
    // the files' in order.
    std::exception_ptr metrics_error, files_error;
    const auto metrics = [&] {
      try {
        const auto t_metrics = Clock::now();
        const double cm = cpuSeconds(RUSAGE_THREAD);
#if PROPRIO_HAVE_EVAL
        if (dataset.groundtruth)
          r.metrics = proprio::eval::evaluateRun(dataset, rows.trajectory, rows.contacts ? &*rows.contacts : nullptr);
#endif
        if (!r.metrics.is_null()) proprio::writeFileAtomic(r.staged->path() / "metrics.json", r.metrics.dump(2) + "\n");
        r.metrics_s = seconds(t_metrics);
        r.job_s.emplace_back("metrics.json", r.metrics_s, cpuSeconds(RUSAGE_THREAD) - cm);
      } catch (...) {
        metrics_error = std::current_exception();
      }
    };
    const auto finishFiles = [&] {
      try {
        files.finish(r.job_s);
      } catch (...) {
        files_error = std::current_exception();
      }
    };
    if (rows.trajectory.size() == files.rows()) {
      metrics();
      finishFiles();
    } else {
      finishFiles();
      proprio::cli::truncateRows(rows, files.rows());
      metrics();
    }
    if (metrics_error) std::rethrow_exception(metrics_error);
    if (files_error) std::rethrow_exception(files_error);
    r.output.trajectory = std::move(rows.trajectory);
    r.output.contacts = std::move(rows.contacts);
    r.output.legodom = std::move(rows.legodom);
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
  out_guard.keep = true;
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
      std::printf("    %-9s metrics and rest of files %7.3f          (files written while it runs; metrics %.3f)\n",
                  r.estimator.name.c_str(), r.write_s, r.metrics_s);
      for (const auto& [file, w, c] : r.job_s) {
        if (w >= 0.0)
          std::printf("      %-33s %7.3f %7.3f\n", file.c_str(), w, c);
        else
          std::printf("      %-33s %7s %7.3f\n", file.c_str(), "-", c);
      }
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
