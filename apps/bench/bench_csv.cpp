// Dataset I/O speed (datasets/FORMAT.md):
//   - BM_CsvParseJoints: the strict CSV parser (whole-file read + std::from_chars) on a generated
//     joints.csv-like file of ~20 MB (HyQ: t + 12 joints x q, qd, tau = 37 columns, full-precision
//     doubles). Target: >= 100 MB/s (bytes_per_second).
//   - BM_ReadJointsStream: the same file through the dataset reader (header checks against the
//     URDF, copy into model-order matrices).
//   - BM_CsvParseJointsThreads/N: the same parse straight into columns (parseRowsInto) on N
//     threads, each on a block of whole lines.
//   - BM_WriteDataset300s / BM_ReadDataset300s: a 300 s log at 1 kHz (imu 300k rows, joints 300k
//     rows x 37 columns) written atomically with shortest round-trip numbers, and read back.
//     Target: writing well under 2 s. Counter x_realtime = 300 s / wall time.
//   - BM_WriteTrajectory300s: a filter-like trajectory.csv of a 300 s log (300k rows, 26 columns)
//     at the output precision of datasets/FORMAT.md (what `proprio run` writes); ns_per_field.
//   - BM_FormatField/0..2: one field of a random value, shortest round trip (0), 9 decimals (1),
//     7 significant digits (2).
#include <benchmark/benchmark.h>
#include <unistd.h>

#include <cmath>
#include <filesystem>
#include <random>

#include "proprio/core/robot_loader.hpp"
#include "proprio/datasets/csv.hpp"
#include "proprio/datasets/io.hpp"
#include "proprio/datasets/outputs.hpp"

namespace fs = std::filesystem;
using namespace proprio;
using namespace proprio::data;

