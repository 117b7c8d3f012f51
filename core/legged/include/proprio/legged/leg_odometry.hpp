// Leg odometry: the paper's eq. (8) with the sign of docs/conventions.md.
//
// A stance foot fixed in the world, p_w_foot = p_w_b + R_w_b p_b_foot = const, gives
//   0 = v_w_b + R_w_b (omega_b x p_b_foot + J_b_foot(q) qd)
// so each stance leg l measures the base velocity in the base frame
//   v_b^l = -(J_b_foot(q_l) qd_l + omega_b x p_b_foot(q_l))                          [m/s]
// and eq. (8) averages over the n_s stance legs (alpha_l = 1):
//   v_b = (1/n_s) sum_l alpha_l v_b^l,   no measurement when n_s = 0.
// (The paper prints "J qd - omega x x": with x = p_b_foot that sign is a typo; a pure rotation
// about a standing foot distinguishes the two, see tests/filter/test_leg_odometry.cpp.)
//
// omega_b is the base angular velocity: R_b_imu (gyro - bias_imu), i.e. the IMU extrinsics are
// applied by the caller (ProprioFilter) before this function. The per-leg function is the one
// model shared with the smoother's leg-odometry factors.
#pragma once

#include <vector>

#include "proprio/core/leg_kinematics.hpp"
#include "proprio/core/robot_model.hpp"
#include "proprio/legged/leg_kinematics_cache.hpp"

namespace proprio::legged {

using LegVelocityJacobianQ = Eigen::Matrix<double, 3, Eigen::Dynamic, 0, 3, kMaxLegDof>;

/// Optional Jacobians of one leg's velocity measurement v_b^l.
struct LegVelocityJacobians {
  /// d v_b^l / d q_l (3 x dof): column j = -( sum_{i<=j} qd_i a_i x J_j + sum_{i>j} qd_i a_j x J_i
  ///                                          + omega_b x J_j ),
  /// a_i the joint axes and J_i the Jacobian columns, base frame.
  LegVelocityJacobianQ d_q;
  /// d v_b^l / d qd_l = -J_b_foot (3 x dof).
  LegVelocityJacobianQ d_qd;
  /// d v_b^l / d omega_b = S(p_b_foot) (3 x 3).
  Mat3 d_omega = Mat3::Zero();
};

/// One leg's base-velocity measurement, v_b^l = -(J qd + omega_b x p_b_foot) [m/s], base frame.
/// p_b_foot_out (if given) receives the foot position [m]. No heap allocation.
Vec3 legBaseVelocity(const Leg& leg, const LegVectorRef& q_leg, const LegVectorRef& qd_leg, const Vec3& omega_b,
                     LegWorkspace& ws, LegVelocityJacobians* jacobians = nullptr, Vec3* p_b_foot_out = nullptr);

/// The same from a precomputed foot Jacobian and position: -(J_b_foot qd_leg + omega_b x p_b_foot).
inline Vec3 legBaseVelocity(const LegJacobian& J_b_foot, const Vec3& p_b_foot, const LegVectorRef& qd_leg,
                            const Vec3& omega_b) {
  return -(J_b_foot * qd_leg + omega_b.cross(p_b_foot));
}
/// The same from the foot velocity relative to the base, v_b_foot = J_b_foot qd_leg [m/s]:
/// -(v_b_foot + omega_b x p_b_foot).
inline Vec3 legBaseVelocityFromFoot(const Vec3& v_b_foot, const Vec3& p_b_foot, const Vec3& omega_b) {
  return -(v_b_foot + omega_b.cross(p_b_foot));
}

/// Rolling of a spherical foot of radius r [m] (compliance.hpp rollingDisplacement, its rate):
/// without slipping the foot centre moves at  r omega_foot x up  while the foot turns, so a stance
/// leg measures  v_b^l = -(J qd + omega_b x p_b_foot) + r omega_foot_b x up_b  [m/s], with
/// omega_foot_b = omega_b + sum_i a_i qd_i (the foot's angular velocity, base frame) and up_b the
/// world's up in the base (-g_b / |g_b|). This returns the added term.
inline Vec3 legRollingVelocity(const Vec3& omega_foot_b, const Vec3& up_b, double radius_m) {
  return radius_m * omega_foot_b.cross(up_b);
}

/// Eq. (8) over all legs of a model.
class LegOdometry {
 public:
  explicit LegOdometry(const RobotModel& model);

  /// Computes every leg's v_b^l (also of swing legs, for logging) and the stance average.
  /// `stance` holds one flag per leg (model order, numLegs() entries). Returns true when n_s > 0.
  /// `kin` (optional) holds the foot kinematics at this q (computed here when null) and receives
  /// the per-leg velocities.
  bool update(const LegVectorRef& q, const LegVectorRef& qd, const Vec3& omega_b, const bool* stance,
              LegKinematicsCache* kin = nullptr);

  /// Average base velocity over the stance legs [m/s], base frame; zero when n_s = 0.
  const Vec3& velocity() const { return v_b_; }
  int numStance() const { return n_stance_; }
  bool valid() const { return n_stance_ > 0; }
  /// Per-leg velocity measurement v_b^l [m/s] and foot position p_b_foot [m] of the last update.
  const Vec3& legVelocity(int i) const { return v_leg_[static_cast<std::size_t>(i)]; }
  const Vec3& footPosition(int i) const { return p_foot_[static_cast<std::size_t>(i)]; }

 private:
  const RobotModel* model_;
  std::vector<Vec3> v_leg_;
  std::vector<Vec3> p_foot_;
  Vec3 v_b_ = Vec3::Zero();
  int n_stance_ = 0;
  LegKinematicsCache own_kin_;
};

}  // namespace proprio::legged
