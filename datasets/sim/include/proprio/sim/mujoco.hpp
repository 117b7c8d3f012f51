// The MuJoCo engine's options (datasets/SIMULATION.md §11): a full rigid-body robot built from
// proprio's robot model (URDF + robot config) with a free-floating base, simulated by Debian's
// MuJoCo 2.2.2 (libmujoco-dev). Run it through simulate() with SimOptions::engine =
// Engine::kMujoco. No MuJoCo header is included here.
#pragma once

#include <string>

namespace proprio {
class RobotModel;
}

namespace proprio::sim {

struct World;
struct SimOptions;

struct MujocoOptions {
  // --- integration ------------------------------------------------------------------------
  double timestep_s = 0.0005;  ///< physics step [s]; 1 ms must be a whole number of steps (<= 20)

  // --- contact (every foot contact; the ground's K, B come from the scenario's kinds) -----
  /// Impedance d of MuJoCo's soft constraint (solimp = (d, d, 1 mm, 0.5, 2), constant) [-].
  /// The normal penetration then obeys r'' + B_s r' + K_s r = (1 - d) a0 with solref =
  /// (-K_s, -B_s); proprio sets K_s = K (1 - d) / m_eff and B_s = B (1 - d) / m_eff per foot and
  /// step, m_eff the foot's effective mass along z, so that the static law is F = K r (+ B r').
  double contact_impedance = 0.5;
  double impratio = 100.0;  ///< friction-to-normal impedance ratio (elliptic cones) [-]
  int solver_iterations = 50;
  double solver_tolerance = 1e-10;

  // --- joints (the URDF gives no damping or friction; applied to every leg joint) ---------
  double joint_damping_nmsprad = 0.0;  ///< viscous joint damping [N m s/rad]
  double joint_friction_nm = 0.0;      ///< dry joint friction (MuJoCo frictionloss) [N m]
  double joint_armature_kgm2 = 0.0;    ///< reflected rotor inertia [kg m^2]
  bool torque_limits = true;           ///< clamp each actuator to the URDF effort limit

  // --- controller (full body; the gait and trunk controller are the shared ones, §3) ------
  double swing_bandwidth_hz = 12.0;   ///< swing joint PD: Kp = M_jj (2 pi f)^2 [Hz]
  double swing_damping_ratio = 0.9;   ///< Kd = 2 zeta M_jj (2 pi f) [-]
  double swing_blend_s = 0.015;       ///< the swing PD blends in from the stance torque over this time after lift-off [s]
  /// Smallest normal force a bearing stance foot presses with [N]: the bias forces hold the leg's
  /// weight, so an unloaded foot would float; this is its weight on the ground (the home engine's
  /// point foot rests with m_f g = 10 N).
  double rest_force_n = 10.0;

  // --- slow foam tiles (GroundLaw::kFoamSlow) -------------------------------------------------
  double tile_size_m = 0.2;      ///< tile side [m]
  int tile_patch = 1;            ///< n x n tiles around each start foothold on the slow foam (1..5)
  double tile_mass_kg = 0.2;     ///< mass of each of a tile's two bodies [kg]
  /// Contact law between a foot and a tile top (in series with the foam's layers) [N/m], [N s/m]:
  /// stiff against the foam, soft enough for the light tile at the time step.
  double tile_contact_stiffness_npm = 1e5;
  double tile_contact_damping_nspm = 100.0;

  void validate() const;
};

/// The MJCF text the MuJoCo engine builds for a robot model and a world (exposed for tests and
/// for inspection with MuJoCo's own tools): bodies "base" (free joint "root") and
/// "<leg>_link<i>" with the model's joint names, foot geoms and sites "<leg>_foot", the IMU site
/// "imu" at the mount named `imu` (default: the robot's first IMU), one motor per joint. The
/// base is at the world origin, level, every joint at 0.
std::string mujocoModelXml(const RobotModel& robot, const World& world, const SimOptions& o, const std::string& imu = "");

}  // namespace proprio::sim
