// The navigation state as one Ceres parameter block, and the manifolds the factors use.
//
// Storage (ambient, 16 doubles):  [qx qy qz qw | p_w_b (3) | v_w_b (3) | b_g (3) | b_a (3)]
//   q: Hamilton unit quaternion of R_w_b (Eigen's x, y, z, w memory order),
//   p_w_b [m], v_w_b [m/s] in the world frame, b_g [rad/s] and b_a [m/s^2] IMU biases in the
//   IMU frame.
// Tangent (15):  δ = [δθ | δp | δv | δb_g | δb_a], with
//   R = R̂ Exp(δθ)   (right perturbation, docs/conventions.md),  p = p̂ + δp,  v = v̂ + δv,
//   b_g = b̂_g + δb_g,  b_a = b̂_a + δb_a.
// Minus is the inverse: δθ = Log(R̂ᵀ R), the rest differences.
//
// Every manifold here is a TangentManifold: besides ceres::Manifold it can lift a Jacobian taken
// with respect to the tangent (what the factors compute analytically) to the ambient Jacobian
// Ceres asks for, J_ambient = J_tangent · PlusJacobian(x)⁺, so that
// J_ambient · PlusJacobian(x) = J_tangent exactly; and it gives d Minus(y ⊞ ε, x)/dε at ε = 0
// for any y (needed by the marginalization prior).
#pragma once

#include <ceres/manifold.h>

#include <Eigen/Core>

#include "proprio/core/imu.hpp"
#include "proprio/core/so3.hpp"

namespace proprio::factors {

inline constexpr int kStateSize = 16;    ///< ambient size of a state block
inline constexpr int kTangentSize = 15;  ///< tangent size of a state block

/// Offsets into the ambient block.
inline constexpr int kQ = 0, kP = 4, kV = 7, kBg = 10, kBa = 13;
/// Offsets into the tangent.
inline constexpr int kDTheta = 0, kDP = 3, kDV = 6, kDBg = 9, kDBa = 12;

using StateVector = Eigen::Matrix<double, kStateSize, 1>;
using TangentVector = Eigen::Matrix<double, kTangentSize, 1>;
using RowMajorMatrix = Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>;

/// The state in readable form.
struct NavBiasState {
  Mat3 R_w_b = Mat3::Identity();
  Vec3 p_w_b = Vec3::Zero();   ///< [m]
  Vec3 v_w_b = Vec3::Zero();   ///< [m/s]
  Vec3 b_g = Vec3::Zero();     ///< gyro bias, IMU frame [rad/s]
  Vec3 b_a = Vec3::Zero();     ///< accelerometer bias, IMU frame [m/s^2]
};

/// Packs a state into a 16-double block (quaternion normalised, w >= 0) and back.
void packState(const NavBiasState& s, double* block);
NavBiasState unpackState(const double* block);
/// R_w_b of a block (its quaternion normalised first).
Mat3 rotationOfBlock(const double* block);

/// A ceres::Manifold that can also lift tangent Jacobians and differentiate Minus.
class TangentManifold : public ceres::Manifold {
 public:
  /// J_ambient (rows x AmbientSize, row-major) = J_tangent (rows x TangentSize, row-major) ·
  /// PlusJacobian(x)⁺.
  virtual void liftJacobian(const double* x, const double* J_tangent, int rows, double* J_ambient) const = 0;
  /// D (TangentSize x TangentSize, row-major) = d Minus(y ⊞ ε, x) / dε at ε = 0.
  virtual void minusJacobianWrtFirst(const double* y, const double* x, double* D) const = 0;
};

/// The navigation state's manifold (16 -> 15), see the top of this file.
class StateManifold final : public TangentManifold {
 public:
  int AmbientSize() const override { return kStateSize; }
  int TangentSize() const override { return kTangentSize; }
  bool Plus(const double* x, const double* delta, double* x_plus_delta) const override;
  bool PlusJacobian(const double* x, double* jacobian) const override;
  bool Minus(const double* y, const double* x, double* y_minus_x) const override;
  bool MinusJacobian(const double* x, double* jacobian) const override;
  void liftJacobian(const double* x, const double* J_tangent, int rows, double* J_ambient) const override;
  void minusJacobianWrtFirst(const double* y, const double* x, double* D) const override;
};

/// The attitude alone (4 -> 3): the quaternion part of StateManifold, R = R̂ Exp(δθ). With it
/// the state can be given to Ceres as two blocks over the same 16 doubles: the quaternion
/// (block, this manifold) and the Euclidean rest [p v b_g b_a] (block + kP, 12 doubles, no
/// manifold); see split_state.hpp.
class QuaternionManifold final : public TangentManifold {
 public:
  int AmbientSize() const override { return 4; }
  int TangentSize() const override { return 3; }
  bool Plus(const double* x, const double* delta, double* x_plus_delta) const override;
  bool PlusJacobian(const double* x, double* jacobian) const override;
  bool Minus(const double* y, const double* x, double* y_minus_x) const override;
  bool MinusJacobian(const double* x, double* jacobian) const override;
  void liftJacobian(const double* x, const double* J_tangent, int rows, double* J_ambient) const override;
  void minusJacobianWrtFirst(const double* y, const double* x, double* D) const override;
};

/// R^n with ordinary addition (for Euclidean blocks in the same graph machinery).
class VectorManifold final : public TangentManifold {
 public:
  explicit VectorManifold(int size) : size_(size) {}
  int AmbientSize() const override { return size_; }
  int TangentSize() const override { return size_; }
  bool Plus(const double* x, const double* delta, double* x_plus_delta) const override;
  bool PlusJacobian(const double* x, double* jacobian) const override;
  bool Minus(const double* y, const double* x, double* y_minus_x) const override;
  bool MinusJacobian(const double* x, double* jacobian) const override;
  void liftJacobian(const double* x, const double* J_tangent, int rows, double* J_ambient) const override;
  void minusJacobianWrtFirst(const double* y, const double* x, double* D) const override;

 private:
  int size_;
};

/// The 4 x 3 derivative of the quaternion (x, y, z, w order) of R̂ Exp(δθ) with respect to δθ at
/// δθ = 0, for a unit quaternion q: 0.5 [qw I + S(q_v); -q_vᵀ]. Its columns are orthogonal with
/// norm 1/2, so its pseudo-inverse is 4 Mᵀ.
Eigen::Matrix<double, 4, 3> quaternionPlusJacobian(const double* q_xyzw);

}  // namespace proprio::factors
