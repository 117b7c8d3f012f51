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
#include "proprio/legged/contact.hpp"
#include "proprio/legged/imu_front_end.hpp"
#include "proprio/legged/initial_state.hpp"
#include "proprio/legged/soft_contact.hpp"

namespace proprio::smoother {

enum class Mode { kFixedLag, kBatch };

struct SmootherOptions {
  Mode mode = Mode::kFixedLag;
  Vec3 gravity_w = Vec3(0.0, 0.0, -kStandardGravity);  ///< g_w [m/s²]
  double keyframe_rate_hz = 20.0;  ///< keyframes per second [Hz], > 0
  double window_s = 1.0;           ///< fixed-lag window [s], >= 1 / keyframe_rate_hz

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

  struct Solver {
    int max_iterations = 1;         ///< per keyframe solve (fixed-lag; warm-started Gauss-Newton-like steps) [-]
    bool dense = false;             ///< fixed-lag: DENSE_NORMAL_CHOLESKY instead of SuiteSparse
    int batch_max_iterations = 30;  ///< per batch solve [-]
    int batch_reweight_passes = 0;  ///< batch: re-weight the soft contacts from the solution and solve again [-]
    bool covariance = true;         ///< output the marginal covariance of the newest keyframe
  } solver;

  /// Throws InputError(kBadOption) naming the field.
  void validate() const;
};

/// Every configuration key of SmootherOptions (core/option_schema.hpp).
std::vector<config::OptionEntry> smootherOptionsSchema(SmootherOptions& o);

/// Reads a `smoother:` / `batch:` section over the defaults of `mode` and validates it (errors
/// name `file` and the node's line and column).
SmootherOptions smootherOptionsFromYaml(const YAML::Node& section, const std::string& file, Mode mode);
/// The documented YAML of every option (without the section key); reading it back gives the
/// same options bit for bit.
std::string smootherOptionsToYaml(const SmootherOptions& options);

}  // namespace proprio::smoother
