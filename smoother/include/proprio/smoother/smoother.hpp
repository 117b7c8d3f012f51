// Factor-graph smoothers over the same states, measurements and robot model as the filter
// (filter/proprio_filter.hpp): attitude R_w_b, position p_w_b, velocity v_w_b, gyro and
// accelerometer biases (IMU frame), one 16-double state per keyframe (factors/state_manifold.hpp),
// given to Ceres as a quaternion block and a Euclidean block (factors/split_state.hpp).
//
// Graph: keyframes every 1/keyframe_rate_hz seconds (at IMU samples); between consecutive
// keyframes an IMU factor (preintegrated, factors/imu_factor.hpp, 15 residuals including the bias
// random walk) and one leg-velocity factor holding every leg-odometry sample of the interval
// (factors/leg_odometry_factor.hpp), each sample weighted by the contact model
// (factors/contact_weight.hpp: binary = the filter's threshold, or soft); a prior on the first
// keyframe (the gauge: position and yaw, plus the initial roll/pitch, velocity and biases).
//
// Per sample (one call per synchronised IMU + joint sample, like the filter):
//   1. the IMU reading at t (the mean over (t_prev, t], datasets/FORMAT.md) is preintegrated over
//      (t_prev, t]; dω_b for the lever arm is the low-passed gyro difference;
//   2. contact: the filter's ContactDetector (GRF from torques with core's legBiasTorques +
//      grfFromTorques) with g_b and ω_b from the current estimate; per leg the filter's
//      legBaseVelocity; weights and the IMU-predicted velocity from the current estimate;
//   3. when t reaches the next keyframe time a keyframe is created (initial guess: the IMU
//      prediction), the interval's factors are added and (fixed-lag) the window is solved and the
//      oldest keyframe marginalised (Schur complement, factors/marginalization.hpp) once the window
//      holds more than window_s of keyframes;
//   4. output: the newest keyframe's estimate propagated with the preintegrated IMU to t
//      (fixed-lag, causal), so it has the filter's time stamps.
// Batch mode streams exactly like fixed-lag (the causal window gives the per-sample contact model
// and the initial guesses, since pure IMU dead reckoning over minutes is no starting point) but
// keeps every factor; finish() solves the whole log in one problem with SPARSE_NORMAL_CHOLESKY
// (SuiteSparse), re-weights the soft contacts from the solution and solves again; outputs are the
// keyframes propagated with the IMU to every sample. A fixed-lag smoother whose window is longer
// than the log therefore solves the same problem as batch.
#pragma once

#include <ceres/ceres.h>

#include <deque>
#include <memory>
#include <vector>

#include "proprio/core/imu.hpp"
#include "proprio/core/robot_model.hpp"
#include "proprio/factors/contact_weight.hpp"
#include "proprio/factors/imu_factor.hpp"
#include "proprio/factors/leg_odometry_factor.hpp"
#include "proprio/factors/marginalization.hpp"
#include "proprio/factors/priors.hpp"
#include "proprio/factors/split_state.hpp"
#include "proprio/filter/contact.hpp"
#include "proprio/filter/leg_odometry.hpp"
#include "proprio/filter/proprio_filter.hpp"

namespace proprio::smoother {

enum class Mode { kFixedLag, kBatch };

struct SmootherOptions {
  Mode mode = Mode::kFixedLag;
  Vec3 gravity_w = Vec3(0.0, 0.0, -kStandardGravity);  ///< g_w [m/s²]
  double keyframe_rate_hz = 20.0;  ///< keyframes per second [Hz], > 0 (docs/smoother.md)
  double window_s = 1.0;           ///< fixed-lag window [s], >= 1 / keyframe_rate_hz
  double domega_cutoff_hz = 30.0;  ///< low-pass of the gyro difference giving dω_b [Hz], > 0 (as the filter)

  /// IMU noise for the factors. The accelerometer density equals the filter's KF s_a (a model
  /// noise that absorbs vibration, not the sensor's datasheet density), the gyro density is the
  /// KVH-grade value inflated tenfold; see docs/smoother.md.
  factors::ImuNoise imu{/*gyro_noise_density=*/3.5e-5, /*acc_noise_density=*/0.05,
                        /*gyro_bias_random_walk=*/1e-6, /*acc_bias_random_walk=*/1e-3};
  double reintegrate_gyro_bias = 2e-3;  ///< [rad/s]
  double reintegrate_acc_bias = 5e-2;   ///< [m/s²]

