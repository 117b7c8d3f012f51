// eXogenous Kalman filter (XKF, Johansen et al. 2017), the paper's eq. (6), for attitude and gyro
// bias, linearised about the NLO's globally convergent estimate (R_nlo, b_nlo) ("x breve").
//
// State x = (R_w_b, b) with b the gyro bias in the base frame [rad/s]. The XKF estimate is kept as
//   R = R_nlo Exp(dtheta),  b = b_nlo + db,   delta = [dtheta db] (6), right perturbation.
// Model (continuous): dR/dt = R S(omega_m - b - n_g), db/dt = n_b; measurement (gravity
// direction) z = f_b / |f_b| = R^T up_w + n_z.
// Per IMU step (dt [s]):
//   propagate: R <- R Exp((omega_m - b) dt), b unchanged (the nonlinear model);
//              P <- Phi P Phi^T + Q_d with Phi and Q_d evaluated at the NLO's estimate:
//              Phi = [Exp(-w dt)  -Jr(w dt) dt; 0  I],  w = omega_m - b_nlo,
//              Q_d = diag(s_g^2 dt I, s_b^2 dt I)   (s_g gyro noise density [rad/s/sqrt(Hz)],
//              s_b bias random-walk density [rad/s^2/sqrt(Hz)]);
//   update:    delta = [Log(R_nlo^T R), b - b_nlo],
//              nu = z - h(x_nlo) - H delta,  h(x_nlo) = R_nlo^T up_w,  H = [S(R_nlo^T up_w)  0],
//              K = P H^T (H P H^T + R_z)^-1,  delta <- delta + K nu,  P <- P - K H P (symmetrised),
//              R_z = (s_z sqrt(1/dt) / |g|)^2 I  (s_z the specific-force noise density incl. the
//              unmodelled base acceleration [m/s^2/sqrt(Hz)]).
// H has rank 2: rotation about up (yaw) is unobservable, its covariance grows with the gyro noise.
// After each update the component of dtheta along h (the twist about up) is removed: the XKF
// takes the NLO's yaw (itself the bias-corrected gyro's), so delta stays in the region where the
// linearisation holds. The covariance is projected the same way, P_tt <- Pi P_tt Pi,
// P_tb <- Pi P_tb with Pi = I - h h^T, so that no bias update leaks through a correlation with the
// discarded yaw; the yaw variance is tracked separately as a random walk (s_g^2 per second) and
// added back in attitudeCovariance().
// Start-up: Johansen's XKF assumes the NLO has converged. While the NLO's own gravity residual
// (low-passed) is above reset_tilt_residual the XKF is held at the NLO's estimate with its initial
// covariance, so that it does not absorb a wrong bias during the NLO's transient.
// Using Jacobians at the NLO's estimate instead of the XKF's own keeps the error dynamics those of
// an LTV Kalman filter driven by a globally convergent signal (Johansen 2017): no divergence from
// a bad linearisation point, near-optimal once the NLO has converged. No heap allocation.
#pragma once

#include <Eigen/Core>

#include "proprio/core/so3.hpp"

namespace proprio::filter {

using Mat6 = Eigen::Matrix<double, 6, 6>;
using Vec6 = Eigen::Matrix<double, 6, 1>;

struct XkfOptions {
  bool enabled = true;                     ///< false: the filter outputs the NLO's estimate
  double gyro_noise_density = 1e-4;        ///< s_g [rad/s/sqrt(Hz)], > 0 (model noise, above the KVH's 3.5e-6)
  double gyro_bias_rw_density = 1e-6;      ///< s_b [rad/s^2/sqrt(Hz)], > 0
  double specific_force_noise_density = 0.03;  ///< s_z [m/s^2/sqrt(Hz)], > 0 (covers the trot's base acceleration)
  /// Reject the gravity update when ||f_b| - |g|| exceeds this [m/s^2]; 0 = never reject.
  double specific_force_gate = 0.0;
  double initial_attitude_sigma = 0.5;     ///< [rad], > 0 (one sigma per axis)
  double initial_bias_sigma = 0.01;        ///< [rad/s], > 0
  /// The XKF is (re)started from the NLO's estimate, with the initial covariance, while the NLO
  /// has not converged: while the angle between the measured gravity direction and the NLO's
  /// prediction, low-passed with time constant reset_time_constant_s, exceeds this [rad], > 0.
  double reset_tilt_residual = 0.1;
  double reset_time_constant_s = 0.5;      ///< [s], > 0
  void validate() const;
};

class AttitudeXkf {
 public:
  /// up_w = -g_w (normalised inside); g = |g_w| [m/s^2].
  AttitudeXkf(const XkfOptions& options, const Vec3& up_w, double g);

  void reset(const Mat3& R_w_b, const Vec3& bias_b);

  /// One IMU step. omega_m_b [rad/s], f_b [m/s^2]; R_nlo, b_nlo: the NLO's estimate at the end of
  /// this step (rotation, bias base frame). Returns false if the measurement was rejected.
  bool update(const Vec3& omega_m_b, const Vec3& f_b, double dt, const Mat3& R_nlo, const Vec3& b_nlo);

  /// Across a hole in the IMU stream (legged/gap.hpp): attitude and bias kept, the attitude
  /// covariance grown by attitude_walk^2 dt [rad^2] (tilt block and yaw random walk alike).
  void hold(double dt, double attitude_walk);

  const Mat3& rotation() const { return R_; }
  const Vec3& bias() const { return b_; }
  /// Covariance of [dtheta db] (attitude right perturbation [rad^2], bias [rad^2/s^2]) without
  /// the unobservable yaw direction.
  const Mat6& covariance() const { return P_; }
  /// Attitude covariance including the yaw random walk along h = R^T up [rad^2].
  Mat3 attitudeCovariance() const;
  long long rejected() const { return rejected_; }
  /// Number of restarts from the NLO (see XkfOptions::reset_tilt_residual).
  long long resets() const { return resets_; }

 private:
  XkfOptions o_;
  Vec3 up_w_;
  double g_;
  Mat3 R_ = Mat3::Identity();
  Vec3 b_ = Vec3::Zero();
  Mat6 P_ = Mat6::Identity();
  double yaw_var_ = 0.0;   ///< variance of the twist about up [rad^2]
  Vec3 h_ = Vec3::UnitZ();  ///< R^T up at the last update
  long long rejected_ = 0;
  long long resets_ = 0;
  double residual_lp_ = 0.0;  ///< low-passed NLO tilt residual [rad]
  bool converged_ = false;
  bool residual_init_ = false;

  void resetState(const Mat3& R_w_b, const Vec3& bias_b);
  void removeTwist(const Vec3& h_unit);
};

}  // namespace proprio::filter
