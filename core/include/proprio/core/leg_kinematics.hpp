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

/// legInverseDynamics without a foot force, for the pose whose forward kinematics fk already holds
/// (as legBiasTorquesFromKinematics): the leg's free-motion torques
///   h_full = M(q) qdd + c(q, qd, base motion) + g(q, base)  [N m],
/// so that F_b_foot = -(J^T)^-1 (tau - h_full) is the ground force with the leg's own inertia
/// removed (the paper's h is the case qdd = 0, base = {omega_b, 0, -g_b}).
void legInverseDynamicsFromKinematics(const Leg& leg, const LegWorkspace& fk, const LegVectorRef& qd_leg,
                                      const LegVectorRef& qdd_leg, const BaseMotion& base,
                                      Eigen::Ref<Eigen::VectorXd> h_out);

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

/// grfFromTorques for a three-joint leg in fixed-size types (the same closed form and fallback,
/// bit-identical; the general form calls it for 3 x 3 J).
Vec3 grfFromTorques3(const Mat3& J_b_foot, const Vec3& tau_leg, const Vec3& h_leg);

/// The same F_b by the complete orthogonal decomposition for every J (the reference and fallback
/// of grfFromTorques).
Vec3 grfFromTorquesCod(const LegJacobian& J_b_foot, const LegVectorRef& tau_leg, const LegVectorRef& h_leg);

// ----------------------------------------------------------------------------------------------
// Fast path for three-joint legs (HyQ's and most quadrupeds'), two legs at a time: the forward
// kinematics, foot Jacobian and bias torques h above in fixed-size types, unrolled, with the legs'
// constants precomputed once and the two legs of a pair computed side by side in the two lanes of
// Lane2 (one SSE2 instruction per operation on both). The same equations; equal to
// legForwardKinematics and legBiasTorques to rounding (tests/core/test_fast_paths.cpp checks
// 1e-12 relative on every three-joint leg of the robots in code). A single leg is paired with
// itself. Used per sample by the filter; nothing here allocates.
// ----------------------------------------------------------------------------------------------

/// Two doubles, one per leg of a pair (lane 0 = leg a, lane 1 = leg b).
using Lane2 = Eigen::Array2d;
/// A 3-vector per lane.
struct Lane2Vec3 {
  std::array<Lane2, 3> v{Lane2::Zero(), Lane2::Zero(), Lane2::Zero()};
  Lane2& operator[](int i) { return v[static_cast<std::size_t>(i)]; }
  const Lane2& operator[](int i) const { return v[static_cast<std::size_t>(i)]; }
  Lane2Vec3() = default;
  Lane2Vec3(const Vec3& a, const Vec3& b) : v{Lane2(a[0], b[0]), Lane2(a[1], b[1]), Lane2(a[2], b[2])} {}
  Vec3 lane(int k) const { return Vec3(v[0][k], v[1][k], v[2][k]); }
};
/// A 3 x 3 matrix per lane, column major: element (r, c) at m[r + 3 c].
struct Lane2Mat3 {
  std::array<Lane2, 9> m;
  Lane2& operator()(int r, int c) { return m[static_cast<std::size_t>(r + 3 * c)]; }
  const Lane2& operator()(int r, int c) const { return m[static_cast<std::size_t>(r + 3 * c)]; }
  Lane2Mat3() { m.fill(Lane2::Zero()); }
  Lane2Mat3(const Mat3& a, const Mat3& b);
  Mat3 lane(int k) const;
};

/// Constants of a pair of three-joint legs (links i = 0, 1, 2 base to foot; L_i =
/// T_prev_joint.linear(), a_i the joint axis), per lane:
///   R_prev_i(q) = L_i Rot(a_i, q) = E_i + cos(q) C_i + sin(q) S_i   (Rodrigues)
///   with E_i = L_i a_i a_i^T, C_i = L_i (I - a_i a_i^T), S_i = L_i S(a_i);
/// and each link's mass m_i, first moment m_i c_i [kg m] and rotational inertia about its own
/// origin I_O,i = I_com,i + m_i (|c_i|^2 I - c_i c_i^T) [kg m^2] (link frame).
struct Leg3PairConstants {
  /// Throws std::invalid_argument unless both legs have three joints. a and b may be the same.
  Leg3PairConstants(const Leg& a, const Leg& b);

