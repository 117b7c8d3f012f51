// The trot shared by both engines (SIMULATION.md §2-3): reference motion, gait schedule, load
// hand-over, swing trajectories and foot placement, the trunk wrench and its distribution over
// the stance feet. Engine-independent: an engine supplies the base state, each foot's position
// and velocity and the ground force under it, and turns the commanded foot forces and swing
// references into its own actuation (point-mass leg forces in the home engine, joint torques in
// MuJoCo). Internal header of proprio::sim.
#pragma once

#include <array>
#include <functional>
#include <vector>

#include "proprio/core/leg_kinematics.hpp"
#include "proprio/core/so3.hpp"
#include "proprio/sim/scenario.hpp"
#include "proprio/sim/simulator.hpp"

namespace proprio::sim::detail {

using Vec2 = Eigen::Vector2d;
using Mat6 = Eigen::Matrix<double, 6, 6>;
using Vec6 = Eigen::Matrix<double, 6, 1>;

inline constexpr double kPi = 3.14159265358979323846;

// Quintic with boundary values (position, velocity, acceleration) at 0 and T, evaluated at tau.
struct Quintic {
  std::array<double, 6> c{};
  static Quintic make(double p0, double v0, double a0, double p1, double v1, double a1, double T);
  void eval(double t, double& p, double& v, double& a) const {
    p = c[0] + t * (c[1] + t * (c[2] + t * (c[3] + t * (c[4] + t * c[5]))));
    v = c[1] + t * (2 * c[2] + t * (3 * c[3] + t * (4 * c[4] + t * 5 * c[5])));
    a = 2 * c[2] + t * (6 * c[3] + t * (12 * c[4] + t * 20 * c[5]));
  }
};

/// S(x) = 10x^3 - 15x^4 + 6x^5 on x clamped to [0, 1].
double smoothstep(double x);

/// §2 Reference motion: base position (x, y) and yaw in the world.
struct Reference {
  Vec3 p = Vec3::Zero();  // x, y, yaw
  Vec3 v = Vec3::Zero();
};

class MotionPlan {
 public:
  MotionPlan(const MotionSpec& spec, double settle_s) : spec_(spec), settle_(settle_s) {}
  /// Position and (central-difference) velocity at t.
  Reference at(double t) const;
  /// The legacy crossing of `mixed` terrain, an 80 s cycle.
  static constexpr double kCycle = 80.0;

 private:
  Vec3 position(double t) const;
  double crossing(double tm) const;
  MotionSpec spec_;
  double settle_;
};

/// Base state, world frame (docs/conventions.md).
struct BaseState {
  Vec3 p_w_b = Vec3::Zero();
  Vec3 v_w_b = Vec3::Zero();
  Mat3 R_w_b = Mat3::Identity();
  Vec3 omega_b = Vec3::Zero();
};

/// Gait and swing state of one leg, shared by the engines.
struct LegGait {
  Vec3 x = Vec3::Zero();  // foot centre, world [m]
  Vec3 v = Vec3::Zero();  // [m/s]
  Vec3 F_ground = Vec3::Zero();  // force of the ground on the foot, world [N] (last known)
  Vec3 F_cmd = Vec3::Zero();     // commanded ground force (held over the 1 ms control period)
  bool stance = true;
  bool latched = false;  // stance contact point recorded
  Vec3 x_contact = Vec3::Zero();
  double share = 1.0;    // load share weight s in (0, 1]
  bool loading = false;  // first half of the stance
  // §3 hand-over: times of the scheduled touchdown, of the detected contact and of the start of
  // this leg's unloading (once every newer stance leg is in contact).
  double t_stance = -1e300, t_contact = 0.0, t_handover = 0.0;
  bool handover = false;
  // swing
  double t_lo = 0.0, T_sw = 0.0;
  Vec3 x_lo = Vec3::Zero();
  Vec3 x_td = Vec3::Zero();
  Quintic zup, zdown;
  double z_apex = 0.0;
};

/// §3 Gait schedule, hand-over, swing planning and force distribution.
class TrotGait {
 public:
  /// `touchdown_z(target)`: the height of a swing's touchdown target at (x, y) of `target`.
  TrotGait(const SimOptions& o, const TerrainFollowing& following, const MotionPlan& plan, const RobotModel& model,
           std::vector<Vec3> p_b_nom, std::function<double(const Vec3& target)> touchdown_z);

