// HyQ trotting simulator: synthetic logs (dataset format v1) with ground truth, on rigid ground,
// on a viscoelastic foam block, or crossing from one to the other. The model and its equations are
// written down in datasets/SIMULATION.md; this header states the interface and the units.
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
#include <string>
#include <string_view>
#include <vector>

#include "proprio/core/so3.hpp"
#include "proprio/datasets/dataset.hpp"

namespace proprio::sim {

enum class Terrain { kRigid, kSoft, kMixed };
enum class Motion { kTrotInPlace, kForwardBackward, kSideToSide, kYaw, kMixed };
enum class ImuGrade { kKvh1775, kGx5 };

/// Parsers accept the CLI spellings ("rigid", "soft", "mixed"; "trot_in_place",
/// "forward_backward", "side_to_side", "yaw", "mixed"; "kvh1775", "gx5") and throw
/// InputError(kBadOption) otherwise. toString() gives the same spellings back.
Terrain parseTerrain(std::string_view s);
Motion parseMotion(std::string_view s);
ImuGrade parseImuGrade(std::string_view s);
std::string_view toString(Terrain t);
std::string_view toString(Motion m);
std::string_view toString(ImuGrade g);

/// Noise figures of one IMU grade. Densities per sqrt(Hz); discrete sigma at 1 kHz is
/// density * sqrt(1000). The bias random walk is the derivative density of the bias.
struct ImuNoise {
  double gyro_noise_density = 0.0;   ///< [rad/s/sqrt(Hz)]
  double gyro_bias_walk = 0.0;       ///< [rad/s^2/sqrt(Hz)]
  double gyro_turn_on_bias = 0.0;    ///< sigma of the constant per-axis bias drawn at start [rad/s]
  double acc_noise_density = 0.0;    ///< [m/s^2/sqrt(Hz)]
  double acc_bias_walk = 0.0;        ///< [m/s^3/sqrt(Hz)]
  double acc_turn_on_bias = 0.0;     ///< [m/s^2]
};
/// The figures used for a grade (from /work/shared/reference/hyq.md; see SIMULATION.md).
ImuNoise imuNoiseFor(ImuGrade grade);

/// Every field of the model (SIMULATION.md). The defaults are the tuned set that tests/sim
/// checks; the trunk controller is tuned for the shipped motions, not a general controller.
struct SimOptions {
  Terrain terrain = Terrain::kRigid;
  Motion motion = Motion::kTrotInPlace;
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

  // --- robot body -------------------------------------------------------------------------
  double gravity_mps2 = 9.80665;  ///< |g| [m/s^2]
  double foot_mass_kg = 1.0;      ///< unsprung mass per leg (lower leg + foot) [kg]
  double structure_freq_hz = 35.0;   ///< trunk structural (bending) mode [Hz]
  double structure_damping = 0.07;   ///< its damping ratio [-]
  double structure_mass_kg = 40.0;   ///< its modal mass [kg]: deflection = force / (m w^2)

  // --- leg impedance (force applied between trunk and foot mass) ---------------------------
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

  // --- rigid ground -----------------------------------------------------------------------
  double ground_stiffness_npm = 8e5;    ///< normal contact stiffness [N/m], >= 1e5
  double ground_damping_nspm = 1800.0;  ///< normal contact damping [N s/m]
  double ground_shear_stiffness_npm = 5e5;  ///< tangential stick stiffness [N/m]
  double ground_shear_damping_nspm = 1500.0;  ///< [N s/m]
  double ground_friction = 0.9;         ///< Coulomb coefficient of the real ground [-]

  // --- foam block (on the rigid floor) ----------------------------------------------------
  double foam_size_x_m = 1.6, foam_size_y_m = 1.2, foam_height_m = 0.20;  ///< [m]
  double foam_stiffness_npm = 2400.0;   ///< low-strain stiffness k0 [N/m]
  double foam_densification = 2.7;      ///< a in f = k0 d (1 + a xi^3 / (1 - xi)), xi = d / H [-]
  double foam_relaxing_stiffness_npm = 4800.0;  ///< k1 of the Maxwell branch [N/m]
  double foam_relaxing_damping_nspm = 240.0;    ///< c1 of the Maxwell branch [N s/m]
  double foam_compression_damping_nspm = 60.0;  ///< c_c, contact damping [N s/m]
  double foam_shear_stiffness_npm = 4000.0;  ///< in-plane stiffness [N/m]
  double foam_shear_damping_nspm = 150.0;    ///< in-plane damping [N s/m]
  double foam_friction = 0.8;           ///< Coulomb limit of the in-plane force [-]

  // --- integration ------------------------------------------------------------------------
  int substeps = 4;  ///< integration sub-steps per 1 ms sample (h = 1 ms / substeps), 1..50

  // --- sensors ----------------------------------------------------------------------------
  double encoder_abs_counts = 4096;      ///< absolute encoder counts per revolution (start-up)
  double encoder_abs_noise_rad = 1.05e-3;  ///< absolute encoder transition noise (0.06 deg) [rad]
  double encoder_inc_counts = 80000;     ///< incremental counts per revolution
  double qd_filter_hz = 100.0;           ///< cut-off of the joint-velocity differentiator [Hz]
  double torque_noise_nm = 0.4;          ///< white torque noise, every joint [N m]
  double mocap_position_noise_m = 1e-3;  ///< per axis [m]
  double mocap_attitude_noise_rad = 1.7e-3;  ///< per axis, right perturbation [rad]

  void validate() const;
};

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
};

/// Counters over the whole run.
struct SimStats {
  std::size_t samples = 0;
  std::size_t joint_limit_violations = 0;  ///< joint samples outside [lower, upper]
  std::size_t ik_failures = 0;             ///< IK solves that did not converge to 1e-10 m
  std::size_t friction_slips = 0;          ///< sub-steps with a stance foot sliding
  double max_ground_penetration_m = 0.0;   ///< rigid contact
  double max_foam_compression_m = 0.0;
};

struct SimResult {
  data::Dataset dataset;
  SimTruth truth;
  SimStats stats;
};

/// Runs the simulation. `progress` (optional) is called with the completed fraction in [0, 1]
/// every ~1 % of the run. Throws InputError(kBadOption) for invalid options.
SimResult simulate(const SimOptions& options, const std::function<void(double fraction)>& progress = {});

}  // namespace proprio::sim
