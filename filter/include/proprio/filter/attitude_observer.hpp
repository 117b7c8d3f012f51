// Nonlinear attitude observer (NLO) of Grip et al. 2015, the paper's eq. (5), in the base frame:
//
//   dR/dt = R S(omega_m - b) + sigma K_P J(R)
//   db/dt = Proj(b, -k vex(P_a(sat(R)^T K_P J(R))))
//   J(R)  = sum_j w_j (y_j^n - R y_j^b) y_j^b^T
//
// R (3 x 3) is a general matrix, not kept on SO(3) (as in Grip 2015); rotation() returns its
// projection onto SO(3) (closest rotation, core projectToSO3). b [rad/s] is the gyro bias in the
// base frame, omega_m = R_b_imu gyro [rad/s] the measured base rate. K_P = k_p I (world frame,
// [1/s]); k [-] the bias gain; sigma >= 1; sat() clips every element to [-1, 1]; Proj is the
// parameter projection of Krstic et al. (Grip 2015, eq. 7) that keeps |b| <= M_b (1 + margin) and
// leaves the update unchanged inside |b| < M_b. P_a(X) = X - symmetricPart(X) is the
// anti-symmetric part: the paper prints the symmetric part, whose vex is identically zero (a
// typo; Grip 2015 uses P_a).
//
// Vector pairs (y^n in the world, y^b its measurement in the base frame, both unit length):
//  1. gravity: y_1^n = -g_w / |g_w| (up), y_1^b = f_b / |f_b| from the accelerometer at the base
//     origin (the caller may subtract the base acceleration first);
//  2. an optional second reference, e.g. a magnetometer (y_2^n = m_w / |m_w|), together with the
//     cross-product pair (y_1 x y_2 normalised, in both frames) so that J is full rank;
//  3. when there is no second reference: two *virtual heading pairs* that hold the estimate's own
//     heading. Gravity alone leaves the rotation about y_1^n unobservable; y_1^n is constant, so
//     Grip's PE condition fails and the part of R orthogonal to gravity is never corrected (a
//     170 degree roll error would leave R with a negative determinant for ever). The virtual pairs
//     are h_i^n (i = 1, 2), an orthonormal basis of the plane orthogonal to y_1^n, and
//     h_i^b = R_ref^T h_i^n with R_ref = Q rotation(): Q is the smallest rotation taking
//     rotation() y_1^b to y_1^n (about an axis orthogonal to y_1^n; swing-twist decomposition).
//     R_ref has the measured tilt and the estimate's own twist about y_1^n, so the pairs inject
//     no yaw information (their correction has no component about y_1^n) while J becomes full
//     rank: roll and pitch converge globally (from any initial attitude, including upside down),
//     yaw follows the bias-corrected gyro, and R stays well-conditioned. docs/filter.md derives
//     this and lists what is unobservable.
//
// Discretisation at the IMU rate (dt [s]): R+ = R Exp((omega_m - b) dt) + dt sigma K_P J(R+ ...)
// evaluated after the gyro step, b+ = b + dt Proj(...). No heap allocation.
#pragma once

#include "proprio/core/so3.hpp"

namespace proprio::filter {

struct NloOptions {
  double k_p = 1.0;        ///< K_P = k_p I [1/s], > 0
  double k_bias = 0.4;     ///< the paper's k [-], > 0 (bias gain; small-error poles s^2 + sigma k_p s + k k_p / 2)
  double sigma = 1.0;      ///< scaling sigma >= 1
  double bias_bound = 0.035;       ///< M_b [rad/s], > 0: known bound on the gyro bias
  double bias_bound_margin = 0.1;  ///< Proj acts between M_b and M_b (1 + margin); > 0
  double heading_pin_weight = 1.0;  ///< weight w of the virtual heading pairs (used without a second reference), > 0
  double second_reference_weight = 1.0;  ///< weight of the second reference pair, > 0
  /// Minimum |f_b| for the gravity pair [m/s^2]; below it (free fall) no correction is applied
  /// and the sample is counted in rejectedGravity(). >= 0.
  double min_specific_force = 1.0;
  void validate() const;
};

class AttitudeObserver {
 public:
  /// y_n_gravity: the world "up" direction -g_w (normalised inside).
  AttitudeObserver(const NloOptions& options, const Vec3& up_w);

  /// Sets the state: R (any 3 x 3, normally a rotation R_w_b) and the bias b [rad/s] (base frame).
  void reset(const Mat3& R_w_b, const Vec3& bias_b);

  /// One step of length dt [s]: omega_m_b measured base rate [rad/s], f_b measured specific force
  /// at the base origin [m/s^2] (gravity pair), y2_b the second reference measured in the base
  /// frame with its world value y2_w (both optional, normalised inside). Returns false when the
  /// gravity pair was rejected (|f_b| < min_specific_force).
  bool update(const Vec3& omega_m_b, const Vec3& f_b, double dt, const Vec3* y2_b = nullptr,
              const Vec3* y2_w = nullptr);

  /// Estimate projected onto SO(3).
  const Mat3& rotation() const { return R_so3_; }
  /// The observer's general-matrix state R.
  const Mat3& matrix() const { return R_; }
  /// Gyro bias estimate, base frame [rad/s].
  const Vec3& bias() const { return b_; }
  long long rejectedGravity() const { return rejected_gravity_; }

  /// The injection J(R) of the last update (for tests and the docs' derivation).
  const Mat3& lastInjection() const { return J_; }

 private:
  NloOptions o_;
  Vec3 up_w_;
  Vec3 h1_w_, h2_w_;  ///< orthonormal basis of the plane orthogonal to up_w_
  Mat3 R_ = Mat3::Identity();
  Mat3 R_so3_ = Mat3::Identity();
  Vec3 b_ = Vec3::Zero();
  Mat3 J_ = Mat3::Zero();
  long long rejected_gravity_ = 0;
};

/// Grip's parameter projection: tau unchanged when |b| < M or b^T tau <= 0, else
/// (I - c(b) b b^T / |b|^2) tau, c(b) = min(1, (|b|^2 - M^2) / (Mhat^2 - M^2)), Mhat = M (1 + margin).
Vec3 biasProjection(const Vec3& b, const Vec3& tau, double M, double margin);

}  // namespace proprio::filter
