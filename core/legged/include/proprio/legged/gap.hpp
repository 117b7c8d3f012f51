// Holes in the sensor streams: an IMU step longer than GapOptions::max_dt_s is a gap, not a
// reading to integrate (a 2 s step integrated with the one reading at its end turns a trot's
// instantaneous acceleration into metres per second of velocity). Every estimator crosses a gap
// with the same motion model, the constant-velocity hold:
//   R_w_b(t + Δ) = R_w_b(t) Exp(w_θ),       Var[w_θ] = q_θ Δ I3,   q_θ = attitude_walk²  [rad²/s]
//   v_w_b(t + Δ) = v_w_b(t) + w_v,          Var[w_v] = q_v Δ I3,   q_v = velocity_walk²  [m²/s³]
//   p_w_b(t + Δ) = p_w_b(t) + Δ v_w_b(t) + ∫ w_v,  (Var: q_v Δ³/3, Cov(p, v): q_v Δ²/2)
// biases held. The filter applies it to its KF and XKF (predict with u = 0 and q_v, covariance
// inflation of the attitude); the smoothers add it to the preintegration as one held reading
// (ΔR = I, the specific force of a base at rest, heldSpecificForce, no bias dependence; noise
// densities attitude_walk and velocity_walk: factors::propagateHeld). The walks are the
// uncertainty of a robot's motion over the hole, not of a sensor: about half a metre per second
// of velocity change per √s covers a trot starting or stopping during the gap.
// Stances do not survive a gap (stance.hpp: a contact flag not seen for merge_gap_s ends it) and
// the filtered derivatives (angular acceleration, q̈) restart after it.
#pragma once

#include "proprio/core/so3.hpp"

namespace proprio::legged {

struct GapOptions {
  double max_dt_s = 0.05;        ///< [s] a longer IMU step is a gap, > 0
  double velocity_walk = 0.5;    ///< [m/s/√s] velocity random walk across a gap, > 0
  double attitude_walk = 0.02;   ///< [rad/√s] attitude random walk across a gap, > 0
  /// Throws InputError(kBadOption) naming the field.
  void validate() const;
  bool isGap(double dt) const { return dt > max_dt_s; }
};

/// The specific force of a base at rest [m/s², base frame]: f_b = -R_w_b^T g_w.
inline Vec3 heldSpecificForce(const Mat3& R_w_b, const Vec3& g_w) { return -(R_w_b.transpose() * g_w); }

}  // namespace proprio::legged
