// The paper's causal state estimator (Fahmi, Fink & Semini; Fink et al. 2020) as one streaming
// class: per 1 kHz sample
//   1. the shared IMU front end (legged/imu_front_end.hpp): omega_m_b = R_b_imu gyro, domega_b
//      from the low-passed gyro difference, f_b at the base origin (lever arm removed);
//   2. NLO (eq. 5, attitude_observer.hpp) and XKF (eq. 6, xkf.hpp): R_w_b, gyro bias b;
//   3. GRF and contact (eqs. 3-4, legged/contact.hpp) with g_b = R_w_b^T g_w and omega_b = omega_m_b - b;
//   4. leg odometry (eq. 8, legged/leg_odometry.hpp);
//   5. LTV KF (eq. 9, ltv_kf.hpp): predict with u = R_w_b f_b + g_w, update with z = R_w_b v_b^LO
//      when n_s > 0.
// Frames and units as in docs/conventions.md. No heap allocation and no I/O in update(). The
// measurement models are proprio::legged's, shared with the smoothers; NLO, XKF and LTV KF are the
// filter's own.
#pragma once

#include <Eigen/Core>
#include <memory>
#include <string>
#include <vector>

#include "proprio/core/imu.hpp"
#include "proprio/core/robot_model.hpp"
#include "proprio/filter/attitude_observer.hpp"
#include "proprio/filter/ltv_kf.hpp"
#include "proprio/filter/terrain_kf.hpp"
#include "proprio/filter/xkf.hpp"
#include "proprio/legged/contact.hpp"
#include "proprio/legged/estimator.hpp"
#include "proprio/legged/gap.hpp"
#include "proprio/legged/imu_front_end.hpp"
#include "proprio/legged/initial_state.hpp"
#include "proprio/legged/leg_odometry.hpp"
#include "proprio/legged/sample.hpp"
#include "proprio/legged/stance.hpp"
#include "proprio/legged/terrain_map.hpp"

namespace proprio::filter {

using legged::InitialAttitude;

struct FilterOptions {
  Vec3 gravity_w = Vec3(0.0, 0.0, -kStandardGravity);  ///< g_w [m/s^2]
  /// A longer IMU step is a gap: held across with the constant-velocity model (legged/gap.hpp).
  legged::GapOptions gap;

  legged::ImuFrontEndOptions imu;     ///< lever arm, angular-acceleration low-pass
  legged::InitialStateOptions init;   ///< state at the first sample
  legged::ContactOptions contact;     ///< GRF threshold of eq. (4)

  struct Nlo : NloOptions {
    /// Subtract the base acceleration from the differentiated leg odometry (a_b = dv_b/dt +
    /// omega_b x v_b, previous sample, low-passed) from the gravity measurement.
    bool remove_legodom_acceleration = false;
    double legodom_acceleration_cutoff_hz = 10.0;  ///< [Hz], > 0
    /// Second vector pair: false = none (virtual heading pairs), true = magnetometer, using
    /// LeggedSample::mag and magnetic_field_w.
    bool use_magnetometer = false;
    Vec3 magnetic_field_w = Vec3(1.0, 0.0, 0.0);  ///< reference field direction in the world (any unit)
  } nlo;

  XkfOptions xkf;
  LtvKfOptions kf;

  /// The terrain-aware variant (off: the paper's filter, unchanged): the LTV KF becomes
  /// TerrainKalmanFilter (terrain_kf.hpp, docs/terrain.md), with footholds, the ground's
  /// compliance per leg and terrain height continuity; the leg-odometry velocity updates are
  /// replaced by contact-point updates.
  struct Terrain : TerrainKfOptions {
    bool enabled = false;
    legged::StanceOptions stance;  ///< stance segmentation of the contact flags
    /// Contact-point updates per second and foot, and the law's integration rate [Hz], > 0.
    double sample_rate_hz = 100.0;
  } terrain;

  /// Throws InputError(kBadOption) naming the field.
  void validate() const;

