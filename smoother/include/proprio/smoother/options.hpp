// Options of the factor-graph smoothers (fixed-lag and batch), with units and defaults; every
// field has a configuration key (smootherOptionsSchema, `proprio config --print-defaults`).
// docs/smoother.md explains the choices.
#pragma once

#include <cmath>
#include <string>
#include <vector>

#include "proprio/core/imu.hpp"
#include "proprio/core/option_schema.hpp"
#include "proprio/factors/imu_preintegration.hpp"
#include "proprio/factors/leg_odometry_factor.hpp"
#include "proprio/factors/terrain_factors.hpp"
#include "proprio/legged/compliance.hpp"
#include "proprio/legged/contact.hpp"
#include "proprio/legged/gap.hpp"
#include "proprio/legged/imu_front_end.hpp"
#include "proprio/legged/initial_state.hpp"
#include "proprio/legged/soft_contact.hpp"
#include "proprio/legged/stance.hpp"
#include "proprio/legged/terrain_map.hpp"

namespace proprio::smoother {

/// The smoothers do not split a stance where the foot comes back elsewhere after a drop
/// (legged::StanceOptions::merge_max_slide_m = 0): on MuJoCo's rigid trot in place (300 s, seed
/// 1) splitting at the feet's scuffs took the terrain-aware fixed-lag smoother's pitch RMSE
/// from 0.109 to 0.191 deg and its ATE from 0.029 to 0.038 m (why was not isolated), while the
/// filter gained (x drift -0.84 -> -0.36 m).
inline legged::StanceOptions smootherStanceDefaults() {
  legged::StanceOptions s;
  s.merge_max_slide_m = 0.0;
  return s;
}

enum class Mode { kFixedLag, kBatch };

struct SmootherOptions {
  Mode mode = Mode::kFixedLag;
  Vec3 gravity_w = Vec3(0.0, 0.0, -kStandardGravity);  ///< g_w [m/s²]
  double keyframe_rate_hz = 20.0;  ///< keyframes per second [Hz], > 0
  double window_s = 1.0;           ///< fixed-lag window [s], >= 1 / keyframe_rate_hz
  /// A longer IMU step is a gap: one held reading in the preintegration (legged/gap.hpp).
  legged::GapOptions gap;

  /// The IMU front end shared with the filter (lever arm, angular-acceleration low-pass).
  legged::ImuFrontEndOptions imu_front_end;
  /// IMU noise for the factors. The accelerometer density equals the filter's KF s_a (a model
  /// noise that absorbs vibration, not the sensor's datasheet density), the gyro density is the
  /// KVH-grade value inflated tenfold.
  factors::ImuNoise imu = [] {
    factors::ImuNoise n;
    n.gyro_noise_density = 3.5e-5;
    n.acc_noise_density = 0.05;
    n.gyro_bias_random_walk = 1e-6;
    n.acc_bias_random_walk = 1e-3;
    return n;
  }();
  double reintegrate_gyro_bias = 2e-3;  ///< [rad/s]
  double reintegrate_acc_bias = 5e-2;   ///< [m/s²]

  /// Leg-odometry noise: the filter's s_lo = 0.003 m/s/√Hz at 1 kHz, 0.095 m/s per sample.
  factors::LegOdometryFactorOptions legodom = [] {
    factors::LegOdometryFactorOptions l;
    l.sigma_v = Vec3::Constant(0.003 * std::sqrt(1000.0));
    l.loss = factors::RobustLoss::kCauchy;
    l.loss_scale = 3.0;
    return l;
  }();
  /// The feet roll (legged/leg_odometry.hpp legRollingVelocity, the robot's foot radii): each leg's
  /// velocity sample gains r omega_foot x up, as the terrain-aware contact points gain the rolling
  /// displacement. false = eq. (8) as the paper's filter has it (a foot centre that stays put).
  bool rolling_feet = true;
  legged::ContactOptions contact;           ///< GRF threshold (the filter's, legged/contact.hpp)
  legged::SoftContactOptions soft_contact;  ///< soft weights about that threshold
  double min_sample_weight = 1e-3;          ///< samples with W below this are not added [-]

  legged::InitialStateOptions init;  ///< the state at the first sample (as the filter's)

  struct Prior {
    double roll_pitch_sigma = 0.02;   ///< [rad] on the initial tilt
    double yaw_sigma = 1e-3;          ///< [rad] (gauge)
    double position_sigma = 1e-3;     ///< [m] (gauge, as the filter's KF)
    double velocity_sigma = 0.1;      ///< [m/s] (as the filter's KF)
    double gyro_bias_sigma = 1e-3;    ///< [rad/s]
    double acc_bias_sigma = 0.05;     ///< [m/s²]
  } prior;

