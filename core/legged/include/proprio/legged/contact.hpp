// Ground reaction forces and binary contact from joint torques: the paper's eqs. (3) and (4).
//
//   F_b_foot = -(J_b_foot^T(q))^-1 (tau - h(q, qd, omega_b, g_b))      [N], base frame, per leg
//   alpha    = 1 if |F_b_foot| > epsilon, else 0
//
// h is core's legBiasTorques, evaluated on the shared forward kinematics (LegKinematicsCache:
// gravity, Coriolis and centrifugal torques of the leg links with the base rotating at omega_b;
// g_b = R_w_b^T g_w from the current attitude estimate) and the solve is core's grfFromTorques.
// Optional hysteresis (two thresholds) and minimum dwell time, both off by default so that the
// paper's single-threshold detector is reproduced.
//
// Optional leg inertia (`inertia`, off by default: the paper's h has qdd = 0): h becomes the leg's
// whole free-motion inverse dynamics,
//   h = ID(q, qd, qdd, {omega_b, domega_b, f_b})  = M(q) qdd + c + g          [N m],
// with qdd the derivative of qd low-passed at qdd_cutoff_hz (first order) and the base's angular
// acceleration domega_b and proper acceleration f_b (accelerometer at the base origin) as measured.
// A swing leg that the controller accelerates then reads as unloaded: without it the torques
// that start a swing read as a load of the order of the leg's weight times its acceleration over
// g (MuJoCo's HyQ: ~450 N for ~60 ms after each lift-off of a front leg).
#pragma once

#include <vector>

#include "proprio/core/leg_kinematics.hpp"
#include "proprio/core/robot_model.hpp"
#include "proprio/legged/leg_kinematics_cache.hpp"

namespace proprio::legged {

struct ContactOptions {
  /// epsilon as a fraction of the static load per leg, m g / n_legs (m = the model's total mass,
  /// g = |g_w|). Used when epsilon_n <= 0. Default 0.35 (docs/filter.md, "Contact threshold").
  double epsilon_fraction = 0.35;
  /// Absolute threshold epsilon [N]; overrides epsilon_fraction when > 0.
  double epsilon_n = 0.0;
  /// Hysteresis band [N]: contact turns on above epsilon + h/2 and off below epsilon - h/2.
  /// 0 = the paper's single threshold. Must be < 2 epsilon.
  double hysteresis_n = 0.0;
  /// Minimum time a contact state is held before it may change [s]. 0 = off.
  double min_dwell_s = 0.0;
  /// Remove the legs' inertial torques from the GRF (see the header comment). false = the paper.
  bool inertia = false;
  /// Cut-off of the first-order low-pass on the joint-velocity difference giving qdd [Hz], > 0.
  double qdd_cutoff_hz = 30.0;
  /// Longer sample steps reset the qdd estimate to zero [s], > 0.
  double qdd_max_dt_s = 0.05;

  /// Throws InputError(kBadOption) for a negative or non-finite field or hysteresis >= 2 epsilon
  /// (checked when the threshold is resolved, see ContactDetector).
  void validate() const;
};

/// Per-leg result of one update.
struct LegContact {
  Vec3 F_b_foot = Vec3::Zero();  ///< force the ground exerts on the foot, base frame [N]
  double force_norm = 0.0;       ///< |F_b_foot| [N]
  bool alpha = false;            ///< contact flag of eq. (4) (after hysteresis/dwell if enabled)
};

/// Streaming GRF + contact detector for all legs of a model. No heap allocation in update().
class ContactDetector {
 public:
  /// `g` = |g_w| [m/s^2] for the default threshold. Throws InputError(kBadOption).
  ContactDetector(const RobotModel& model, const ContactOptions& options, double g);

  /// Resolved threshold epsilon [N].
  double epsilon() const { return epsilon_; }

  /// One sample: q, qd, tau in the model's joint order; omega_b the (bias-corrected) base angular
  /// velocity [rad/s]; g_b gravity in the base frame [m/s^2]; t [s] for the dwell time. `kin`
  /// (optional) holds the forward kinematics at this q (computed here when null) and receives h.
  void update(double t, const LegVectorRef& q, const LegVectorRef& qd, const LegVectorRef& tau,
              const Vec3& omega_b, const Vec3& g_b, LegKinematicsCache* kin = nullptr);
  /// The same with the base's measured motion: base.omega_b as omega_b above; base.domega_b
  /// [rad/s^2] and base.f_b (proper acceleration of the base origin, base frame [m/s^2]) are used
  /// when options.inertia is on (else g_b as above).
  void update(double t, const LegVectorRef& q, const LegVectorRef& qd, const LegVectorRef& tau,
              const BaseMotion& base, const Vec3& g_b, LegKinematicsCache* kin = nullptr);

  /// The joint accelerations of the last update [rad/s^2] (zero unless options.inertia).
  const Eigen::VectorXd& jointAccelerations() const { return qdd_; }

  const std::vector<LegContact>& legs() const { return legs_; }
  const LegContact& leg(int i) const { return legs_[static_cast<std::size_t>(i)]; }
  int numStance() const;
  void reset();

 private:
  const RobotModel* model_;
  ContactOptions options_;
  double epsilon_ = 0.0;
  std::vector<LegContact> legs_;
  std::vector<double> t_switch_;  ///< time of each leg's last state change [s]
  bool started_ = false;
  LegKinematicsCache own_kin_;
  Eigen::VectorXd qd_prev_, qdd_;  ///< inertia: the last qd and the low-passed qdd (model order)
  double t_prev_ = 0.0;
};

/// Resolved contact threshold [N]: epsilon_n if > 0, else epsilon_fraction m g / n_legs.
double contactThreshold(const ContactOptions& options, const RobotModel& model, double g);

}  // namespace proprio::legged
