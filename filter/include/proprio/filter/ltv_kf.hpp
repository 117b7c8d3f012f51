// Linear time-varying Kalman filter for base position and velocity, the paper's eq. (9).
//
// State x = [p_w_b v_w_b] (6) in the world frame [m, m/s]; covariance P (6 x 6), blocks [p v].
// Continuous model: dp/dt = v, dv/dt = u + w_a, u = R_w_b f_b + g_w (the base acceleration; the
// paper writes u = R f_s - g with its gravity sign), w_a white with density s_a [m/s^2/sqrt(Hz)].
// Exact discretisation over dt with u held constant:
//   F = [I  dt I; 0  I],  B u = [dt^2/2 u; dt u],
//   Q_d = s_a^2 [dt^3/3 I  dt^2/2 I; dt^2/2 I  dt I]   (integral of F(s) G G^T F(s)^T over dt).
// Measurement: z = R_w_b v_b^LO (leg odometry rotated into the world) = H x + n,
//   H = [0 I], R_z = (s_lo^2 / dt) I, s_lo the leg-odometry noise density [m/s/sqrt(Hz)].
// Optional chi-square gate on the innovation (3 dof). No heap allocation.
#pragma once

#include <Eigen/Core>

#include "proprio/core/so3.hpp"

namespace proprio::filter {

struct LtvKfOptions {
  double acc_noise_density = 0.05;       ///< s_a [m/s^2/sqrt(Hz)], > 0
  double legodom_noise_density = 0.003;  ///< s_lo [m/s/sqrt(Hz)], > 0 (0.095 m/s per sample at 1 kHz)
  double initial_position_sigma = 1e-3;  ///< [m], > 0
  double initial_velocity_sigma = 0.1;   ///< [m/s], > 0
  /// Reject a leg-odometry update whose innovation has nu^T S^-1 nu above this; 0 = never.
  double legodom_gate_chi2 = 0.0;
  void validate() const;
};

class LtvKalmanFilter {
 public:
  using Vec6 = Eigen::Matrix<double, 6, 1>;
  using Mat6 = Eigen::Matrix<double, 6, 6>;

  explicit LtvKalmanFilter(const LtvKfOptions& options);

  void reset(const Vec3& p_w_b, const Vec3& v_w_b);
  /// Sets the covariance (for tests and custom initialisation).
  void setCovariance(const Mat6& P) { P_ = P; }

  /// Time update with the base acceleration u [m/s^2] (world) over dt [s].
  void predict(const Vec3& u_w, double dt);
  /// Across a hole in the IMU stream (legged/gap.hpp): the same time update with u = 0 and the
  /// velocity random walk velocity_walk [m/s/sqrt(s)] in place of s_a.
  void hold(double dt, double velocity_walk);
  /// Measurement update with a world-frame velocity z [m/s] and its covariance R_z [m^2/s^2].
  /// Returns false (state untouched) when the gate rejects it.
  bool updateVelocity(const Vec3& z_w, const Mat3& R_z);
  /// The default leg-odometry covariance for a sample of length dt: (s_lo^2 / dt) I.
  Mat3 legOdometryCovariance(double dt) const;

  Vec3 position() const { return x_.head<3>(); }
  Vec3 velocity() const { return x_.tail<3>(); }
  const Vec6& state() const { return x_; }
  const Mat6& covariance() const { return P_; }
  /// Normalised innovation squared of the last update.
  double lastNis() const { return nis_; }
  long long rejected() const { return rejected_; }

 private:
  LtvKfOptions o_;
  Vec6 x_ = Vec6::Zero();
  Mat6 P_ = Mat6::Identity();
  double nis_ = 0.0;
  long long rejected_ = 0;

  void propagate(const Vec3& u_w, double dt, double q);
};

}  // namespace proprio::filter
