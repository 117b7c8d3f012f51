// Terrain compliance: how far the contact point of a loaded foot sinks into the ground.
//
// The ground under a stance foot is a viscoelastic element between the foot and the surface's
// unloaded height. With d >= 0 the vertical sinkage of the contact point below that height [m]
// and F >= 0 the vertical ground reaction force [N] (the z component, world frame, of the force
// the ground exerts on the foot):
//   Kelvin-Voigt (spring-damper):   F = k d       + c ḋ
//   Hunt-Crossley (1975):           F = k d^n     + c d^n ḋ      (n in [1, 2]; no force jump at
//                                                                    touchdown, hysteresis from c)
// k [N/m^n] the stiffness, c [N s/m^(n+1)] the damping. Rigid ground is a stiff case of the same
// law (floors and rubber foot pads give by about a millimetre under a quarter of a robot's weight).
// Both parameters are positive and span orders of magnitude, so they are estimated as
// theta = (log k, log c).
//
// Given the force F(t), the sinkage follows the ODE  c d^m ḋ = F - k d^n  (m = 0 Kelvin-Voigt,
// m = n Hunt-Crossley), integrated here with implicit Euler at the sample rate, divided by d^m:
//   h(d) = c (d - d_prev) / dt + k d^(n-m) - F d^(-m) = 0,   d > 0,
// strictly increasing in d (n >= m): Kelvin-Voigt in closed form, Hunt-Crossley by safeguarded
// Newton; the sensitivities by the implicit function theorem:
//   ∂d/∂θ = -(∂h/∂θ + ∂h/∂d_prev ∂d_prev/∂θ) / (∂h/∂d),
//   ∂h/∂log k = k d^(n-m),  ∂h/∂log c = c (d - d_prev)/dt,  ∂h/∂d_prev = -c / dt.
// With F = 0 (the foot unloaded) the same equation relaxes the sinkage back towards the surface:
// exponentially (Kelvin-Voigt, time constant c/k) or at the rate k/c (Hunt-Crossley).
//
// The secant stiffness at a load F (what a linear law with the same static sinkage would have):
// k_sec = F / d_static(F), d_static = (F / k)^(1/n). For Kelvin-Voigt k_sec = k.
#pragma once

#include <algorithm>
#include <cmath>

#include "proprio/core/so3.hpp"

namespace proprio::legged {

enum class ComplianceLaw { kKelvinVoigt, kHuntCrossley };

struct ComplianceOptions {
  ComplianceLaw law = ComplianceLaw::kHuntCrossley;
  double exponent = 1.5;  ///< n (Hunt-Crossley; Kelvin-Voigt uses 1), in [1, 3]
  /// Throws InputError(kBadOption) naming the field.
  void validate() const;
  double n() const { return law == ComplianceLaw::kKelvinVoigt ? 1.0 : exponent; }
  double m() const { return law == ComplianceLaw::kKelvinVoigt ? 0.0 : exponent; }
};

/// theta = (log k, log c) of one foot's ground.
struct ComplianceParams {
  double log_k = std::log(1e4);
  double log_c = std::log(1e2);
  double k() const { return std::exp(log_k); }
  double c() const { return std::exp(log_c); }
};

/// The sinkage and its sensitivities to theta.
struct SinkageState {
  double d = 0.0;         ///< [m]
  double dd_dlogk = 0.0;  ///< [m]
  double dd_dlogc = 0.0;  ///< [m]
};

/// One implicit-Euler step of the sinkage ODE over dt [s] under the force F [N] (clipped at 0).
SinkageState sinkageStep(const SinkageState& prev, double force_n, double dt, const ComplianceParams& theta,
                         const ComplianceOptions& options);

/// The one-step partials of sinkageStep (what a filter with d and theta in its state needs):
/// d_next = g(d_prev, theta) and ∂g/∂d_prev, ∂g/∂log k, ∂g/∂log c.
struct SinkagePartials {
  double d = 0.0;
  double dd_ddprev = 0.0;
  double dd_dlogk = 0.0;
  double dd_dlogc = 0.0;
};
SinkagePartials sinkagePartials(double d_prev, double force_n, double dt, const ComplianceParams& theta,
                                const ComplianceOptions& options);

/// Quasi-static sinkage under F [N]: (F / k)^(1/n), with its sensitivities (∂/∂log c = 0).
SinkageState staticSinkage(double force_n, const ComplianceParams& theta, const ComplianceOptions& options);

/// Secant stiffness at a load F > 0 [N/m]: F / d_static(F).
double secantStiffness(double force_n, const ComplianceParams& theta, const ComplianceOptions& options);

/// Rolling of a spherical foot of radius r on a horizontal surface: without slipping, the foot
/// centre moves as the foot turns, v_centre = r ω × e_z (ω the foot's world angular velocity), so
/// that since touchdown it has moved by  r φ × e_z,  φ = Log(R_w_foot(t) R_w_foot(t_td)^T)  (the
/// foot's rotation since touchdown, world frame). What the contact model adds to the foothold to
/// predict the foot centre [m], world frame.
inline Vec3 rollingDisplacement(const Mat3& R_w_foot_touchdown, const Mat3& R_w_foot, double radius_m) {
  return radius_m * logSO3(R_w_foot * R_w_foot_touchdown.transpose()).cross(Vec3::UnitZ());
}

/// Effective rolling radius of a sphere of radius r sunk by d into the ground [m]: it turns about
/// the centre of its contact cap, d/2 below the surface, so its centre rolls at (r - d/2) omega;
/// on rigid ground (d ~ 1 mm) nearly r, and a foot sunk by 2 r or more turns in its pocket (0).
inline double rollingRadius(double radius_m, double sinkage_m) {
  return std::max(0.0, radius_m - 0.5 * std::max(0.0, sinkage_m));
}

/// rollingDisplacement accumulated step by step with each step's effective radius (the sinkage
/// changes through a stance): o += r_eff Log(R_w_foot R_prev^T) x e_z. For a constant radius and
/// a fixed rotation axis it equals rollingDisplacement from the touchdown orientation.
struct RollingAccumulator {
  Mat3 R_prev = Mat3::Identity();  ///< the foot's orientation at the last step
  Vec3 o = Vec3::Zero();           ///< the centre's rolling since reset, world [m]
  void reset(const Mat3& R_w_foot) {
    R_prev = R_w_foot;
    o.setZero();
  }
  const Vec3& update(const Mat3& R_w_foot, double radius_m) {
    o += radius_m * logSO3(R_w_foot * R_prev.transpose()).cross(Vec3::UnitZ());
    R_prev = R_w_foot;
    return o;
  }
};

}  // namespace proprio::legged