  /// The defaults of the terrain-aware variant (`filter_terrain`): terrain.enabled, and the GRF with
  /// the legs' inertia removed (contact.inertia), since its compliance law takes the load as an
  /// input. The default-constructed options are the paper's filter.
  static FilterOptions terrainAware();
};

/// Counters over the run (rejected measurements are counted, never silently dropped).
struct FilterStats {
  long long samples = 0;            ///< accepted samples
  long long rejected_samples = 0;   ///< non-finite input or time not increasing: sample ignored
  long long time_gaps = 0;          ///< IMU steps longer than gap.max_dt_s (held, not integrated)
  double gap_time_s = 0.0;          ///< their total length [s]
  double longest_gap_s = 0.0;       ///< the longest [s]
  long long joint_gap_samples = 0;  ///< samples inside a hole of the joint stream (joints not used)
  long long nonfinite_resets = 0;   ///< restarts from the last finite state (ProprioFilter::guard)
  long long nlo_gravity_rejected = 0;  ///< |f_b| below the NLO's min_specific_force
  long long xkf_rejected = 0;       ///< XKF gravity updates gated out
  long long xkf_resets = 0;         ///< XKF restarts from the NLO after it had converged
  long long legodom_missing = 0;    ///< samples with n_s = 0 (no leg-odometry measurement)
  long long legodom_rejected = 0;   ///< leg-odometry updates gated out by the KF
  long long legodom_updates = 0;
  long long stances = 0;            ///< terrain-aware: stances estimated
  long long contact_updates = 0;    ///< terrain-aware: contact-point updates
  long long height_priors = 0;      ///< terrain-aware: footholds tied to an earlier one
  long long height_rejected = 0;    ///< terrain-aware: height priors a real step rejected
};

class ProprioFilter final : public legged::Estimator {
 public:
  /// Throws InputError(kBadOption) for invalid options.
  ProprioFilter(std::shared_ptr<const RobotModel> model, const ImuExtrinsics& mount, const FilterOptions& options);

  /// Overrides the initial state used at the first sample (e.g. from ground truth in tests).
  void setInitialState(const legged::InitialState& state);
  void setInitialState(const Mat3& R_w_b, const Vec3& p_w_b, const Vec3& v_w_b, const Vec3& gyro_bias_imu) {
    setInitialState(legged::InitialState{R_w_b, p_w_b, v_w_b, gyro_bias_imu});
  }

  /// Processes one sample; false when it was rejected (non-finite or time not increasing).
  bool update(const legged::LeggedSample& in) override;

  // legged::Estimator
  legged::EstimateLayout layout() const override;
  /// The state, covariance diagonals, contacts and leg odometry at the last accepted sample
  /// (assembled on demand from the components below).
  const legged::LeggedEstimate& estimate() const override;
  legged::EstimatorStatistics statistics() const override;
  long long rejectedMeasurements() const override;
  legged::ContactSource contactSource() const override { return options_.contact.source; }
  void flushStances(legged::EstimateSink& sink) override;
  /// The terrain-aware KF (null for the paper's filter).
  const TerrainKalmanFilter* terrainKf() const { return tkf_.get(); }

  bool initialized() const { return initialized_; }
  double time() const { return t_; }
  const Mat3& rotation() const { return R_w_b_; }  ///< R_w_b (XKF, or NLO when the XKF is off)
  Vec3 position() const { return tkf_ ? tkf_->position() : kf_.position(); }
  Vec3 velocity() const { return tkf_ ? tkf_->velocity() : kf_.velocity(); }
  /// Gyro bias, IMU frame [rad/s] (the observers estimate it in the base frame).
  Vec3 gyroBiasImu() const { return mount_.R_b_imu.transpose() * bias_b_; }
  const Vec3& gyroBiasBase() const { return bias_b_; }
  /// Base angular velocity omega_m_b - b [rad/s] and specific force at the base origin [m/s^2].
  const Vec3& omegaBase() const { return omega_b_; }
  const Vec3& specificForceBase() const { return f_b_; }

