// Soft contact: how much each leg's velocity is trusted at a sample, on top of the binary detector
// of contact.hpp (the same GRF from torques and the same threshold epsilon).
//
// Binary (the paper's eq. 4): alpha_l = 1 if |F_l| > epsilon, else 0.
// Soft: a continuous probability that leg l is in firm contact,
//   w_l = P_F(|F_l|) * P_C(e_l),
//   P_F(F) = 1 / (1 + exp(-(F - epsilon) / s_F))            (logistic in the GRF magnitude [N])
//   P_C(e) = exp(-1/2 (e / sigma_C)^2),  e_l = |v_b,l - v_hat_b|   (consistency with the IMU [m/s])
// where epsilon is ContactDetector::epsilon(), v_b,l the leg's own odometry velocity (base frame)
// and v_hat_b the base velocity the estimator predicts at the sample. P_C is switched off with
// use_consistency.
//
// A sample combines the legs as the weighted mean  v_b = sum w_l v_b,l / sum w_l  with the sample
// weight W = max_l w_l (binary: W = 1 when any leg is in stance).
#pragma once

#include <span>

#include "proprio/core/so3.hpp"

namespace proprio::legged {

struct SoftContactOptions {
  bool soft = true;                 ///< false: the binary threshold (the paper's eq. 4)
  double force_scale = 15.0;        ///< s_F [N], > 0: width of the logistic about epsilon
  bool use_consistency = true;      ///< multiply by P_C (soft only)
  double consistency_sigma = 0.4;   ///< sigma_C [m/s], > 0 (docs/smoother.md)
  /// Throws InputError(kBadOption) naming the field.
  void validate() const;
};

/// P_F (soft) or alpha (binary) for a force magnitude [N] and the contact threshold epsilon [N].
double forceContactProbability(double force_norm, double epsilon, const SoftContactOptions& options);
/// P_C for a velocity discrepancy [m/s]; 1 when binary or use_consistency is off.
double consistencyProbability(double velocity_error, const SoftContactOptions& options);

struct LegVelocityCombination {
  Vec3 v_b = Vec3::Zero();  ///< [m/s]
  double weight = 0.0;      ///< W in [0, 1]; 0 = no measurement
};

/// Combines per-leg velocities with per-leg weights as described above.
LegVelocityCombination combineLegVelocities(std::span<const Vec3> v_b_leg, std::span<const double> w_leg);

}  // namespace proprio::legged
