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

/// Central-difference tangent Jacobian of block `b` of a cost function (Plus of `manifold`, or
/// plain addition when it is null) at `params`, step h; rows = residuals.
inline RowMajorMatrix centralDifferenceJacobian(const ceres::CostFunction& cost, std::vector<const double*> params,
                                               std::size_t b, const ceres::Manifold* manifold, double h) {
  const int m = cost.num_residuals();
  const int ambient = cost.parameter_block_sizes()[b];
  const int tangent = manifold ? manifold->TangentSize() : ambient;
  RowMajorMatrix J(m, tangent);
  std::vector<double> xp(static_cast<std::size_t>(ambient)), xm(static_cast<std::size_t>(ambient));
  Eigen::VectorXd rp(m), rm(m), d = Eigen::VectorXd::Zero(tangent);
  const double* x = params[b];
  for (int j = 0; j < tangent; ++j) {
    d.setZero();
    d[j] = h;
    if (manifold) {
      manifold->Plus(x, d.data(), xp.data());
      d[j] = -h;
      manifold->Plus(x, d.data(), xm.data());
    } else {
      std::copy(x, x + ambient, xp.begin());
      std::copy(x, x + ambient, xm.begin());
      xp[static_cast<std::size_t>(j)] += h;
      xm[static_cast<std::size_t>(j)] -= h;
    }
    params[b] = xp.data();
    cost.Evaluate(params.data(), rp.data(), nullptr);
    params[b] = xm.data();
    cost.Evaluate(params.data(), rm.data(), nullptr);
    params[b] = x;
    J.col(j) = (rp - rm) / (2.0 * h);
  }
  return J;
}

}  // namespace proprio::factors::test
