// SO(3) and IMU property tests on random samples (fixed seed), including angles near 0 and near pi.
#include <gtest/gtest.h>

#include <cmath>
#include <random>
#include <vector>

#include "proprio/core/imu.hpp"
#include "proprio/core/so3.hpp"

namespace proprio {
namespace {

constexpr double kPi = 3.14159265358979323846;

Vec3 randomUnit(std::mt19937& rng) {
  std::normal_distribution<double> n(0.0, 1.0);
  Vec3 v(n(rng), n(rng), n(rng));
  return v.normalized();
}

/// 400 rotation vectors with |phi| in [0, pi]: 100 uniform in angle, 100 below 1e-4 rad (some
/// below the 1e-8 Taylor switch), 100 within 1e-3 of pi (some within 1e-9), 100 at moderate angles.
std::vector<Vec3> samplePhis() {
  std::mt19937 rng(12345);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  std::vector<Vec3> out;
  for (int i = 0; i < 100; ++i) out.push_back(kPi * u(rng) * randomUnit(rng));
  for (int i = 0; i < 100; ++i) out.push_back(std::pow(10.0, -12.0 + 8.0 * u(rng)) * randomUnit(rng));
  for (int i = 0; i < 100; ++i) out.push_back((kPi - std::pow(10.0, -12.0 + 9.0 * u(rng))) * randomUnit(rng));
  for (int i = 0; i < 100; ++i) out.push_back((0.1 + 2.0 * u(rng)) * randomUnit(rng));
  out.push_back(Vec3::Zero());
  out.push_back(kPi * Vec3::UnitX());
  out.push_back(kPi * Vec3(0.0, -1.0, 1.0).normalized());
  return out;
}

bool isRotation(const Mat3& R, double tol) {
  return (R.transpose() * R - Mat3::Identity()).norm() < tol && std::abs(R.determinant() - 1.0) < tol;
}

TEST(So3, SkewAndVex) {
  std::mt19937 rng(1);
  std::normal_distribution<double> n(0.0, 2.0);
  for (int k = 0; k < 300; ++k) {
    const Vec3 v(n(rng), n(rng), n(rng));
    const Vec3 w(n(rng), n(rng), n(rng));
    const Mat3 S = skew(v);
    EXPECT_LT((S * w - v.cross(w)).norm(), 1e-14 * (1.0 + v.norm() * w.norm()));
    EXPECT_LT((S + S.transpose()).norm(), 1e-300);
    EXPECT_LT((vex(S) - v).norm(), 1e-15 * (1.0 + v.norm()));
    // vex of a general matrix is vex of its skew part.
    Mat3 X = Mat3::Random();
    X += skew(v);
    EXPECT_LT((vex(X) - vex(0.5 * (X - X.transpose()))).norm(), 1e-15 * (1.0 + X.norm()));
  }
}

TEST(So3, ExpIsRotationWithRodriguesProperties) {
  for (const Vec3& phi : samplePhis()) {
    const Mat3 R = expSO3(phi);
    ASSERT_TRUE(isRotation(R, 1e-14)) << phi.transpose();
    // The axis is fixed by the rotation; the angle is |phi|.
    EXPECT_LT((R * phi - phi).norm(), 1e-15 * (1.0 + phi.norm()));
    EXPECT_NEAR(R.trace(), 1.0 + 2.0 * std::cos(phi.norm()), 1e-14);
    // Exp(-phi) = Exp(phi)^T
    EXPECT_LT((expSO3(-phi) - R.transpose()).norm(), 1e-15);
  }
  // Against Eigen's angle-axis on a generic sample.
  const Vec3 phi(0.3, -1.1, 0.7);
  EXPECT_LT((expSO3(phi) - Eigen::AngleAxisd(phi.norm(), phi.normalized()).toRotationMatrix()).norm(), 1e-15);
}

TEST(So3, LogOfExpReturnsPhi) {
  double worst = 0.0;
  for (const Vec3& phi : samplePhis()) {
    const Vec3 back = logSO3(expSO3(phi));
    EXPECT_LE(back.norm(), kPi + 1e-15);
    double err = (back - phi).norm();
    // At exactly |phi| = pi, phi and -phi are the same rotation: both are valid logarithms.
    if (kPi - phi.norm() < 1e-9) err = std::min(err, (back + phi).norm());
    worst = std::max(worst, err);
    EXPECT_LT(err, 1e-9) << "phi = " << phi.transpose() << " |phi| = " << phi.norm() << " log = " << back.transpose();
  }
  RecordProperty("worst_log_exp_error", ::testing::PrintToString(worst));
}

TEST(So3, ExpOfLogReturnsR) {
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  double worst = 0.0;
  for (const Vec3& phi : samplePhis()) {
    // A rotation that did not come from expSO3: Eigen's quaternion route.
    const Quat q(Eigen::AngleAxisd(phi.norm(), phi.norm() > 0 ? Vec3(phi.normalized()) : Vec3::UnitZ()));
    const Mat3 R = q.toRotationMatrix();
    const Mat3 back = expSO3(logSO3(R));
    worst = std::max(worst, (back - R).norm());
    EXPECT_LT((back - R).norm(), 1e-13) << "phi = " << phi.transpose() << " |phi| = " << phi.norm();
  }
  for (int k = 0; k < 200; ++k) {
    const Mat3 R = projectToSO3(Mat3::Random());
    EXPECT_LT((expSO3(logSO3(R)) - R).norm(), 1e-13);
  }
  RecordProperty("worst_exp_log_error", ::testing::PrintToString(worst));
}

// Central difference of a vector function of a 3-vector: column i = (f(x + h e_i) - f(x - h e_i)) / 2h.
template <typename F>
Mat3 centralDiff(F f, double h) {
  Mat3 J;
  for (int i = 0; i < 3; ++i) {
    const Vec3 e = h * Vec3::Unit(i);
    J.col(i) = (f(e) - f(-e)) / (2.0 * h);
  }
  return J;
}

TEST(So3, RightJacobianMatchesCentralDifferences) {
  // Exp(phi + d) = Exp(phi) Exp(Jr d): d/dd Log(Exp(phi)^T Exp(phi + d)) at d = 0 is Jr(phi).
  const double h = 1e-6;
  for (const Vec3& phi : samplePhis()) {
    if (phi.norm() > kPi - 1e-3) continue;  // the probe Log(Exp(phi)^T Exp(phi+d)) is fine, but keep |phi + d| < pi
    const Mat3 R = expSO3(phi);
    const Mat3 Jnum = centralDiff([&](const Vec3& d) { return logSO3(R.transpose() * expSO3(phi + d)); }, h);
    EXPECT_LT((Jnum - rightJacobianSO3(phi)).norm(), 1e-8) << phi.transpose();
  }
}

TEST(So3, RightJacobianInverseMatchesCentralDifferences) {
  // Log(Exp(phi) Exp(d)) = phi + Jr^-1(phi) d.
  const double h = 1e-6;
  for (const Vec3& phi : samplePhis()) {
    if (phi.norm() > kPi - 1e-3) continue;  // Log wraps at pi: the difference quotient would jump
    const Mat3 R = expSO3(phi);
    const Mat3 Jnum = centralDiff([&](const Vec3& d) { return logSO3(R * expSO3(d)); }, h);
    EXPECT_LT((Jnum - rightJacobianInverseSO3(phi)).norm(), 1e-7 * (1.0 + rightJacobianInverseSO3(phi).norm()))
        << phi.transpose();
  }
}

TEST(So3, RightJacobianTimesInverseIsIdentity) {
  for (const Vec3& phi : samplePhis()) {
    const Mat3 Jr = rightJacobianSO3(phi);
    const Mat3 Jri = rightJacobianInverseSO3(phi);
    EXPECT_LT((Jr * Jri - Mat3::Identity()).norm(), 1e-12) << phi.transpose();
    EXPECT_LT((Jri * Jr - Mat3::Identity()).norm(), 1e-12) << phi.transpose();
    // Jl(phi) = Jr(-phi) = R Jr(phi).
    EXPECT_LT((leftJacobianSO3(phi) - expSO3(phi) * Jr).norm(), 1e-14) << phi.transpose();
  }
}

TEST(So3, SaturateAndSymmetricPart) {
  Mat3 X;
  X << 0.5, -2.0, 1.0, 3.0, -1.0, -0.999, 1e9, -1e-3, -7.0;
  Mat3 expect;
  expect << 0.5, -1.0, 1.0, 1.0, -1.0, -0.999, 1.0, -1e-3, -1.0;
  EXPECT_EQ(saturate(X), expect);
  std::mt19937 rng(3);
  std::normal_distribution<double> n(0.0, 1.5);
  for (int k = 0; k < 300; ++k) {
    Mat3 M;
    for (int i = 0; i < 9; ++i) M(i) = n(rng);
    const Mat3 S = saturate(M);
    for (int i = 0; i < 9; ++i) {
      EXPECT_LE(std::abs(S(i)), 1.0);
      const double expect_i = std::abs(M(i)) <= 1.0 ? M(i) : (M(i) > 0 ? 1.0 : -1.0);
      EXPECT_EQ(S(i), expect_i);
    }
    const Mat3 P = symmetricPart(M);
    EXPECT_EQ(P, P.transpose());
    EXPECT_LT((P + 0.5 * (M - M.transpose()) - M).norm(), 1e-15 * M.norm());
    EXPECT_LT((symmetricPart(skew(Vec3(n(rng), n(rng), n(rng))))).norm(), 1e-300);
  }
}

TEST(So3, ProjectToSO3) {
  std::mt19937 rng(11);
  std::normal_distribution<double> n(0.0, 1.0);
  for (const Vec3& phi : samplePhis()) {
    const Mat3 R = expSO3(phi);
    // A rotation projects to itself.
    EXPECT_LT((projectToSO3(R) - R).norm(), 1e-14);
    // A small perturbation projects back to a rotation near R, closer than the perturbed matrix.
    Mat3 E;
    for (int i = 0; i < 9; ++i) E(i) = 1e-3 * n(rng);
    const Mat3 P = projectToSO3(R + E);
    EXPECT_TRUE(isRotation(P, 1e-13));
    EXPECT_LT((P - R).norm(), E.norm());
    // The symmetric part of the perturbation is removed to first order: P ≈ R Exp(vex-part).
    const Mat3 A = R.transpose() * E;
    EXPECT_LT((P - R * expSO3(vex(A))).norm(), 10.0 * E.squaredNorm());
  }
  // A reflection (det = -1) is mapped to a proper rotation.
  Mat3 F = Mat3::Identity();
  F(2, 2) = -1.0;
  EXPECT_TRUE(isRotation(projectToSO3(F * expSO3(Vec3(0.1, 0.2, 0.3))), 1e-13));
}

TEST(So3, QuaternionRoundTrip) {
  for (const Vec3& phi : samplePhis()) {
    const Mat3 R = expSO3(phi);
    const Quat q = quaternionFromRotation(R);
    EXPECT_GE(q.w(), 0.0);
    EXPECT_NEAR(q.norm(), 1.0, 1e-15);
    EXPECT_LT((rotationFromQuaternion(q) - R).norm(), 1e-14);
    // Hamilton: q = (cos(θ/2), sin(θ/2) axis), up to the sign fixed by w >= 0.
    const double th = phi.norm();
    if (th > 1e-6 && th < kPi - 1e-6) {  // w > 0 for sure
      EXPECT_NEAR(q.w(), std::cos(th / 2.0), 1e-14);
      EXPECT_LT((q.vec() - std::sin(th / 2.0) * phi / th).norm(), 1e-14);
    }
    // An unnormalised quaternion is normalised first.
    Quat q2 = q;
    q2.coeffs() *= 3.7;
    EXPECT_LT((rotationFromQuaternion(q2) - R).norm(), 1e-14);
  }
}

TEST(So3, RollPitchYawRoundTrip) {
  std::mt19937 rng(5);
  std::uniform_real_distribution<double> ang(-kPi + 1e-9, kPi);
  std::uniform_real_distribution<double> pit(-kPi / 2 + 1e-3, kPi / 2 - 1e-3);
  for (int k = 0; k < 400; ++k) {
    const double roll = ang(rng), pitch = pit(rng), yaw = ang(rng);
    const Mat3 R = rotationFromRollPitchYaw(roll, pitch, yaw);
    const Mat3 expect = expSO3(yaw * Vec3::UnitZ()) * expSO3(pitch * Vec3::UnitY()) * expSO3(roll * Vec3::UnitX());
    EXPECT_LT((R - expect).norm(), 1e-14);
    const Vec3 rpy = rollPitchYawFromRotation(R);
    EXPECT_NEAR(rpy.x(), roll, 1e-11);
    EXPECT_NEAR(rpy.y(), pitch, 1e-11);
    EXPECT_NEAR(rpy.z(), yaw, 1e-11);
    EXPECT_NEAR(yawFromRotation(R), yaw, 1e-11);
    const Mat3 R2 = rotationFromRollPitchYaw(rpy.x(), rpy.y(), rpy.z());
    EXPECT_NEAR(rotationAngleBetween(R, R2), 0.0, 1e-12);
  }
}

TEST(So3, RotationAngleBetween) {
  std::mt19937 rng(9);
  for (const Vec3& phi : samplePhis()) {
    const Mat3 Ra = projectToSO3(Mat3::Random());
    EXPECT_NEAR(rotationAngleBetween(Ra, Ra * expSO3(phi)), phi.norm(), 1e-9);
  }
}

// ----------------------------------------------------------------------------------------------
// IMU
// ----------------------------------------------------------------------------------------------
TEST(Imu, StrapdownIsExactForConstantInputs) {
  // With omega_b and f_b constant, R(t) = R0 Exp(omega t) and the world acceleration is
  // a(t) = g + R0 Exp(omega t) f. Closed form, for omega = w u (|u| = 1), S = S(u):
  //   int_0^t Exp(omega s) ds  = t I + (1 - cos wt)/w S + (t - sin(wt)/w) S^2,
  //   int_0^t int_0^s Exp(omega r) dr ds = t^2/2 I + (t/w - sin(wt)/w^2) S + (t^2/2 - (1 - cos wt)/w^2) S^2.
  // With omega = 0 one step is exact for any dt. With omega != 0 the rotation is exact for any
  // step, while v and p (the step holds R f constant over dt, Forster eq. 20) converge to the
  // closed form with an error of first order in dt.
  std::mt19937 rng(21);
  std::normal_distribution<double> n(0.0, 1.0);
  const Vec3 g_w(0.0, 0.0, -kStandardGravity);
  for (int trial = 0; trial < 20; ++trial) {
    NavState x0;
    x0.R_w_b = expSO3(Vec3(n(rng), n(rng), n(rng)));
    x0.p_w_b = Vec3(n(rng), n(rng), n(rng));
    x0.v_w_b = Vec3(n(rng), n(rng), n(rng));
    const Vec3 f_b(n(rng), n(rng), 9.0 + n(rng));
    const double T = 0.7;

    // omega = 0: one step of any length is exact.
    {
      const NavState y = integrateStrapdown(x0, Vec3::Zero(), f_b, T, g_w);
      const Vec3 a = g_w + x0.R_w_b * f_b;
      EXPECT_LT((y.v_w_b - (x0.v_w_b + a * T)).norm(), 1e-13);
      EXPECT_LT((y.p_w_b - (x0.p_w_b + x0.v_w_b * T + 0.5 * a * T * T)).norm(), 1e-13);
      EXPECT_LT((y.R_w_b - x0.R_w_b).norm(), 1e-15);
    }

    const Vec3 omega = 1.3 * Vec3(n(rng), n(rng), n(rng));
    const double w = omega.norm();
    const Mat3 S = skew(omega / w);
    const Mat3 I1 = T * Mat3::Identity() + (1 - std::cos(w * T)) / w * S + (T - std::sin(w * T) / w) * S * S;
    const Mat3 I2 = 0.5 * T * T * Mat3::Identity() + (T / w - std::sin(w * T) / (w * w)) * S +
                    (0.5 * T * T - (1 - std::cos(w * T)) / (w * w)) * S * S;
    const Vec3 v_exact = x0.v_w_b + g_w * T + x0.R_w_b * I1 * f_b;
    const Vec3 p_exact = x0.p_w_b + x0.v_w_b * T + 0.5 * g_w * T * T + x0.R_w_b * I2 * f_b;
    const Mat3 R_exact = x0.R_w_b * expSO3(omega * T);

    double err_prev = 0.0;
    for (int steps : {1000, 2000}) {
      NavState x = x0;
      for (int k = 0; k < steps; ++k) x = integrateStrapdown(x, omega, f_b, T / steps, g_w);
      EXPECT_LT((x.R_w_b - R_exact).norm(), 1e-12);
      const double err = (x.v_w_b - v_exact).norm() + (x.p_w_b - p_exact).norm();
      // First-order hold of R f: the error is O(dt) per unit time; bounded by |f| w T dt.
      EXPECT_LT(err, f_b.norm() * w * T * (T / steps)) << "steps " << steps;
      if (err_prev > 0.0) {
        EXPECT_NEAR(err_prev / err, 2.0, 0.1);  // halves with dt
      }
      err_prev = err;
    }
  }
}

TEST(Imu, IdealReadingAndItsInverse) {
  std::mt19937 rng(23);
  std::normal_distribution<double> n(0.0, 1.0);
  const Vec3 g_w(0.0, 0.0, -kStandardGravity);
  for (int k = 0; k < 200; ++k) {
    ImuExtrinsics mount;
    mount.R_b_imu = expSO3(Vec3(n(rng), n(rng), n(rng)));
    mount.p_b_imu = 0.3 * Vec3(n(rng), n(rng), n(rng));
    const Mat3 R_w_b = expSO3(Vec3(n(rng), n(rng), n(rng)));
    const Vec3 omega(n(rng), n(rng), n(rng)), domega(n(rng), n(rng), n(rng)), a_w(n(rng), n(rng), n(rng));
    const ImuReading r = idealImuReading(mount, R_w_b, omega, domega, a_w, g_w);
    EXPECT_LT((baseAngularVelocity(mount, r.gyro) - omega).norm(), 1e-14);
    EXPECT_LT((baseSpecificForce(mount, r.acc, omega, domega) - R_w_b.transpose() * (a_w - g_w)).norm(), 1e-13);
    // The accelerometer reads the proper acceleration of the IMU point, obtained independently
    // by differentiating its world position p_w_imu(t) = p(t) + R(t) p twice (R(t) = R Exp(omega t + domega t^2/2)
    // has R^T dR/dt = S(omega) at t = 0).
    const double h = 1e-4;
    auto p_imu = [&](double t) {
      const Mat3 Rt = R_w_b * expSO3(omega * t + 0.5 * domega * t * t);
      return Vec3(0.5 * a_w * t * t + Rt * mount.p_b_imu);
    };
    const Vec3 a_imu = (p_imu(h) - 2.0 * p_imu(0.0) + p_imu(-h)) / (h * h);
    const Vec3 acc_expect = mount.R_b_imu.transpose() * R_w_b.transpose() * (a_imu - g_w);
    // R(t) = R Exp(phi(t)) has omega_b = Jr(phi) dphi/dt, whose derivative at t = 0 is
    // domega - (1/2) omega x omega = domega exactly.
    EXPECT_LT((r.acc - acc_expect).norm(), 1e-6 * (1.0 + acc_expect.norm()));
  }
}

TEST(Imu, AtRestReadsMinusGravity) {
  ImuExtrinsics mount;
  mount.R_b_imu = rotationFromRollPitchYaw(kPi, 0.0, kPi / 4);
  mount.p_b_imu = Vec3(0.316, 0.0, 0.089);
  const Vec3 g_w(0.0, 0.0, -kStandardGravity);
  const ImuReading r = idealImuReading(mount, Mat3::Identity(), Vec3::Zero(), Vec3::Zero(), Vec3::Zero(), g_w);
  // Upside down: the sensor's z axis points down, so it reads -9.80665 on z.
  EXPECT_NEAR(r.acc.z(), -kStandardGravity, 1e-12);
  EXPECT_NEAR(r.acc.head<2>().norm(), 0.0, 1e-12);
  EXPECT_EQ(r.gyro, Vec3::Zero());
}

}  // namespace
}  // namespace proprio
