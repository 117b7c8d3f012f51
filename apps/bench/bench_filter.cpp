// ProprioFilter::update: the whole per-sample pipeline (GRF + contact + leg odometry + NLO + XKF +
// LTV KF) on a simulated HyQ trot (noisy KVH data), and its components alone (the core functions
// both by the general per-leg path and by the three-joint pair path the filter uses). Target:
// <= 2 us per 1 kHz sample (>= 500x real time). For context, the IIT offline benchmark reports
// 10 us per update for MUSE and 20 us for an invariant EKF.
#include <benchmark/benchmark.h>

#include <memory>
#include <vector>

#include "proprio/core/leg_kinematics.hpp"
#include "proprio/datasets/io.hpp"
#include "proprio/filter/proprio_filter.hpp"
#include "proprio/sim/simulator.hpp"

namespace {

using namespace proprio;

struct Log {
  data::Dataset dataset;
  std::vector<legged::LeggedSample> inputs;
};

Log& trotLog() {
  static Log log = [] {
    sim::SimOptions o;
    o.duration_s = 12.0;
    o.seed = 3;
    Log l;
    l.dataset = sim::simulate(o).dataset;
    data::SensorPlayback playback(l.dataset);
    legged::LeggedSample f(l.dataset.robot->numJoints());
    while (playback.next(f)) l.inputs.push_back(f);
    return l;
  }();
  return log;
}

ImuExtrinsics mountOf(const data::Dataset& ds) {
  ImuExtrinsics m;
  m.R_b_imu = ds.meta.R_b_imu;
  m.p_b_imu = ds.meta.p_b_imu;
  return m;
}

// The log replayed with time stamps shifted by its length on every pass, so that the filter sees
// one long, increasing stream.
void filterUpdate(benchmark::State& state, bool terrain) {
  Log& log = trotLog();
  // The registered estimators' options: the paper's filter, or filter_terrain's defaults.
  const filter::FilterOptions options = terrain ? filter::FilterOptions::terrainAware() : filter::FilterOptions{};
  filter::ProprioFilter f(log.dataset.robot, mountOf(log.dataset), options);
  const double span = log.inputs.back().t - log.inputs.front().t + 1e-3;
  std::size_t k = 0;
  double offset = 0.0;
  for (auto _ : state) {
    legged::LeggedSample& in = log.inputs[k];
    const double t = in.t;
    in.t += offset;
    benchmark::DoNotOptimize(f.update(in));
    in.t = t;
    if (++k == log.inputs.size()) {
      k = 0;
      offset += span;
    }
  }
  state.counters["x_real_time"] =
      benchmark::Counter(static_cast<double>(state.iterations()) * 1e-3, benchmark::Counter::kIsRate);
}
void BM_FilterUpdate(benchmark::State& state) { filterUpdate(state, false); }
BENCHMARK(BM_FilterUpdate);
/// The terrain-aware variant (filter_terrain), stances flushed to nowhere as a run would.
void BM_FilterTerrainUpdate(benchmark::State& state) { filterUpdate(state, true); }
BENCHMARK(BM_FilterTerrainUpdate);

void BM_ContactDetector(benchmark::State& state) {
  const Log& log = trotLog();
  const RobotModel& m = *log.dataset.robot;
  legged::ContactDetector d(m, legged::ContactOptions{}, kStandardGravity);
  std::size_t k = 0;
  for (auto _ : state) {
    const auto& in = log.inputs[k];
    d.update(in.t, in.q, in.qd, in.tau, in.gyro, Vec3(0, 0, -kStandardGravity));
    benchmark::DoNotOptimize(d.leg(0).force_norm);
    if (++k == log.inputs.size()) k = 0;
  }
}
BENCHMARK(BM_ContactDetector);

void BM_LegOdometry(benchmark::State& state) {
  const Log& log = trotLog();
  legged::LegOdometry lo(*log.dataset.robot);
  bool stance[4] = {true, false, false, true};
  std::size_t k = 0;
  for (auto _ : state) {
    const auto& in = log.inputs[k];
    benchmark::DoNotOptimize(lo.update(in.q, in.qd, in.gyro, stance));
    if (++k == log.inputs.size()) k = 0;
  }
}
BENCHMARK(BM_LegOdometry);

void BM_NloXkf(benchmark::State& state) {
  const Log& log = trotLog();
  filter::AttitudeObserver nlo(filter::NloOptions{}, Vec3::UnitZ());
  filter::AttitudeXkf xkf(filter::XkfOptions{}, Vec3::UnitZ(), kStandardGravity);
  nlo.reset(Mat3::Identity(), Vec3::Zero());
  xkf.reset(Mat3::Identity(), Vec3::Zero());
  std::size_t k = 0;
  for (auto _ : state) {
    const auto& in = log.inputs[k];
    nlo.update(in.gyro, in.acc, 1e-3);
    xkf.update(in.gyro, in.acc, 1e-3, nlo.rotation(), nlo.bias());
    benchmark::DoNotOptimize(xkf.rotation().data());
    if (++k == log.inputs.size()) k = 0;
  }
}
BENCHMARK(BM_NloXkf);

// The core functions the GRF + contact step calls per sample for all four legs, for attribution.
void BM_CoreKinematics4Legs(benchmark::State& state) {
  const Log& log = trotLog();
  const RobotModel& m = *log.dataset.robot;
  LegWorkspace ws;
  std::size_t k = 0;
  for (auto _ : state) {
    const auto& in = log.inputs[k];
    for (const auto& leg : m.legs()) {
      LegJacobian J;
      benchmark::DoNotOptimize(legForwardKinematics(leg, in.q.segment(leg.first_joint, leg.dof), ws, &J));
    }
    if (++k == log.inputs.size()) k = 0;
  }
}
BENCHMARK(BM_CoreKinematics4Legs);

void BM_CoreBiasTorques4Legs(benchmark::State& state) {
  const Log& log = trotLog();
  const RobotModel& m = *log.dataset.robot;
  LegWorkspace ws;
  LegVector h(3);
  std::size_t k = 0;
  for (auto _ : state) {
    const auto& in = log.inputs[k];
    for (const auto& leg : m.legs())
      legBiasTorques(leg, in.q.segment(leg.first_joint, leg.dof), in.qd.segment(leg.first_joint, leg.dof), in.gyro,
                     Vec3(0, 0, -kStandardGravity), ws, h);
    benchmark::DoNotOptimize(h.data());
    if (++k == log.inputs.size()) k = 0;
  }
}
BENCHMARK(BM_CoreBiasTorques4Legs);

// What the filter calls: h on the rotations its forward kinematics already holds.
void BM_CoreBiasTorquesFromKinematics4Legs(benchmark::State& state) {
  const Log& log = trotLog();
  const RobotModel& m = *log.dataset.robot;
  // Forward kinematics of the first 256 samples, computed outside the timed loop.
  constexpr std::size_t kSamples = 256;
  std::vector<std::vector<LegWorkspace>> ws(kSamples, std::vector<LegWorkspace>(m.legs().size()));
  for (std::size_t k = 0; k < kSamples; ++k)
    for (std::size_t l = 0; l < m.legs().size(); ++l) {
      const Leg& leg = m.legs()[l];
      legForwardKinematics(leg, log.inputs[k].q.segment(leg.first_joint, leg.dof), ws[k][l]);
    }
  LegVector h(3);
  std::size_t k = 0;
  for (auto _ : state) {
    const auto& in = log.inputs[k];
    for (std::size_t l = 0; l < m.legs().size(); ++l) {
      const Leg& leg = m.legs()[l];
      legBiasTorquesFromKinematics(leg, ws[k][l], in.qd.segment(leg.first_joint, leg.dof), in.gyro,
                                   Vec3(0, 0, -kStandardGravity), h);
      benchmark::DoNotOptimize(h.data());
    }
    if (++k == kSamples) k = 0;
  }
}
BENCHMARK(BM_CoreBiasTorquesFromKinematics4Legs);

// What the filter calls for HyQ's three-joint legs: the pair path (two legs per call in SIMD lanes).
void BM_CoreLeg3PairKinematics4Legs(benchmark::State& state) {
  const Log& log = trotLog();
  const RobotModel& m = *log.dataset.robot;
  const Leg3PairConstants front(m.leg(0), m.leg(1)), hind(m.leg(2), m.leg(3));
  Leg3PairKinematics fk_front, fk_hind;
  std::size_t k = 0;
  for (auto _ : state) {
    const auto& q = log.inputs[k].q;
    leg3PairForwardKinematics(front, q.segment<3>(0), q.segment<3>(3), fk_front);
    leg3PairForwardKinematics(hind, q.segment<3>(6), q.segment<3>(9), fk_hind);
    benchmark::DoNotOptimize(fk_front.p_b_foot[0].data());
    benchmark::DoNotOptimize(fk_hind.p_b_foot[0].data());
    if (++k == log.inputs.size()) k = 0;
  }
}
BENCHMARK(BM_CoreLeg3PairKinematics4Legs);

// h and the GRF of four legs by the pair path, on forward kinematics computed outside the loop.
void BM_CoreLeg3PairBiasTorquesAndGrf4Legs(benchmark::State& state) {
  const Log& log = trotLog();
  const RobotModel& m = *log.dataset.robot;
  const Leg3PairConstants front(m.leg(0), m.leg(1)), hind(m.leg(2), m.leg(3));
  constexpr std::size_t kSamples = 256;
  std::vector<Leg3PairKinematics> fk_front(kSamples), fk_hind(kSamples);
  for (std::size_t k = 0; k < kSamples; ++k) {
    const auto& q = log.inputs[k].q;
    leg3PairForwardKinematics(front, q.segment<3>(0), q.segment<3>(3), fk_front[k]);
    leg3PairForwardKinematics(hind, q.segment<3>(6), q.segment<3>(9), fk_hind[k]);
  }
  const Vec3 g_b(0, 0, -kStandardGravity);
  std::size_t k = 0;
  for (auto _ : state) {
    const auto& in = log.inputs[k];
    Vec3 h[4], F[4];
    leg3PairBiasTorques(front, fk_front[k], in.qd.segment<3>(0), in.qd.segment<3>(3), in.gyro, g_b, h[0], h[1]);
    leg3PairBiasTorques(hind, fk_hind[k], in.qd.segment<3>(6), in.qd.segment<3>(9), in.gyro, g_b, h[2], h[3]);
    leg3PairGroundReactionForces(fk_front[k], in.tau.segment<3>(0), in.tau.segment<3>(3), h[0], h[1], F[0], F[1]);
    leg3PairGroundReactionForces(fk_hind[k], in.tau.segment<3>(6), in.tau.segment<3>(9), h[2], h[3], F[2], F[3]);
    benchmark::DoNotOptimize(F[0].data());
    benchmark::DoNotOptimize(F[3].data());
    if (++k == kSamples) k = 0;
  }
}
BENCHMARK(BM_CoreLeg3PairBiasTorquesAndGrf4Legs);

void BM_CoreGrfFromTorquesCod4Legs(benchmark::State& state) {
  const Log& log = trotLog();
  const RobotModel& m = *log.dataset.robot;
  std::vector<LegJacobian> J;
  for (const auto& leg : m.legs()) J.push_back(footJacobian(leg, log.inputs[0].q.segment(leg.first_joint, leg.dof)));
  const LegVector h = LegVector::Zero(3);
  std::size_t k = 0;
  for (auto _ : state) {
    const auto& in = log.inputs[k];
    for (std::size_t l = 0; l < J.size(); ++l)
      benchmark::DoNotOptimize(grfFromTorquesCod(J[l], in.tau.segment(m.legs()[l].first_joint, 3), h));
    if (++k == log.inputs.size()) k = 0;
  }
}
BENCHMARK(BM_CoreGrfFromTorquesCod4Legs);

void BM_CoreGrfFromTorques4Legs(benchmark::State& state) {
  const Log& log = trotLog();
  const RobotModel& m = *log.dataset.robot;
  std::vector<LegJacobian> J;
  for (const auto& leg : m.legs()) J.push_back(footJacobian(leg, log.inputs[0].q.segment(leg.first_joint, leg.dof)));
  const LegVector h = LegVector::Zero(3);
  std::size_t k = 0;
  for (auto _ : state) {
    const auto& in = log.inputs[k];
    for (std::size_t l = 0; l < J.size(); ++l)
      benchmark::DoNotOptimize(grfFromTorques(J[l], in.tau.segment(m.legs()[l].first_joint, 3), h));
    if (++k == log.inputs.size()) k = 0;
  }
}
BENCHMARK(BM_CoreGrfFromTorques4Legs);

void BM_CoreProjectToSO3(benchmark::State& state) {
  Mat3 M = expSO3(Vec3(0.3, -0.2, 0.1)) + 1e-3 * Mat3::Ones();
  for (auto _ : state) {
    benchmark::DoNotOptimize(projectToSO3(M).data());
    M(0, 1) += 1e-12;
  }
}
BENCHMARK(BM_CoreProjectToSO3);

void BM_CoreProjectToSO3Svd(benchmark::State& state) {
  Mat3 M = expSO3(Vec3(0.3, -0.2, 0.1)) + 1e-3 * Mat3::Ones();
  for (auto _ : state) {
    benchmark::DoNotOptimize(projectToSO3Svd(M).data());
    M(0, 1) += 1e-12;
  }
}
BENCHMARK(BM_CoreProjectToSO3Svd);

void BM_LtvKf(benchmark::State& state) {
  filter::LtvKalmanFilter kf(filter::LtvKfOptions{});
  const Mat3 R = kf.legOdometryCovariance(1e-3);
  double s = 0.0;
  for (auto _ : state) {
    s += 1e-3;
    kf.predict(Vec3(std::sin(s), 0.1, 0.0), 1e-3);
    benchmark::DoNotOptimize(kf.updateVelocity(Vec3(0.01, 0.0, std::cos(s)), R));
  }
}
BENCHMARK(BM_LtvKf);

}  // namespace

BENCHMARK_MAIN();
