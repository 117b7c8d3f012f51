// Speed of the HyQ simulator: a 300 s dataset (trot in place, rigid and soft) must take at most
// 5 s. Reported: wall time per run, ms per simulated second and the real-time ratio
// (simulated seconds per wall-clock second).
#include <benchmark/benchmark.h>

#include "proprio/sim/simulator.hpp"

namespace {

void BM_Simulate(benchmark::State& state) {
  proprio::sim::SimOptions o;
  o.terrain = state.range(0) == 0 ? proprio::sim::Terrain::kRigid : proprio::sim::Terrain::kSoft;
  o.duration_s = static_cast<double>(state.range(1));
  for (auto _ : state) {
    proprio::sim::SimResult r = proprio::sim::simulate(o);
    benchmark::DoNotOptimize(r.dataset.imu.acc.data());
  }
  state.SetLabel(state.range(0) == 0 ? "rigid" : "soft");
  // Per iteration: simulated seconds. kIsRate makes Google Benchmark report them per wall second,
  // i.e. the real-time ratio; ms_per_sim_s is the inverse, in milliseconds.
  state.counters["realtime_x"] = benchmark::Counter(o.duration_s, benchmark::Counter::kIsIterationInvariantRate);
  state.counters["ms_per_sim_s"] =
      benchmark::Counter(1e-3 * o.duration_s, benchmark::Counter::kIsIterationInvariantRate | benchmark::Counter::kInvert);
}

BENCHMARK(BM_Simulate)->Args({0, 300})->Args({1, 300})->Unit(benchmark::kMillisecond)->Iterations(1)->Repetitions(3)
    ->ReportAggregatesOnly(true);

}  // namespace

BENCHMARK_MAIN();
