// IMU preintegration against exact integration, a Monte-Carlo covariance and numerical bias
// Jacobians.
#include <gtest/gtest.h>

#include <Eigen/Eigenvalues>

#include <cmath>
#include <random>

#include "factor_test_utils.hpp"
#include "proprio/core/error.hpp"
#include "proprio/factors/imu_preintegration.hpp"

namespace proprio::factors {
namespace {

using test::AnalyticTrajectory;

PreintegrationOptions mountedOptions(bool lever_arm) {
  PreintegrationOptions o;
  o.mount.R_b_imu = rotationFromRollPitchYaw(3.14159265358979, 0.0, 0.78539816339745);  // KVH-like
  o.mount.p_b_imu = lever_arm ? Vec3(0.316, 0.0, 0.089) : Vec3::Zero();
  return o;
}

// Constant rate: ΔR = Exp(ω T) exactly (sample-and-hold is exact), whatever the mount.
TEST(Preintegration, ConstantRateRotationIsExact) {
  const PreintegrationOptions o = mountedOptions(false);
  const Vec3 omega_b(0.4, -1.1, 2.0);
  const Vec3 gyro = o.mount.R_b_imu.transpose() * omega_b;
  ImuPreintegration pre(&o);
  const double dt = 1e-3;
  for (int k = 0; k < 1000; ++k) pre.integrate(gyro, Vec3::Zero(), Vec3::Zero(), dt);
  EXPECT_NEAR(pre.deltaTime(), 1.0, 1e-12);
  EXPECT_LT((pre.deltaR() - expSO3(omega_b * 1.0)).norm(), 1e-11);
}

// No rotation, constant specific force: Δv = f T and Δp = ½ f T² exactly.
TEST(Preintegration, ConstantForceTranslationIsExact) {
  const PreintegrationOptions o = mountedOptions(true);  // lever arm irrelevant without rotation
  const Vec3 f_b(0.3, -2.0, 9.0);
  const Vec3 acc = o.mount.R_b_imu.transpose() * f_b;
  ImuPreintegration pre(&o);
  for (int k = 0; k < 500; ++k) pre.integrate(Vec3::Zero(), acc, Vec3::Zero(), 2e-3);
  const double T = 1.0;
  EXPECT_LT((pre.deltaV() - f_b * T).norm(), 1e-11);
  EXPECT_LT((pre.deltaP() - 0.5 * f_b * T * T).norm(), 1e-11);
  EXPECT_LT((pre.deltaR() - Mat3::Identity()).norm(), 1e-15);
}

// Smooth analytic trajectory with ideal IMU readings (core's idealImuReading, lever arm and
// rotated mount). Sample-and-hold (Forster eq. 37-38) is exact for the rotation here (constant
// rate) and first order in dt for v and p: it applies ΔR_k of the step's start to the whole step,
// so the velocity error grows like ½ |ω| dt |f| T. Check that bound at 1 kHz and the first-order
// convergence when dt is halved.
TEST(Preintegration, AnalyticTrajectoryPredictionConverges) {
  const PreintegrationOptions o = mountedOptions(true);
  const AnalyticTrajectory traj;
  const double t0 = 0.2, T = 0.5;
  double prev_err = 0.0;
  for (int level = 0; level < 3; ++level) {
    const int n = 500 << level;
    const double dt = T / n;
    ImuPreintegration pre(&o);
    for (int k = 0; k < n; ++k) {
      // Hold the reading of the interval's midpoint: second-order accurate sample-and-hold.
      const ImuReading m = traj.imu(o.mount, t0 + (k + 0.5) * dt, o.g_w);
      pre.integrate(m.gyro, m.acc, Vec3::Zero(), dt);
    }
    const PredictedState x = pre.predict(traj.R(t0), traj.p(t0), traj.v(t0), Vec3::Zero(), Vec3::Zero());
    const double err_p = (x.p_w_b - traj.p(t0 + T)).norm();
    const double err_v = (x.v_w_b - traj.v(t0 + T)).norm();
    const double err_R = rotationAngleBetween(x.R_w_b, traj.R(t0 + T));
    EXPECT_LT(err_R, 1e-12);  // constant rate: exact
    if (level == 0) {
      const double f_max = 12.0;  // |f| <= |g| + |a| on this trajectory [m/s^2]
      const double bound_v = 0.5 * traj.omega_b.norm() * dt * f_max * T;
      EXPECT_LT(err_v, bound_v);
      EXPECT_LT(err_p, bound_v * T);
    } else {
      // Halving dt at least halves the error.
      EXPECT_LT(err_p + err_v, 0.55 * prev_err);
    }
    prev_err = err_p + err_v;
  }
}

Eigen::Matrix<double, 9, 1> errorVector(const ImuPreintegration& truth, const ImuPreintegration& noisy) {
  Eigen::Matrix<double, 9, 1> e;
  e.segment<3>(0) = logSO3(truth.deltaR().transpose() * noisy.deltaR());
  e.segment<3>(3) = noisy.deltaV() - truth.deltaV();
  e.segment<3>(6) = noisy.deltaP() - truth.deltaP();
  return e;
}

// The propagated 9 x 9 covariance against 2000 noisy runs on a rotating, accelerating trajectory.
// No lever arm here: with this (deliberately large) gyro noise the lever-arm term's second-order
// noise bias would dominate, and it is not modelled.
TEST(Preintegration, CovarianceMatchesMonteCarlo) {
  PreintegrationOptions o = mountedOptions(false);
  o.noise.gyro_noise_density = 2e-2;  // large, so that the rotation coupling shows
  o.noise.acc_noise_density = 5e-2;
  const AnalyticTrajectory traj;
  const int n = 200;
  const double dt = 1e-3;
  ImuPreintegration truth(&o);
  std::vector<ImuReading> readings;
  for (int k = 0; k < n; ++k) {
    readings.push_back(traj.imu(o.mount, 0.3 + k * dt, o.g_w));
    truth.integrate(readings.back().gyro, readings.back().acc, Vec3::Zero(), dt);
  }
  std::mt19937 rng(2024);
  std::normal_distribution<double> nrm(0.0, 1.0);
  const double sg = o.noise.gyro_noise_density / std::sqrt(dt), sa = o.noise.acc_noise_density / std::sqrt(dt);
  const int runs = 2000;
  Mat9 emp = Mat9::Zero();
  ImuPreintegration noisy(&o);
  noisy.reserve(n);
  for (int r = 0; r < runs; ++r) {
    noisy.reset(Vec3::Zero(), Vec3::Zero());
    for (int k = 0; k < n; ++k) {
      const Vec3 ng(nrm(rng), nrm(rng), nrm(rng)), na(nrm(rng), nrm(rng), nrm(rng));
      noisy.integrate(readings[k].gyro + sg * ng, readings[k].acc + sa * na, Vec3::Zero(), dt);
    }
    const auto e = errorVector(truth, noisy);
    emp += e * e.transpose();
  }
  emp /= runs;
  const Mat9& P = truth.covariance();
  // Compare in the propagated covariance's own metric: P^-1/2 emp P^-1/2 ≈ I (sampling error of
  // a 9-dim covariance from 2000 runs: ~sqrt(2/2000) = 3% per diagonal element).
  const Eigen::SelfAdjointEigenSolver<Mat9> es(P);
  const Mat9 Pmh = es.eigenvectors() * es.eigenvalues().cwiseSqrt().cwiseInverse().asDiagonal() * es.eigenvectors().transpose();
  const Mat9 Wm = Pmh * emp * Pmh;
  EXPECT_LT((Wm - Mat9::Identity()).cwiseAbs().maxCoeff(), 0.12) << Wm;
  for (int i = 0; i < 9; ++i) EXPECT_NEAR(emp(i, i) / P(i, i), 1.0, 0.1) << "element " << i;
}

/// The five bias Jacobians of `pre` against central differences of full re-integration about
/// (bg0, ba0), each within `tol`.
void expectBiasJacobiansMatchNumerical(const ImuPreintegration& pre, const Vec3& bg0, const Vec3& ba0, double tol) {
  ImuPreintegration probe = pre;
  const double h = 1e-6;
  Mat3 nRg, nvg, nva, npg, npa;
  for (int c = 0; c < 3; ++c) {
    const Vec3 e = Vec3::Unit(c) * h;
    probe.reintegrate(bg0 + e, ba0);
    const Mat3 Rp = probe.deltaR();
    const Vec3 vp = probe.deltaV(), pp = probe.deltaP();
    probe.reintegrate(bg0 - e, ba0);
    nRg.col(c) = (logSO3(pre.deltaR().transpose() * Rp) - logSO3(pre.deltaR().transpose() * probe.deltaR())) / (2 * h);
    nvg.col(c) = (vp - probe.deltaV()) / (2 * h);
    npg.col(c) = (pp - probe.deltaP()) / (2 * h);
    probe.reintegrate(bg0, ba0 + e);
    const Vec3 va = probe.deltaV(), pa = probe.deltaP();
    probe.reintegrate(bg0, ba0 - e);
    nva.col(c) = (va - probe.deltaV()) / (2 * h);
    npa.col(c) = (pa - probe.deltaP()) / (2 * h);
  }
  EXPECT_LT((nRg - pre.dR_dbg()).cwiseAbs().maxCoeff(), tol);
  EXPECT_LT((nvg - pre.dv_dbg()).cwiseAbs().maxCoeff(), tol);
  EXPECT_LT((nva - pre.dv_dba()).cwiseAbs().maxCoeff(), tol);
  EXPECT_LT((npg - pre.dp_dbg()).cwiseAbs().maxCoeff(), tol);
  EXPECT_LT((npa - pre.dp_dba()).cwiseAbs().maxCoeff(), tol);
}

// Bias Jacobians against central differences of full re-integration, with a rotated mount and a
// lever arm (the Jacobians are exact derivatives of the discrete recursion).
TEST(Preintegration, BiasJacobiansMatchNumericalDifferences) {
  const PreintegrationOptions o = mountedOptions(true);
  const AnalyticTrajectory traj;
  const Vec3 bg0(0.01, -0.02, 0.005), ba0(0.1, 0.05, -0.2);
  ImuPreintegration pre(&o, bg0, ba0);
  for (int k = 0; k < 300; ++k) {
    const ImuReading m = traj.imu(o.mount, 0.1 + k * 1e-3, o.g_w);
    pre.integrate(m.gyro + bg0, m.acc + ba0, Vec3::Zero(), 1e-3);
  }
  expectBiasJacobiansMatchNumerical(pre, bg0, ba0, 1e-7);
  // The deltas are not trivially zero-Jacobian.
  EXPECT_GT(pre.dv_dbg().norm(), 1e-3);
}

// First-order bias correction: error quadratic in δb; re-integration triggers past the threshold
// and then reproduces a fresh integration exactly.
TEST(Preintegration, FirstOrderCorrectionAndReintegration) {
  const PreintegrationOptions o = mountedOptions(true);
  const AnalyticTrajectory traj;
  std::vector<ImuReading> readings;
  for (int k = 0; k < 50; ++k) readings.push_back(traj.imu(o.mount, 0.1 + k * 1e-3, o.g_w));
  ImuPreintegration pre(&o);
  for (const auto& m : readings) pre.integrate(m.gyro, m.acc, Vec3::Zero(), 1e-3);
  double prev = 0.0;
  for (int level = 0; level < 2; ++level) {
    const double s = level == 0 ? 1e-3 : 5e-4;
    const Vec3 bg = Vec3(1.0, -2.0, 0.5) * s, ba = Vec3(-3.0, 1.0, 2.0) * s * 10;
    ImuPreintegration fresh(&o, bg, ba);
    for (const auto& m : readings) fresh.integrate(m.gyro, m.acc, Vec3::Zero(), 1e-3);
    const CorrectedDeltas c = pre.corrected(bg, ba);
    const double err = (c.dp - fresh.deltaP()).norm() + (c.dv - fresh.deltaV()).norm() +
                       rotationAngleBetween(c.dR, fresh.deltaR());
    if (level == 1) {
      EXPECT_LT(err, 0.3 * prev);  // quadratic: 1/4 expected
    }
    prev = err;
  }
  const Vec3 small(1e-4, 0.0, 0.0), large(0.0, 3e-3, 0.0);
  EXPECT_FALSE(pre.needsReintegration(small, Vec3::Zero()));
  EXPECT_TRUE(pre.needsReintegration(large, Vec3::Zero()));
  EXPECT_TRUE(pre.needsReintegration(Vec3::Zero(), Vec3(0.0, 0.0, 0.06)));
  pre.reintegrate(large, Vec3::Zero());
  ImuPreintegration fresh(&o, large, Vec3::Zero());
  for (const auto& m : readings) fresh.integrate(m.gyro, m.acc, Vec3::Zero(), 1e-3);
  EXPECT_LT((pre.deltaP() - fresh.deltaP()).norm(), 1e-15);
  EXPECT_LT((pre.covariance() - fresh.covariance()).norm(), 1e-18);
}

TEST(Preintegration, OptionsValidate) {
  PreintegrationOptions o;
  EXPECT_NO_THROW(o.validate());
  o.noise.acc_noise_density = -1.0;
  EXPECT_THROW(o.validate(), InputError);
  o = PreintegrationOptions{};
  o.mount.R_b_imu(0, 0) = 2.0;
  EXPECT_THROW(o.validate(), InputError);
}


// A held reading across a hole in the IMU stream (legged/gap.hpp): alone, it keeps the attitude
// and the velocity (with the specific force of a base at rest) and its covariance is the hold's
// random walks; inside an interval, the bias Jacobians stay the exact derivatives of the
// recursion (central differences of re-integration), the hold adding no bias dependence of its own.
TEST(Preintegration, HeldReadingKeepsAttitudeAndVelocityWithTheWalksCovariance) {
  PreintegrationOptions o = mountedOptions(true);
  o.hold_attitude_walk = 0.03;
  o.hold_velocity_walk = 0.4;
  const Mat3 R_w_b = expSO3(Vec3(0.1, -0.2, 0.7));
  const Vec3 p_w_b(1.0, 2.0, 0.5), v_w_b(0.3, -0.1, 0.05);
  const double dt = 2.0;
  ImuPreintegration pre(&o, Vec3(0.01, 0.0, 0.0), Vec3(0.1, 0.0, 0.0));
  pre.integrateHeld(-(R_w_b.transpose() * o.g_w), dt);
  const PredictedState x = pre.predict(R_w_b, p_w_b, v_w_b, pre.biasGyroLin(), pre.biasAccLin());
  EXPECT_LT(rotationAngleBetween(x.R_w_b, R_w_b), 1e-12);
  EXPECT_LT((x.v_w_b - v_w_b).norm(), 1e-12);
  EXPECT_LT((x.p_w_b - (p_w_b + dt * v_w_b)).norm(), 1e-12);
  const Mat9& P = pre.covariance();
  for (int i = 0; i < 3; ++i) {
    EXPECT_NEAR(P(i, i), 0.03 * 0.03 * dt, 1e-12);
    EXPECT_NEAR(P(3 + i, 3 + i), 0.4 * 0.4 * dt, 1e-12);
    EXPECT_NEAR(P(6 + i, 6 + i), 0.4 * 0.4 * dt * dt * dt / 4.0, 1e-12);  // the discrete recursion's
  }
  EXPECT_LT(pre.dv_dbg().norm() + pre.dv_dba().norm() + pre.dR_dbg().norm(), 1e-15);  // no reading, no bias
}

TEST(Preintegration, BiasJacobiansAcrossAHeldReadingMatchNumericalDifferences) {
  const PreintegrationOptions o = mountedOptions(true);
  const AnalyticTrajectory traj;
  const Vec3 bg0(0.01, -0.02, 0.005), ba0(0.1, 0.05, -0.2);
  ImuPreintegration pre(&o, bg0, ba0);
  for (int k = 0; k < 300; ++k) {
    if (k == 150) pre.integrateHeld(Vec3(0.3, -0.2, 9.7), 0.7);
    const ImuReading m = traj.imu(o.mount, 0.1 + k * 1e-3, o.g_w);
    pre.integrate(m.gyro + bg0, m.acc + ba0, Vec3::Zero(), 1e-3);
  }
  expectBiasJacobiansMatchNumerical(pre, bg0, ba0, 1e-6);
  EXPECT_GT(pre.dp_dbg().norm(), 1e-2);  // the hold carries the first half's dependence over 0.7 s
}

}  // namespace
}  // namespace proprio::factors