  /// Covariance diagonals: position [m^2], velocity [m^2/s^2] (KF); attitude [rad^2] and gyro
  /// bias [rad^2/s^2] (XKF, base frame; zero when the XKF is off).
  Vec3 varPosition() const { return tkf_ ? tkf_->varPosition() : Vec3(kf_.covariance().diagonal().head<3>()); }
  Vec3 varVelocity() const { return tkf_ ? tkf_->varVelocity() : Vec3(kf_.covariance().diagonal().tail<3>()); }
  Vec3 varAttitude() const;
  Vec3 varGyroBias() const;

  const legged::ContactDetector& contacts() const { return contact_; }
  const legged::LegOdometry& legOdometry() const { return legodom_; }
  const AttitudeObserver& nlo() const { return nlo_; }
  const AttitudeXkf& xkf() const { return xkf_; }
  const LtvKalmanFilter& kf() const { return kf_; }
  const FilterStats& stats() const { return stats_; }
  const FilterOptions& options() const { return options_; }
  const RobotModel& model() const { return *model_; }

 private:
  void initialize(const legged::LeggedSample& in);
  void legStage(const legged::LeggedSample& in);
  /// One accepted sample after the first (stages 1-5).
  void step(const legged::LeggedSample& in);
  bool stateFinite() const;
  /// Restarts from the last finite state when the state is not finite (counted).
  void guard(const legged::LeggedSample& in);
  /// NLO then XKF over one IMU step: R_w_b_, bias_b_.
  void attitudeStage(const legged::LeggedSample& in, const Vec3& omega_m_b, double dt);
  void terrainStage(const legged::LeggedSample& in, double dt);

  std::shared_ptr<const RobotModel> model_;
  ImuExtrinsics mount_;
  FilterOptions options_;
  Vec3 up_w_;
  double g_;
  legged::ImuFrontEnd imu_;
  legged::LegKinematicsCache kin_;
  legged::ContactDetector contact_;
  legged::LegOdometry legodom_;
  AttitudeObserver nlo_;
  AttitudeXkf xkf_;
  LtvKalmanFilter kf_;
  std::unique_ptr<bool[]> stance_;
  std::unique_ptr<Vec3[]> feet_w_;  ///< per leg: the foot in the world at this sample (terrain-aware)

  bool initialized_ = false;
  /// The last finite state (guard).
  struct GoodState {
    Mat3 R_w_b = Mat3::Identity();
    Vec3 bias_b = Vec3::Zero();
    Vec3 p_w_b = Vec3::Zero();
    Vec3 v_w_b = Vec3::Zero();
  } good_;
  bool has_initial_state_ = false;
  legged::InitialState initial_state_;
  double t_ = 0.0;
  Mat3 R_w_b_ = Mat3::Identity();
  Vec3 bias_b_ = Vec3::Zero();
  Vec3 omega_b_ = Vec3::Zero();
  Vec3 f_b_ = Vec3::Zero();
  Vec3 v_lo_prev_ = Vec3::Zero();
  bool v_lo_prev_valid_ = false;
  Vec3 a_lo_b_ = Vec3::Zero();  ///< low-passed base acceleration from leg odometry [m/s^2]
  FilterStats stats_;
  // Terrain-aware variant.
  std::unique_ptr<TerrainKalmanFilter> tkf_;
  legged::StanceTracker tracker_;
  legged::TerrainMap map_;
  struct LegTerrain {
    double bin_force = 0.0, bin_dt = 0.0;  ///< the force bin being filled
    int bin_n = 0;
    double load_sum = 0.0;                 ///< over the stance's contact samples [N]
    int contact_samples = 0;
    double max_sinkage = 0.0;
    double t_last_contact = 0.0;
    /// false for a stance already open at the first sample: the foot was loaded before the log
    /// began, its sinkage at touchdown was never seen (its foothold is no spot's reference).
    bool touchdown_seen = true;
    legged::RollingAccumulator rolling;  ///< the foot's rolling since touchdown
  };
  long long terrain_samples_ = 0;  ///< samples through terrainStage
  std::vector<LegTerrain> leg_terrain_;
  std::vector<legged::StanceEstimate> finished_;  ///< reserved: flushed after every update
  mutable legged::LeggedEstimate estimate_;
  mutable std::vector<legged::LegEstimate> leg_estimates_;
};

}  // namespace proprio::filter