  /// Terrain-aware estimation (docs/terrain.md): each stance of each foot gets a foothold (the
  /// unloaded surface point) tied to the base by the leg kinematics at its contact samples, a
  /// compliance law that lets the contact point sink under the measured load, with its
  /// parameters estimated per stance (random walk from stance to stance), and terrain height
  /// continuity between a new foothold and the nearest earlier one. Replaces the leg-velocity
  /// factors.
  struct Terrain {
    bool enabled = false;
    legged::ComplianceOptions compliance;  ///< law and exponent
    /// Contact-point samples per second and foot, and the compliance law's integration rate [Hz], > 0.
    double sample_rate_hz = 100.0;
    factors::FootholdFactorOptions foothold;  ///< per-sample contact-point noise and robust loss
    /// The leg-velocity samples stay, weighted by 1 / (1 + (d_static / this)^2) with d_static the
    /// law's static sinkage under the foot's current load: where the ground barely gives (rigid
    /// ground, rubber pads) the foot is still and the velocity model right [m], > 0.
    double still_sinkage_m = 0.003;
    /// And by 1 / (1 + (dv_up / this)^2), dv_up the vertical difference between the leg's velocity
    /// and the IMU-predicted one: a foot sinking into ground whose law is not learnt yet (the first
    /// stances on foam) reads as the base rising at the sink rate [m/s], > 0.
    double still_speed_mps = 0.05;
    /// The contact-point samples' horizontal sigma grows with the law's static sinkage:
    /// sigma_xy = foothold.sigma_m + this * d_static. A foot sunk into soft ground moves sideways
    /// with it (shear, not modelled); on rigid ground (1 mm) nearly sigma_m [-], >= 0.
    double foothold_sigma_xy_per_sinkage = 0.0;
    double walk_sigma_log_k = 0.2;   ///< random walk of log k from stance to stance [-], > 0
    double walk_sigma_log_c = 0.3;   ///< of log c [-], > 0
    double walk_loss_scale = 2.0;    ///< Cauchy scale of the walk [sigma] (the terrain may change), > 0
    double prior_stiffness = 1e5;    ///< k of the first stance's prior [N/m^n], > 0
    double prior_damping = 1e4;      ///< c of that prior [N s/m^(n+1)], > 0
    double prior_sigma_log = 4.0;    ///< its sigma of log k and log c [-], > 0
    legged::TerrainHeightOptions height;  ///< height continuity of footholds
    legged::StanceOptions stance = smootherStanceDefaults();  ///< stance segmentation of the contact flags
  } terrain;

  struct Solver {
    int max_iterations = 1;         ///< per keyframe solve (fixed-lag; warm-started Gauss-Newton-like steps) [-]
    bool dense = false;             ///< fixed-lag: DENSE_NORMAL_CHOLESKY instead of SuiteSparse
    int batch_max_iterations = 30;  ///< per batch solve [-]
    int batch_reweight_passes = 0;  ///< batch: re-weight the soft contacts from the solution and solve again [-]
    bool covariance = true;         ///< output the marginal covariance of the newest keyframe
  } solver;

  /// Throws InputError(kBadOption) naming the field.
  void validate() const;

  /// The defaults of the terrain-aware variants (`smoother_terrain`, `batch_terrain`) in `mode`:
  /// terrain.enabled; 10 Hz keyframes (the contact points tie the states together well enough,
  /// and the stance variables make each keyframe's solve dearer); the GRF with the legs' inertia
  /// removed (contact.inertia), the compliance law's load (docs/terrain.md).
  static SmootherOptions terrainAware(Mode mode);
};

/// Every configuration key of SmootherOptions (core/option_schema.hpp).
std::vector<config::OptionEntry> smootherOptionsSchema(SmootherOptions& o);

/// Reads a `smoother:` / `batch:` section over `base` (its mode and defaults) and validates it
/// (errors name `file` and the node's line and column).
SmootherOptions smootherOptionsFromYaml(const YAML::Node& section, const std::string& file, SmootherOptions base);
/// The same over the defaults of `mode`.
inline SmootherOptions smootherOptionsFromYaml(const YAML::Node& section, const std::string& file, Mode mode) {
  SmootherOptions o;
  o.mode = mode;
  return smootherOptionsFromYaml(section, file, o);
}
/// The documented YAML of every option (without the section key); reading it back gives the
/// same options bit for bit.
std::string smootherOptionsToYaml(const SmootherOptions& options);

}  // namespace proprio::smoother
