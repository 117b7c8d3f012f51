// Running the runs of a study (docs/sweep.md, "Backends"). A run is one `proprio run` of one
// estimator over one dataset with one configuration file; it lives in STUDY/runs/<run hash>/ and
// counts only when complete: it is built in staging/<host>/ and renamed into runs/.
//
// Study folder:
//   tasks/<hash>.json    what the run is (dataset, estimator, config file, hashes); written by the planner
//   configs/<hash>.yaml  its `proprio run --config` file (absent when the run has no overrides)
//   runs/<hash>/         a finished run: task.json, log.txt (the command's output), out/ (OUT of proprio run)
//   staging/<host>/      runs being made (<hash>.<pid>.<n>), renamed into runs/ when complete
//   failed/<hash>.log    the last failure of a run (removed when it succeeds)
//   slurm/               batch scripts, task lists and task logs of the slurm backend
#pragma once

#include <cstdio>
#include <filesystem>
#include <string>
#include <vector>

namespace proprio::sweep {

/// Spawns argv (argv[0] searched in PATH), stdin from /dev/null, stdout and stderr into
/// `output` (truncated; none: inherited), and waits. Returns the exit code, or 128 + the signal.
/// Throws std::runtime_error when it cannot start.
int runProcess(const std::vector<std::string>& argv, const std::filesystem::path& output = {});

/// Like runProcess, with stdout and stderr returned in `output`.
int runProcessCapture(const std::vector<std::string>& argv, std::string& output);

/// The task of one run, as the planner writes it to tasks/<hash>.json.
struct Task {
  std::string hash;
  std::filesystem::path dataset;  ///< absolute
  std::string dataset_hash;
  std::string estimator;
  std::filesystem::path config;   ///< absolute; empty: defaults
  std::string version;
};

void writeTask(const std::filesystem::path& study, const Task& task, const std::string& config_yaml);
Task readTask(const std::filesystem::path& study, const std::string& hash);

bool runComplete(const std::filesystem::path& study, const std::string& hash);

/// Runs one task with the `proprio` binary `exe`: `exe run --dataset D --estimator E [--config C]
/// --out <staged>/out`, then commits runs/<hash>/. Returns true on success; on failure writes
/// failed/<hash>.log (the command, its exit code and output) and returns false.
bool executeTask(const std::filesystem::path& exe, const std::filesystem::path& study, const std::string& hash);

struct ExecutionReport {
  std::size_t executed = 0;  ///< runs attempted
  std::size_t failed = 0;
  std::vector<std::string> failed_hashes;
  double wall_s = 0.0;
};

struct LocalOptions {
  unsigned jobs = 0;          ///< processes at once; 0 = one per core (std::thread::hardware_concurrency)
  std::FILE* progress = stderr;  ///< progress line "done/running/failed, ETA" (nullptr: none)
};

/// Runs `hashes` with a pool of `jobs` processes.
ExecutionReport runLocal(const std::filesystem::path& exe, const std::filesystem::path& study,
                         const std::vector<std::string>& hashes, const LocalOptions& options);

/// Runs arbitrary commands with the same pool (the dataset simulations): returns the indices of
/// the ones that failed. `logs[i]` receives command i's output.
std::vector<std::size_t> runCommandsLocal(const std::vector<std::vector<std::string>>& commands,
                                          const std::vector<std::filesystem::path>& logs, unsigned jobs,
                                          std::FILE* progress, const std::string& what);

struct SlurmOptions {
  std::size_t chunk = 1;                  ///< runs per array task, >= 1
  std::vector<std::string> sbatch_args;   ///< extra arguments for sbatch (e.g. --partition=x)
  bool dry_run = false;                   ///< write the batch script, do not submit
  bool wait = true;                       ///< follow the job (squeue, then sacct) until it ends
  double poll_s = 1.0;                    ///< [s] between squeue calls, > 0
  std::FILE* progress = stderr;
};

/// Writes the batch script (an array job, one task per chunk of `hashes`) and, unless dry_run,
/// submits it with sbatch and follows it with squeue until it leaves the queue, then asks sacct
/// for the tasks' states (when accounting is on). The outcome of every run is read from the
/// study folder (runs/, failed/), whichever way the tasks ended. `script` receives the batch
/// script's path. Throws std::runtime_error when sbatch fails.
ExecutionReport runSlurm(const std::filesystem::path& exe, const std::filesystem::path& study,
                         const std::vector<std::string>& hashes, const SlurmOptions& options,
                         std::filesystem::path* script = nullptr);

/// The hashes of array task `index` of a task list written by runSlurm (chunk runs per task).
std::vector<std::string> taskChunk(const std::filesystem::path& list, std::size_t index, std::size_t chunk);

}  // namespace proprio::sweep
