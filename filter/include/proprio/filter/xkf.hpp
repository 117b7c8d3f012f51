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
//              K = P H^T (H P H^T + R_z)^-1,  delta <- delta + K nu,  P <- Joseph form,
//              R_z = (s_z sqrt(1/dt) / |g|)^2 I  (s_z the specific-force noise density incl. the
//              unmodelled base acceleration [m/s^2/sqrt(Hz)]).
// H has rank 2: rotation about up (yaw) is unobservable, its covariance grows with the gyro noise.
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

  const Mat3& rotation() const { return R_; }
  const Vec3& bias() const { return b_; }
  /// Covariance of [dtheta db] (attitude right perturbation [rad^2], bias [rad^2/s^2]).
  const Mat6& covariance() const { return P_; }
  long long rejected() const { return rejected_; }

 private:
  XkfOptions o_;
  Vec3 up_w_;
  double g_;
  Mat3 R_ = Mat3::Identity();
  Vec3 b_ = Vec3::Zero();
  Mat6 P_ = Mat6::Identity();
  long long rejected_ = 0;
};

}  // namespace proprio::filter
