#include "proprio/sweep/runner.hpp"

#include <fcntl.h>
#include <signal.h>
#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <cerrno>
#include <chrono>
#include <cmath>
#include <cstring>
#include <fstream>
#include <mutex>
#include <nlohmann/json.hpp>
#include <sstream>
#include <stdexcept>
#include <thread>

#include "proprio/core/atomic_output.hpp"
#include "proprio/core/error.hpp"
#include "proprio/sweep/hash.hpp"

extern char** environ;

namespace fs = std::filesystem;
using nlohmann::json;
using Clock = std::chrono::steady_clock;

namespace proprio::sweep {

namespace {

std::vector<char*> cArgv(const std::vector<std::string>& argv) {
  std::vector<char*> out;
  for (const auto& a : argv) out.push_back(const_cast<char*>(a.c_str()));
  out.push_back(nullptr);
  return out;
}

int waitFor(pid_t pid) {
  int status = 0;
  while (::waitpid(pid, &status, 0) < 0)
    if (errno != EINTR) return 127;
  if (WIFEXITED(status)) return WEXITSTATUS(status);
  if (WIFSIGNALED(status)) return 128 + WTERMSIG(status);
  return 127;
}

std::string slurp(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

void replaceAll(std::string& s, const std::string& from, const std::string& to) {
  if (from.empty()) return;
  for (std::size_t pos = 0; (pos = s.find(from, pos)) != std::string::npos; pos += to.size()) s.replace(pos, from.size(), to);
}

std::string shellQuote(const std::string& s) {
  std::string out = "'";
  for (char c : s) out += c == '\'' ? std::string("'\\''") : std::string(1, c);
  return out + "'";
}

std::string commandLine(const std::vector<std::string>& argv) {
  std::string out;
  for (const auto& a : argv) out += (out.empty() ? "" : " ") + shellQuote(a);
  return out;
}

std::string clock(double s) {
  if (!std::isfinite(s) || s < 0) return "-";
  const long t = std::lround(s);
  char buf[32];
  std::snprintf(buf, sizeof buf, "%ld:%02ld:%02ld", t / 3600, (t / 60) % 60, t % 60);
  return buf;
}

/// The progress line: done/running/failed of total, elapsed, ETA.
class Progress {
 public:
  Progress(std::FILE* out, std::string what, std::size_t total, unsigned jobs)
      : out_(out), what_(std::move(what)), total_(total), jobs_(jobs), tty_(out && ::isatty(::fileno(out)) != 0) {}
  void update(std::size_t done, std::size_t running, std::size_t failed, bool final = false) {
    if (!out_) return;
    const double el = std::chrono::duration<double>(Clock::now() - t0_).count();
    const double per = done > 0 ? el / static_cast<double>(done) : NAN;
    const double eta = done > 0 ? per * static_cast<double>(total_ - done) : NAN;
    char buf[256];
    std::snprintf(buf, sizeof buf, "%s: %zu/%zu done, %zu running, %zu failed, elapsed %s, ETA %s", what_.c_str(), done, total_,
                  running, failed, clock(el).c_str(), final ? "0:00:00" : clock(eta).c_str());
    std::lock_guard<std::mutex> lock(mu_);
    if (tty_) {
      std::fprintf(out_, "\r%-100s%s", buf, final ? "\n" : "");
    } else {
      // Not a terminal (a log file): one line each time a run ends, and the final line.
      const std::string key = std::to_string(done) + "/" + std::to_string(failed) + (final ? "f" : "");
      if (key == last_ || (!final && done == 0 && !last_.empty())) return;
      if (final && last_ == std::to_string(done) + "/" + std::to_string(failed)) {
        last_ = key;
        return;  // the last line already said it
      }
      std::fprintf(out_, "%s\n", buf);
      last_ = key;
    }
    std::fflush(out_);
    (void)jobs_;
  }

 private:
  std::FILE* out_;
  std::string what_;
  std::size_t total_;
  unsigned jobs_;
  bool tty_;
  Clock::time_point t0_ = Clock::now();
  std::mutex mu_;
  std::string last_;
};

unsigned defaultJobs(unsigned jobs) {
  if (jobs > 0) return jobs;
  const unsigned n = std::thread::hardware_concurrency();
  return n > 0 ? n : 1;
}

/// Runs work(i) for i in [0, n) on `jobs` threads; returns the failed indices.
template <typename Work>
std::vector<std::size_t> pool(std::size_t n, unsigned jobs, std::FILE* progress, const std::string& what, Work work) {
  jobs = std::max(1u, std::min<unsigned>(defaultJobs(jobs), static_cast<unsigned>(std::max<std::size_t>(1, n))));
  Progress bar(progress, what, n, jobs);
  std::atomic<std::size_t> next{0}, done{0}, running{0}, failed{0};
  std::mutex mu;
  std::vector<std::size_t> failures;
  if (n > 0) bar.update(0, 0, 0);
  std::vector<std::thread> threads;
  for (unsigned t = 0; t < jobs; ++t)
    threads.emplace_back([&] {
      for (std::size_t i; (i = next.fetch_add(1)) < n;) {
        ++running;
        bar.update(done, running, failed);
        bool ok = false;
        try {
          ok = work(i);
        } catch (const std::exception& e) {
          if (progress) std::fprintf(progress, "\n%s: %s\n", what.c_str(), e.what());
        }
        --running;
        if (!ok) {
          ++failed;
          std::lock_guard<std::mutex> lock(mu);
          failures.push_back(i);
        }
        ++done;
        bar.update(done, running, failed);
      }
    });
  for (auto& th : threads) th.join();
  if (n > 0) bar.update(done, 0, failed, true);
  std::sort(failures.begin(), failures.end());
  return failures;
}

}  // namespace

int runProcess(const std::vector<std::string>& argv, const fs::path& output) {
  posix_spawn_file_actions_t fa;
  posix_spawn_file_actions_init(&fa);
  posix_spawn_file_actions_addopen(&fa, STDIN_FILENO, "/dev/null", O_RDONLY, 0);
  const std::string out = output.string();
  if (!output.empty()) {
    posix_spawn_file_actions_addopen(&fa, STDOUT_FILENO, out.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
    posix_spawn_file_actions_adddup2(&fa, STDOUT_FILENO, STDERR_FILENO);
  }
  auto args = cArgv(argv);
  pid_t pid = 0;
  const int rc = ::posix_spawnp(&pid, args[0], &fa, nullptr, args.data(), environ);
  posix_spawn_file_actions_destroy(&fa);
  if (rc != 0) throw std::runtime_error("cannot start " + argv[0] + ": " + std::strerror(rc));
  return waitFor(pid);
}

int runProcessCapture(const std::vector<std::string>& argv, std::string& output) {
  int fds[2];
  if (::pipe2(fds, O_CLOEXEC) != 0) throw std::runtime_error(std::string("pipe: ") + std::strerror(errno));
  posix_spawn_file_actions_t fa;
  posix_spawn_file_actions_init(&fa);
  posix_spawn_file_actions_addopen(&fa, STDIN_FILENO, "/dev/null", O_RDONLY, 0);
  posix_spawn_file_actions_adddup2(&fa, fds[1], STDOUT_FILENO);
  posix_spawn_file_actions_adddup2(&fa, fds[1], STDERR_FILENO);
  auto args = cArgv(argv);
  pid_t pid = 0;
  const int rc = ::posix_spawnp(&pid, args[0], &fa, nullptr, args.data(), environ);
  posix_spawn_file_actions_destroy(&fa);
  ::close(fds[1]);
  if (rc != 0) {
    ::close(fds[0]);
    throw std::runtime_error("cannot start " + argv[0] + ": " + std::strerror(rc));
  }
  output.clear();
  char buf[4096];
  for (;;) {
    const ssize_t n = ::read(fds[0], buf, sizeof buf);
    if (n > 0) output.append(buf, static_cast<std::size_t>(n));
    else if (n == 0 || errno != EINTR) break;
  }
  ::close(fds[0]);
  return waitFor(pid);
}

void writeTask(const fs::path& study, const Task& t, const std::string& config_yaml) {
  if (!config_yaml.empty()) {
    const fs::path c = study / "configs" / (t.hash + ".yaml");
    if (!fs::exists(c)) writeFileAtomic(c, "# proprio sweep: the configuration of run " + t.hash + "\n" + config_yaml);
  }
  const json j = {{"hash", t.hash},
                  {"dataset", t.dataset.string()},
                  {"dataset_hash", t.dataset_hash},
                  {"estimator", t.estimator},
                  {"config", t.config.empty() ? json(nullptr) : json(t.config.string())},
                  {"version", t.version}};
  const std::string text = j.dump(2) + "\n";
  const fs::path p = study / "tasks" / (t.hash + ".json");
  if (!fs::exists(p) || slurp(p) != text) writeFileAtomic(p, text);
}

Task readTask(const fs::path& study, const std::string& hash) {
  const fs::path p = study / "tasks" / (hash + ".json");
  std::ifstream in(p);
  if (!in) throw InputError(ErrorKind::kIo, p.string(), 0, 0, "no such task (plan the study with `proprio sweep` first)");
  try {
    const json j = json::parse(in);
    Task t;
    t.hash = j.at("hash").get<std::string>();
    t.dataset = j.at("dataset").get<std::string>();
    t.dataset_hash = j.at("dataset_hash").get<std::string>();
    t.estimator = j.at("estimator").get<std::string>();
    if (!j.at("config").is_null()) t.config = j.at("config").get<std::string>();
    t.version = j.at("version").get<std::string>();
    return t;
  } catch (const json::exception& e) {
    throw InputError(ErrorKind::kBadValue, p.string(), 0, 0, std::string("not a task file: ") + e.what());
  }
}

bool runComplete(const fs::path& study, const std::string& hash) {
  std::error_code ec;
  return fs::is_directory(study / "runs" / hash, ec);
}

namespace {

/// A run's staging folder: DIR/staging/<host>/<hash>.<pid>.<n>, renamed to runs/<hash> when the
/// run is complete. Per host, so that a task never takes another node's live folder for a dead
/// one; what a killed sweep or task left on this host is removed (its pid no longer runs).
class RunStage {
 public:
  RunStage(const fs::path& study, const std::string& hash) {
    char host[256] = {};
    ::gethostname(host, sizeof host - 1);
    const fs::path dir = study / "staging" / (host[0] ? host : "host");
    fs::create_directories(dir);
    std::error_code ec;
    for (const auto& e : fs::directory_iterator(dir, ec)) {
      const std::string n = e.path().filename().string();
      const auto a = n.find('.'), b = n.rfind('.');
      if (a == std::string::npos || b <= a) continue;
      const long pid = std::strtol(n.substr(a + 1, b - a - 1).c_str(), nullptr, 10);
      if (pid > 0 && ::kill(static_cast<pid_t>(pid), 0) != 0 && errno == ESRCH) fs::remove_all(e.path(), ec);
    }
    static std::atomic<unsigned> counter{0};
    path_ = dir / (hash + "." + std::to_string(::getpid()) + "." + std::to_string(counter++));
    fs::create_directories(path_);
  }
  ~RunStage() {
    std::error_code ec;
    if (!committed_) fs::remove_all(path_, ec);
  }
  RunStage(const RunStage&) = delete;
  RunStage& operator=(const RunStage&) = delete;
  const fs::path& path() const { return path_; }
  /// Renames the folder to `target`; a target another task completed meanwhile is kept.
  void commit(const fs::path& target) {
    std::error_code ec;
    fs::create_directories(target.parent_path());
    fs::rename(path_, target, ec);
    if (ec && !fs::is_directory(target))
      throw InputError(ErrorKind::kIo, target.string(), 0, 0, "cannot move the finished run into place: " + ec.message());
    committed_ = !ec;
  }

 private:
  fs::path path_;
  bool committed_ = false;
};

}  // namespace

bool executeTask(const fs::path& exe, const fs::path& study, const std::string& hash) {
  const Task t = readTask(study, hash);
  const fs::path target = study / "runs" / hash;
  RunStage staged(study, hash);
  std::vector<std::string> argv{exe.string(), "run", "--dataset", t.dataset.string(), "--estimator", t.estimator};
  if (!t.config.empty()) argv.insert(argv.end(), {"--config", t.config.string()});
  argv.insert(argv.end(), {"--out", (staged.path() / "out").string()});
  const fs::path log = staged.path() / "log.txt";
  const auto t0 = Clock::now();
  const int code = runProcess(argv, log);
  const double secs = std::chrono::duration<double>(Clock::now() - t0).count();
  // The log names the run's final place, never the staging folder.
  std::string text = slurp(log);
  replaceAll(text, staged.path().string(), target.string());
  argv.back() = (target / "out").string();
  if (code != 0) {
    writeFileAtomic(study / "failed" / (hash + ".log"), "# proprio sweep: run " + hash + " failed (exit code " +
                                                            std::to_string(code) + ")\n$ " + commandLine(argv) + "\n" + text);
    return false;
  }
  writeFileAtomic(log, text);
  const json j = {{"hash", t.hash},          {"dataset", t.dataset.string()}, {"dataset_hash", t.dataset_hash},
                  {"estimator", t.estimator}, {"config", t.config.empty() ? json(nullptr) : json(t.config.string())},
                  {"version", t.version},     {"command", commandLine(argv)},   {"wall_time_s", secs}};
  writeFileAtomic(staged.path() / "task.json", j.dump(2) + "\n");
  staged.commit(target);
  std::error_code ec;
  fs::remove(study / "failed" / (hash + ".log"), ec);
  return true;
}

ExecutionReport runLocal(const fs::path& exe, const fs::path& study, const std::vector<std::string>& hashes,
                         const LocalOptions& options) {
  const auto t0 = Clock::now();
  ExecutionReport r;
  const auto failed = pool(hashes.size(), options.jobs, options.progress, "sweep",
                           [&](std::size_t i) { return executeTask(exe, study, hashes[i]); });
  r.executed = hashes.size();
  r.failed = failed.size();
  for (const std::size_t i : failed) r.failed_hashes.push_back(hashes[i]);
  r.wall_s = std::chrono::duration<double>(Clock::now() - t0).count();
  return r;
}

std::vector<std::size_t> runCommandsLocal(const std::vector<std::vector<std::string>>& commands,
                                          const std::vector<fs::path>& logs, unsigned jobs, std::FILE* progress,
                                          const std::string& what) {
  return pool(commands.size(), jobs, progress, what, [&](std::size_t i) { return runProcess(commands[i], logs.at(i)) == 0; });
}

std::vector<std::string> taskChunk(const fs::path& list, std::size_t index, std::size_t chunk) {
  std::ifstream in(list);
  if (!in) throw InputError(ErrorKind::kIo, list.string(), 0, 0, "cannot open the task list");
  std::vector<std::string> all;
  for (std::string line; std::getline(in, line);)
    if (!line.empty() && line[0] != '#') all.push_back(line);
  if (chunk == 0) chunk = 1;
  std::vector<std::string> out;
  for (std::size_t k = index * chunk; k < std::min(all.size(), (index + 1) * chunk); ++k) out.push_back(all[k]);
  if (out.empty())
    throw InputError(ErrorKind::kBadOption, list.string(), 0, 0,
                     "task index " + std::to_string(index) + " is past the list's " + std::to_string(all.size()) + " runs");
  return out;
}

ExecutionReport runSlurm(const fs::path& exe, const fs::path& study, const std::vector<std::string>& hashes,
                         const SlurmOptions& o, fs::path* script_out) {
  if (!(o.poll_s > 0.0)) throw InputError(ErrorKind::kBadOption, "SlurmOptions", 0, 0, "poll_s must be > 0 [s]");
  if (o.chunk == 0) throw InputError(ErrorKind::kBadOption, "SlurmOptions", 0, 0, "chunk must be >= 1 run per array task");
  const auto t0 = Clock::now();
  ExecutionReport r;
  if (hashes.empty()) return r;
  const std::size_t chunk = std::max<std::size_t>(1, o.chunk);
  const std::size_t tasks = (hashes.size() + chunk - 1) / chunk;
  std::string list_text = "# proprio sweep: run hashes, " + std::to_string(chunk) + " per array task\n";
  Fnv1a64 h;
  for (const auto& x : hashes) {
    list_text += x + "\n";
    h.update(x + "\n");
  }
  const std::string id = hex64(h.value()).substr(0, 12) + "-c" + std::to_string(chunk);
  const fs::path dir = fs::absolute(study / "slurm");
  const fs::path list = dir / ("tasks-" + id + ".txt");
  const fs::path script = dir / ("sweep-" + id + ".sbatch");
  fs::create_directories(dir / "logs");
  writeFileAtomic(list, list_text);
  std::string s = "#!/bin/sh\n";
  s += "# proprio sweep: " + std::to_string(hashes.size()) + " runs in " + std::to_string(tasks) + " array tasks of up to " +
       std::to_string(chunk) + " (" + list.string() + ")\n";
  s += "#SBATCH --job-name=proprio-sweep\n";
  s += "#SBATCH --array=0-" + std::to_string(tasks - 1) + "\n";
  s += "#SBATCH --ntasks=1\n#SBATCH --cpus-per-task=1\n";
  s += "#SBATCH --output=" + (dir / "logs" / "task-%A_%a.out").string() + "\n";
  for (const auto& a : o.sbatch_args) s += "#SBATCH " + a + "\n";
  s += "exec " + shellQuote(exe.string()) + " sweep-task --study " + shellQuote(fs::absolute(study).string()) + " --list " +
       shellQuote(list.string()) + " --chunk " + std::to_string(chunk) + " --index \"$SLURM_ARRAY_TASK_ID\"\n";
  writeFileAtomic(script, s);
  fs::permissions(script, fs::perms::owner_exec | fs::perms::group_exec, fs::perm_options::add);
  if (script_out) *script_out = script;
  if (o.dry_run) return r;

  std::string out;
  const int code = runProcessCapture({"sbatch", "--parsable", script.string()}, out);
  if (code != 0) throw std::runtime_error("sbatch " + script.string() + " failed (exit code " + std::to_string(code) + "): " + out);
  const std::string job = out.substr(0, out.find_first_of(";\n"));
  if (o.progress) std::fprintf(o.progress, "sweep: submitted job %s (%zu array tasks) with %s\n", job.c_str(), tasks, script.string().c_str());
  r.executed = hashes.size();
  if (!o.wait) return r;

  // Follow: squeue lists the job's pending and running tasks; the runs' folders say how far it is.
  Progress bar(o.progress, "sweep (slurm job " + job + ")", hashes.size(), 0);
  for (;;) {
    std::string q;
    const int qc = runProcessCapture({"squeue", "-h", "-j", job, "-o", "%i %T"}, q);
    std::size_t running = 0, queued = 0;
    std::istringstream lines(q);
    for (std::string line; std::getline(lines, line);) {
      if (line.find("RUNNING") != std::string::npos) ++running;
      else if (!line.empty()) ++queued;
    }
    std::size_t done = 0, failed = 0;
    for (const auto& x : hashes) {
      if (runComplete(study, x)) ++done;
      else if (fs::exists(study / "failed" / (x + ".log"))) ++failed;
    }
    bar.update(done + failed, running * chunk, failed);
    if (qc != 0 || running + queued == 0) break;  // left the queue (or squeue no longer knows it)
    std::this_thread::sleep_for(std::chrono::duration<double>(o.poll_s));
  }
  // sacct, when accounting is on: the tasks that did not complete.
  std::string acct;
  if (runProcessCapture({"sacct", "-j", job, "-X", "-n", "-P", "-o", "JobID,State,ExitCode"}, acct) == 0) {
    std::istringstream lines(acct);
    for (std::string line; std::getline(lines, line);)
      if (!line.empty() && line.find("|COMPLETED|") == std::string::npos && o.progress)
        std::fprintf(o.progress, "sweep: slurm task %s\n", line.c_str());
  }
  for (std::size_t i = 0; i < hashes.size(); ++i)
    if (!runComplete(study, hashes[i])) {
      ++r.failed;
      r.failed_hashes.push_back(hashes[i]);
      if (!fs::exists(study / "failed" / (hashes[i] + ".log")))
        writeFileAtomic(study / "failed" / (hashes[i] + ".log"),
                        "# proprio sweep: run " + hashes[i] + " did not finish in slurm job " + job + " task " +
                            std::to_string(i / chunk) + " (see " + (dir / "logs").string() + "/task-" + job + "_" +
                            std::to_string(i / chunk) + ".out)\n");
    }
  if (o.progress && r.failed > 0) {
    std::fprintf(o.progress, "sweep: failed array tasks of job %s:", job.c_str());
    std::size_t last = static_cast<std::size_t>(-1);
    for (std::size_t i = 0; i < hashes.size(); ++i)
      if (!runComplete(study, hashes[i]) && i / chunk != last) std::fprintf(o.progress, " %s_%zu", job.c_str(), last = i / chunk);
    std::fprintf(o.progress, "\nsweep: run `proprio sweep` again to resubmit only the failed and missing runs\n");
  }
  r.wall_s = std::chrono::duration<double>(Clock::now() - t0).count();
  return r;
}

}  // namespace proprio::sweep
