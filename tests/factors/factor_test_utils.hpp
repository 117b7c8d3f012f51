// Shared helpers for the factor tests: random states, an analytic trajectory and its ideal IMU.
#pragma once

#include <cmath>
#include <random>

#include <ceres/gradient_checker.h>

#include "proprio/core/imu.hpp"
#include "proprio/factors/state_manifold.hpp"

namespace proprio::factors::test {

inline Vec3 randomVec(std::mt19937& rng, double scale) {
  std::normal_distribution<double> n(0.0, scale);
  return Vec3(n(rng), n(rng), n(rng));
}

inline NavBiasState randomState(std::mt19937& rng) {
  NavBiasState s;
  s.R_w_b = expSO3(randomVec(rng, 1.0));
  s.p_w_b = randomVec(rng, 2.0);
  s.v_w_b = randomVec(rng, 1.0);
  s.b_g = randomVec(rng, 0.01);
  s.b_a = randomVec(rng, 0.1);
  return s;
}

/// A smooth base trajectory: constant body rate ω about a fixed axis, R(t) = R0 Exp(ω t), and a
/// position p(t) = c + A sin(Ω t + φ) per axis. Everything analytic.
struct AnalyticTrajectory {
  Mat3 R0 = rotationFromRollPitchYaw(0.1, -0.2, 0.3);
  Vec3 omega_b = Vec3(0.3, -0.5, 0.8);   // [rad/s]
  Vec3 A = Vec3(0.3, 0.2, 0.1);          // [m]
  Vec3 W = Vec3(1.1, 1.7, 2.3);          // [rad/s]
  Vec3 phase = Vec3(0.0, 0.5, 1.0);

  Mat3 R(double t) const { return R0 * expSO3(omega_b * t); }
  Vec3 p(double t) const {
    Vec3 out;
    for (int k = 0; k < 3; ++k) out[k] = A[k] * std::sin(W[k] * t + phase[k]);
    return out;
  }
  Vec3 v(double t) const {
    Vec3 out;
    for (int k = 0; k < 3; ++k) out[k] = A[k] * W[k] * std::cos(W[k] * t + phase[k]);
    return out;
  }
  Vec3 a(double t) const {
    Vec3 out;
    for (int k = 0; k < 3; ++k) out[k] = -A[k] * W[k] * W[k] * std::sin(W[k] * t + phase[k]);
    return out;
  }
  ImuReading imu(const ImuExtrinsics& mount, double t, const Vec3& g_w) const {
    return idealImuReading(mount, R(t), omega_b, Vec3::Zero(), a(t), g_w);
  }
};

/// The largest difference between a probe's analytic and numerical tangent Jacobians, relative
/// to the largest numerical entry of the same block: a block-wise relative error. (The checker's
/// own element-wise relative error is the rounding noise of central differences on entries that
/// are 1e-9 of the block's scale.)
inline double blockRelativeJacobianError(const ceres::GradientChecker::ProbeResults& r) {
  double worst = 0.0;
  for (std::size_t k = 0; k < r.local_jacobians.size(); ++k) {
    const double scale = std::max(r.local_numeric_jacobians[k].cwiseAbs().maxCoeff(), 1e-300);
    worst = std::max(worst, (r.local_jacobians[k] - r.local_numeric_jacobians[k]).cwiseAbs().maxCoeff() / scale);
  }
  return worst;
}

}  // namespace proprio::factors::test
