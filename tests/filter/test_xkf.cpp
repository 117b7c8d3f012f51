// XKF (eq. 6) linearised about the NLO: kinematic rotations with exact and with noisy sensors.
#include <gtest/gtest.h>

#include <Eigen/Cholesky>
#include <algorithm>
#include <cstdio>
#include <random>

#include "kinematic_motion.hpp"
#include "proprio/core/error.hpp"
#include "proprio/filter/attitude_observer.hpp"
#include "proprio/filter/xkf.hpp"

namespace proprio::filter {
namespace {

constexpr double kDeg = M_PI / 180.0;
const Vec3 kUp = Vec3::UnitZ();

Vec3 rate(double t) { return Vec3(0.5 * std::sin(0.9 * t), 0.4 * std::sin(0.6 * t + 1.0), 0.3 * std::sin(0.35 * t)); }

struct Errors {
  double nlo_tilt_rms = 0.0, xkf_tilt_rms = 0.0;  // [rad], after the transient
  double xkf_tilt_max_late = 0.0;
  Vec3 xkf_bias_error = Vec3::Zero();
  bool finite = true;
};

// Gyro with white noise and a constant bias; accelerometer direction disturbed by a periodic
// "trot" acceleration plus white noise.
Errors run(const Mat3& init_error, double disturbance, double duration, std::uint32_t seed) {
  const test::RotationHistory h = test::integrateRotation(rate, Mat3::Identity(), 1000.0, duration);
  std::mt19937 rng(seed);
  std::normal_distribution<double> n(0.0, 1.0);
  const Vec3 bias = Vec3(0.3, -0.2, 0.4) * kDeg;
  AttitudeObserver nlo(NloOptions{}, kUp);
  AttitudeXkf xkf(XkfOptions{}, kUp, kStandardGravity);
  nlo.reset(h.R[0] * init_error, Vec3::Zero());
  xkf.reset(h.R[0] * init_error, Vec3::Zero());
  Errors e;
  double sn = 0, sx = 0;
  int cnt = 0;
  for (std::size_t k = 1; k < h.t.size(); ++k) {
    const double dt = 1e-3, t = h.t[k];
    const Vec3 omega = logSO3(h.R[k - 1].transpose() * h.R[k]) / dt + bias +
                       Vec3(n(rng), n(rng), n(rng)) * (3.5e-6 * std::sqrt(1000.0));
    const Vec3 a_w = disturbance * Vec3(0.3 * std::sin(2 * M_PI * 1.4 * t), 0.2 * std::cos(2 * M_PI * 1.4 * t),
                                        std::sin(2 * M_PI * 2.8 * t + 0.3));
    const Vec3 f_b = h.R[k].transpose() * (kUp * kStandardGravity + a_w) +
                     Vec3(n(rng), n(rng), n(rng)) * (1.2e-3 * std::sqrt(1000.0));
    nlo.update(omega, f_b, dt);
    xkf.update(omega, f_b, dt, nlo.rotation(), nlo.bias());
    e.finite = e.finite && xkf.rotation().allFinite() && xkf.covariance().allFinite();
    if (t > 30.0) {
      const double en = test::tiltError(nlo.rotation(), h.R[k]);
      const double ex = test::tiltError(xkf.rotation(), h.R[k]);
      sn += en * en;
      sx += ex * ex;
      ++cnt;
      if (t > duration - 30.0) e.xkf_tilt_max_late = std::max(e.xkf_tilt_max_late, ex);
    }
  }
  e.nlo_tilt_rms = std::sqrt(sn / cnt);
  e.xkf_tilt_rms = std::sqrt(sx / cnt);
  e.xkf_bias_error = xkf.bias() - bias;
  return e;
}

TEST(Xkf, FollowsTheNloFromALargeInitialError) {
  // 170 deg initial error, no acceleration disturbance: the XKF's own estimate converges as the
  // NLO does (its linearisation point), and ends more accurate than the NLO.
  const Errors e = run(expSO3(Vec3(0.3, 1.0, 0.1).normalized() * 170.0 * kDeg), 0.0, 120.0, 1);
  EXPECT_TRUE(e.finite);
  EXPECT_LT(e.xkf_tilt_max_late, 0.05 * kDeg);
  EXPECT_LT(e.xkf_bias_error.norm(), 0.01 * kDeg);
}

TEST(Xkf, FiltersAccelerationDisturbancesBetterThanTheNlo) {
  // A 1 m/s^2 periodic base acceleration corrupts the gravity direction by ~6 deg peak; the NLO
  // (bandwidth ~ k_p = 1 rad/s) passes part of it, the XKF averages it out.
  const Errors e = run(Mat3::Identity(), 1.0, 120.0, 2);
  EXPECT_TRUE(e.finite);
  EXPECT_LT(e.xkf_tilt_rms, 0.1 * kDeg);
  EXPECT_LT(e.xkf_tilt_rms, 0.5 * e.nlo_tilt_rms) << "NLO " << e.nlo_tilt_rms / kDeg << " deg";
}

TEST(Xkf, JacobiansMatchTheNonlinearModel) {
  // H: h(R_nlo Exp(d)) = R^T up ~ h(R_nlo) + S(R_nlo^T up) d. Phi: the error of the propagated
  // estimate against the propagated NLO, to first order in (dtheta, db).
  std::mt19937 rng(4);
  std::normal_distribution<double> n(0.0, 1.0);
  for (int i = 0; i < 20; ++i) {
    const Mat3 Rn = expSO3(Vec3(n(rng), n(rng), n(rng)));
    const Vec3 h0 = Rn.transpose() * kUp;
    const double eps = 1e-6;
    for (int k = 0; k < 3; ++k) {
      const Vec3 d = Vec3::Unit(k) * eps;
      const Vec3 num = ((Rn * expSO3(d)).transpose() * kUp - (Rn * expSO3(-d)).transpose() * kUp) / (2 * eps);
      EXPECT_LT((num - skew(h0).col(k)).norm(), 1e-8);
    }
    const Vec3 w(n(rng), n(rng), n(rng));
    const double dt = 0.01;
    const Mat3 A = expSO3(-w * dt);
    const Mat3 B = -rightJacobianSO3(w * dt) * dt;
    for (int k = 0; k < 6; ++k) {
      Eigen::Matrix<double, 6, 1> d0 = Eigen::Matrix<double, 6, 1>::Zero();
      d0[k] = eps;
      const auto prop = [&](const Eigen::Matrix<double, 6, 1>& d) {
        // estimate R = Rn Exp(dth), b = bn + db, both propagated with omega_m = w + bn.
        const Mat3 R1 = Rn * expSO3(d.head<3>()) * expSO3((w - d.tail<3>()) * dt);
        const Mat3 Rn1 = Rn * expSO3(w * dt);
        return Vec3(logSO3(Rn1.transpose() * R1));
      };
      const Vec3 num = (prop(d0) - prop(-d0)) / (2 * eps);
      const Vec3 ana = k < 3 ? Vec3(A.col(k)) : Vec3(B.col(k - 3));
      EXPECT_LT((num - ana).norm(), 1e-7) << "column " << k;
    }
  }
}

// The XKF's equations (xkf.hpp) written densely: Phi and H as 6 x 6 and 3 x 6 matrices, the gain
// by Cholesky, the twist projection as Pi P Pi. The reference for the blockwise implementation.
struct DenseXkf {
  XkfOptions o;
  Vec3 up = kUp;
  double g = kStandardGravity;
  Mat3 R = Mat3::Identity();
  Vec3 b = Vec3::Zero();
  Mat6 P = Mat6::Zero();
  double yaw_var = 0.0, residual_lp = 0.0;
  bool residual_init = false;
  int restarts = 0;  ///< start-up restarts from the NLO

