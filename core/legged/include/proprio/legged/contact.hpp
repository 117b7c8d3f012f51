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
//
// Contact sources (ContactOptions::source; every estimator takes its contact from here):
//   torque      the above (needs tau); the default, the paper.
//   foot_force  a foot force / pressure sensor per leg (LeggedSample::foot_force, feet.csv
//               `<leg>.force`), calibrated per leg as
//                 F_l = max(0, scale_l (raw_l - offset_l))                       [N]
//               with hysteresis: contact turns on when F_l > F_on and off when F_l <= F_off
//               (F_on > F_off, in N or as fractions of the static load m g / n_legs).
//               No torques are used. The sensor gives a magnitude only: F_b_foot is taken along
//               the estimated vertical n_b = -g_b / |g_b| (the attitude estimate's up; the terrain
//               normal is not known here), F_b_foot = F_l n_b. So F_w_foot.z() = F_l: on flat
//               ground this is the vertical GRF up to the friction part (|F_t| / |F| ~ 0.1-0.3 in
//               a trot overstates F_z by 0.5-5 %); on a slope of angle s, by 1 / cos(s) at most.
//   given       contact flags per leg (LeggedSample::foot_contact, feet.csv `<leg>.contact`,
//               1 = stance). No force is measured: each stance leg is given the static share of
//               the weight, F_l = m |g| / n_stance along n_b (0 for a swing leg), which is what the
//               soft-contact weight and the terrain-aware sinkage models see. (Newton's law for
//               the whole robot, m f_b / n_stance from the accelerometer, was measured worse on
//               MuJoCo foam: terrain-aware velocity RMS 0.10-0.15 m/s against 0.02-0.09.)
// The per-sample update makes no heap allocation for any source.
#pragma once

#include <vector>

#include "proprio/core/leg_kinematics.hpp"
#include "proprio/core/robot_model.hpp"
#include "proprio/legged/leg_kinematics_cache.hpp"
#include "proprio/legged/sample.hpp"

namespace proprio::legged {

enum class ContactSource { kTorque, kFootForce, kGiven };

/// "torque", "foot_force", "given" (the YAML spellings).
const char* toString(ContactSource source);

/// Calibration and thresholds of the foot force sensors (contact.source: foot_force).
struct FootForceOptions {
  /// Per-leg gain [N per sensor unit], > 0: one value for every leg or one per leg (model order).
  std::vector<double> scale{1.0};
  /// Per-leg reading at zero load [sensor units]: one value for every leg or one per leg.
  std::vector<double> offset{0.0};
  /// Contact turns on above F_on = on_fraction m g / n_legs (or on_n [N] when > 0) ...
  double on_fraction = 0.30;
  /// ... and off at or below F_off = off_fraction m g / n_legs (or off_n when > 0); F_on > F_off >= 0.
  double off_fraction = 0.15;
  double on_n = 0.0;   ///< [N], > 0 overrides on_fraction
  double off_n = 0.0;  ///< [N], > 0 overrides off_fraction
};

struct ContactOptions {
  /// Where contact comes from (see the header comment). Default: the paper's GRF from torques.
  ContactSource source = ContactSource::kTorque;
  FootForceOptions foot;  ///< source foot_force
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

  /// Resolved threshold epsilon [N] (foot_force: (F_on + F_off) / 2, the centre of the soft
  /// contact's logistic).
  double epsilon() const { return epsilon_; }
  /// foot_force: the resolved on/off thresholds [N].
  double footOn() const { return foot_on_; }
  double footOff() const { return foot_off_; }
  ContactSource source() const { return options_.source; }

  /// One sample from whichever source the options name: torque as the update below (in.q, in.qd,
  /// in.tau); foot_force from in.foot_force, given from in.foot_contact (a sample without them:
  /// every leg unloaded, no contact). kin's dynamics (h, its GRF) are only updated for torque.
  void update(const LeggedSample& in, const BaseMotion& base, const Vec3& g_b, LegKinematicsCache* kin = nullptr);
  /// foot_force / given alone: per leg the raw reading (or flag) in model order, g_b gravity in
  /// the base frame [m/s^2] (the estimated vertical).
  void updateFromFeet(double t, const Eigen::VectorXd& feet, const Vec3& g_b);
  /// Calibrated force of leg l for a raw reading [N]: max(0, scale_l (raw - offset_l)).
  double calibratedForce(int leg, double raw) const;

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
  double foot_on_ = 0.0, foot_off_ = 0.0;
  double weight_n_ = 0.0;  ///< m |g| [N] (given)
  std::vector<double> scale_, offset_;  ///< per leg (foot_force)
  std::vector<LegContact> legs_;
  std::vector<double> t_switch_;  ///< time of each leg's last state change [s]
  bool started_ = false;
  /// Eq. (4) with hysteresis and dwell time, for either source: leg k's flag from its force [N]
  /// against the on/off thresholds at time t (the first sample against epsilon_, their centre).
  void switchLeg(std::size_t k, double force_norm, double on, double off, double t);
  LegKinematicsCache own_kin_;
  Eigen::VectorXd qd_prev_, qdd_;  ///< inertia: the last qd and the low-passed qdd (model order)
  double t_prev_ = 0.0;
};

/// Resolved contact threshold [N]: epsilon_n if > 0, else epsilon_fraction m g / n_legs.
double contactThreshold(const ContactOptions& options, const RobotModel& model, double g);

}  // namespace proprio::legged
