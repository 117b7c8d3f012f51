// Sensor models of both engines (SIMULATION.md §7).
#include "proprio/sim/sensors.hpp"

#include <algorithm>
#include <cmath>

namespace proprio::sim {

namespace {
constexpr double kPi = 3.14159265358979323846;
}

NoiseSource::NoiseSource(std::uint64_t seed, std::uint32_t index) {
  std::seed_seq seq{static_cast<std::uint32_t>(seed & 0xffffffffu), static_cast<std::uint32_t>(seed >> 32), index,
                    0x5eed51u};
  gen_.seed(seq);
}

Vec3 NoiseSource::vec3() {
  const double a = normal_(gen_);
  const double b = normal_(gen_);
  const double c = normal_(gen_);
  return {a, b, c};
}

SensorModel::SensorModel(const SensorSpec& spec, int n_joints, std::uint64_t seed)
    : spec_(spec),
      n_gyro_(seed, 1),
      n_acc_(seed, 2),
      n_gyro_bias_(seed, 3),
      n_acc_bias_(seed, 4),
      n_turn_on_(seed, 5),
      n_enc_(seed, 6),
      n_tau_(seed, 7),
      n_mocap_(seed, 8),
      q_abs0_(n_joints),
      q_true0_(n_joints),
      q_meas_prev_(n_joints),
      qd_filt_(Eigen::VectorXd::Zero(n_joints)) {
  const bool noisy = spec_.noisy;
  b_gyro_ = noisy ? Vec3(spec_.imu.gyro_turn_on_bias * n_turn_on_.vec3()) : Vec3::Zero();
  b_acc_ = noisy ? Vec3(spec_.imu.acc_turn_on_bias * n_turn_on_.vec3()) : Vec3::Zero();
  res_abs_ = 2 * kPi / spec_.encoder_abs_counts;
  res_inc_ = 2 * kPi / spec_.encoder_inc_counts;
  alpha_qd_ = 1.0 - std::exp(-2 * kPi * spec_.qd_filter_hz * kSampleDt);
}

void SensorModel::imu(Vec3& gyro, Vec3& acc) {
  if (!spec_.noisy) return;
  const double fs = 1.0 / kSampleDt;
  const ImuNoise& n = spec_.imu;
  gyro += b_gyro_ + n.gyro_noise_density * std::sqrt(fs) * n_gyro_.vec3();
  acc += b_acc_ + n.acc_noise_density * std::sqrt(fs) * n_acc_.vec3();
  b_gyro_ += n.gyro_bias_walk * std::sqrt(kSampleDt) * n_gyro_bias_.vec3();
  b_acc_ += n.acc_bias_walk * std::sqrt(kSampleDt) * n_acc_bias_.vec3();
}

void SensorModel::joint(std::size_t k, int jn, double q, double qd_true, double tau, double& q_meas, double& qd_meas,
                        double& tau_meas) {
  if (!spec_.noisy) {
    q_meas = q;
    qd_meas = qd_true;
    tau_meas = tau;
    return;
  }
  if (k == 0) {
    q_true0_[jn] = q;
    q_abs0_[jn] = res_abs_ * std::round((q + spec_.encoder_abs_noise_rad * n_enc_()) / res_abs_);
  }
  const double qm = q_abs0_[jn] + res_inc_ * std::floor((q - q_true0_[jn]) / res_inc_);
  if (k > 0) qd_filt_[jn] += alpha_qd_ * ((qm - q_meas_prev_[jn]) / kSampleDt - qd_filt_[jn]);
  q_meas_prev_[jn] = qm;
  q_meas = qm;
  qd_meas = qd_filt_[jn];
  tau_meas = tau + spec_.torque_noise_nm * n_tau_();
}

void SensorModel::mocap(Vec3& p, Mat3& R) {
  if (!spec_.noisy) return;
  p += spec_.mocap_position_noise_m * n_mocap_.vec3();
  R = R * expSO3(spec_.mocap_attitude_noise_rad * n_mocap_.vec3());
}

double FootForceSensor::read(double force_norm_n) {
  const double noise = spec_.noisy ? spec_.foot_force_noise_n * n_() : 0.0;
  const double f = std::min(std::max(force_norm_n + noise, 0.0), spec_.foot_force_saturation_n);
  return spec_.foot_force_offset + f / spec_.foot_force_scale;
}

}  // namespace proprio::sim
