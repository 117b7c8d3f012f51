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

namespace proprio::legged {

class LegKinematicsCache {
 public:
  explicit LegKinematicsCache(const RobotModel& model);

  /// Forward kinematics of every leg; q in the model's joint order.
  void update(const LegVectorRef& q);

  /// The paper's h_l and eq. (3) without alpha, F_b_foot = -(J^T)^-1 (tau_l - h_l) [N] (base frame,
  /// core grfFromTorques), of every leg at the q of the last update(): h with qdd = 0, the base
  /// rotating at omega_b [rad/s] and gravity g_b in the base frame [m/s^2] (core legBiasTorques).
  /// qd, tau in the model's joint order. Read them with biasTorques() and groundReactionForce().
  void updateDynamics(const LegVectorRef& qd, const LegVectorRef& tau, const Vec3& omega_b, const Vec3& g_b);
  /// The same with the legs' inertia: h = M(q) qdd + c(q, qd, base) + g(q, base), the joint
  /// accelerations qdd [rad/s^2] (model order) and the base's full motion (core
  /// legInverseDynamicsFromKinematics, leg3PairInverseDynamics), so that F is the ground's force
  /// alone while a leg accelerates (a swing leg's torques are not read as a load).
  void updateDynamics(const LegVectorRef& qd, const LegVectorRef& qdd, const LegVectorRef& tau,
                      const BaseMotion& base);

  const Vec3& footPosition(int leg) const { return slots_[static_cast<std::size_t>(leg)].p; }
  /// R_b_foot(q): the foot frame's orientation in the base at the q of the last update() (the
  /// last link's rotation times the fixed foot offset). Computed on demand.
  Mat3 footRotation(int leg) const;
  /// h_l of the last updateDynamics() [N m] (leg.dof entries).
  const LegVector& biasTorques(int leg) const { return slots_[static_cast<std::size_t>(leg)].h; }
  /// F_b_foot of the last updateDynamics() [N].
  const Vec3& groundReactionForce(int leg) const { return slots_[static_cast<std::size_t>(leg)].F; }

  /// Eq. (8) per leg at the q of the last update(): v_b^l = -(J_b_foot qd_l + omega_b x p_b_foot)
  /// [m/s] (legBaseVelocity, leg_odometry.hpp); qd in the model's joint order. Read them with
  /// baseVelocity().
  void updateBaseVelocities(const LegVectorRef& qd, const Vec3& omega_b);
  /// The same for feet that roll (leg_odometry.hpp legRollingVelocity): each leg's v_b^l gains
  /// r_l (omega_b + sum_i a_i qd_i) x up_b, r_l the model's foot radius, up_b the world's up in the
  /// base frame (unit).
  void updateBaseVelocities(const LegVectorRef& qd, const Vec3& omega_b, const Vec3& up_b);
  /// v_b^l of the last updateBaseVelocities() [m/s].
  const Vec3& baseVelocity(int leg) const { return slots_[static_cast<std::size_t>(leg)].v; }

 private:
  /// Both updateDynamics(): h of every pair by pair_h(pair, a, b, h_a, h_b) and of every other leg
  /// by leg_h(k, slot), then each leg's F from tau and h (defined in the .cpp, used only there).
  template <class PairH, class LegH>
  void updateForces(const LegVectorRef& tau, PairH&& pair_h, LegH&& leg_h);

  struct Slot {  ///< one leg
    int first_joint = 0;
    int dof = 0;
    bool fast = false;  ///< three-joint leg: in a Pair
    Vec3 p = Vec3::Zero();  ///< p_b_foot
    LegVector h;
    Vec3 F = Vec3::Zero();  ///< F_b_foot
    Vec3 v = Vec3::Zero();  ///< v_b^l
  };
  struct Pair {
    int leg_a, leg_b;  ///< model leg indices (equal for a leg paired with itself)
    Leg3PairConstants constants;
    Leg3PairKinematics fk;
  };
  const RobotModel* model_;
  std::vector<Slot> slots_;
  std::vector<Pair> pairs_;
  std::vector<LegJacobian> J_;    ///< general legs: foot Jacobians (three-joint legs: in Pair::fk)
  std::vector<LegWorkspace> ws_;  ///< general legs: forward-kinematics workspaces
};

}  // namespace proprio::legged
