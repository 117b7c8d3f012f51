// XKF (eq. 6) linearised about the NLO: kinematic rotations with exact and with noisy sensors.
#include <gtest/gtest.h>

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
