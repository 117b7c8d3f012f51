// HyQ trotting simulator with two engines: synthetic logs (dataset format v1) with ground truth.
// The home-made engine (a lumped trunk with point-mass feet, SIMULATION.md §1-9) and the MuJoCo
// engine (full rigid-body robot built from the robot model, SIMULATION.md §11) run the same
// scenarios (scenario.hpp, SIMULATION.md §10) with the same gait, motions and sensor models
// (sensors.hpp). This header states the interface and the units.
//
// Frames (docs/conventions.md): w = world, z up, g_w = (0, 0, -gravity_mps2); b = base (trunk);
// imu = the IMU frame of the chosen grade's mount in the robot model.
//
// Time: the log starts at t = 0. Sample k of every 1 kHz stream is at t_k = k * 1e-3 s. An IMU
// sample at t_k is the mean of the (ideal) reading over (t_k - 1 ms, t_k], as a strapdown IMU
// reports it; joints, contacts and SimTruth are instantaneous values at t_k. The motion-capture
// ground truth is every 4th sample (250 Hz).
//
// Deterministic: the same options give bit-identical results (one std::mt19937_64 per noise
// source, seeded from `seed` and the source's index).
#pragma once

#include <cstdint>
#include <functional>
#include <memory>
#include <string>
#include <string_view>
#include <vector>

#include "proprio/core/so3.hpp"
#include "proprio/datasets/dataset.hpp"
#include "proprio/sim/events.hpp"
#include "proprio/sim/mujoco.hpp"
#include "proprio/sim/scenario.hpp"
#include "proprio/sim/sensors.hpp"

namespace proprio::sim {

enum class ImuGrade { kKvh1775, kGx5 };
/// The simulation engine: the home-made lumped-trunk model or MuJoCo.
enum class Engine { kHome, kMujoco };

/// Parsers accept the CLI spellings ("kvh1775", "gx5"; "home", "mujoco") and throw
/// InputError(kBadOption) otherwise (parseTerrain and parseMotion: scenario.hpp).
ImuGrade parseImuGrade(std::string_view s);
Engine parseEngine(std::string_view s);
std::string_view toString(ImuGrade g);
std::string_view toString(Engine e);

/// The figures used for a grade (from /work/shared/reference/hyq.md; see SIMULATION.md).
ImuNoise imuNoiseFor(ImuGrade grade);

/// Every field of the model (SIMULATION.md). The defaults are the tuned set that tests/sim
/// checks; the trunk controller is tuned for the shipped motions, not a general controller.
/// Fields marked [home] apply to the home-made engine only; MuJoCo's own fields are in `mujoco`.
struct SimOptions {
  Engine engine = Engine::kHome;
  /// A scenario name (listScenarios(), SIMULATION.md §10); empty = the legacy pair terrain/motion.
  std::string scenario;
  Terrain terrain = Terrain::kRigid;           ///< legacy terrain (used when scenario is empty)
  Motion motion = Motion::kTrotInPlace;        ///< legacy motion (used when scenario is empty)
  double duration_s = 300.0;   ///< length of the log [s], > 0
  std::uint64_t seed = 1;      ///< seeds every noise source
  ImuGrade imu = ImuGrade::kKvh1775;

  // --- gait -------------------------------------------------------------------------------
  double step_frequency_hz = 1.4;  ///< trot cycles per second [Hz]
  double duty_factor = 0.65;       ///< stance fraction of a cycle, in (0.5, 0.9)
  double step_height_m = 0.12;     ///< swing apex above the higher end, at most this above the nominal foot level [m]
  double settle_s = 1.0;           ///< four-leg stance before the first swing [s]
  double load_ramp_s = 0.015;      ///< a new stance foot's load share ramps in over this time from its detected contact [s]
  double unload_ramp_s = 0.03;     ///< a stance foot's share ramps out over this time once every newer stance foot is in contact, and at the latest before lift-off [s]
  double handover_load_fraction = 0.25; ///< a foot unloads once every newer stance foot carries this fraction of M g / n_stance [-]
  double touchdown_speed_mps = 0.35;  ///< downward speed at the end of a swing trajectory [m/s]
  bool sensor_noise = true;        ///< false: ideal sensors (exact q, qd, tau, noise-free IMU and mocap)

  // --- robot body [home] ------------------------------------------------------------------
  double gravity_mps2 = 9.80665;  ///< |g| [m/s^2]
  double foot_mass_kg = 1.0;      ///< unsprung mass per leg (lower leg + foot) [kg]
  double structure_freq_hz = 35.0;   ///< trunk structural (bending) mode [Hz]
  double structure_damping = 0.07;   ///< its damping ratio [-]
  double structure_mass_kg = 40.0;   ///< its modal mass [kg]: deflection = force / (m w^2)

