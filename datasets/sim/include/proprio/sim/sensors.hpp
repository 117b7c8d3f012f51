// Sensor models shared by both engines (datasets/SIMULATION.md §7): what the robot's IMU,
// encoders, torque sensors and the motion-capture system report for the true motion. One
// implementation: the home-made engine and the MuJoCo engine call the same code with the same
// seeds, so a log's noise depends only on (options, seed), not on the engine.
//
// Every noise source has its own std::mt19937_64, seeded from (seed, source index): indices 1-8
// are gyro white noise, acc white noise, gyro bias walk, acc bias walk, turn-on biases, absolute
// encoder, torque, mocap; 9 the foot force sensors. The physics never sees the noise.
//
// Time: every 1 kHz stream has sample k at t_k = k * kSampleDt.
#pragma once

#include <Eigen/Core>
#include <cstdint>
#include <random>

#include "proprio/core/so3.hpp"

namespace proprio::sim {

inline constexpr double kSampleDt = 1e-3;   ///< period of every 1 kHz stream [s]
inline constexpr int kMocapDecimation = 4;  ///< motion capture every 4th sample (250 Hz)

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

/// The sensor figures of a log (the sensor fields of SimOptions, SIMULATION.md §7).
struct SensorSpec {
  bool noisy = true;                     ///< false: exact q, qd, tau; noise-free IMU and mocap
  ImuNoise imu;
  double encoder_abs_counts = 4096;      ///< absolute encoder counts per revolution (start-up)
  double encoder_abs_noise_rad = 1.05e-3;  ///< absolute encoder transition noise [rad]
  double encoder_inc_counts = 80000;     ///< incremental counts per revolution
  double qd_filter_hz = 100.0;           ///< cut-off of the joint-velocity differentiator [Hz]
  double torque_noise_nm = 0.4;          ///< white torque noise, every joint [N m]
  double mocap_position_noise_m = 1e-3;  ///< per axis [m]
  double mocap_attitude_noise_rad = 1.7e-3;  ///< per axis, right perturbation [rad]
  /// Foot force sensors (feet.csv, FootForceSensor): raw = offset + min(max(|F| + sigma n, 0), F_sat) / scale.
  double foot_force_offset = 20.0;         ///< reading at zero load [sensor units]
  double foot_force_scale = 0.5;           ///< [N per sensor unit], > 0
  double foot_force_noise_n = 3.0;         ///< white noise on the force [N]
  double foot_force_saturation_n = 1500.0; ///< the sensor reads at most this force [N], > 0
};

/// One Gaussian noise source with its own generator (deterministic given seed and index).
class NoiseSource {
 public:
  NoiseSource(std::uint64_t seed, std::uint32_t index);
  double operator()() { return normal_(gen_); }
  /// Three draws in the order x, y, z.
  Vec3 vec3();

 private:
  std::mt19937_64 gen_;
  std::normal_distribution<double> normal_{0.0, 1.0};
};

/// The sensors of one log. Call imu() once per 1 kHz sample in order, joint() for every joint of
/// every sample in order (sample 0 first: it reads the absolute encoders), mocap() for every
/// mocap sample in order.
class SensorModel {
 public:
  SensorModel(const SensorSpec& spec, int n_joints, std::uint64_t seed);

  bool noisy() const { return spec_.noisy; }

  /// IMU sample from the ideal reading (the mean over the sample period):
  ///   gyro += b_g + sigma_g sqrt(1 kHz) n,  acc += b_a + sigma_a sqrt(1 kHz) n,
  /// then the biases take one random-walk step, b += B sqrt(1 ms) n. No-op when noise-free.
  void imu(Vec3& gyro, Vec3& acc);

  /// Joint `jn` at sample k from its true angle q [rad] and torque tau [N m]:
  ///   q_meas = q_abs0 + res_inc floor((q - q0) / res_inc), q_abs0 = res_abs round((q0 + n) / res_abs)
  ///   qd_meas: backward difference of q_meas through a first-order low-pass at qd_filter_hz
  ///   tau_meas = tau + sigma_tau n
  /// Noise-free: q, qd_true, tau exactly.
  void joint(std::size_t k, int jn, double q, double qd_true, double tau, double& q_meas, double& qd_meas,
             double& tau_meas);

  /// Motion capture: p += sigma_p n, R = R Exp(sigma_R n). No-op when noise-free.
  void mocap(Vec3& p, Mat3& R);

 private:
  SensorSpec spec_;
  NoiseSource n_gyro_, n_acc_, n_gyro_bias_, n_acc_bias_, n_turn_on_, n_enc_, n_tau_, n_mocap_;
  Vec3 b_gyro_ = Vec3::Zero(), b_acc_ = Vec3::Zero();
  double res_abs_ = 0.0, res_inc_ = 0.0, alpha_qd_ = 0.0;
  Eigen::VectorXd q_abs0_, q_true0_, q_meas_prev_, qd_filt_;
};

/// The foot force (pressure) sensors of a log, one per foot (noise source index 9): for the true
/// force the ground exerts on the foot F (the engine's contact force) the reading is
///   raw = offset + min(max(|F| + sigma n, 0), F_sat) / scale          [sensor units]
/// (noise-free spec: sigma = 0; offset, scale and saturation are the sensor's, kept). Calibrated
/// back by contact.foot_force with the same scale and offset: F = scale (raw - offset).
class FootForceSensor {
 public:
  FootForceSensor(const SensorSpec& spec, std::uint64_t seed) : spec_(spec), n_(seed, 9) {}
  /// One reading, for |F| [N]; call for every foot of every sample in order.
  double read(double force_norm_n);

 private:
  SensorSpec spec_;
  NoiseSource n_;
};

}  // namespace proprio::sim
