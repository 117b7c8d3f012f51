// SO(3) tools used by every estimator, the factors and the simulator.
//
// Conventions (docs/conventions.md): rotations are active, R_a_b maps coordinates in frame b to
// frame a (x_a = R_a_b x_b). Perturbations are on the right: R = R0 * Exp(phi), phi in R^3
// expressed in the body (right) frame. Quaternions are Hamilton, stored (w, x, y, z) in files.
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>

namespace proprio {

using Vec3 = Eigen::Vector3d;
using Mat3 = Eigen::Matrix3d;
using Quat = Eigen::Quaterniond;

/// S(v): the skew-symmetric matrix with S(v) w = v x w.
Mat3 skew(const Vec3& v);

/// vex(S): the inverse of skew() for a skew-symmetric S. For a general square X it returns
/// vex of the skew part (X - X^T)/2, i.e. (X32 - X23, X13 - X31, X21 - X12) / 2.
Vec3 vex(const Mat3& X);

/// Exp: R^3 -> SO(3), Rodrigues' formula
///   Exp(phi) = I + sin(θ)/θ S(phi) + (1 - cos θ)/θ² S(phi)²,  θ = |phi|,
/// with a Taylor expansion below θ = 1e-8 rad.
Mat3 expSO3(const Vec3& phi);

/// Log: SO(3) -> R^3, the inverse of expSO3 with |result| in [0, π]. Accurate near θ = 0 and
/// near θ = π (the axis is then taken from the symmetric part of R).
Vec3 logSO3(const Mat3& R);

/// Right Jacobian of SO(3) (Forster et al. 2017, eq. 8):
///   Exp(phi + dphi) ≈ Exp(phi) Exp(Jr(phi) dphi),
///   Jr(phi) = I - (1 - cos θ)/θ² S(phi) + (θ - sin θ)/θ³ S(phi)².
Mat3 rightJacobianSO3(const Vec3& phi);

/// Inverse of the right Jacobian:
///   Log(Exp(phi) Exp(dphi)) ≈ phi + Jr^-1(phi) dphi,
///   Jr^-1(phi) = I + S(phi)/2 + (1/θ² - (1 + cos θ)/(2 θ sin θ)) S(phi)².
Mat3 rightJacobianInverseSO3(const Vec3& phi);

/// Left Jacobian, Jl(phi) = Jr(-phi).
Mat3 leftJacobianSO3(const Vec3& phi);

/// sat(X): every element of X clipped to [-1, 1] (Grip et al. 2015; the paper's eq. 5).
Mat3 saturate(const Mat3& X);

/// P(X) = (X + X^T) / 2, the symmetric part of a square matrix (the paper's eq. 5).
Mat3 symmetricPart(const Mat3& X);

/// Project a nearly orthogonal matrix onto SO(3) (closest rotation in the Frobenius norm, with
/// det = +1 enforced). For det M > 0 by Newton's polar iteration X <- (g X + X^-T / g) / 2
/// (scaled while far from orthogonal; a handful of 3 x 3 cross products per step), equal to the
/// SVD result to rounding; for det M <= 0, a non-finite M or no convergence, by projectToSO3Svd.
Mat3 projectToSO3(const Mat3& M);

/// The same projection by SVD: U diag(1, 1, det(U V^T)) V^T with M = U S V^T.
Mat3 projectToSO3Svd(const Mat3& M);

/// Rotation from Hamilton quaternion (normalised first); and back, with w >= 0.
Mat3 rotationFromQuaternion(const Quat& q);
Quat quaternionFromRotation(const Mat3& R);

/// Roll, pitch, yaw (Z-Y-X intrinsic; R = Rz(yaw) Ry(pitch) Rx(roll)) and back. Angles in rad.
Vec3 rollPitchYawFromRotation(const Mat3& R);
Mat3 rotationFromRollPitchYaw(double roll, double pitch, double yaw);

/// Yaw of R (rotation about world z), in (-π, π].
double yawFromRotation(const Mat3& R);

/// A unit vector orthogonal to the unit vector v, as close as possible to `hint`.
Vec3 orthogonalUnit(const Vec3& v, const Vec3& hint);

/// The smallest rotation Q with Q u = v for unit vectors u, v (about u x v; for antiparallel
/// vectors a half turn about an axis orthogonal to v chosen from `hint`).
Mat3 minimalRotationBetween(const Vec3& u, const Vec3& v, const Vec3& hint);

/// Geodesic angle between two rotations, |Log(Ra^T Rb)| in rad.
double rotationAngleBetween(const Mat3& Ra, const Mat3& Rb);

}  // namespace proprio
