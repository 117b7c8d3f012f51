// A short mixed-terrain dataset and a run folder with two estimators, written with the datasets
// writers (no simulator): what `proprio run` would leave behind, for the renderer and CLI tests.
#pragma once

#include <unistd.h>

#include <atomic>
#include <filesystem>
#include <nlohmann/json.hpp>
#include <random>

#include "eval_cases.hpp"
#include "temp_dir.hpp"
#include "proprio/core/atomic_output.hpp"
#include "proprio/core/robot_loader.hpp"
#include "proprio/datasets/io.hpp"
#include "proprio/datasets/csv.hpp"
#include "proprio/datasets/output_writer.hpp"
#include "proprio/datasets/outputs.hpp"
#include "proprio/eval/run_folder.hpp"

namespace proprio::test {

inline constexpr double kFixtureT0 = 0.0;
inline constexpr double kFixtureDuration = 8.0;  ///< [s]: rigid [0, 4), soft [4, 8)

/// True contact of foot f at time t: trot, period 0.7 s, stance 0.45 s, diagonal pairs together.
inline bool fixtureStance(int f, double t) {
  const double shift = (f == 0 || f == 3) ? 0.0 : 0.35;
  const double phase = std::fmod(t + shift, 0.7);
  return phase >= 0.1 && phase < 0.55;
}

inline data::Dataset fixtureDataset() {
  const Motion m;
  data::Dataset ds = makeDataset(m, kFixtureDuration, kFixtureT0);
  ds.robot = std::make_shared<const RobotModel>(loadShippedRobot("hyq"));
  ds.meta.robot = "hyq";
  ds.meta.terrain = "mixed";
  ds.meta.segments = {{0.0, 4.0, "rigid", "rigid", "kelvin_voigt", {{"secant_stiffness_npm", 2e5}}},
                      {4.0, kFixtureDuration + 1.0, "soft", "foam", "kelvin_voigt", {{"secant_stiffness_npm", 6e3}}}};
  ds.meta.description = "eval renderer test fixture";
  const int nj = ds.robot->numJoints();
  const int n = static_cast<int>(kFixtureDuration * 1000.0) + 1;
  std::mt19937 rng(1);
  std::normal_distribution<double> noise(0.0, 0.05);
  ds.joints.q = Eigen::MatrixXd::Zero(nj, n);
  ds.joints.qd = Eigen::MatrixXd::Zero(nj, n);
  ds.joints.tau = Eigen::MatrixXd::Zero(nj, n);
  const int nf = ds.robot->numLegs();
  data::ContactStream c;
  for (const auto& leg : ds.robot->legs()) c.feet.push_back(leg.name);
  c.contact.resize(nf, n);
  c.force_w = Eigen::MatrixXd::Zero(3 * nf, n);
  for (int k = 0; k < n; ++k) {
    const double t = kFixtureT0 + 0.001 * k;
    ds.imu.t.push_back(t);
    ds.joints.t.push_back(t);
    c.t.push_back(t);
    const bool soft = t >= 4.0;
    // Impacts ring on rigid ground; foam gives slow loading.
    const double acc_z = 9.81 + (soft ? 1.5 * std::sin(2 * M_PI * 1.4 * t) : 3.0 * std::sin(2 * M_PI * 25.0 * t) *
                                                                               std::exp(-8.0 * std::fmod(t, 0.35)));
    ds.imu.gyro.push_back(Vec3(noise(rng), noise(rng), noise(rng)) * 0.1);
    ds.imu.acc.push_back(Vec3(noise(rng), noise(rng), acc_z + noise(rng)));
    for (int f = 0; f < nf; ++f) {
      const bool s = fixtureStance(f, t);
      c.contact(f, k) = s ? 1 : 0;
      c.force_w(3 * f + 2, k) = s ? 400.0 * std::sin(M_PI * (std::fmod(t + ((f == 0 || f == 3) ? 0.0 : 0.35), 0.7) - 0.1) / 0.45) : 0.0;
    }
  }
  ds.contacts = c;
  return ds;
}

/// Writes dataset `data/` and run folder `run/` (estimators "filter" with covariance, contacts and
/// leg odometry, and "smoother" without, but with terrain.csv: stiff stances on the rigid half,
/// soft ones on the foam half) under `root`, and each metrics.json. Returns the run folder.
inline std::filesystem::path writeFixtureRun(const std::filesystem::path& root) {
  const data::Dataset ds = fixtureDataset();
  data::writeDataset(ds, root / "data");
  const data::Dataset back = data::readDataset(root / "data");
  const std::filesystem::path out = root / "run";
  const Motion m;
  const Vec3 vd(0.004, -0.002, 0.01);
  for (const std::string name : {"filter", "smoother"}) {
    const double scale = name == "filter" ? 1.0 : 0.4;
    data::Trajectory tr = makeEstimate(kFixtureT0, kFixtureDuration, [&](double t) {
      return EstSample{m.p(t) + scale * vd * t, m.q(t), m.v(t) + scale * vd};
    });
    tr.estimator = name;
    if (name == "filter") {
      for (std::size_t k = 0; k < tr.size(); ++k) {
        tr.var_p.push_back(Vec3::Constant(1e-4 + 1e-4 * tr.t[k]));
        tr.var_v.push_back(Vec3::Constant(4e-4));
      }
    }
    std::filesystem::create_directories(out / name);
    data::writeTrajectoryCsv(tr, out / name / "trajectory.csv");
    data::writeTrajectoryTum(tr, out / name / "trajectory.tum");
    if (name == "filter") {
      data::ContactEstimates ce;
      ce.feet = ds.contacts->feet;
      const auto n = static_cast<Eigen::Index>(tr.size());
      ce.alpha.resize(static_cast<Eigen::Index>(ce.feet.size()), n);
      ce.force_norm.resize(static_cast<Eigen::Index>(ce.feet.size()), n);
      data::LegOdometryLog lo;
      for (Eigen::Index k = 0; k < n; ++k) {
        const double t = tr.t[static_cast<std::size_t>(k)];
        ce.t.push_back(t);
        int stance = 0;
        for (Eigen::Index f = 0; f < ce.alpha.rows(); ++f) {
          const bool s = fixtureStance(static_cast<int>(f), t - 0.015);  // detected 15 ms late
          ce.alpha(f, k) = s ? 1 : 0;
          ce.force_norm(f, k) = s ? 380.0 : 20.0;
          stance += s ? 1 : 0;
        }
        lo.t.push_back(t);
        const Vec3 v = m.v(t) + vd + Vec3(0, 0, stance == 2 ? 0.0 : 0.05);
        lo.v_w.push_back(v);
        lo.v_b.push_back(m.q(t).conjugate() * v);
        lo.n_stance.push_back(stance);
      }
      data::writeContactsCsv(ce, out / name / "contacts.csv");
      data::writeLegOdometryCsv(lo, out / name / "legodom.csv");
    } else {
      data::CsvWriter w((out / name / "terrain.csv").string());
      w.header(data::terrainCsvColumns());
      long long id = 0;
      for (double t0 = 0.1; t0 + 0.45 < kFixtureDuration; t0 += 0.35)
        for (int f = 0; f < 4; ++f) {
          if (!fixtureStance(f, t0 + 0.01)) continue;
          legged::StanceEstimate st;
          st.leg = f;
          st.id = id++;
          st.t_touchdown = t0;
          st.t_liftoff = t0 + 0.449;
          st.mean_load_n = 200.0;
          st.secant_stiffness = t0 < 4.0 ? 2e5 : 6e3;
          st.stiffness = st.secant_stiffness;
          st.max_sinkage_m = 2.0 * st.mean_load_n / st.secant_stiffness;
          st.samples = 450;
          data::putStanceRow(w, st, ds.contacts->feet);
        }
      writeFileAtomic(out / name / "terrain.csv", w.str());
    }
  }
  const nlohmann::json run{{"dataset", std::filesystem::absolute(root / "data").string()},
                           {"estimators", {{"filter", nlohmann::json::object()}, {"smoother", nlohmann::json::object()}}},
                           {"config", nlohmann::json::object()},
                           {"version", "test"}};
  writeFileAtomic(out / "run.json", run.dump(2));
  for (const std::string name : {"filter", "smoother"})
    writeFileAtomic(out / name / "metrics.json", eval::evaluateEstimatorFolder(back, out, name).dump(2));
  return out;
}

}  // namespace proprio::test
