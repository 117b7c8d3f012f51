// Speed of the simulators. Home-made engine: a 300 s dataset (trot in place, rigid and soft) must
// take at most 5 s. MuJoCo engine (issue 12): 300 s of trotting must take at most 30 s on one
// core (the simulation is single-threaded). Reported: wall and CPU time per run, ms per
// simulated second and the real-time ratio (simulated seconds per wall-clock second). Medians
// over the repetitions; `./proprio.sh bench` runs 5.
#include <benchmark/benchmark.h>

#include "proprio/sim/simulator.hpp"

namespace {

void counters(benchmark::State& state, double duration_s) {
  // Per iteration: simulated seconds. kIsRate makes Google Benchmark report them per wall second,
  // i.e. the real-time ratio; ms_per_sim_s is the inverse, in milliseconds.
  state.counters["realtime_x"] = benchmark::Counter(duration_s, benchmark::Counter::kIsIterationInvariantRate);
  state.counters["ms_per_sim_s"] =
      benchmark::Counter(1e-3 * duration_s, benchmark::Counter::kIsIterationInvariantRate | benchmark::Counter::kInvert);
}

void BM_Simulate(benchmark::State& state) {
  proprio::sim::SimOptions o;
  o.terrain = state.range(0) == 0 ? proprio::sim::Terrain::kRigid : proprio::sim::Terrain::kSoft;
  o.duration_s = static_cast<double>(state.range(1));
  for (auto _ : state) {
    proprio::sim::SimResult r = proprio::sim::simulate(o);
    benchmark::DoNotOptimize(r.dataset.imu.acc.data());
  }
  state.SetLabel(state.range(0) == 0 ? "rigid" : "soft");
  counters(state, o.duration_s);
}

BENCHMARK(BM_Simulate)->Args({0, 300})->Args({1, 300})->Unit(benchmark::kMillisecond)->Iterations(1)->Repetitions(3)
    ->ReportAggregatesOnly(true);

// MuJoCo: trot in place on the scenarios rigid (0), foam (1) and foam_slow (2, the tiles), 300 s,
// sensor noise on (what `proprio simulate --engine mujoco` does before writing the files).
void BM_SimulateMujoco(benchmark::State& state) {
  static const char* kScenarios[] = {"rigid", "foam", "foam_slow"};
  proprio::sim::SimOptions o;
  o.engine = proprio::sim::Engine::kMujoco;
  o.scenario = kScenarios[state.range(0)];
  o.duration_s = static_cast<double>(state.range(1));
  for (auto _ : state) {
    proprio::sim::SimResult r = proprio::sim::simulate(o);
    benchmark::DoNotOptimize(r.dataset.imu.acc.data());
  }
  state.SetLabel(o.scenario);
  counters(state, o.duration_s);
}

BENCHMARK(BM_SimulateMujoco)->Args({0, 300})->Args({1, 300})->Args({2, 300})->Unit(benchmark::kMillisecond)
    ->Iterations(1)->Repetitions(3)->ReportAggregatesOnly(true)->MeasureProcessCPUTime()->UseRealTime();

}  // namespace

BENCHMARK_MAIN();
