// proprio sweep: what the sweep costs beyond the estimator (docs/sweep.md, "Speed").
//   BM_DirectRun          one `proprio run --estimator filter` of a 0.5 s log, spawned as a process
//   BM_ExecuteTask        the same run through the sweep's executeTask (task file, staged run
//                         folder, log, rename): minus BM_DirectRun = the per-run overhead
//   BM_SweepPerRun        a whole `proprio sweep --jobs 1` of 8 such runs (planning, hashing,
//                         the runs, the tables), per run: minus BM_DirectRun = the per-run overhead
//                         seen by a user (target <= 50 ms)
//   BM_SweepRerunPerRun   a rerun of those 8 complete runs (the sweep's own work), per run
//   BM_Merge1000Runs      collectResults + writeResults of 1000 finished runs (target <= 5 s)
#include <benchmark/benchmark.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>

#include "proprio/sweep/hash.hpp"
#include "proprio/sweep/results.hpp"
#include "proprio/sweep/runner.hpp"
#include "proprio/sweep/study.hpp"

namespace fs = std::filesystem;
namespace sw = proprio::sweep;

namespace {

const fs::path& root() {
  static const fs::path r = [] {
    fs::path p = fs::temp_directory_path() / ("proprio_bench_sweep_" + std::to_string(::getpid()));
    fs::remove_all(p);
    fs::create_directories(p);
    return p;
  }();
  return r;
}

struct Cleanup {
  ~Cleanup() {
    std::error_code ec;
    fs::remove_all(root(), ec);
  }
} cleanup;

/// A 0.5 s simulated log (once).
const fs::path& dataset() {
  static const fs::path d = [] {
    const fs::path p = root() / "log";
    if (sw::runProcess({PROPRIO_CLI, "simulate", "--scenario", "rigid", "--duration", "0.5", "--seed", "1", "--out", p.string()},
                       root() / "simulate.txt") != 0)
      throw std::runtime_error("proprio simulate failed");
    return p;
  }();
  return d;
}

int counter = 0;

void BM_DirectRun(benchmark::State& state) {
  const fs::path d = dataset();
  for (auto _ : state) {
    const fs::path out = root() / ("direct_" + std::to_string(counter++));
    if (sw::runProcess({PROPRIO_CLI, "run", "--dataset", d.string(), "--estimator", "filter", "--out", out.string()},
                       root() / "direct.txt") != 0)
      state.SkipWithError("proprio run failed");
    state.PauseTiming();
    fs::remove_all(out);
    state.ResumeTiming();
  }
}
BENCHMARK(BM_DirectRun)->Unit(benchmark::kMillisecond)->Iterations(10)->UseRealTime();

void BM_ExecuteTask(benchmark::State& state) {
  const fs::path d = dataset();
  const fs::path study = root() / "task_study";
  const std::string dh = sw::hex64(sw::hashDataset(d));
  for (auto _ : state) {
    state.PauseTiming();
    sw::Task t;
    t.hash = sw::runHash(dh, "filter", "", std::to_string(counter++));
    t.dataset = d;
    t.dataset_hash = dh;
    t.estimator = "filter";
    t.version = "bench";
    sw::writeTask(study, t, "");
    state.ResumeTiming();
    if (!sw::executeTask(PROPRIO_CLI, study, t.hash)) state.SkipWithError("executeTask failed");
  }
  fs::remove_all(study);
}
BENCHMARK(BM_ExecuteTask)->Unit(benchmark::kMillisecond)->Iterations(10)->UseRealTime();

void BM_SweepPerRun(benchmark::State& state) {
  const fs::path d = dataset();
  const fs::path spec = root() / "study8.yaml";
  std::ofstream(spec) << "datasets:\n  - {name: a, path: " << d.string()
                      << "}\nestimators: [filter]\ngrid: {filter.kf.acc_noise_density: [0.01, 0.02, 0.03, 0.04, 0.05, 0.06, 0.07, 0.08]}\n"
                         "metrics: {z: \"overall.final_drift_m[2]\", w: run.wall_time_s}\n";
  for (auto _ : state) {
    const fs::path study = root() / ("sweep_" + std::to_string(counter++));
    if (sw::runProcess({PROPRIO_CLI, "sweep", "--spec", spec.string(), "--out", study.string(), "--jobs", "1", "--no-figures"},
                       root() / "sweep.txt") != 0)
      state.SkipWithError("proprio sweep failed");
    state.PauseTiming();
    fs::remove_all(study);
    state.ResumeTiming();
  }
  state.counters["runs"] = 8;
  // Wall time per run [s] (real time: the runs are child processes).
  state.counters["s_per_run"] = benchmark::Counter(8.0 * static_cast<double>(state.iterations()),
                                                   benchmark::Counter::kIsRate | benchmark::Counter::kInvert);
}
BENCHMARK(BM_SweepPerRun)->Unit(benchmark::kMillisecond)->Iterations(3)->UseRealTime();

void BM_SweepRerunPerRun(benchmark::State& state) {
  // The sweep's own work around the runs: a rerun of 8 complete runs (planning, the cached
  // hashes of the binary and the dataset, the tables), per run.
  const fs::path study = root() / "rerun";
  const fs::path spec = root() / "study8.yaml";
  if (sw::runProcess({PROPRIO_CLI, "sweep", "--spec", spec.string(), "--out", study.string(), "--jobs", "1", "--no-figures"},
                     root() / "rerun.txt") != 0)
    state.SkipWithError("proprio sweep failed");
  for (auto _ : state)
    if (sw::runProcess({PROPRIO_CLI, "sweep", "--spec", spec.string(), "--out", study.string(), "--no-figures"},
                       root() / "rerun.txt") != 0)
      state.SkipWithError("proprio sweep failed");
  state.counters["s_per_run"] = benchmark::Counter(8.0 * static_cast<double>(state.iterations()),
                                                   benchmark::Counter::kIsRate | benchmark::Counter::kInvert);
}
BENCHMARK(BM_SweepRerunPerRun)->Unit(benchmark::kMillisecond)->Iterations(5)->UseRealTime();

void BM_Merge1000Runs(benchmark::State& state) {
  const fs::path d = dataset();
  const fs::path study = root() / "merge";
  // One real run's files, copied into 1000 run folders of a 1000-value grid.
  const fs::path real = root() / "merge_real";
  fs::remove_all(study);
  fs::remove_all(real);
  if (sw::runProcess({PROPRIO_CLI, "run", "--dataset", d.string(), "--estimator", "filter", "--out", real.string()},
                     root() / "merge_real.txt") != 0) {
    state.SkipWithError("proprio run failed");
    return;
  }
  std::ostringstream grid;
  for (int i = 1; i <= 1000; ++i) grid << (i > 1 ? ", " : "") << 0.001 * i;
  const fs::path spec = root() / "study1000.yaml";
  std::ofstream(spec) << "datasets:\n  - {name: a, path: " << d.string()
                      << "}\nestimators: [filter]\ngrid: {filter.contact.epsilon_fraction: [" << grid.str()
                      << "]}\nmetrics: {z: \"overall.final_drift_m[2]\", xy: overall.xy_drift_m, ate: overall.ate_m, "
                         "acc: overall.contact_accuracy, w: run.wall_time_s}\npareto: [xy, z]\n";
  sw::StudyContext ctx;
  ctx.defaults = YAML::Load("filter: {contact: {epsilon_fraction: 0.35}}");
  ctx.cache_dir = study / "datasets";
  ctx.version = "bench";
  const sw::StudySpec s = sw::loadStudy(spec, ctx);
  const auto plan = sw::planRuns(s, {sw::hex64(sw::hashDataset(d))}, "bench");
  for (const auto& p : plan) {
    const fs::path out = study / "runs" / p.hash / "out";
    fs::create_directories(out / "filter");
    fs::copy_file(real / "run.json", out / "run.json");
    fs::copy_file(real / "filter" / "metrics.json", out / "filter" / "metrics.json");
  }
  std::size_t ok = 0;
  for (auto _ : state) {
    const auto rows = sw::collectResults(s, plan, study);
    sw::writeResults(s, plan, rows, study);
    ok = 0;
    for (const auto& r : rows) ok += r.status == sw::RunStatus::kOk && r.values[0].has_value();
  }
  if (ok != 1000) state.SkipWithError("not every run was merged");
  state.counters["runs"] = static_cast<double>(ok);
}
BENCHMARK(BM_Merge1000Runs)->Unit(benchmark::kMillisecond)->Iterations(3)->UseRealTime();

}  // namespace

BENCHMARK_MAIN();
