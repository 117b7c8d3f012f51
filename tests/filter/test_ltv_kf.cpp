// LTV KF (eq. 9): exact discretisation and consistency (NEES) on a linear-Gaussian system whose
// noise matches the filter's model.
#include <gtest/gtest.h>

#include <Eigen/Cholesky>
#include <random>

#include "proprio/core/error.hpp"
#include "proprio/filter/ltv_kf.hpp"

namespace proprio::filter {
namespace {

using Vec6 = LtvKalmanFilter::Vec6;
using Mat6 = LtvKalmanFilter::Mat6;

// Chi-square quantile (Wilson-Hilferty), accurate to < 0.1 % for dof >= 30.
double chi2Quantile(double dof, double z) {
  const double a = 2.0 / (9.0 * dof);
  return dof * std::pow(1.0 - a + z * std::sqrt(a), 3);
}

TEST(LtvKf, DiscretisationIsExact) {
  // The process covariance equals the integral of F(s) G q G^T F(s)^T over the step (fine
  // Riemann sum), and the mean follows p + v dt + u dt^2/2.
  LtvKfOptions o;
  o.acc_noise_density = 0.3;
  LtvKalmanFilter kf(o);
  kf.reset(Vec3(1, 2, 3), Vec3(0.1, -0.2, 0.3));
  kf.setCovariance(Mat6::Zero());
  const double dt = 0.01;
  const Vec3 u(0.5, -1.0, 2.0);
  kf.predict(u, dt);
  EXPECT_LT((kf.position() - (Vec3(1, 2, 3) + Vec3(0.1, -0.2, 0.3) * dt + 0.5 * u * dt * dt)).norm(), 1e-15);
  EXPECT_LT((kf.velocity() - (Vec3(0.1, -0.2, 0.3) + u * dt)).norm(), 1e-15);
  Mat6 Q = Mat6::Zero();
  const int n = 20000;
  for (int i = 0; i < n; ++i) {
    const double s = (i + 0.5) * dt / n;  // time remaining until the end of the step
    Eigen::Matrix<double, 6, 3> FG;
    FG << Mat3::Identity() * s, Mat3::Identity();
    Q += FG * FG.transpose() * (0.09 * dt / n);
  }
  EXPECT_LT((kf.covariance() - Q).norm(), 1e-8 * Q.norm());
}

// Across a hole the KF holds: u = 0 and the velocity random walk in place of s_a.
TEST(LtvKf, HoldIsTheConstantVelocityModelWithTheWalk) {
  LtvKfOptions o;
  LtvKalmanFilter kf(o);
  kf.reset(Vec3(1, 2, 3), Vec3(0.1, -0.2, 0.3));
  const Mat6 P0 = kf.covariance();
  const double dt = 2.0, w = 0.5;
  kf.hold(dt, w);
  EXPECT_LT((kf.position() - (Vec3(1, 2, 3) + dt * Vec3(0.1, -0.2, 0.3))).norm(), 1e-12);
  EXPECT_LT((kf.velocity() - Vec3(0.1, -0.2, 0.3)).norm(), 1e-12);
  Mat6 F = Mat6::Identity();
  F.topRightCorner<3, 3>() = dt * Mat3::Identity();
  Mat6 Q = Mat6::Zero();
  Q.topLeftCorner<3, 3>() = w * w * dt * dt * dt / 3.0 * Mat3::Identity();
  Q.topRightCorner<3, 3>() = Q.bottomLeftCorner<3, 3>() = w * w * dt * dt / 2.0 * Mat3::Identity();
  Q.bottomRightCorner<3, 3>() = w * w * dt * Mat3::Identity();
  EXPECT_LT((kf.covariance() - (F * P0 * F.transpose() + Q)).cwiseAbs().maxCoeff(), 1e-12);
}

TEST(LtvKf, VelocityUpdateEqualsTheTextbookJosephForm) {
  // The blockwise update (closed-form S^-1, Joseph form written out for H = [0 I]) against the
  // dense textbook form: K = P H^T (H P H^T + R)^-1 by Cholesky, P = (I - K H) P (I - K H)^T +
  // K R K^T, on random covariances, measurements and noise.
  std::mt19937 rng(9);
  std::normal_distribution<double> n(0.0, 1.0);
  Eigen::Matrix<double, 3, 6> H = Eigen::Matrix<double, 3, 6>::Zero();
  H.rightCols<3>().setIdentity();
  for (int trial = 0; trial < 200; ++trial) {
    Mat6 G;
    for (int i = 0; i < 36; ++i) G.data()[i] = n(rng);
    const Mat6 P = 1e-3 * (G * G.transpose() + 0.1 * Mat6::Identity());
    Mat3 Gr;
    for (int i = 0; i < 9; ++i) Gr.data()[i] = n(rng);
    const Mat3 R = trial % 2 == 0 ? Mat3(9e-3 * Mat3::Identity()) : Mat3(1e-2 * (Gr * Gr.transpose() + 0.1 * Mat3::Identity()));
    const Vec6 x(n(rng), n(rng), n(rng), n(rng), n(rng), n(rng));
    const Vec3 z = x.tail<3>() + 0.1 * Vec3(n(rng), n(rng), n(rng));
    LtvKalmanFilter kf(LtvKfOptions{});
    kf.reset(x.head<3>(), x.tail<3>());
    kf.setCovariance(P);
    ASSERT_TRUE(kf.updateVelocity(z, R));
    const Mat3 S = H * P * H.transpose() + R;
    const Eigen::Matrix<double, 6, 3> K = P * H.transpose() * Eigen::LLT<Mat3>(S).solve(Mat3::Identity());
    const Vec3 nu = z - H * x;
    const Vec6 x_ref = x + K * nu;
    const Mat6 IKH = Mat6::Identity() - K * H;
    const Mat6 P_ref = IKH * P * IKH.transpose() + K * R * K.transpose();
    EXPECT_LE((kf.state() - x_ref).norm(), 1e-12 * x_ref.norm()) << trial;
    EXPECT_LE((kf.covariance() - P_ref).norm(), 1e-12 * P_ref.norm()) << trial;
    EXPECT_EQ(kf.covariance(), kf.covariance().transpose());
    EXPECT_NEAR(kf.lastNis(), nu.dot(Eigen::LLT<Mat3>(S).solve(nu)), 1e-12 * kf.lastNis());
  }
}

TEST(LtvKf, NeesIsInsideThe95PercentBounds) {
  // 60 Monte-Carlo runs of 2000 steps at 1 kHz with the filter's own noise model.
  LtvKfOptions o;
  const int runs = 60, steps = 2000;
  const double dt = 1e-3;
  std::mt19937 rng(2024);
  std::normal_distribution<double> n(0.0, 1.0);
  std::vector<double> nees(steps, 0.0);
  const double q = o.acc_noise_density * o.acc_noise_density;
  Mat6 Qd;
  Qd << Mat3::Identity() * q * dt * dt * dt / 3, Mat3::Identity() * q * dt * dt / 2, Mat3::Identity() * q * dt * dt / 2,
      Mat3::Identity() * q * dt;
  const Eigen::LLT<Mat6> Lq(Qd);
  double nis_sum = 0.0;
  long nis_n = 0;
  for (int r = 0; r < runs; ++r) {
    LtvKalmanFilter kf(o);
    const Mat3 Rz = kf.legOdometryCovariance(dt);
    Vec6 x;
    for (int i = 0; i < 3; ++i) {
      x[i] = o.initial_position_sigma * n(rng);
      x[3 + i] = o.initial_velocity_sigma * n(rng);
    }
    kf.reset(Vec3::Zero(), Vec3::Zero());
    for (int k = 0; k < steps; ++k) {
      const Vec3 u(std::sin(0.01 * k), 0.5, -std::cos(0.003 * k));
      Vec6 w;
      for (int i = 0; i < 6; ++i) w[i] = n(rng);
      x.head<3>() += dt * x.tail<3>() + 0.5 * dt * dt * u;
      x.tail<3>() += dt * u;
      x += Lq.matrixL() * w;
      kf.predict(u, dt);
      if (k % 3 != 2) {  // leave some steps without a measurement (n_s = 0)
        const Vec3 z = x.tail<3>() + Vec3(n(rng), n(rng), n(rng)) * std::sqrt(Rz(0, 0));
        ASSERT_TRUE(kf.updateVelocity(z, Rz));
        nis_sum += kf.lastNis();
        ++nis_n;
      }
      const Vec6 e = x - kf.state();
      nees[static_cast<std::size_t>(k)] += e.dot(kf.covariance().ldlt().solve(e));
    }
  }
  const double lo = chi2Quantile(6.0 * runs, -1.959964) / runs;
  const double hi = chi2Quantile(6.0 * runs, 1.959964) / runs;
  int outside = 0;
  double mean = 0.0;
  for (double v : nees) {
    const double avg = v / runs;
    mean += avg / steps;
    if (avg < lo || avg > hi) ++outside;
  }
  EXPECT_GT(mean, lo);
  EXPECT_LT(mean, hi);
  EXPECT_NEAR(mean, 6.0, 0.3);
  // ~5 % of the steps fall outside a 95 % band by chance; allow up to 10 %.
  EXPECT_LT(outside, steps / 10) << "bounds [" << lo << ", " << hi << "]";
  EXPECT_NEAR(nis_sum / static_cast<double>(nis_n), 3.0, 0.1);
}

TEST(LtvKf, GateRejectsOutliers) {
  LtvKfOptions o;
  o.legodom_gate_chi2 = 16.0;
  LtvKalmanFilter kf(o);
  kf.predict(Vec3::Zero(), 1e-3);
  const Mat3 R = kf.legOdometryCovariance(1e-3);
  EXPECT_FALSE(kf.updateVelocity(Vec3(10.0, 0, 0), R));
  EXPECT_EQ(kf.rejected(), 1);
  EXPECT_TRUE(kf.velocity().isZero());
  EXPECT_TRUE(kf.updateVelocity(Vec3(0.05, 0, 0), R));
  o.acc_noise_density = 0.0;
  EXPECT_THROW(LtvKalmanFilter{o}, InputError);
}

}  // namespace
}  // namespace proprio::filter
