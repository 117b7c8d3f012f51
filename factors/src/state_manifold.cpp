#include "proprio/factors/state_manifold.hpp"

#include <Eigen/Geometry>
#include <algorithm>

namespace proprio::factors {

namespace {
Eigen::Quaterniond quatOf(const double* block) {
  Eigen::Quaterniond q(block[3], block[0], block[1], block[2]);
  q.normalize();
  return q;
}
void storeQuat(Eigen::Quaterniond q, double* block) {
  q.normalize();
  if (q.w() < 0.0) q.coeffs() = -q.coeffs();
  block[0] = q.x();
  block[1] = q.y();
  block[2] = q.z();
  block[3] = q.w();
}
}  // namespace

void packState(const NavBiasState& s, double* block) {
  storeQuat(Eigen::Quaterniond(projectToSO3(s.R_w_b)), block);
  Eigen::Map<Vec3>(block + kP) = s.p_w_b;
  Eigen::Map<Vec3>(block + kV) = s.v_w_b;
  Eigen::Map<Vec3>(block + kBg) = s.b_g;
  Eigen::Map<Vec3>(block + kBa) = s.b_a;
}

NavBiasState unpackState(const double* block) {
  NavBiasState s;
  s.R_w_b = rotationOfBlock(block);
  s.p_w_b = Eigen::Map<const Vec3>(block + kP);
  s.v_w_b = Eigen::Map<const Vec3>(block + kV);
  s.b_g = Eigen::Map<const Vec3>(block + kBg);
  s.b_a = Eigen::Map<const Vec3>(block + kBa);
  return s;
}

Mat3 rotationOfBlock(const double* block) { return quatOf(block).toRotationMatrix(); }

Eigen::Matrix<double, 4, 3> quaternionPlusJacobian(const double* q_xyzw) {
  const Eigen::Quaterniond q = quatOf(q_xyzw);
  Eigen::Matrix<double, 4, 3> M;
  M.topRows<3>() = 0.5 * (q.w() * Mat3::Identity() + skew(q.vec()));
  M.row(3) = -0.5 * q.vec().transpose();
  return M;
}

// --- StateManifold --------------------------------------------------------------------------
bool StateManifold::Plus(const double* x, const double* delta, double* x_plus_delta) const {
  const Eigen::Map<const Vec3> dtheta(delta + kDTheta);
  // R̂ Exp(δθ) as a quaternion product q̂ ⊗ Exp_q(δθ).
  const double angle = dtheta.norm();
  Eigen::Quaterniond dq;
  if (angle < 1e-12) {
    dq = Eigen::Quaterniond(1.0, 0.5 * dtheta.x(), 0.5 * dtheta.y(), 0.5 * dtheta.z());
  } else {
    const Vec3 axis_sin = std::sin(0.5 * angle) / angle * dtheta;
    dq = Eigen::Quaterniond(std::cos(0.5 * angle), axis_sin.x(), axis_sin.y(), axis_sin.z());
  }
  storeQuat(quatOf(x) * dq, x_plus_delta);
  for (int i = 0; i < 12; ++i) x_plus_delta[kP + i] = x[kP + i] + delta[kDP + i];
  return true;
}

bool StateManifold::PlusJacobian(const double* x, double* jacobian) const {
  Eigen::Map<Eigen::Matrix<double, kStateSize, kTangentSize, Eigen::RowMajor>> J(jacobian);
  J.setZero();
  J.block<4, 3>(kQ, kDTheta) = quaternionPlusJacobian(x);
  J.block<12, 12>(kP, kDP).setIdentity();
  return true;
}

bool StateManifold::Minus(const double* y, const double* x, double* y_minus_x) const {
  const Mat3 Rx = rotationOfBlock(x);
  const Mat3 Ry = rotationOfBlock(y);
  Eigen::Map<Vec3>(y_minus_x + kDTheta) = logSO3(Rx.transpose() * Ry);
  for (int i = 0; i < 12; ++i) y_minus_x[kDP + i] = y[kP + i] - x[kP + i];
  return true;
}

bool StateManifold::MinusJacobian(const double* x, double* jacobian) const {
  // d Minus(y, x)/dy at y = x: the pseudo-inverse of PlusJacobian.
  Eigen::Map<Eigen::Matrix<double, kTangentSize, kStateSize, Eigen::RowMajor>> J(jacobian);
  J.setZero();
  J.block<3, 4>(kDTheta, kQ) = 4.0 * quaternionPlusJacobian(x).transpose();
  J.block<12, 12>(kDP, kP).setIdentity();
  return true;
}

void StateManifold::liftJacobian(const double* x, const double* J_tangent, int rows, double* J_ambient) const {
  const Eigen::Map<const RowMajorMatrix> Jt(J_tangent, rows, kTangentSize);
  Eigen::Map<RowMajorMatrix> Ja(J_ambient, rows, kStateSize);
  const Eigen::Matrix<double, 3, 4> Mpinv = 4.0 * quaternionPlusJacobian(x).transpose();
  Ja.leftCols<4>().noalias() = Jt.leftCols<3>() * Mpinv;
  Ja.rightCols<12>() = Jt.rightCols<12>();
}

void StateManifold::minusJacobianWrtFirst(const double* y, const double* x, double* D) const {
  Eigen::Map<Eigen::Matrix<double, kTangentSize, kTangentSize, Eigen::RowMajor>> J(D);
  J.setIdentity();
  // Log(R̂xᵀ R̂y Exp(ε)) ≈ φ + Jr⁻¹(φ) ε.
  const Vec3 phi = logSO3(rotationOfBlock(x).transpose() * rotationOfBlock(y));
  J.block<3, 3>(kDTheta, kDTheta) = rightJacobianInverseSO3(phi);
}

// --- QuaternionManifold ---------------------------------------------------------------------
bool QuaternionManifold::Plus(const double* x, const double* delta, double* x_plus_delta) const {
  // The rotation part of StateManifold::Plus (the rest of a state is 12 zeros here).
  double xs[kStateSize] = {x[0], x[1], x[2], x[3]};
  double ds[kTangentSize] = {delta[0], delta[1], delta[2]};
  double out[kStateSize];
  StateManifold().Plus(xs, ds, out);
  std::copy(out, out + 4, x_plus_delta);
  return true;
}

bool QuaternionManifold::PlusJacobian(const double* x, double* jacobian) const {
  Eigen::Map<Eigen::Matrix<double, 4, 3, Eigen::RowMajor>> J(jacobian);
  J = quaternionPlusJacobian(x);
  return true;
}

bool QuaternionManifold::Minus(const double* y, const double* x, double* y_minus_x) const {
  Eigen::Map<Vec3> d(y_minus_x);
  d = logSO3(rotationOfBlock(x).transpose() * rotationOfBlock(y));
  return true;
}

bool QuaternionManifold::MinusJacobian(const double* x, double* jacobian) const {
  Eigen::Map<Eigen::Matrix<double, 3, 4, Eigen::RowMajor>> J(jacobian);
  J = 4.0 * quaternionPlusJacobian(x).transpose();
  return true;
}

void QuaternionManifold::liftJacobian(const double* x, const double* J_tangent, int rows, double* J_ambient) const {
  const Eigen::Map<const Eigen::Matrix<double, Eigen::Dynamic, 3, Eigen::RowMajor>> Jt(J_tangent, rows, 3);
  Eigen::Map<Eigen::Matrix<double, Eigen::Dynamic, 4, Eigen::RowMajor>> Ja(J_ambient, rows, 4);
  Ja.noalias() = Jt * (4.0 * quaternionPlusJacobian(x).transpose());
}

void QuaternionManifold::minusJacobianWrtFirst(const double* y, const double* x, double* D) const {
  const Vec3 phi = logSO3(rotationOfBlock(x).transpose() * rotationOfBlock(y));
  Eigen::Map<Eigen::Matrix<double, 3, 3, Eigen::RowMajor>> J(D);
  J = rightJacobianInverseSO3(phi);
}

// --- VectorManifold -------------------------------------------------------------------------
bool VectorManifold::Plus(const double* x, const double* delta, double* x_plus_delta) const {
  for (int i = 0; i < size_; ++i) x_plus_delta[i] = x[i] + delta[i];
  return true;
}
bool VectorManifold::PlusJacobian(const double* /*x*/, double* jacobian) const {
  Eigen::Map<RowMajorMatrix>(jacobian, size_, size_).setIdentity();
  return true;
}
bool VectorManifold::Minus(const double* y, const double* x, double* y_minus_x) const {
  for (int i = 0; i < size_; ++i) y_minus_x[i] = y[i] - x[i];
  return true;
}
bool VectorManifold::MinusJacobian(const double* /*x*/, double* jacobian) const {
  Eigen::Map<RowMajorMatrix>(jacobian, size_, size_).setIdentity();
  return true;
}
void VectorManifold::liftJacobian(const double* /*x*/, const double* J_tangent, int rows, double* J_ambient) const {
  std::copy(J_tangent, J_tangent + rows * size_, J_ambient);
}
void VectorManifold::minusJacobianWrtFirst(const double* /*y*/, const double* /*x*/, double* D) const {
  Eigen::Map<RowMajorMatrix>(D, size_, size_).setIdentity();
}

}  // namespace proprio::factors
