// proprio sweep --spec STUDY.yaml --out DIR [--backend local|slurm] [--jobs N] [--chunk N]
//               [--dry-run] [--sbatch-arg ARG]... [--no-wait] [--no-figures]
// proprio sweep-task --study DIR (--run HASH | --list FILE --index I [--chunk N])   (internal)
//
// A study (docs/sweep.md): datasets (folders, globs, simulated scenarios with seeds, simulated
// into DIR/datasets/) x configurations (a grid or list of option overrides, checked against the
// estimators' documented defaults) x estimators. Every run is a pure function of (dataset
// content, options, proprio version) and lives in DIR/runs/<hash of the three>/, renamed into
// place when complete: a repeated or extended study runs only what is new, an interrupted one
// resumes. The runs go to a pool of local processes or to a Slurm job array; the results are
// DIR/table.{csv,md} (run x metric, overrides as columns), DIR/summary.{csv,md} (median and
// spread per configuration over the logs of each group) and DIR/figures/ (python3, when present).
//
// Exit codes: 2 for a bad spec or option (file:line:column, nothing written), 1 when a run or a
// simulation failed (the others still run; the tables list it), 0 otherwise.
#include <unistd.h>

#include <cstdio>
#include <filesystem>
#include <memory>
#include <set>

#include "commands.hpp"
#include "estimators.hpp"
#include "proprio/core/error.hpp"
#include "proprio/sweep/hash.hpp"
#include "proprio/sweep/results.hpp"
#include "proprio/sweep/runner.hpp"
#include "proprio/sweep/study.hpp"
#if PROPRIO_HAVE_SIM
#include "proprio/sim/scenario.hpp"
#endif