  /// Leg-odometry noise: the filter's s_lo = 0.003 m/s/√Hz at 1 kHz, 0.095 m/s per sample.
  factors::LegOdometryFactorOptions legodom{Vec3::Constant(0.003 * std::sqrt(1000.0)), factors::RobustLoss::kCauchy, 3.0};
  /// Contact model; force_threshold <= 0 takes the filter's threshold (contact.epsilon_*).
  factors::ContactWeightOptions contact{true, -1.0, 15.0, true, 0.4};
  filter::ContactOptions filter_contact;  ///< GRF detector (threshold) shared with the filter
  double min_sample_weight = 1e-3;        ///< samples with W below this are not added [-]

  struct Prior {
    double roll_pitch_sigma = 0.02;   ///< [rad] on the accelerometer tilt
    double yaw_sigma = 1e-3;          ///< [rad] (gauge)
    double position_sigma = 1e-3;     ///< [m] (gauge, as the filter's KF)
    double velocity_sigma = 0.1;      ///< [m/s] (as the filter's KF)
    double gyro_bias_sigma = 1e-3;    ///< [rad/s]
    double acc_bias_sigma = 0.05;     ///< [m/s²]
  } prior;

  struct Solver {
    int max_iterations = 1;         ///< per keyframe solve (fixed-lag; warm-started Gauss-Newton-like steps) [-]
    bool dense = false;             ///< fixed-lag: DENSE_NORMAL_CHOLESKY instead of SuiteSparse
    int batch_max_iterations = 30;  ///< per batch solve [-]
    int batch_reweight_passes = 0;  ///< batch: re-weight the soft contacts from the solution and solve again [-] (docs/smoother.md)
    bool covariance = true;         ///< output the marginal covariance of the newest keyframe
  } solver;

  filter::FilterOptions filter;  ///< the filter's init (attitude, position, velocity, gyro bias) is used

  /// Throws InputError(kBadOption) naming the field.
  void validate() const;
};

struct SmootherStats {
  long long samples = 0;
  long long rejected_samples = 0;      ///< non-finite or time not increasing
  long long keyframes = 0;
  long long solves = 0;
  long long solver_iterations = 0;
  long long marginalizations = 0;
  long long reintegrations = 0;
  long long legodom_samples = 0;       ///< leg-odometry samples in factors
  long long legodom_missing = 0;       ///< samples without a usable leg (W below min_sample_weight)
  double solve_time_s = 0.0;           ///< wall time inside ceres::Solve [s]
};

/// One output sample.
struct SmootherEstimate {
  double t = 0.0;
  factors::NavBiasState x;
  Eigen::Matrix<double, 15, 1> var = Eigen::Matrix<double, 15, 1>::Zero();  ///< tangent variances [θ p v bg ba]
};

class FactorGraphSmoother {
 public:
  /// Throws InputError(kBadOption) for invalid options, and std::runtime_error when Ceres lacks
  /// SuiteSparse.
  FactorGraphSmoother(std::shared_ptr<const RobotModel> model, const ImuExtrinsics& mount, const SmootherOptions& options);
  ~FactorGraphSmoother();
  FactorGraphSmoother(const FactorGraphSmoother&) = delete;
  FactorGraphSmoother& operator=(const FactorGraphSmoother&) = delete;

  /// Overrides the initial state (as ProprioFilter::setInitialState).
  void setInitialState(const Mat3& R_w_b, const Vec3& p_w_b, const Vec3& v_w_b, const Vec3& gyro_bias_imu);

  /// One synchronised sample. Returns false when it was rejected.
  bool update(const filter::FilterInput& in);
  /// Batch: solves the whole log. Fixed-lag: closes the trailing interval (a final keyframe at
  /// the last sample) and solves once more; the outputs are unchanged. Call once after the last
  /// update().
  void finish();

  /// Fixed-lag: the causal estimate at the last sample. Batch: the IMU propagation of the current
  /// keyframe guess (before finish()).
  const SmootherEstimate& current() const { return current_; }
  /// Estimates at every accepted sample: fixed-lag causal outputs; batch after finish().
  const std::vector<SmootherEstimate>& outputs() const { return outputs_; }
  /// Keyframe estimates (batch: after finish(); fixed-lag: the value each keyframe had when it
  /// left the window, then the window's current values).
  std::vector<SmootherEstimate> keyframes() const;