  void project(const Vec3& h) {
    Mat6 Pi = Mat6::Identity();
    Pi.topLeftCorner<3, 3>() -= h * h.transpose();
    P = Pi * P * Pi;
  }
  void resetState(const Mat3& R0, const Vec3& b0) {
    R = R0;
    b = b0;
    P.setZero();
    P.topLeftCorner<3, 3>() = Mat3::Identity() * (o.initial_attitude_sigma * o.initial_attitude_sigma);
    yaw_var = o.initial_attitude_sigma * o.initial_attitude_sigma;
    project(R0.transpose() * up);
    P.bottomRightCorner<3, 3>() = Mat3::Identity() * (o.initial_bias_sigma * o.initial_bias_sigma);
  }
  void update(const Vec3& omega, const Vec3& f, double dt, const Mat3& R_nlo, const Vec3& b_nlo) {
    R = R * expSO3((omega - b) * dt);
    const Vec3 w_dt = (omega - b_nlo) * dt;
    Mat6 Phi = Mat6::Identity();
    Phi.topLeftCorner<3, 3>() = expSO3(-w_dt);
    Phi.topRightCorner<3, 3>() = -rightJacobianSO3(w_dt) * dt;
    Mat6 Q = Mat6::Zero();
    Q.topLeftCorner<3, 3>().diagonal().setConstant(o.gyro_noise_density * o.gyro_noise_density * dt);
    Q.bottomRightCorner<3, 3>().diagonal().setConstant(o.gyro_bias_rw_density * o.gyro_bias_rw_density * dt);
    P = Phi * P * Phi.transpose() + Q;
    yaw_var += o.gyro_noise_density * o.gyro_noise_density * dt;
    const double nf = f.norm();
    const Vec3 z = f / nf;
    const Vec3 h = R_nlo.transpose() * up;
    const double residual = std::atan2(z.cross(h).norm(), z.dot(h));
    if (!residual_init) {
      residual_lp = residual;
      residual_init = true;
    }
    residual_lp += (1.0 - std::exp(-dt / o.reset_time_constant_s)) * (residual - residual_lp);
    if (residual_lp > o.reset_tilt_residual) {
      resetState(R_nlo, b_nlo);
      ++restarts;
      return;
    }
    Vec6 delta;
    delta << logSO3(R_nlo.transpose() * R), b - b_nlo;
    Eigen::Matrix<double, 3, 6> H = Eigen::Matrix<double, 3, 6>::Zero();
    H.leftCols<3>() = skew(h);
    const double s_z = o.specific_force_noise_density / (g * std::sqrt(dt));
    const Mat3 S = H * P * H.transpose() + s_z * s_z * Mat3::Identity();
    const Eigen::Matrix<double, 6, 3> K = P * H.transpose() * Eigen::LLT<Mat3>(S).solve(Mat3::Identity());
    delta += K * (z - h - H * delta);
    delta.head<3>() -= h * h.dot(delta.head<3>());
    const Mat6 KHP = K * H * P;
    project(h);
    P -= KHP;
    P = 0.5 * (P + P.transpose());
    R = R_nlo * expSO3(delta.head<3>());
    b = b_nlo + delta.tail<3>();
  }
};

TEST(Xkf, BlockwiseUpdateEqualsTheDenseEquations) {
  // 20 s of noisy rotation from a 40 degree initial error (the start-up restarts included), the
  // XKF and the dense reference on the same NLO: equal to rounding at every step.
  const test::RotationHistory hist = test::integrateRotation(rate, Mat3::Identity(), 1000.0, 20.0);
  std::mt19937 rng(21);
  std::normal_distribution<double> n(0.0, 1.0);
  const Vec3 bias = Vec3(0.3, -0.2, 0.4) * kDeg;
  const Mat3 R0 = hist.R[0] * expSO3(Vec3(0.5, -0.4, 0.3));
  AttitudeObserver nlo(NloOptions{}, kUp);
  AttitudeXkf xkf(XkfOptions{}, kUp, kStandardGravity);
  DenseXkf ref;
  nlo.reset(R0, Vec3::Zero());
  xkf.reset(R0, Vec3::Zero());
  ref.resetState(R0, Vec3::Zero());
  double worst_R = 0.0, worst_b = 0.0, worst_P = 0.0;
  for (std::size_t k = 1; k < hist.t.size(); ++k) {
    const double dt = 1e-3, t = hist.t[k];
    const Vec3 omega = logSO3(hist.R[k - 1].transpose() * hist.R[k]) / dt + bias +
                       Vec3(n(rng), n(rng), n(rng)) * (3.5e-6 * std::sqrt(1000.0));
    const Vec3 a_w = Vec3(0.3 * std::sin(2 * M_PI * 1.4 * t), 0.2 * std::cos(2 * M_PI * 1.4 * t),
                          std::sin(2 * M_PI * 2.8 * t + 0.3));
    const Vec3 f_b = hist.R[k].transpose() * (kUp * kStandardGravity + a_w) +
                     Vec3(n(rng), n(rng), n(rng)) * (1.2e-3 * std::sqrt(1000.0));
    nlo.update(omega, f_b, dt);
    xkf.update(omega, f_b, dt, nlo.rotation(), nlo.bias());
    ref.update(omega, f_b, dt, nlo.rotation(), nlo.bias());
    worst_R = std::max(worst_R, (xkf.rotation() - ref.R).norm());
    worst_b = std::max(worst_b, (xkf.bias() - ref.b).norm() / ref.b.norm());
    worst_P = std::max(worst_P, (xkf.covariance() - ref.P).norm() / ref.P.norm());
  }
  EXPECT_GT(ref.restarts, 100);  // the start-up path was exercised
  EXPECT_LE(worst_R, 1e-12);
  EXPECT_LE(worst_b, 1e-12);
  EXPECT_LE(worst_P, 1e-12);
  std::printf("XKF blockwise vs dense over 20 s: |dR| %.2e, |db|/|b| %.2e, |dP|/|P| %.2e\n", worst_R, worst_b,
              worst_P);
}

TEST(Xkf, YawCovarianceGrowsRollPitchStaysBounded) {
  AttitudeXkf xkf(XkfOptions{}, kUp, kStandardGravity);
  xkf.reset(Mat3::Identity(), Vec3::Zero());
  for (int k = 0; k < 20000; ++k)
    xkf.update(Vec3::Zero(), Vec3(0, 0, kStandardGravity), 1e-3, Mat3::Identity(), Vec3::Zero());
  const auto& P = xkf.covariance();
  const Mat3 Pth = xkf.attitudeCovariance();
  EXPECT_LT(Pth(0, 0), 1e-5);
  EXPECT_LT(Pth(1, 1), 1e-5);
  EXPECT_GT(Pth(2, 2), 0.25);  // initial 0.25 rad^2 plus the gyro random walk, never observed
  EXPECT_LT(P(2, 2), 1e-12);   // the filter's own state carries no yaw
  EXPECT_LT(P(3, 3), P(5, 5));  // horizontal bias observed through the tilt, vertical not
}

TEST(Xkf, GateRejectsAndCounts) {
  XkfOptions o;
  o.specific_force_gate = 2.0;
  AttitudeXkf xkf(o, kUp, kStandardGravity);
  xkf.reset(Mat3::Identity(), Vec3::Zero());
  EXPECT_FALSE(xkf.update(Vec3::Zero(), Vec3(0, 0, 13.0), 1e-3, Mat3::Identity(), Vec3::Zero()));
  EXPECT_TRUE(xkf.update(Vec3::Zero(), Vec3(0, 0, 10.0), 1e-3, Mat3::Identity(), Vec3::Zero()));
  EXPECT_EQ(xkf.rejected(), 1);
  o.gyro_noise_density = -1.0;
  EXPECT_THROW(AttitudeXkf(o, kUp, kStandardGravity), InputError);
}

}  // namespace
}  // namespace proprio::filter