  std::array<Lane2Mat3, 3> E, C, S;
  std::array<Lane2Vec3, 3> t;       ///< origin of link i in link i-1 (the base for i = 0) [m]
  std::array<Lane2Vec3, 3> axis;    ///< a_i, link frame (unit)
  std::array<Lane2Vec3, 3> L_axis;  ///< L_i a_i = R_prev_i(q) a_i: the axis in link i-1
  Lane2Vec3 t_foot;                 ///< foot centre in link 2 [m]
  std::array<Lane2, 3> mass;        ///< [kg]
  std::array<Lane2Vec3, 3> mc;      ///< m_i c_i [kg m]
  std::array<Lane2Mat3, 3> I_O;     ///< [kg m^2]
};

/// Forward kinematics of a pair of three-joint legs, per lane.
struct Leg3PairKinematics {
  std::array<Lane2Mat3, 3> R_prev;  ///< link i orientation in link i-1 (the base for i = 0)
  std::array<Lane2Vec3, 3> p_b;     ///< link i origin in the base [m]
  std::array<Lane2Vec3, 3> axis_b;  ///< joint i axis in the base
  Lane2Vec3 p_b_foot;               ///< foot centre in the base [m]
  std::array<Lane2Vec3, 3> J_b_foot;  ///< columns of the translational foot Jacobian [m/rad]

  Vec3 footPosition(int lane) const { return p_b_foot.lane(lane); }
  /// J_b_foot of legForwardKinematics for the leg in `lane`.
  Mat3 jacobian(int lane) const;
};

/// legForwardKinematics for a pair: q_a, q_b the legs' own three angles [rad].
void leg3PairForwardKinematics(const Leg3PairConstants& legs, const Vec3& q_a, const Vec3& q_b,
                               Leg3PairKinematics& fk);

/// legBiasTorques for a pair, on its forward kinematics fk at the same angles: the paper's h of
/// eq. (3), ID(q, qd, 0, {omega_b, 0, -g_b}) [N m] (omega_b, g_b the base's, shared by both legs),
/// by the same Newton-Euler recursion (link frames) written with the first moments and origin
/// inertias:
///   forward (i = 0, 1, 2; w, dw, acc of the parent; the base's: omega_b, 0, -g_b):
///     w_i = R_i^T w_{i-1} + a_i qd_i,  dw_i = R_i^T dw_{i-1} + (R_i^T w_{i-1}) x a_i qd_i,
///     acc_i = R_i^T (acc_{i-1} + dw_{i-1} x t_i + w_{i-1} x (w_{i-1} x t_i)),
///     f_i = m_i acc_i + dw_i x mc_i + w_i x (w_i x mc_i),
///     n_i = I_O,i dw_i + w_i x (I_O,i w_i) + mc_i x acc_i   (moment about the link origin);
///   backward: F_2 = f_2, N_2 = n_2; F_i = f_i + R_{i+1} F_{i+1},
///     N_i = n_i + R_{i+1} N_{i+1} + t_{i+1} x R_{i+1} F_{i+1};  h_i = a_i . N_i.
void leg3PairBiasTorques(const Leg3PairConstants& legs, const Leg3PairKinematics& fk, const Vec3& qd_a,
                         const Vec3& qd_b, const Vec3& omega_b, const Vec3& g_b, Vec3& h_a, Vec3& h_b);

/// legInverseDynamicsFromKinematics for a pair: the same recursion with the joint accelerations
/// qdd (added to each link's angular acceleration, a_i qdd_i) and the base's full motion (omega_b,
/// domega_b, proper acceleration f_b) instead of {omega_b, 0, -g_b} [N m].
void leg3PairInverseDynamics(const Leg3PairConstants& legs, const Leg3PairKinematics& fk, const Vec3& qd_a,
                             const Vec3& qd_b, const Vec3& qdd_a, const Vec3& qdd_b, const BaseMotion& base,
                             Vec3& h_a, Vec3& h_b);

/// v_b_foot = J_b_foot qd [m/s] (footVelocity) for a pair on its forward kinematics fk.
void leg3PairFootVelocities(const Leg3PairKinematics& fk, const Vec3& qd_a, const Vec3& qd_b, Vec3& v_a, Vec3& v_b);

/// grfFromTorques3 for a pair on its forward kinematics fk: F = -(J^T)^-1 (tau - h) [N] per leg,
/// the closed form in lanes (the same function as grfFromTorques3's), its fallback per leg.
void leg3PairGroundReactionForces(const Leg3PairKinematics& fk, const Vec3& tau_a, const Vec3& tau_b, const Vec3& h_a,
                                  const Vec3& h_b, Vec3& F_a, Vec3& F_b);

}  // namespace proprio