  // --- leg impedance (force applied between trunk and foot mass) [home] --------------------
  double swing_stiffness_npm = 12000.0;   ///< swing Cartesian stiffness [N/m]
  double swing_damping_nspm = 220.0;      ///< swing Cartesian damping [N s/m]
  double stance_damping_nspm = 1500.0;    ///< stance damping of the foot velocity relative to the trunk [N s/m]
  double stance_stiffness_npm = 3000.0;    ///< stance stiffness about the contact point [N/m]

  // --- trunk controller -------------------------------------------------------------------
  double height_m = 0.0;  ///< base height above the stance feet centres [m]; 0 = the nominal stance's
  double kp_height = 160.0, kd_height = 24.0;  ///< [1/s^2], [1/s]
  double kp_xy = 80.0, kd_xy = 18.0;           ///< horizontal position PD [1/s^2], [1/s]
  double kp_att = 250.0, kd_att = 30.0;        ///< roll/pitch/yaw PD [1/s^2], [1/s]
  double placement_gain_s = 0.08;  ///< foot placement feedback on the velocity error [s]
  double placement_position_gain = 1.0;  ///< position error -> desired velocity in the placement [1/s]
  double friction_coeff = 0.7;     ///< friction cone used by the controller [-]
  double touchdown_normal_force_n = 120.0;  ///< smallest commanded normal force, first half of a stance [N] (SIMULATION.md §3)
  double touchdown_force_hold_s = 0.03;  ///< the floor holds this long after the detected contact, within the first half of the stance [s]
  double min_normal_force_n = 0.0;  ///< smallest commanded normal force, second half of a stance (0: an unloaded foot only rests) [N]

  // --- rigid ground (legacy terrains; scenarios carry their own, world.hpp) ---------------
  double ground_stiffness_npm = 8e5;    ///< normal contact stiffness [N/m], >= 1e5
  double ground_damping_nspm = 1800.0;  ///< normal contact damping [N s/m]
  double ground_shear_stiffness_npm = 5e5;  ///< tangential stick stiffness [N/m]
  double ground_shear_damping_nspm = 1500.0;  ///< [N s/m]
  double ground_friction = 0.9;         ///< Coulomb coefficient of the real ground [-]

  // --- foam block (on the rigid floor; legacy terrains and the home engine's kFoam law) ----
  double foam_size_x_m = 1.6, foam_size_y_m = 1.2, foam_height_m = 0.20;  ///< [m]
  double foam_stiffness_npm = 2400.0;   ///< low-strain stiffness k0 [N/m]
  double foam_densification = 2.7;      ///< a in f = k0 d (1 + a xi^3 / (1 - xi)), xi = d / H [-]
  double foam_relaxing_stiffness_npm = 4800.0;  ///< k1 of the Maxwell branch [N/m]
  double foam_relaxing_damping_nspm = 240.0;    ///< c1 of the Maxwell branch [N s/m]
  double foam_compression_damping_nspm = 60.0;  ///< c_c, contact damping [N s/m]
  double foam_shear_stiffness_npm = 4000.0;  ///< in-plane stiffness [N/m]
  double foam_shear_damping_nspm = 150.0;    ///< in-plane damping [N s/m]
  double foam_friction = 0.8;           ///< Coulomb limit of the in-plane force [-]

  // --- integration [home] -----------------------------------------------------------------
  int substeps = 4;  ///< integration sub-steps per 1 ms sample (h = 1 ms / substeps), 1..50

  // --- sensors ----------------------------------------------------------------------------
  double encoder_abs_counts = 4096;      ///< absolute encoder counts per revolution (start-up)
  double encoder_abs_noise_rad = 1.05e-3;  ///< absolute encoder transition noise (0.06 deg) [rad]
  double encoder_inc_counts = 80000;     ///< incremental counts per revolution
  double qd_filter_hz = 100.0;           ///< cut-off of the joint-velocity differentiator [Hz]
  double torque_noise_nm = 0.4;          ///< white torque noise, every joint [N m]
  double mocap_position_noise_m = 1e-3;  ///< per axis [m]
  double mocap_attitude_noise_rad = 1.7e-3;  ///< per axis, right perturbation [rad]
  // Foot force sensors (feet.csv: <leg>.force raw, <leg>.contact the true flag; SIMULATION.md §7)
  double foot_force_offset = 20.0;         ///< reading at zero load [sensor units]
  double foot_force_scale = 0.5;           ///< [N per sensor unit], > 0
  double foot_force_noise_n = 3.0;         ///< white noise on the force [N], >= 0
  double foot_force_saturation_n = 1500.0; ///< largest force the sensor reads [N], > 0
  bool write_feet = true;                  ///< false: no feet.csv (the dataset's feet stream empty)

  // --- MuJoCo engine ----------------------------------------------------------------------
  MujocoOptions mujoco;

  // --- scenario events (events.hpp, SIMULATION.md §13) ------------------------------------
  /// Pushes (both engines) and slipping feet (home engine only), in any order; each within the log.
  std::vector<SimEvent> events;

