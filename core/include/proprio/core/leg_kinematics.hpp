// Leg kinematics and dynamics: forward kinematics, foot Jacobian, foot velocity, recursive
// Newton-Euler inverse dynamics, the paper's bias torques h and the ground reaction force from
// joint torques. One implementation, used by the filter, the factors, the simulator and the tests.
//
// All quantities are in the base frame b unless a name says otherwise. q_leg, qd_leg, qdd_leg
// are the leg's own joint vectors (leg.dof entries, base to foot), e.g.
// q.segment(leg.first_joint, leg.dof). Nothing here allocates on the heap.
//
// Why our own Newton-Euler and not orocos-kdl: the estimators need the leg's torques with the
// base *moving* (angular velocity, angular acceleration and proper acceleration of the base as
// inputs) and the wrench the leg puts on the base, in the same fixed-capacity types as the rest of
// proprio; KDL's ChainIdSolver_RNE takes only a constant gravity vector and allocates its own
// KDL types. The recursion is 40 lines and is tested against two independent routes.
#pragma once

#include <array>

#include "proprio/core/robot_model.hpp"

namespace proprio {

using LegVectorRef = Eigen::Ref<const Eigen::VectorXd>;

/// Scratch space for one leg, sized for kMaxLegDof. Reuse it across calls; it holds no state
/// that outlives a call.
struct LegWorkspace {
  std::array<Mat3, kMaxLegDof> R_b_i;      ///< link i orientation in the base
  std::array<Vec3, kMaxLegDof> p_b_i;      ///< link i origin in the base [m]
  std::array<Vec3, kMaxLegDof> axis_b_i;   ///< joint i axis in the base
  std::array<Mat3, kMaxLegDof> R_prev_i;   ///< link i orientation in link i-1 (base for i = 0)
  std::array<Vec3, kMaxLegDof> omega_i;    ///< link angular velocity, link frame [rad/s]
  std::array<Vec3, kMaxLegDof> domega_i;   ///< link angular acceleration, link frame [rad/s^2]
  std::array<Vec3, kMaxLegDof> acc_i;      ///< proper acceleration of the link origin, link frame [m/s^2]
  std::array<Vec3, kMaxLegDof> force_i;    ///< net inertial force on link i, link frame [N]
  std::array<Vec3, kMaxLegDof> moment_i;   ///< net inertial moment about link i's CoM [N m]
};

/// Forward kinematics: p_b_foot, the foot centre in the base frame [m]. If J_b_foot is given it
/// receives the 3 x dof translational Jacobian, v_b_foot = J_b_foot * qd_leg (velocity of the foot
/// relative to the base, in the base frame). Column i = axis_b_i x (p_b_foot - p_b_i).
Vec3 legForwardKinematics(const Leg& leg, const LegVectorRef& q_leg, LegWorkspace& ws,
                          LegJacobian* J_b_foot = nullptr);

/// Convenience forms with their own workspace.
Vec3 footPosition(const Leg& leg, const LegVectorRef& q_leg);
LegJacobian footJacobian(const Leg& leg, const LegVectorRef& q_leg);
/// v_b_foot = J_b_foot(q) qd [m/s]: foot velocity relative to the base, in the base frame.
Vec3 footVelocity(const Leg& leg, const LegVectorRef& q_leg, const LegVectorRef& qd_leg);

/// Motion of the base (the leg's root) in the base frame.
struct BaseMotion {
  Vec3 omega_b = Vec3::Zero();   ///< angular velocity [rad/s]
  Vec3 domega_b = Vec3::Zero();  ///< angular acceleration [rad/s^2]
  /// Proper acceleration of the base origin, a_b - g_b [m/s^2] (what an ideal accelerometer at
  /// the base origin reads). At rest with z up: (0, 0, +9.81) rotated into the base.
  Vec3 f_b = Vec3::Zero();
};

/// Wrench that a leg exerts on the base: force and moment about the base origin, base frame.
struct Wrench {
  Vec3 force = Vec3::Zero();   ///< [N]
  Vec3 moment = Vec3::Zero();  ///< [N m]
};

/// Recursive Newton-Euler inverse dynamics of one leg on a moving base:
///   tau = M(q) qdd + c(q, qd, base motion) + g(q, base) - J_b_foot^T F_b_foot,
/// where F_b_foot is the force the ground exerts on the foot (base frame, applied at the foot
/// centre; zero when null). tau_out must have leg.dof rows. If on_base is given it receives the
/// wrench the leg exerts on the base.
void legInverseDynamics(const Leg& leg, const LegVectorRef& q_leg, const LegVectorRef& qd_leg,
                        const LegVectorRef& qdd_leg, const BaseMotion& base, LegWorkspace& ws,
                        Eigen::Ref<Eigen::VectorXd> tau_out, const Vec3* F_b_foot = nullptr,
                        Wrench* on_base = nullptr);

/// The paper's h_l of eq. (3): gravity, Coriolis and centrifugal torques of the leg links with
/// qdd = 0 and no base acceleration, the base rotating at omega_b:
///   h = ID(q, qd, 0, {omega_b, 0, -g_b}),
/// g_b = gravity in the base frame [m/s^2] (e.g. R_w_b^T (0, 0, -9.81)).
void legBiasTorques(const Leg& leg, const LegVectorRef& q_leg, const LegVectorRef& qd_leg,
                    const Vec3& omega_b, const Vec3& g_b, LegWorkspace& ws,
                    Eigen::Ref<Eigen::VectorXd> h_out);

/// legBiasTorques for the pose whose forward kinematics fk already holds, without trigonometry:
/// fk must be the workspace of legForwardKinematics(leg, q_leg, fk) (or legInverseDynamics) for
/// the same leg and joint angles; only its R_prev_i and R_b_i are read. Same h, same equation.
void legBiasTorquesFromKinematics(const Leg& leg, const LegWorkspace& fk, const LegVectorRef& qd_leg,
                                  const Vec3& omega_b, const Vec3& g_b, Eigen::Ref<Eigen::VectorXd> h_out);

/// Smallest Hadamard ratio |det J| / (|J_0| |J_1| |J_2|) (1 for orthogonal columns, 0 when
/// singular) for which grfFromTorques solves a square 3 x 3 J in closed form; below it the
/// complete orthogonal decomposition is used.
inline constexpr double kGrfMinHadamardRatio = 1e-3;

/// Ground reaction force on the foot from joint torques (the paper's eq. 3 without alpha):
///   F_b = -(J^T)^+ (tau - h),
/// the exact inverse for a square J, least squares for dof > 3 and the minimum-norm solution for
/// dof < 3 or a singular J (complete orthogonal decomposition; a straight leg gives no vertical
/// force, never inf/NaN). [N], base frame.
/// For a 3 x 3 J with Hadamard ratio >= kGrfMinHadamardRatio: the closed-form inverse (cofactors
/// over det J), equal to the decomposition's solution to rounding (~1e-16 cond).
Vec3 grfFromTorques(const LegJacobian& J_b_foot, const LegVectorRef& tau_leg, const LegVectorRef& h_leg);

/// The same F_b by the complete orthogonal decomposition for every J (the reference and fallback
/// of grfFromTorques).
Vec3 grfFromTorquesCod(const LegJacobian& J_b_foot, const LegVectorRef& tau_leg, const LegVectorRef& h_leg);

}  // namespace proprio