  /// Per-sample contact model outputs (for contacts.csv and legodom.csv).
  struct ContactSample {
    double t;
    Vec3 v_b;       ///< combined leg-odometry velocity, base frame [m/s]
    double weight;  ///< sample weight W
    int n_stance;   ///< legs with α = 1 (binary detector)
  };
  const std::vector<ContactSample>& contactLog() const { return contact_log_; }
  /// Per-leg |F| [N], α and w (legs x samples, column-major in time).
  const std::vector<double>& legForceLog() const { return leg_force_log_; }
  const std::vector<std::uint8_t>& legAlphaLog() const { return leg_alpha_log_; }
  const std::vector<double>& legWeightLog() const { return leg_weight_log_; }

  const SmootherStats& stats() const { return stats_; }
  const SmootherOptions& options() const { return options_; }
  double contactThreshold() const { return force_threshold_; }

 private:
  struct Keyframe;
  struct Factor;
  void initialize(const filter::FilterInput& in, const Vec3& omega_m_b);
  void startInterval();
  void closeInterval(double t);
  void solveWindow(int max_iterations);
  void marginalizeOldest();
  void refreshPreintegrations();
  void updateCovariance();
  void addFactor(std::unique_ptr<ceres::CostFunction> cost, std::vector<double*> blocks,
                 std::unique_ptr<factors::ImuPreintegration> pre = nullptr, bool is_leg = false);
  void addStateBlock(double* x);
  factors::NavBiasState propagateFromNewest(factors::PredictedState* pred = nullptr) const;
  void reweightBatch();
  void fillBatchOutputs();

  std::shared_ptr<const RobotModel> model_;
  ImuExtrinsics mount_;
  SmootherOptions options_;
  factors::PreintegrationOptions pre_options_;
  factors::StateManifold manifold_;            // the state's manifold (marginalization, covariance)
  factors::QuaternionManifold quat_manifold_;  // Ceres sees each state as (q, e), split_state.hpp
  double force_threshold_ = 0.0;
  filter::ContactDetector contact_;
  LegWorkspace ws_;

  std::unique_ptr<ceres::Problem> problem_;
  std::deque<std::unique_ptr<Keyframe>> window_;
  std::vector<std::unique_ptr<Keyframe>> retired_;  // batch keeps all in window_; fixed-lag archives values only
  std::vector<SmootherEstimate> retired_estimates_;
  std::vector<std::unique_ptr<Factor>> factors_;
  std::vector<std::unique_ptr<Factor>> archive_;  // batch: factors of keyframes that left the window
  std::unique_ptr<factors::LinearizedPriorFactor> marg_prior_;

  // Current interval.
  std::unique_ptr<factors::ImuPreintegration> pre_;
  std::unique_ptr<factors::LegVelocityFactor> leg_;
  double next_keyframe_t_ = 0.0;

  // Sample state.
  bool initialized_ = false;
  bool has_initial_state_ = false;
  factors::NavBiasState init_state_;
  double t_ = 0.0;
  Vec3 gyro_prev_ = Vec3::Zero(), acc_prev_ = Vec3::Zero();
  Vec3 omega_m_prev_ = Vec3::Zero();
  Vec3 domega_b_ = Vec3::Zero();
  Eigen::Matrix<double, 15, 1> newest_var_ = Eigen::Matrix<double, 15, 1>::Zero();
  Eigen::Matrix<double, 15, 15> newest_info_ = Eigen::Matrix<double, 15, 15>::Identity();
  std::vector<Vec3> v_leg_;
  std::vector<double> w_leg_;
  std::vector<bool> stance_;

  SmootherEstimate current_;
  std::vector<SmootherEstimate> outputs_;
  std::vector<double> sample_t_;  // batch: sample times (outputs filled by finish())
  std::vector<ContactSample> contact_log_;
  std::vector<double> leg_force_log_, leg_weight_log_;
  std::vector<std::uint8_t> leg_alpha_log_;
  SmootherStats stats_;
};

/// Throws std::runtime_error with a clear message when Ceres was built without SuiteSparse.
void requireSuiteSparse();

}  // namespace proprio::smoother
