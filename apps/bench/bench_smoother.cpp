// Speed of the factor-graph smoothers on simulated HyQ trot-in-place logs (1 kHz IMU and joints):
//   BM_FixedLag: the fixed-lag smoother with 20 Hz keyframes and a 1 s window (defaults) over a
//     20 s rigid log, through its streaming API (one update() per sample). Target: >= 20x real
//     time on one core. Counters: x_realtime (log seconds per CPU second), ms_per_keyframe.
//   BM_Batch300: the batch smoother over a 300 s log (streaming pass + final SuiteSparse solve).
//     Target: <= 30 s. Counter: x_realtime.
// Peer: the IIT offline benchmark reports 0.11-0.58 ms per update for an invariant smoother
// with windows of 1-5 states.
#include <benchmark/benchmark.h>

#include <ctime>
#include <map>

#include "proprio/datasets/io.hpp"
#include "proprio/sim/simulator.hpp"
#include "proprio/smoother/smoother.hpp"

namespace {

using namespace proprio;

const data::Dataset& logOf(double duration_s, sim::Terrain terrain) {
  static std::map<std::pair<int, int>, data::Dataset> cache;
  const auto key = std::make_pair(static_cast<int>(duration_s), static_cast<int>(terrain));
  auto it = cache.find(key);
  if (it == cache.end()) {
    sim::SimOptions o;
    o.duration_s = duration_s;
    o.terrain = terrain;
    it = cache.emplace(key, sim::simulate(o).dataset).first;
  }
  return it->second;
}

double runOnce(const data::Dataset& ds, const smoother::SmootherOptions& o, long long* keyframes) {
  ImuExtrinsics mount;
  mount.R_b_imu = ds.meta.R_b_imu;
  mount.p_b_imu = ds.meta.p_b_imu;
  const std::clock_t c0 = std::clock();
  smoother::FactorGraphSmoother s(ds.robot, mount, o);
  data::SensorPlayback pb(ds);
  legged::LeggedSample in(ds.robot->numJoints());
  double sum = 0.0;
  while (pb.next(in)) {
    s.update(in);
    sum += s.estimate().p_w_b.z();  // what a caller reads per sample (fixed-lag)
  }
  s.finish(nullptr);
  benchmark::DoNotOptimize(sum);
  *keyframes = s.stats().keyframes;
  return static_cast<double>(std::clock() - c0) / CLOCKS_PER_SEC;
}

/// The options of the registered estimators: the smoothers, and their terrain-aware variants
/// (SmootherOptions::terrainAware).
smoother::SmootherOptions optionsOf(smoother::Mode mode, bool terrain) {
  if (terrain) return smoother::SmootherOptions::terrainAware(mode);
  smoother::SmootherOptions o;
  o.mode = mode;
  return o;
}

void fixedLag(benchmark::State& state, sim::Terrain terrain, bool terrain_aware) {
  const data::Dataset& ds = logOf(20.0, terrain);
  const double duration = ds.imu.t.back() - ds.imu.t.front();
  const smoother::SmootherOptions o = optionsOf(smoother::Mode::kFixedLag, terrain_aware);
  double cpu = 0.0;
  long long kf = 0;
  for (auto _ : state) {
    const double c = runOnce(ds, o, &kf);
    state.SetIterationTime(c);
    cpu += c;
  }
  const double per_run = cpu / static_cast<double>(state.iterations());
  state.counters["x_realtime"] = duration / per_run;
  state.counters["ms_per_keyframe"] = 1e3 * per_run / static_cast<double>(kf);
}
void BM_FixedLag(benchmark::State& state) { fixedLag(state, sim::Terrain::kRigid, false); }
BENCHMARK(BM_FixedLag)->UseManualTime()->Unit(benchmark::kMillisecond)->Iterations(3);
void BM_FixedLagTerrain(benchmark::State& state) { fixedLag(state, sim::Terrain::kRigid, true); }
BENCHMARK(BM_FixedLagTerrain)->UseManualTime()->Unit(benchmark::kMillisecond)->Iterations(3);
void BM_FixedLagTerrainSoft(benchmark::State& state) { fixedLag(state, sim::Terrain::kSoft, true); }
BENCHMARK(BM_FixedLagTerrainSoft)->UseManualTime()->Unit(benchmark::kMillisecond)->Iterations(3);

void batch300(benchmark::State& state, bool terrain_aware) {
  const data::Dataset& ds = logOf(300.0, sim::Terrain::kRigid);
  const double duration = ds.imu.t.back() - ds.imu.t.front();
  const smoother::SmootherOptions o = optionsOf(smoother::Mode::kBatch, terrain_aware);
  double cpu = 0.0;
  long long kf = 0;
  for (auto _ : state) {
    const double c = runOnce(ds, o, &kf);
    state.SetIterationTime(c);
    cpu += c;
  }
  state.counters["x_realtime"] = duration / (cpu / static_cast<double>(state.iterations()));
}
void BM_Batch300(benchmark::State& state) { batch300(state, false); }
BENCHMARK(BM_Batch300)->UseManualTime()->Unit(benchmark::kSecond)->Iterations(1);
void BM_Batch300Terrain(benchmark::State& state) { batch300(state, true); }
BENCHMARK(BM_Batch300Terrain)->UseManualTime()->Unit(benchmark::kSecond)->Iterations(1);

}  // namespace

BENCHMARK_MAIN();
