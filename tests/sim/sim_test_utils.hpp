// Shared by the simulator tests: engine names, scenario logs simulated once per binary, and the
// determinism check (same seed: byte-identical files; another seed: other sensor noise, the
// same physics).
#pragma once

#include <gtest/gtest.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <iterator>
#include <map>
#include <string>
#include <tuple>

#include "proprio/datasets/io.hpp"
#include "proprio/sim/simulator.hpp"

namespace proprio::sim::test {

inline const char* name(Engine e) { return e == Engine::kHome ? "home" : "mujoco"; }

/// A scenario of either engine, seed 7, simulated once per binary.
inline const SimResult& scenarioLog(Engine engine, const std::string& scenario, double duration, bool noise) {
  static std::map<std::tuple<int, std::string, double, bool>, SimResult> cache;
  const auto key = std::make_tuple(static_cast<int>(engine), scenario, duration, noise);
  auto it = cache.find(key);
  if (it == cache.end()) {
    SimOptions o;
    o.engine = engine;
    o.scenario = scenario;
    o.duration_s = duration;
    o.seed = 7;
    o.sensor_noise = noise;
    it = cache.emplace(key, simulate(o)).first;
  }
  return it->second;
}

inline std::string readAll(const std::filesystem::path& p) {
  std::ifstream f(p, std::ios::binary);
  return {std::istreambuf_iterator<char>(f), std::istreambuf_iterator<char>()};
}

/// Simulates `o` twice and with `other_seed`, writes the three datasets under a temporary folder
/// named after `tag`: the same seed gives byte-identical files, the other seed different ones
/// (but for contacts.csv, truth only), and the sensor noise does not feed back into the physics.
/// The first dataset validates.
inline void expectSeedDeterminism(SimOptions o, unsigned other_seed, const std::string& tag) {
  const auto base = std::filesystem::temp_directory_path() / ("proprio_test_" + tag + "_" + std::to_string(::getpid()));
  std::filesystem::remove_all(base);
  const SimResult a = simulate(o), b = simulate(o);
  o.seed = other_seed;
  const SimResult c = simulate(o);
  data::writeDataset(a.dataset, base / "a");
  data::writeDataset(b.dataset, base / "b");
  data::writeDataset(c.dataset, base / "c");
  for (const char* f : {"meta.yaml", "imu.csv", "joints.csv", "groundtruth.csv", "contacts.csv"}) {
    const std::string fa = readAll(base / "a" / f), fb = readAll(base / "b" / f), fc = readAll(base / "c" / f);
    EXPECT_FALSE(fa.empty()) << f;
    EXPECT_EQ(fa, fb) << f;
    // contacts.csv holds only truth, which the sensor noise does not touch.
    if (std::string(f) == "contacts.csv") {
      EXPECT_EQ(fa, fc) << f;
    } else {
      EXPECT_NE(fa, fc) << f;
    }
  }
  EXPECT_TRUE(data::validateDataset(base / "a").empty());
  std::filesystem::remove_all(base);
  ASSERT_EQ(a.truth.p_w_b.size(), c.truth.p_w_b.size());
  EXPECT_EQ(a.truth.p_w_b.back(), c.truth.p_w_b.back());
  EXPECT_NE(a.dataset.imu.acc.back(), c.dataset.imu.acc.back());
}

}  // namespace proprio::sim::test