  int numLegs() const { return static_cast<int>(p_b_nom_.size()); }
  const std::vector<Vec3>& nominalFeet() const { return p_b_nom_; }
  double period() const { return T_; }
  double swingTime() const { return T_sw_; }

  /// Scheduled stance or swing of leg l at time t; `share` is the schedule's bound on the load
  /// share, which is zero at lift-off.
  void schedule(double t, int l, bool& stance, double& share, double& phase_time, bool& loading) const;
  /// The gait-schedule step at t: stance/swing transitions (plans a swing at each lift-off).
  void updateSchedule(double t, std::vector<LegGait*>& legs, const BaseState& base) const;
  /// The load hand-over of §3 (shares from the contact events); M the mass the shares split [kg].
  void updateShares(double t, std::vector<LegGait*>& legs, double M) const;
  /// Plans a swing at lift-off time t for leg l.
  void planSwing(double t, int l, LegGait& s, const BaseState& base) const;
  /// Swing reference of a leg at time t.
  static void swingReference(const LegGait& s, double t, Vec3& x, Vec3& v, Vec3& a);
  /// A stance leg carries load once its contact is detected (during settling: always).
  bool bearing(const LegGait& s) const {
    return s.stance && (s.latched || s.F_ground.z() > 0.0 || s.t_stance < o_.settle_s);
  }
  /// The velocity the stance damping D_st pulls a stance foot at x towards (§3): the trunk point's
  /// velocity v_att, minus (damp_relative_to_plan) the velocity the plan gives that point.
  Vec3 stanceDampingTarget(double t, const Vec3& x, const BaseState& base) const;
  /// Weighted minimum-norm distribution of the wrench (about the base origin, world) over the
  /// bearing legs, then the touchdown floor and the friction cone; sets F_cmd.
  void distribute(double t, const Vec6& wrench, const Vec3& p_w_b, std::vector<LegGait*>& legs) const;

 private:
  const SimOptions& o_;
  TerrainFollowing following_;
  const MotionPlan& plan_;
  std::vector<Vec3> p_b_nom_;
  std::function<double(const Vec3&)> touchdown_z_;
  std::vector<double> phase_offset_;
  double T_, T_st_, T_sw_;
};

/// §3 Trunk controller: the desired wrench about the base origin (world).
class TrunkController {
 public:
  /// M_ctrl, c_b, I_o: the controlled body (mass [kg], CoM and inertia about the base origin in
  /// the base frame); height_ref the base height above the stance feet [m].
  TrunkController(const SimOptions& o, const TerrainFollowing& following, double M_ctrl, const Vec3& c_b,
                  const Mat3& I_o, double height_ref, double z_ground0);
  /// Updates the stance-feet height (and slope) low-passes at 1 kHz and returns the wrench.
  /// gravity_mass: the mass whose weight the stance feet carry [kg].
  Vec6 wrench(const Reference& ref, const BaseState& base, const std::vector<LegGait*>& legs, double gravity_mass);
  double groundHeight() const { return z_ground_est_; }

 private:
  const SimOptions& o_;
  TerrainFollowing following_;
  double M_;
  Vec3 c_b_;
  Mat3 I_o_;
  double height_ref_;
  double z_ground_est_;
  double slope_est_ = 0.0;
};

/// Newton's method on core's forward kinematics: the leg angles q whose foot is at p_b_foot,
/// from the warm start in q (updated). Returns the final error norm [m].
double solveLegIk(const Leg& leg, const Vec3& p_b_foot, LegVector& q, LegWorkspace& ws, LegJacobian& J);

}  // namespace proprio::sim::detail
