// Contact model for the leg-odometry factors: how much each leg's velocity is trusted at a
// sample.
//
// Binary (the paper's eq. 4): α_l = 1 if |F_l| > ε, else 0.
// Soft: a continuous probability that leg l is in firm contact,
//   w_l = P_F(|F_l|) · P_C(e_l),
//   P_F(F) = 1 / (1 + exp(-(F - ε)/s_F))                 (logistic in the GRF magnitude)
//   P_C(e) = exp(-½ (e/σ_C)²),  e_l = |v_b,l - v̂_b|      (consistency with the IMU prediction)
// where v_b,l is the leg's own odometry velocity (base frame) and v̂_b the base velocity the IMU
// predicts at the sample from the current estimate. P_C is switched off with use_consistency.
// F_l comes from the joint torques (core: legBiasTorques + grfFromTorques).
//
// A sample combines the legs as the weighted mean  v_b = Σ w_l v_b,l / Σ w_l  with the sample
// weight W = max_l w_l (binary: W = 1 when any leg is in stance). W scales the information of the
// sample's velocity factor.
#pragma once

#include <Eigen/Core>
#include <span>

#include "proprio/core/so3.hpp"

namespace proprio::factors {

struct ContactWeightOptions {
  bool soft = true;                  ///< false: binary threshold (ablation / the paper)
  double force_threshold = 60.0;     ///< ε [N], the binary threshold and the logistic's midpoint
  double force_scale = 15.0;         ///< s_F [N], width of the logistic
  bool use_consistency = true;       ///< multiply by P_C (soft only)
  double consistency_sigma = 0.15;   ///< σ_C [m/s]
  void validate() const;
};

/// P_F (soft) or α (binary) for a force magnitude [N].
double forceContactProbability(double force_norm, const ContactWeightOptions& options);
/// P_C for a velocity discrepancy [m/s]; 1 when binary or use_consistency is off.
double consistencyProbability(double velocity_error, const ContactWeightOptions& options);

struct LegVelocityCombination {
  Vec3 v_b = Vec3::Zero();  ///< [m/s]
  double weight = 0.0;      ///< W in [0, 1]; 0 = no measurement
};

/// Combines per-leg velocities with per-leg weights as described above.
LegVelocityCombination combineLegVelocities(std::span<const Vec3> v_b_leg, std::span<const double> w_leg);

}  // namespace proprio::factors
