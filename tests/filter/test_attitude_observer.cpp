// NLO (eq. 5) on kinematically generated rotations: exact gyro (plus a constant bias) and exact
// specific force (no translation, so f_b = R^T up g).
#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "kinematic_motion.hpp"
#include "proprio/core/error.hpp"
#include "proprio/filter/attitude_observer.hpp"

namespace proprio::filter {
namespace {

constexpr double kDeg = M_PI / 180.0;
const Vec3 kUp = Vec3::UnitZ();

// Rotation on all axes with roll/pitch excursions of tens of degrees: every bias component becomes
// observable over a few periods.
Vec3 excitingRate(double t) {
  return Vec3(0.6 * std::sin(0.5 * t), 0.5 * std::sin(0.37 * t + 1.0), 0.4 * std::sin(0.23 * t + 2.0));
}

struct RunResult {
  double max_tilt_after_20s = 0.0;  // [rad]
  Vec3 final_bias_error = Vec3::Zero();
  bool finite = true;
};

RunResult runNlo(const Mat3& R_init_error, double duration, const NloOptions& o = NloOptions{}) {
  const test::RotationHistory h = test::integrateRotation(excitingRate, Mat3::Identity(), 1000.0, duration);
  const Vec3 bias = Vec3(0.5, -0.5, 0.5) * kDeg;
  AttitudeObserver nlo(o, kUp);
  nlo.reset(h.R[0] * R_init_error, Vec3::Zero());
  RunResult r;
  for (std::size_t k = 1; k < h.t.size(); ++k) {
    const double dt = h.t[k] - h.t[k - 1];
    // Gyro held over the step: the mean rate of the interval, i.e. Log(R_k-1^T R_k) / dt.
    const Vec3 omega = logSO3(h.R[k - 1].transpose() * h.R[k]) / dt + bias;
    const Vec3 f_b = h.R[k].transpose() * kUp * kStandardGravity;
    nlo.update(omega, f_b, dt);
    r.finite = r.finite && nlo.matrix().allFinite() && nlo.bias().allFinite() && nlo.rotation().allFinite();
    if (h.t[k] >= 20.0) r.max_tilt_after_20s = std::max(r.max_tilt_after_20s, test::tiltError(nlo.rotation(), h.R[k]));
  }
  r.final_bias_error = nlo.bias() - bias;
  return r;
}

TEST(Nlo, ConvergesFrom170DegreesWithABiasedGyro) {
  const RunResult r = runNlo(expSO3(Vec3(1.0, 0.3, -0.2).normalized() * 170.0 * kDeg), 90.0);
  EXPECT_TRUE(r.finite);
  EXPECT_LT(r.max_tilt_after_20s, 0.5 * kDeg);
  EXPECT_LT(r.final_bias_error.norm(), 0.02 * kDeg) << r.final_bias_error.transpose() / kDeg << " deg/s";
}

TEST(Nlo, ConvergesFromUpsideDown) {
  for (const Vec3& axis : std::vector<Vec3>{Vec3::UnitX(), Vec3::UnitY(), Vec3(1, 1, 0).normalized()}) {
    const RunResult r = runNlo(expSO3(axis * M_PI), 90.0);
    EXPECT_TRUE(r.finite);
    EXPECT_LT(r.max_tilt_after_20s, 0.5 * kDeg) << axis.transpose();
    EXPECT_LT(r.final_bias_error.norm(), 0.02 * kDeg) << r.final_bias_error.transpose() / kDeg << " deg/s";
  }
}

TEST(Nlo, YawIsLeftToTheGyroWithoutASecondReference) {
  // Level and still, no bias: a 30 deg yaw error plus a 40 deg roll error. Roll converges, the yaw
  // (the twist about "up") is never corrected: the heading pins inject no yaw information.
  AttitudeObserver nlo(NloOptions{}, kUp);
  const Mat3 R_true = rotationFromRollPitchYaw(0.0, 0.0, 0.5);
  nlo.reset(rotationFromRollPitchYaw(40.0 * kDeg, 0.0, 0.5 + 30.0 * kDeg), Vec3::Zero());
  for (int k = 0; k < 60000; ++k) nlo.update(Vec3::Zero(), R_true.transpose() * kUp * kStandardGravity, 0.001);
  EXPECT_LT(test::tiltError(nlo.rotation(), R_true), 1e-6);
  EXPECT_NEAR(yawFromRotation(nlo.rotation()) - 0.5, 30.0 * kDeg, 1e-3);
  EXPECT_LT(nlo.bias().norm(), 1e-6);
  // The state matrix stays a rotation (well-conditioned).
  EXPECT_LT((nlo.matrix() - nlo.rotation()).norm(), 1e-6);
}

TEST(Nlo, MagnetometerMakesYawObservable) {
  AttitudeObserver nlo(NloOptions{}, kUp);
  const Vec3 m_w(0.4, 0.1, -0.9);
  const test::RotationHistory h = test::integrateRotation(excitingRate, Mat3::Identity(), 1000.0, 60.0);
  nlo.reset(h.R[0] * expSO3(Vec3(0.2, -0.4, 1.0).normalized() * 2.5), Vec3::Zero());
  for (std::size_t k = 1; k < h.t.size(); ++k) {
    const double dt = h.t[k] - h.t[k - 1];
    const Vec3 omega = logSO3(h.R[k - 1].transpose() * h.R[k]) / dt;
    const Vec3 m_b = h.R[k].transpose() * m_w;
    nlo.update(omega, h.R[k].transpose() * kUp * kStandardGravity, dt, &m_b, &m_w);
  }
  EXPECT_LT(rotationAngleBetween(nlo.rotation(), h.R.back()), 1e-4);
}

TEST(Nlo, FreeFallIsRejectedAndCounted) {
  AttitudeObserver nlo(NloOptions{}, kUp);
  nlo.reset(Mat3::Identity(), Vec3::Zero());
  EXPECT_FALSE(nlo.update(Vec3(0.1, 0, 0), Vec3(0.1, 0.0, 0.2), 0.001));
  EXPECT_EQ(nlo.rejectedGravity(), 1);
  EXPECT_TRUE(nlo.rotation().allFinite());
  EXPECT_LT(rotationAngleBetween(nlo.rotation(), expSO3(Vec3(1e-4, 0, 0))), 1e-12);
}

TEST(Nlo, ProjectionKeepsTheBiasBounded) {
  // A gyro bias far above M_b: the estimate saturates at M_b (1 + margin) and stays finite.
  NloOptions o;
  o.bias_bound = 0.01;
  AttitudeObserver nlo(o, kUp);
  nlo.reset(Mat3::Identity(), Vec3::Zero());
  for (int k = 0; k < 60000; ++k) nlo.update(Vec3(0.2, 0.0, 0.0), Vec3(0, 0, kStandardGravity), 0.001);
  EXPECT_LE(nlo.bias().norm(), o.bias_bound * (1.0 + o.bias_bound_margin) + 1e-12);
  EXPECT_GT(nlo.bias().norm(), o.bias_bound);
  EXPECT_TRUE(nlo.rotation().allFinite());
}

TEST(Nlo, ProjectionOperator) {
  const Vec3 b(0.03, 0.0, 0.0);
  const Vec3 tau(1.0, 2.0, 0.0);
  EXPECT_EQ(biasProjection(Vec3(0.01, 0, 0), tau, 0.02, 0.1), tau);   // inside
  EXPECT_EQ(biasProjection(b, Vec3(-1.0, 2.0, 0), 0.02, 0.1), Vec3(-1.0, 2.0, 0));  // pointing in
  const Vec3 p = biasProjection(Vec3(0.022, 0, 0), tau, 0.02, 0.1);  // at M_b (1 + margin): c = 1
  EXPECT_NEAR(p.x(), 0.0, 1e-12);
  EXPECT_NEAR(p.y(), 2.0, 1e-12);
}

TEST(Nlo, MinimalRotationBetween) {
  std::mt19937 rng(5);
  std::normal_distribution<double> n(0.0, 1.0);
  for (int i = 0; i < 50; ++i) {
    const Vec3 u = Vec3(n(rng), n(rng), n(rng)).normalized();
    const Vec3 v = Vec3(n(rng), n(rng), n(rng)).normalized();
    const Mat3 Q = minimalRotationBetween(u, v, Vec3::UnitX());
    EXPECT_LT((Q * u - v).norm(), 1e-12);
    EXPECT_NEAR(logSO3(Q).dot(v), 0.0, 1e-12);  // axis orthogonal to v: no twist about v
  }
  const Mat3 Q = minimalRotationBetween(-kUp, kUp, Vec3::UnitX());
  EXPECT_LT((Q * -kUp - kUp).norm(), 1e-12);
  // The trigonometry-free form (u . v > 0) against Exp(angle * axis) from 90 degrees down to
  // nearly parallel vectors (the NLO's case: the estimate's gravity direction close to the measured).
  for (int i = 0; i < 200; ++i) {
    const Vec3 u = Vec3(n(rng), n(rng), n(rng)).normalized();
    const Vec3 w = Vec3(n(rng), n(rng), n(rng)).cross(u).normalized();
    const double angle = 1.5 * std::pow(10.0, -0.05 * i);  // 1.5 rad .. 1e-10 rad
    const Vec3 v = std::cos(angle) * u + std::sin(angle) * w;
    const Vec3 axis = u.cross(v);
    const Mat3 Q_exp = expSO3(axis * (std::atan2(axis.norm(), u.dot(v)) / axis.norm()));
    const Mat3 Qi = minimalRotationBetween(u, v, Vec3::UnitX());
    EXPECT_LT((Qi - Q_exp).norm(), 1e-15) << "angle " << angle;
    EXPECT_LT((Qi.transpose() * Qi - Mat3::Identity()).norm(), 1e-15);
  }
}

TEST(Nlo, OptionsAreValidated) {
  NloOptions o;
  o.sigma = 0.5;
  EXPECT_THROW(AttitudeObserver(o, kUp), InputError);
  o = NloOptions{};
  o.k_p = 0.0;
  EXPECT_THROW(o.validate(), InputError);
}

}  // namespace
}  // namespace proprio::filter