  void validate() const;
};

/// The sensor figures of SimOptions (sensors.hpp).
SensorSpec sensorSpec(const SimOptions& o);

/// The scenario a SimOptions describes: makeScenario(o.scenario, o.duration_s), or for an empty
/// name the legacy terrain/motion pair (floor at z = 0, the foam block of the foam_* fields at the
/// origin for `soft` and at x = 1.9 m for `mixed`).
Scenario resolveScenario(const SimOptions& o);

/// Ground truth at 1 kHz, index k = the k-th sample of imu.csv / joints.csv / contacts.csv.
struct SimTruth {
  std::vector<double> t;
  std::vector<Vec3> p_w_b;      ///< base origin [m]
  std::vector<Mat3> R_w_b;
  std::vector<Vec3> v_w_b;      ///< [m/s]
  std::vector<Vec3> omega_b;    ///< [rad/s]
  std::vector<Vec3> domega_b;   ///< [rad/s^2]
  std::vector<Vec3> a_w_b;      ///< acceleration of the base origin, world [m/s^2]
  /// The trunk's structural mode: deflection of the IMU mount along base z relative to the
  /// rigid trunk (static sag included) and its rate. The IMU sees its acceleration; the
  /// rigid-body truth above does not include it.
  std::vector<double> mount_deflection_m, mount_deflection_rate_mps;
  Eigen::MatrixXd q, qd, qdd;   ///< joints x samples, model order [rad, rad/s, rad/s^2]
  /// Per leg (model order), per sample: foot centre, its velocity, the force the ground exerts
  /// on the foot (world) and the contact flag (1 when that force is non-zero).
  std::vector<std::vector<Vec3>> p_w_foot, v_w_foot, F_w_foot;
  std::vector<std::vector<std::uint8_t>> contact;
  /// Per leg, per sample: 1 when the foot is over the foam block.
  std::vector<std::vector<std::uint8_t>> on_foam;
  /// Per leg, per sample: 1 when the gait schedules stance.
  std::vector<std::vector<std::uint8_t>> scheduled_stance;
  /// Per leg, per sample: the ground kind under the foot (index into SimResult::world.kinds).
  std::vector<std::vector<std::uint8_t>> terrain;
  /// Per leg, per sample: sinkage = rest (undeformed) surface height under the foot minus the
  /// foot's lowest point z_foot - r [m]; > 0 below the rest surface, < 0 above it (swing).
  std::vector<std::vector<double>> sinkage_m;
  /// Per leg, per sample: height of the actual (deformed) surface under the foot [m]: the foot's
  /// lowest point while in contact; otherwise the rest surface minus the dent that has not
  /// recovered yet (slow foam), else the rest surface.
  std::vector<std::vector<double>> surface_z_m;
};

/// Per ground kind of the world, measured over the run (SIMULATION.md §10.2).
struct GroundStats {
  std::size_t stance_samples = 0;  ///< foot samples in contact on this kind
  double mean_stance_load_n = 0.0; ///< mean normal force over them [N]
  double mean_sinkage_m = 0.0;     ///< mean sinkage over them [m]
  /// The law's secant stiffness at the mean stance load [N/m] (static, from the law's
  /// parameters; for MuJoCo's compliant contact the converted K), 0 without stance samples.
  double secant_stiffness_npm = 0.0;
};

/// Counters over the whole run. IK, slips and the penetration maxima are the home-made engine's
/// (0 in MuJoCo runs, whose joints are states and whose contacts are MuJoCo's).
struct SimStats {
  std::size_t samples = 0;
  std::size_t joint_limit_violations = 0;  ///< joint samples outside [lower, upper]
  std::size_t ik_failures = 0;             ///< IK solves that did not converge to 1e-10 m [home]
  std::size_t friction_slips = 0;          ///< sub-steps with a stance foot sliding [home]
  double max_ground_penetration_m = 0.0;   ///< rigid contact [home]
  double max_foam_compression_m = 0.0;     ///< [home]
  /// MuJoCo: contact steps whose law was softened to stay stable at the time step (a light foot
  /// on stiff ground; SIMULATION.md §11.3). 0 for HyQ on every scenario.
  std::size_t contact_laws_limited = 0;
};

struct SimResult {
  data::Dataset dataset;
  SimTruth truth;
  SimStats stats;
  Scenario scenario;                  ///< what was simulated (world, motion)
  std::vector<GroundStats> ground;    ///< per kind of scenario.world.kinds
};

/// Runs the simulation with the engine of the options. `progress` (optional) is called with the
/// completed fraction in [0, 1] every ~1 % of the run. Throws InputError(kBadOption) for invalid
/// options. `robot` (MuJoCo engine only; default the shipped HyQ) is any robot model whose legs
/// all have three joints.
SimResult simulate(const SimOptions& options, const std::function<void(double fraction)>& progress = {},
                   std::shared_ptr<const RobotModel> robot = nullptr);

}  // namespace proprio::sim
