// ROS1 bag import speed (proprio::bag, datasets/bag/README.md). The target: >= 50 MB of
// bag per second.
//   - BM_BagReadDecode/<compression>: open a bag of IMU (sensor_msgs/Imu) and 12-joint
//     JointState at 1 kHz (80 s, ~80 MB uncompressed), read every message in time order, decode
//     each into a value tree with its connection's definition and read a few fields by path.
//     bytes_per_second = the bag file's size / wall time (the measure); uncompressed_Bps =
//     the chunks' uncompressed bytes / wall time. Compression 0 none, 1 lz4, 2 bz2 (the same
//     messages; the synthetic signals compress to 29 % with lz4 and 15 % with bz2).
//   - BM_BagRead/<compression>: the same without decoding (index, chunk reads, decompression,
//     record parsing, time-order merge).
// The bags are written once into /tmp/proprio_bench_bag/ by tests/bag/make_bags.py
// (python3-rosbag) when absent.
#include <benchmark/benchmark.h>

#include <cstdlib>
#include <filesystem>
#include <map>
#include <string>

#include "proprio/bag/bag_reader.hpp"
#include "proprio/bag/message_value.hpp"

namespace fs = std::filesystem;
using namespace proprio::bag;

namespace {

constexpr double kSeconds = 80.0;
const char* const kCompressions[] = {"none", "lz4", "bz2"};

std::string benchBag(const std::string& compression) {
  const fs::path dir = "/tmp/proprio_bench_bag";
  const fs::path path = dir / ("imu_joints_1khz_" + std::to_string(int(kSeconds)) + "s_" + compression + ".bag");
  if (!fs::exists(path)) {
    fs::create_directories(dir);
    const fs::path tmp = path.string() + ".tmp";
    const std::string cmd = std::string("/usr/bin/python3 ") + PROPRIO_SOURCE_DIR + "/tests/bag/make_bags.py bench " +
                            tmp.string() + " " + std::to_string(kSeconds) + " " + compression;
    if (std::system(cmd.c_str()) != 0) return {};
    fs::rename(tmp, path);
  }
  return path.string();
}

void readBag(benchmark::State& state, bool decode) {
  const std::string compression = kCompressions[state.range(0)];
  const std::string path = benchBag(compression);
  if (path.empty()) {
    state.SkipWithError("cannot write the benchmark bag (python3-rosbag missing?)");
    return;
  }
  uint64_t messages = 0, uncompressed = 0;
  for (auto _ : state) {
    const BagReader bag(path);
    uncompressed = 0;
    for (const auto& c : bag.chunks()) uncompressed += c.uncompressed_size;
    std::map<uint32_t, MessageSchema> schemas;
    for (const auto& c : bag.connections()) schemas.emplace(c.id, MessageSchema::parse(c.type, c.message_definition, path));
    double sum = 0.0;
    messages = 0;
    bag.forEachMessage({}, [&](const MessageRef& m) {
      ++messages;
      if (!decode) {
        sum += static_cast<double>(m.data.size());
        return;
      }
      const Value v = decodeMessage(schemas.at(m.connection->id), m.data, path);
      if (m.connection->type == "sensor_msgs/Imu")
        sum += v.number("header.stamp") + v.number("angular_velocity.z") + v.number("linear_acceleration.x");
      else
        sum += v.number("position[3]") + v.number("velocity[11]") + v.number("effort[0]");
    });
    benchmark::DoNotOptimize(sum);
  }
  state.SetBytesProcessed(static_cast<int64_t>(state.iterations()) * static_cast<int64_t>(fs::file_size(path)));
  state.counters["messages"] = static_cast<double>(messages);
  state.counters["MB"] = static_cast<double>(fs::file_size(path)) / 1e6;
  // Records decompressed per second (equal to bytes_per_second but for the index, when none).
  state.counters["uncompressed_Bps"] = benchmark::Counter(
      static_cast<double>(state.iterations()) * static_cast<double>(uncompressed), benchmark::Counter::kIsRate);
  state.SetLabel(compression);
}

void BM_BagReadDecode(benchmark::State& state) { readBag(state, true); }
void BM_BagRead(benchmark::State& state) { readBag(state, false); }

}  // namespace

BENCHMARK(BM_BagReadDecode)->DenseRange(0, 2)->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK(BM_BagRead)->DenseRange(0, 2)->Unit(benchmark::kMillisecond)->UseRealTime();

BENCHMARK_MAIN();