namespace {

namespace fs = std::filesystem;
namespace sw = proprio::sweep;
using proprio::ErrorKind;
using proprio::InputError;

struct SweepArgs {
  std::string spec;
  std::string out;
  std::string backend = "local";
  unsigned jobs = 0;
  std::size_t chunk = 1;
  bool dry_run = false;
  bool no_wait = false;
  bool no_figures = false;
  std::vector<std::string> sbatch_args;
};

fs::path selfExe() {
  std::error_code ec;
  const fs::path p = fs::read_symlink("/proc/self/exe", ec);
  if (ec) throw std::runtime_error("cannot find the proprio binary (/proc/self/exe): " + ec.message());
  return p;
}

[[noreturn]] void badOption(const std::string& msg) { throw InputError(ErrorKind::kBadOption, "proprio sweep", 0, 0, msg); }

/// proprio's version in the run hashes: the release, and in "binary" mode the binary's hash too.
std::string versionKey(const std::string& mode, sw::HashCache& cache) {
  std::string v = PROPRIO_VERSION;
  if (mode == "binary") v += "+bin." + sw::hex64(cache.fileHash(selfExe()));
  return v;
}

void runSweep(const SweepArgs& a) {
  if (a.backend != "local" && a.backend != "slurm") badOption("--backend: expected local or slurm, got '" + a.backend + "'");
  if (a.chunk == 0) badOption("--chunk: expected at least 1 run per array task");
  if (a.dry_run && a.backend != "slurm") badOption("--dry-run applies to --backend slurm (it writes the batch script)");
  const fs::path study = fs::absolute(a.out).lexically_normal();
  const fs::path exe = selfExe();

  // The estimators' documented defaults: what an override key must name.
  sw::StudyContext ctx;
  ctx.defaults = YAML::Node(YAML::NodeType::Map);
  for (const auto& e : proprio::cli::registeredEstimators()) ctx.defaults[e.name] = YAML::Load(e.default_config_yaml());
#if PROPRIO_HAVE_SIM
  for (const auto& [name, desc] : proprio::sim::listScenarios()) ctx.scenarios.push_back(name);
#endif
  ctx.cache_dir = study / "datasets";
  sw::HashCache cache(study / "cache" / "file_hashes.json");
  // The release version names simulated logs; the run hashes use the spec's version mode.
  ctx.version = PROPRIO_VERSION;
  sw::StudySpec spec = sw::loadStudy(a.spec, ctx);  // bad input: nothing written yet
  const std::string version = versionKey(spec.version_mode, cache);

  // 1. Simulated logs that are not in the cache yet.
  std::vector<std::vector<std::string>> sims;
  std::vector<fs::path> sim_logs;
  std::set<fs::path> queued;
  for (const auto& d : spec.datasets)
    if (d.simulate && !fs::is_directory(d.path) && queued.insert(d.path).second) {
      auto args = d.simulate->arguments();
      args.insert(args.begin(), exe.string());
      args.insert(args.end(), {"--out", d.path.string()});
      sims.push_back(args);
      sim_logs.push_back(study / "logs" / ("simulate_" + d.path.filename().string() + ".txt"));
    }
  fs::create_directories(study / "logs");
  if (!sims.empty()) {
    const auto failed = sw::runCommandsLocal(sims, sim_logs, a.jobs, stderr, "simulate");
    if (!failed.empty()) {
      std::string list;
      for (const auto i : failed) list += " " + sim_logs[i].string();
      throw std::runtime_error(std::to_string(failed.size()) + " simulation(s) failed, see" + list);
    }
  }

  // 2. Dataset hashes, the plan, the task files.
  std::vector<std::string> dataset_hashes;
  for (const auto& d : spec.datasets) dataset_hashes.push_back(sw::hex64(sw::hashDataset(d.path, &cache)));
  cache.save();
  const std::vector<sw::PlannedRun> plan = sw::planRuns(spec, dataset_hashes, version);
  std::vector<std::string> distinct, pending;
  std::set<std::string> seen;
  for (const auto& p : plan) {
    if (!seen.insert(p.hash).second) continue;
    distinct.push_back(p.hash);
    if (sw::runComplete(study, p.hash)) continue;
    pending.push_back(p.hash);
    sw::Task t;
    t.hash = p.hash;
    t.dataset = spec.datasets[p.dataset].path;
    t.dataset_hash = p.dataset_hash;
    t.estimator = p.estimator;
    if (!p.config_yaml.empty()) t.config = study / "configs" / (p.hash + ".yaml");
    t.version = version;
    sw::writeTask(study, t, p.config_yaml);
  }

  // 3. The runs.
  sw::ExecutionReport report;
  fs::path script;
  if (a.backend == "local") {
    sw::LocalOptions lo;
    lo.jobs = a.jobs;
    report = sw::runLocal(exe, study, pending, lo);
  } else {
    sw::SlurmOptions so;
    so.chunk = a.chunk;
    so.sbatch_args = a.sbatch_args;
    so.dry_run = a.dry_run;
    so.wait = !a.no_wait;
    report = sw::runSlurm(exe, study, pending, so, &script);
  }

  // 4. The tables and the figures.
  const auto rows = sw::collectResults(spec, plan, study);
  sw::writeResults(spec, plan, rows, study);
  bool figures = false;
  const char* py_env = std::getenv("PROPRIO_PYTHON");
  const std::string python = py_env && *py_env ? py_env : "/usr/bin/python3";
  const fs::path script_py = fs::path(PROPRIO_SOURCE_DIR) / "apps" / "sweep" / "sweep_figures.py";
  if (!a.no_figures && ::access(python.c_str(), X_OK) == 0 && fs::exists(script_py)) {
    const int code = sw::runProcess({python, script_py.string(), "--study", study.string()}, study / "logs" / "figures.txt");
    figures = code == 0;
    if (!figures) std::fprintf(stderr, "proprio sweep: warning: the figures failed (see %s)\n", (study / "logs" / "figures.txt").c_str());
  }

  std::printf("proprio sweep: study '%s': %zu rows (%zu datasets x %zu configurations x %zu estimators), %zu distinct runs: "
              "%zu complete before, ",
              spec.name.c_str(), plan.size(), spec.datasets.size(), spec.configurations.size(), spec.estimators.size(),
              distinct.size(), distinct.size() - pending.size());
  if (a.backend == "slurm" && (a.dry_run || a.no_wait))
    std::printf("%s %zu (not run yet)\n", a.dry_run ? "scripted" : "submitted", pending.size());
  else
    std::printf("executed %zu (%zu ok, %zu failed)\n", report.executed, report.executed - report.failed, report.failed);
  if (a.backend == "slurm" && a.dry_run)
    std::printf("  dry run: wrote %s (submit it with: sbatch %s)\n", script.c_str(), script.c_str());
  else if (a.backend == "slurm" && a.no_wait && !pending.empty())
    std::printf("  submitted %s; run the same command again when the job has ended to collect the table\n", script.c_str());
  for (const auto& h : report.failed_hashes) std::printf("  failed: run %s (see %s)\n", h.c_str(), (study / "failed" / (h + ".log")).c_str());
  std::printf("  wrote %s, %s, %s, %s%s\n", (study / "table.csv").c_str(), (study / "table.md").c_str(),
              (study / "summary.csv").c_str(), (study / "summary.md").c_str(), figures ? (", " + (study / "figures").string() + "/").c_str() : "");
  if (report.failed > 0) throw std::runtime_error(std::to_string(report.failed) + " run(s) failed (listed above)");
}

struct TaskArgs {
  std::string study;
  std::string run;
  std::string list;
  std::size_t index = 0;
  std::size_t chunk = 1;
  CLI::Option* index_opt = nullptr;
};

void runTask(const TaskArgs& a) {
  std::vector<std::string> hashes;
  if (!a.run.empty()) hashes.push_back(a.run);
  else if (!a.list.empty()) hashes = sw::taskChunk(a.list, a.index, a.chunk);
  else throw InputError(ErrorKind::kBadOption, "proprio sweep-task", 0, 0, "give --run HASH or --list FILE --index I");
  const fs::path exe = selfExe();
  std::size_t failed = 0;
  for (const auto& h : hashes) {
    if (sw::runComplete(a.study, h)) continue;
    const bool ok = sw::executeTask(exe, a.study, h);
    std::printf("sweep-task: run %s %s\n", h.c_str(), ok ? "ok" : "FAILED");
    failed += ok ? 0 : 1;
  }
  if (failed > 0) throw std::runtime_error(std::to_string(failed) + " run(s) failed");
}

PROPRIO_COMMAND({"sweep", "Run a study: datasets x option overrides x estimators, cached by content hash, locally or on Slurm", 60,
                 [](CLI::App& sub) {
                   auto a = std::make_shared<SweepArgs>();
                   sub.add_option("--spec", a->spec, "Study spec YAML (docs/sweep.md)")->required();
                   sub.add_option("--out", a->out, "Study folder (runs, dataset cache, tables, figures)")->required();
                   sub.add_option("--backend", a->backend, "local (a pool of processes) or slurm (a job array)")->capture_default_str();
                   sub.add_option("--jobs", a->jobs, "Local processes at once (0 = one per core); also the simulations")->capture_default_str();
                   sub.add_option("--chunk", a->chunk, "Slurm: runs per array task")->capture_default_str();
                   sub.add_flag("--dry-run", a->dry_run, "Slurm: write the batch script, do not submit it");
                   sub.add_flag("--no-wait", a->no_wait, "Slurm: submit and return (run again later for the table)");
                   sub.add_option("--sbatch-arg", a->sbatch_args, "Slurm: an extra #SBATCH line, e.g. --sbatch-arg=--partition=cpu (repeatable)")
                       ->expected(1);
                   sub.add_flag("--no-figures", a->no_figures, "Do not draw the figures");
                   sub.callback([a] { runSweep(*a); });
                 }});

PROPRIO_COMMAND({"sweep-task", "", 61, [](CLI::App& sub) {
                   // Internal: one array task of `proprio sweep --backend slurm` (hidden from --help).
                   auto a = std::make_shared<TaskArgs>();
                   sub.group("");
                   sub.add_option("--study", a->study, "Study folder")->required();
                   sub.add_option("--run", a->run, "One run hash");
                   sub.add_option("--list", a->list, "Task list of the batch script");
                   sub.add_option("--index", a->index, "Array task index");
                   sub.add_option("--chunk", a->chunk, "Runs per array task");
                   sub.callback([a] { runTask(*a); });
                 }});

}  // namespace
