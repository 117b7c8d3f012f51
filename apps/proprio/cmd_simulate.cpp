// proprio simulate [--engine home|mujoco] [--scenario NAME | --terrain rigid|soft|mixed
//                  --motion trot_in_place|forward_backward|side_to_side|yaw|mixed]
//                  --duration S --seed N --imu kvh1775|gx5 [--ideal-sensors]
//                  [--event KIND:key=value,...]... [--events FILE] --out DIR
// proprio simulate --list-scenarios
//
// Simulates HyQ trotting (datasets/SIMULATION.md) with the home-made engine or MuJoCo and writes
// a dataset v1 folder atomically: nothing appears at DIR unless the whole dataset was written. A
// progress bar goes to stderr when it is a terminal; a one-line summary to stdout at the end.
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <memory>
#include <string>
#include <vector>

#include "commands.hpp"
#include "proprio/core/error.hpp"
#include "proprio/datasets/io.hpp"
#include "proprio/sim/simulator.hpp"

namespace {

struct SimulateArgs {
  std::string engine = "home";
  std::string scenario;
  std::string terrain = "rigid";
  std::string motion = "trot_in_place";
  double duration = 300.0;
  std::uint64_t seed = 1;
  std::string imu = "kvh1775";
  bool ideal = false;
  bool list = false;
  std::vector<std::string> events;  ///< --event, the CLI form of sim/events.hpp
  std::string events_file;          ///< --events, the YAML form
  std::string out;
  CLI::Option* terrain_opt = nullptr;
  CLI::Option* motion_opt = nullptr;
};

[[noreturn]] void badArgs(const std::string& msg) {
  throw proprio::InputError(proprio::ErrorKind::kBadOption, "proprio simulate", 0, 0, msg);
}

void runSimulate(const SimulateArgs& a) {
  if (a.list) {
    for (const auto& [name, desc] : proprio::sim::listScenarios()) std::printf("%-14s %s\n", name.c_str(), desc.c_str());
    return;
  }
  if (a.out.empty()) badArgs("--out is required (the dataset folder to write)");
  if (!a.scenario.empty() && (a.terrain_opt->count() > 0 || a.motion_opt->count() > 0))
    badArgs("--scenario names the terrain and the motion: do not combine it with --terrain or --motion");
  proprio::sim::SimOptions o;
  o.engine = proprio::sim::parseEngine(a.engine);
  o.scenario = a.scenario;
  o.terrain = proprio::sim::parseTerrain(a.terrain);
  o.motion = proprio::sim::parseMotion(a.motion);
  o.imu = proprio::sim::parseImuGrade(a.imu);
  o.duration_s = a.duration;
  o.seed = a.seed;
  o.sensor_noise = !a.ideal;
  if (!a.events_file.empty()) o.events = proprio::sim::readEventSpec(a.events_file);
  for (const std::string& e : a.events) o.events.push_back(proprio::sim::parseEvent(e));
  o.validate();

  const bool bar = proprio::cli::progressEnabled();
  int last = -1;
  auto progress = [&](double f) {
    if (!bar) return;
    const int pct = static_cast<int>(std::lround(100.0 * std::clamp(f, 0.0, 1.0)));
    if (pct == last) return;
    last = pct;
    const int filled = pct * 30 / 100;
    std::fprintf(stderr, "\rsimulate [%s%s] %3d%%", std::string(static_cast<std::size_t>(filled), '#').c_str(),
                 std::string(static_cast<std::size_t>(30 - filled), ' ').c_str(), pct);
    std::fflush(stderr);
  };
  const auto t0 = std::chrono::steady_clock::now();
  const proprio::sim::SimResult r = proprio::sim::simulate(o, progress);
  if (bar) std::fprintf(stderr, "\r%-50s\r", "");
  proprio::data::writeDataset(r.dataset, a.out);
  const double secs = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();

  // Summary: mean vertical ground force per loaded foot and the base height range.
  double f_sum = 0.0, z_min = 1e9, z_max = -1e9;
  std::size_t f_n = 0;
  for (std::size_t k = 0; k < r.truth.t.size(); ++k) {
    z_min = std::min(z_min, r.truth.p_w_b[k].z());
    z_max = std::max(z_max, r.truth.p_w_b[k].z());
    for (std::size_t l = 0; l < r.truth.F_w_foot.size(); ++l)
      if (r.truth.contact[l][k]) {
        f_sum += r.truth.F_w_foot[l][k].z();
        ++f_n;
      }
  }
  const std::string what = a.scenario.empty() ? a.motion + " on " + a.terrain : "scenario " + a.scenario;
  std::printf(
      "simulated %.0f s HyQ %s (%s engine, %s, seed %llu%s): %zu IMU/joint rows, %zu mocap rows, base z %.3f..%.3f m, "
      "mean stance GRF %.0f N, %zu joint-limit samples; %.2f s; wrote %s\n",
      o.duration_s, what.c_str(), a.engine.c_str(), a.imu.c_str(), static_cast<unsigned long long>(o.seed),
      a.ideal ? ", ideal sensors" : "", r.dataset.imu.size(), r.dataset.groundtruth->size(), z_min, z_max,
      f_n ? f_sum / static_cast<double>(f_n) : 0.0, r.stats.joint_limit_violations, secs, a.out.c_str());
}

PROPRIO_COMMAND({"simulate", "Simulate HyQ trotting (home-made engine or MuJoCo; scenarios) and write a dataset", 20,
                 [](CLI::App& sub) {
                   auto a = std::make_shared<SimulateArgs>();
                   sub.add_option("--engine", a->engine, "Physics: home (lumped trunk, point feet) or mujoco (full body)")
                       ->capture_default_str();
                   sub.add_option("--scenario", a->scenario, "A scenario (see --list-scenarios); replaces --terrain/--motion");
                   a->terrain_opt = sub.add_option("--terrain", a->terrain, "rigid, soft or mixed")->capture_default_str();
                   a->motion_opt = sub.add_option("--motion", a->motion, "trot_in_place, forward_backward, side_to_side, yaw or mixed")
                                       ->capture_default_str();
                   sub.add_option("--duration", a->duration, "Log length [s]")->capture_default_str();
                   sub.add_option("--seed", a->seed, "Seed of every noise source")->capture_default_str();
                   sub.add_option("--imu", a->imu, "IMU grade: kvh1775 or gx5")->capture_default_str();
                   sub.add_flag("--ideal-sensors", a->ideal, "No sensor noise, quantisation or bias");
                   sub.add_flag("--list-scenarios", a->list, "Print every scenario with its description and exit");
                   sub.add_option("--event", a->events,
                                  "A scenario event, repeatable: push:t=S,dv=X,Y,Z[,duration=S], "
                                  "slip:t=S,leg=NAME,distance=X,Y[,duration=S] (home engine) or "
                                  "lift:t=S[,duration=S][,height=M] (SIMULATION.md §13)");
                   sub.add_option("--events", a->events_file, "A YAML file of scenario events ({events: [...]}, SIMULATION.md §13)");
                   sub.add_option("--out", a->out, "Dataset folder to write");
                   sub.callback([a] { runSimulate(*a); });
                 }});

}  // namespace
