#include "proprio/core/so3.hpp"

#include <Eigen/SVD>
#include <algorithm>
#include <cmath>

namespace proprio {

namespace {
constexpr double kSmallAngle = 1e-8;
constexpr double kPi = 3.14159265358979323846;
constexpr int kPolarMaxIterations = 30;
// Stop once a Newton step moves X by less than this (Frobenius); the returned X is then within
// ~tolerance^2 (i.e. rounding) of the polar factor.
constexpr double kPolarStepTolerance = 1e-9;
}  // namespace

Mat3 skew(const Vec3& v) {
  Mat3 S;
  S << 0.0, -v.z(), v.y(),  //
      v.z(), 0.0, -v.x(),   //
      -v.y(), v.x(), 0.0;
  return S;
}

Vec3 vex(const Mat3& X) {
  return 0.5 * Vec3(X(2, 1) - X(1, 2), X(0, 2) - X(2, 0), X(1, 0) - X(0, 1));
}

Mat3 expSO3(const Vec3& phi) {
  const double theta2 = phi.squaredNorm();
  const double theta = std::sqrt(theta2);
  const Mat3 S = skew(phi);
  double a = 0.0;
  double b = 0.0;
  if (theta < kSmallAngle) {
    a = 1.0 - theta2 / 6.0;
    b = 0.5 - theta2 / 24.0;
  } else {
    const double s_half = std::sin(0.5 * theta);
    a = std::sin(theta) / theta;
    b = 2.0 * s_half * s_half / theta2;  // (1 - cos θ)/θ² without the cancellation
  }
  return Mat3::Identity() + a * S + b * S * S;
}

Vec3 logSO3(const Mat3& R) {
  // The angle from atan2(sin, cos), with sin θ = |vex(R)| and cos θ from the trace: acos of the
  // trace alone loses half the digits near 0 and near π, and dividing by sin(acos(..)) there
  // amplified that error to ~1e-5 rad at θ = π - 5e-6.
  const Vec3 w = vex(R);  // = sin(θ) * axis
  const double sin_theta = w.norm();
  const double cos_theta = 0.5 * (R.trace() - 1.0);
  const double theta = std::atan2(sin_theta, cos_theta);
  if (theta < kSmallAngle) {
    // R ≈ I + S(phi) + S(phi)^2/2: the skew part gives phi to second order.
    return w;
  }
  if (cos_theta >= 0.0) return (theta / sin_theta) * w;
  // θ in (π/2, π]: the skew part is small and loses relative accuracy; take the axis from the
  // symmetric part, P(R) = cos θ I + (1 - cos θ) a a^T, which is well conditioned here, and its
  // sign from the skew part (either sign is right at θ = π).
  const Mat3 aaT = (symmetricPart(R) - cos_theta * Mat3::Identity()) / (1.0 - cos_theta);
  int k = 0;
  aaT.diagonal().maxCoeff(&k);
  Vec3 axis = aaT.col(k) / std::sqrt(std::max(aaT(k, k), 1e-300));
  axis.normalize();
  if (axis.dot(w) < 0.0) axis = -axis;
  return theta * axis;
}

Mat3 rightJacobianSO3(const Vec3& phi) {
  const double theta2 = phi.squaredNorm();
  const double theta = std::sqrt(theta2);
  const Mat3 S = skew(phi);
  if (theta < 1e-5) {
    return Mat3::Identity() - 0.5 * S + (1.0 / 6.0) * S * S;
  }
  // 1 - cos θ as 2 sin²(θ/2): the plain difference cancels and, multiplied by S(phi) (size θ),
  // gave an error of ~1e-16/θ (1e-11 at θ = 1e-5).
  const double s_half = std::sin(0.5 * theta);
  return Mat3::Identity() - (2.0 * s_half * s_half / theta2) * S +
         ((theta - std::sin(theta)) / (theta2 * theta)) * S * S;
}

Mat3 rightJacobianInverseSO3(const Vec3& phi) {
  const double theta2 = phi.squaredNorm();
  const double theta = std::sqrt(theta2);
  const Mat3 S = skew(phi);
  if (theta < 1e-5) {
    return Mat3::Identity() + 0.5 * S + (1.0 / 12.0) * S * S;
  }
  // (1 + cos θ)/sin θ written as cot(θ/2): the plain form cancels near θ = π (error ~1e-16/(π - θ)).
  const double c = 1.0 / theta2 - std::cos(0.5 * theta) / (2.0 * theta * std::sin(0.5 * theta));
  return Mat3::Identity() + 0.5 * S + c * S * S;
}

Mat3 leftJacobianSO3(const Vec3& phi) { return rightJacobianSO3(-phi); }

Mat3 saturate(const Mat3& X) { return X.cwiseMax(-1.0).cwiseMin(1.0); }

Mat3 symmetricPart(const Mat3& X) { return 0.5 * (X + X.transpose()); }

Mat3 projectToSO3Svd(const Mat3& M) {
  Eigen::JacobiSVD<Mat3> svd(M, Eigen::ComputeFullU | Eigen::ComputeFullV);
  Mat3 D = Mat3::Identity();
  D(2, 2) = (svd.matrixU() * svd.matrixV().transpose()).determinant() < 0.0 ? -1.0 : 1.0;
  return svd.matrixU() * D * svd.matrixV().transpose();
}

Mat3 projectToSO3(const Mat3& M) {
  // Newton's iteration for the orthogonal polar factor U of M = U H (Higham 1986):
  //   X_0 = M,  X_{k+1} = (g_k X_k + X_k^-T / g_k) / 2,
  // with the Frobenius scaling g_k = (|X_k^-1|_F / |X_k|_F)^(1/2) while X_k is far from
  // orthogonal. For det M > 0, U is the closest rotation (the SVD's U V^T). Convergence is
  // quadratic: once a step changes X by d, X_{k+1} is within ~d^2 of U. X^-T has the columns
  // (x1 x x2, x2 x x0, x0 x x1) / det X.
  Mat3 X = M;
  bool scale = true;
  for (int k = 0; k < kPolarMaxIterations; ++k) {
    const Vec3 x0 = X.col(0);
    const Vec3 x1 = X.col(1);
    const Vec3 x2 = X.col(2);
    const Vec3 c0 = x1.cross(x2);
    const double det = x0.dot(c0);
    if (!(det > 0.0) || !std::isfinite(det)) break;  // det <= 0 or NaN: the SVD decides
    Mat3 Xit;
    Xit.col(0) = c0 / det;
    Xit.col(1) = x2.cross(x0) / det;
    Xit.col(2) = x0.cross(x1) / det;
    Mat3 Xn;
    if (scale) {
      const double g = std::sqrt(std::sqrt(Xit.squaredNorm() / X.squaredNorm()));
      Xn = 0.5 * (g * X + Xit / g);
    } else {
      Xn = 0.5 * (X + Xit);
    }
    const double d2 = (Xn - X).squaredNorm();
    X = Xn;
    if (d2 < 1e-4) scale = false;
    if (d2 < kPolarStepTolerance * kPolarStepTolerance) return X;
  }
  return projectToSO3Svd(M);
}

Mat3 rotationFromQuaternion(const Quat& q) { return q.normalized().toRotationMatrix(); }

Quat quaternionFromRotation(const Mat3& R) {
  Quat q(R);
  q.normalize();
  if (q.w() < 0.0) q.coeffs() = -q.coeffs();
  return q;
}

Vec3 rollPitchYawFromRotation(const Mat3& R) {
  const double pitch = std::asin(std::clamp(-R(2, 0), -1.0, 1.0));
  const double roll = std::atan2(R(2, 1), R(2, 2));
  const double yaw = std::atan2(R(1, 0), R(0, 0));
  return {roll, pitch, yaw};
}

Mat3 rotationFromRollPitchYaw(double roll, double pitch, double yaw) {
  return (Eigen::AngleAxisd(yaw, Vec3::UnitZ()) * Eigen::AngleAxisd(pitch, Vec3::UnitY()) *
          Eigen::AngleAxisd(roll, Vec3::UnitX()))
      .toRotationMatrix();
}

double yawFromRotation(const Mat3& R) { return std::atan2(R(1, 0), R(0, 0)); }

Vec3 orthogonalUnit(const Vec3& v, const Vec3& hint) {
  Vec3 w = hint - v * v.dot(hint);
  if (w.norm() < 1e-6) {
    const Vec3 alt = std::abs(v.x()) < 0.9 ? Vec3::UnitX() : Vec3::UnitY();
    w = alt - v * v.dot(alt);
  }
  return w.normalized();
}

Mat3 minimalRotationBetween(const Vec3& u, const Vec3& v, const Vec3& hint) {
  const Vec3 axis = u.cross(v);
  const double c = u.dot(v);
  if (c > 0.0) {
    // Rodrigues about k = u x v with sin = |k| and 1 - cos = 1 - c: Q = I + S(k) + S(k)^2 (1 - c)/|k|^2,
    // and (1 - c)/|k|^2 = 1/(1 + c) for unit u, v (no cancellation for c > 0, no trigonometry).
    const Mat3 K = skew(axis);
    return Mat3::Identity() + K + (1.0 / (1.0 + c)) * (K * K);
  }
  const double s = axis.norm();
  if (s > 1e-12) return expSO3(axis * (std::atan2(s, c) / s));
  return expSO3(orthogonalUnit(v, hint) * kPi);
}

double rotationAngleBetween(const Mat3& Ra, const Mat3& Rb) {
  return logSO3(Ra.transpose() * Rb).norm();
}

}  // namespace proprio
