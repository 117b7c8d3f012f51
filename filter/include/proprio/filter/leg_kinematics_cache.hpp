// Per-sample kinematics and bias torques of every leg, computed once and shared by the GRF
// (eq. 3) and the leg odometry (eq. 8): foot positions p_b_foot(q) [m], foot Jacobians
// J_b_foot(q) (3 x dof, base frame) and the bias torques h(q, qd, omega_b, g_b) on the same joint
// rotations (no second round of trigonometry). Three-joint legs take core's fixed-size fast path
// two legs at a time (leg3PairForwardKinematics, leg3PairBiasTorques; equal to the general
// functions to rounding), other legs core's legForwardKinematics and
// legBiasTorquesFromKinematics. No heap allocation after construction.
#pragma once

#include <vector>

#include "proprio/core/leg_kinematics.hpp"
#include "proprio/core/robot_model.hpp"

namespace proprio::filter {

class LegKinematicsCache {
 public:
  explicit LegKinematicsCache(const RobotModel& model);

  /// Forward kinematics of every leg; q in the model's joint order.
  void update(const LegVectorRef& q);

  /// The paper's h_l of every leg (core legBiasTorques: qdd = 0, base rotating at omega_b
  /// [rad/s], gravity g_b in the base frame [m/s^2]) at the q of the last update(); qd in the
  /// model's joint order. Read them with biasTorques().
  void updateBiasTorques(const LegVectorRef& qd, const Vec3& omega_b, const Vec3& g_b);

  const Vec3& footPosition(int leg) const { return slots_[static_cast<std::size_t>(leg)].p; }
  /// h_l of the last updateBiasTorques() [N m] (leg.dof entries).
  const LegVector& biasTorques(int leg) const { return slots_[static_cast<std::size_t>(leg)].h; }

  /// Eq. (3) without alpha: F_b_foot = -(J^T)^-1 (tau_l - h_l) [N], base frame (core
  /// grfFromTorques), with J of the last update() and h of the last updateBiasTorques(); tau in
  /// the model's joint order (the leg's own entries are used).
  Vec3 groundReactionForce(int leg, const LegVectorRef& tau) const;

  /// Eq. (8) for one leg at the q of the last update(): v_b^l = -(J_b_foot qd_l + omega_b x
  /// p_b_foot) [m/s] (legBaseVelocity, leg_odometry.hpp); qd in the model's joint order.
  Vec3 baseVelocity(int leg, const LegVectorRef& qd, const Vec3& omega_b) const;

 private:
  struct Slot {  ///< one leg
    int first_joint = 0;
    int dof = 0;
    bool fast = false;  ///< three-joint leg: in a Pair, J in J3
    Vec3 p = Vec3::Zero();
    Mat3 J3 = Mat3::Zero();
    LegVector h;
  };
  struct Pair {
    int leg_a, leg_b;  ///< model leg indices (equal for a leg paired with itself)
    Leg3PairConstants constants;
    Leg3PairKinematics fk;
  };
  const RobotModel* model_;
  std::vector<Slot> slots_;
  std::vector<Pair> pairs_;
  std::vector<LegJacobian> J_;    ///< general legs: foot Jacobians
  std::vector<LegWorkspace> ws_;  ///< general legs: forward-kinematics workspaces
};

}  // namespace proprio::filter