namespace {

const fs::path& scratch() {
  struct Dir {
    fs::path path = fs::temp_directory_path() / ("proprio_bench_csv_" + std::to_string(::getpid()));
    Dir() { fs::create_directories(path); }
    ~Dir() {
      std::error_code ec;
      fs::remove_all(path, ec);
    }
  };
  static const Dir dir;
  return dir.path;
}

/// A HyQ dataset of `seconds` at 1 kHz (IMU and joints), values like a simulator's: smooth
/// signals plus noise, every digit significant.
Dataset makeDataset(double seconds) {
  Dataset ds;
  ds.robot = std::make_shared<const RobotModel>(loadShippedRobot("hyq"));
  ds.meta.robot = "hyq";
  ds.meta.imu_name = "kvh1775";
  ds.meta.terrain = "rigid";
  const auto n = static_cast<std::size_t>(seconds * 1000.0);
  std::mt19937 rng(7);
  std::normal_distribution<double> N(0.0, 1.0);
  ds.imu.t.resize(n);
  ds.imu.gyro.resize(n);
  ds.imu.acc.resize(n);
  const int nj = ds.robot->numJoints();
  ds.joints.t.resize(n);
  ds.joints.q.resize(nj, static_cast<Eigen::Index>(n));
  ds.joints.qd.resize(nj, static_cast<Eigen::Index>(n));
  ds.joints.tau.resize(nj, static_cast<Eigen::Index>(n));
  for (std::size_t k = 0; k < n; ++k) {
    const double t = 1e-3 * static_cast<double>(k);
    ds.imu.t[k] = t;
    ds.imu.gyro[k] = Vec3(0.3 * std::sin(7.0 * t), 0.2 * std::cos(5.0 * t), 0.05) + 1e-3 * Vec3(N(rng), N(rng), N(rng));
    ds.imu.acc[k] = Vec3(0.5 * std::sin(9.0 * t), 0.1, 9.80665 + std::cos(9.0 * t)) + 1e-2 * Vec3(N(rng), N(rng), N(rng));
    ds.joints.t[k] = t + 2e-4;
    const auto kk = static_cast<Eigen::Index>(k);
    for (int j = 0; j < nj; ++j) {
      const double ph = 0.7 * j;
      ds.joints.q(j, kk) = 0.7 * std::sin(2 * M_PI * 1.4 * t + ph) + 1e-4 * N(rng);
      ds.joints.qd(j, kk) = 6.2 * std::cos(2 * M_PI * 1.4 * t + ph) + 1e-2 * N(rng);
      ds.joints.tau(j, kk) = 40.0 * std::sin(2 * M_PI * 1.4 * t + 2 * ph) + 0.5 * N(rng);
    }
  }
  return ds;
}

/// A dataset folder holding a ~20 MB joints.csv (and a short imu.csv).
const fs::path& joints20MB() {
  static const fs::path dir = [] {
    const fs::path d = scratch() / "joints20mb";
    Dataset ds = makeDataset(28.0);  // 28k rows x 37 columns ~ 20 MB
    writeDataset(ds, d);
    return d;
  }();
  return dir;
}

const fs::path& log300s() {
  static const fs::path dir = [] {
    const fs::path d = scratch() / "log300s";
    writeDataset(makeDataset(300.0), d);
    return d;
  }();
  return dir;
}

void BM_CsvParseJoints(benchmark::State& state) {
  const fs::path file = joints20MB() / "joints.csv";
  const auto bytes = static_cast<std::int64_t>(fs::file_size(file));
  std::size_t rows = 0;
  for (auto _ : state) {
    CsvFile csv = CsvFile::open(file);
    csv.parseRows(0);
    rows = csv.rows();
    benchmark::DoNotOptimize(csv.values().data());
  }
  state.SetBytesProcessed(bytes * static_cast<std::int64_t>(state.iterations()));
  state.counters["rows"] = static_cast<double>(rows);
  state.counters["file_MB"] = static_cast<double>(bytes) / 1e6;
}
BENCHMARK(BM_CsvParseJoints)->Unit(benchmark::kMillisecond)->UseRealTime();

void BM_CsvParseJointsThreads(benchmark::State& state) {
  const fs::path file = joints20MB() / "joints.csv";
  const auto bytes = static_cast<std::int64_t>(fs::file_size(file));
  const int threads = static_cast<int>(state.range(0));
  for (auto _ : state) {
    CsvFile csv = CsvFile::open(file);
    const auto nc = static_cast<std::size_t>(csv.numColumns());
    std::vector<double> out(csv.countLines() * nc);
    std::vector<CsvFile::ColumnSink> sinks(nc);
    for (std::size_t c = 0; c < nc; ++c) sinks[c] = {out.data() + c, nc};
    csv.parseRowsInto(0, sinks, threads);
    benchmark::DoNotOptimize(out.data());
  }
  state.SetBytesProcessed(bytes * static_cast<std::int64_t>(state.iterations()));
}
BENCHMARK(BM_CsvParseJointsThreads)->Arg(1)->Arg(2)->Unit(benchmark::kMillisecond)->UseRealTime();

void BM_ReadJointsStream(benchmark::State& state) {
  const fs::path dir = joints20MB();
  const auto bytes = static_cast<std::int64_t>(fs::file_size(dir / "joints.csv") + fs::file_size(dir / "imu.csv"));
  for (auto _ : state) {
    Dataset ds = readDataset(dir);
    benchmark::DoNotOptimize(ds.joints.q.data());
  }
  state.SetBytesProcessed(bytes * static_cast<std::int64_t>(state.iterations()));
}
BENCHMARK(BM_ReadJointsStream)->Unit(benchmark::kMillisecond)->UseRealTime();

void BM_WriteDataset300s(benchmark::State& state) {
  const Dataset ds = makeDataset(300.0);
  const fs::path out = scratch() / "write300s";
  for (auto _ : state) writeDataset(ds, out);
  const auto bytes = static_cast<std::int64_t>(fs::file_size(out / "joints.csv") + fs::file_size(out / "imu.csv"));
  state.SetBytesProcessed(bytes * static_cast<std::int64_t>(state.iterations()));
  state.counters["x_realtime"] = benchmark::Counter(300.0 * static_cast<double>(state.iterations()), benchmark::Counter::kIsRate);
}
BENCHMARK(BM_WriteDataset300s)->Unit(benchmark::kMillisecond)->UseRealTime()->Iterations(2);

void BM_ReadDataset300s(benchmark::State& state) {
  const fs::path dir = log300s();
  const auto bytes = static_cast<std::int64_t>(fs::file_size(dir / "joints.csv") + fs::file_size(dir / "imu.csv"));
  for (auto _ : state) {
    Dataset ds = readDataset(dir);
    benchmark::DoNotOptimize(ds.joints.q.data());
  }
  state.SetBytesProcessed(bytes * static_cast<std::int64_t>(state.iterations()));
  state.counters["x_realtime"] = benchmark::Counter(300.0 * static_cast<double>(state.iterations()), benchmark::Counter::kIsRate);
}
BENCHMARK(BM_ReadDataset300s)->Unit(benchmark::kMillisecond)->UseRealTime()->Iterations(2);

/// A filter-like trajectory: position, attitude, velocity, gyro bias and four variance blocks.
Trajectory filterLikeTrajectory(std::size_t n) {
  std::mt19937 rng(3);
  std::normal_distribution<double> N(0.0, 1.0);
  Trajectory tr;
  tr.estimator = "filter";
  for (std::size_t k = 0; k < n; ++k) {
    const double t = 1e-3 * static_cast<double>(k);
    tr.t.push_back(t);
    tr.p_w_b.push_back(Vec3(0.01 * t, 0.001 * N(rng), 0.6 + 0.01 * N(rng)));
    tr.q_w_b.push_back(Quat(1.0, 0.01 * N(rng), 0.01 * N(rng), 0.1 * N(rng)).normalized());
    tr.v_w_b.push_back(Vec3(0.1 * N(rng), 0.1 * N(rng), 0.01 * N(rng)));
    tr.gyro_bias.push_back(1e-4 * Vec3(N(rng), N(rng), N(rng)));
    tr.var_p.push_back(Vec3::Constant(1e-6 + 1e-6 * t) + 1e-9 * Vec3(N(rng), N(rng), N(rng)).cwiseAbs());
    tr.var_v.push_back(Vec3::Constant(4e-3) + 1e-5 * Vec3(N(rng), N(rng), N(rng)).cwiseAbs());
    tr.var_theta.push_back(Vec3::Constant(1e-2) + 1e-4 * Vec3(N(rng), N(rng), N(rng)).cwiseAbs());
    tr.var_gyro_bias.push_back(Vec3::Constant(1e-8) + 1e-10 * Vec3(N(rng), N(rng), N(rng)).cwiseAbs());
  }
  return tr;
}

void BM_WriteTrajectory300s(benchmark::State& state) {
  const Trajectory tr = filterLikeTrajectory(300000);
  const fs::path file = scratch() / "trajectory.csv";
  for (auto _ : state) writeTrajectoryCsv(tr, file);
  const auto bytes = static_cast<std::int64_t>(fs::file_size(file));
  state.SetBytesProcessed(bytes * static_cast<std::int64_t>(state.iterations()));
  state.counters["file_MB"] = static_cast<double>(bytes) / 1e6;
  state.counters["ns_per_field"] =
      benchmark::Counter(300000.0 * 26.0 * static_cast<double>(state.iterations()) * 1e-9,
                         benchmark::Counter::kIsRate | benchmark::Counter::kInvert);
}
BENCHMARK(BM_WriteTrajectory300s)->Unit(benchmark::kMillisecond)->UseRealTime()->Iterations(3);

void BM_FormatField(benchmark::State& state) {
  std::mt19937_64 rng(1);
  std::normal_distribution<double> N(0.0, 1.0);
  std::vector<double> values(4096);
  for (auto& v : values) v = N(rng) * std::pow(10.0, static_cast<int>(rng() % 8) - 6);
  CsvWriter w("bench.csv", std::size_t{1} << 20);
  std::size_t i = 0;
  for (auto _ : state) {
    const double v = values[i++ & 4095];
    if (state.range(0) == 0) w.field(v);
    if (state.range(0) == 1) w.fieldFixed(v, 9);
    if (state.range(0) == 2) w.fieldSignificant(v, 7);
    if (w.sizeBytes() > (std::size_t{1} << 19)) w.clear();
  }
  benchmark::DoNotOptimize(w.str().data());
}
BENCHMARK(BM_FormatField)->Arg(0)->Arg(1)->Arg(2);

}  // namespace

BENCHMARK_MAIN();
