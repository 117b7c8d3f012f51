// Factor-graph smoothers over the same states, measurements and measurement models as the
// filter (proprio::legged): attitude R_w_b, position p_w_b, velocity v_w_b, gyro and
// accelerometer biases (IMU frame), one 16-double state per keyframe (factors/state_manifold.hpp).
//
// Graph (window_graph.hpp): keyframes every 1/keyframe_rate_hz seconds (at IMU samples); between
// consecutive keyframes an IMU factor (preintegrated, 15 residuals including the bias random walk)
// and one leg-velocity factor holding every leg-odometry sample of the interval (interval.hpp),
// each sample weighted by the contact model (legged/soft_contact.hpp); a prior on the first
// keyframe (the gauge: position and yaw, plus the initial roll/pitch, velocity and biases).
//
// Per sample (update(), one call per synchronised IMU + joint sample, like the filter):
//   1. the IMU front end (legged/imu_front_end.hpp): the reading at t (the mean over (t_prev, t],
//      datasets/FORMAT.md) is preintegrated over (t_prev, t] with domega_b from the low-passed
//      gyro difference;
//   2. when t reaches the next keyframe time a keyframe is created (initial guess: the IMU
//      prediction), the interval's factors are added, the window is solved and (fixed-lag) the
//      oldest keyframe marginalised once the window spans more than window_s;
//   3. contact and leg odometry at this sample with the current estimate's attitude and bias:
//      legged::ContactDetector (GRF from torques) and the per-leg velocities of the shared
//      kinematics cache, soft weights against the IMU-predicted velocity, one combined sample
//      for the interval's leg factor;
//   4. estimate(): the newest keyframe propagated with the preintegrated IMU to t (causal), with
//      the newest keyframe's recursive marginal covariance.
// Batch mode streams exactly like fixed-lag (the causal window gives the per-sample contact model
// and the initial guesses, since pure IMU dead reckoning over minutes is no starting point) but
// keeps every factor; finish() solves the whole log in one problem with SPARSE_NORMAL_CHOLESKY
// (SuiteSparse), optionally re-weights the soft contacts from the solution and solves again, and
// writes the keyframes propagated with the IMU to every sample to the sink. A fixed-lag smoother
// whose window is longer than the log therefore solves the same problem as batch.
#pragma once

#include <array>
#include <memory>
#include <vector>

#include "proprio/core/imu.hpp"
#include "proprio/core/robot_model.hpp"
#include "proprio/legged/contact.hpp"
#include "proprio/legged/estimator.hpp"
#include "proprio/legged/imu_front_end.hpp"
#include "proprio/legged/initial_state.hpp"
#include "proprio/legged/leg_kinematics_cache.hpp"
#include "proprio/legged/stance.hpp"
#include "proprio/legged/terrain_map.hpp"
#include "proprio/smoother/interval.hpp"
#include "proprio/smoother/options.hpp"
#include "proprio/smoother/window_graph.hpp"

namespace proprio::smoother {

struct SmootherStats {
  long long samples = 0;
  long long rejected_samples = 0;      ///< non-finite or time not increasing
  long long time_gaps = 0;             ///< IMU steps longer than gap.max_dt_s (held, not integrated)
  double gap_time_s = 0.0;             ///< their total length [s]
  double longest_gap_s = 0.0;          ///< the longest [s]
  long long joint_gap_samples = 0;     ///< samples inside a hole of the joint stream (joints not used)
  long long keyframes = 0;
  long long solves = 0;
  long long solver_iterations = 0;
  long long reintegrations = 0;
  long long legodom_samples = 0;       ///< leg-odometry samples in factors
  long long legodom_missing = 0;       ///< samples without a usable leg (W below min_sample_weight)
  long long stances = 0;               ///< terrain-aware: stances (footholds) estimated
  long long foothold_samples = 0;      ///< terrain-aware: contact-point samples in factors
  long long height_links = 0;          ///< terrain-aware: footholds related to an earlier one
  long long covariance_failures = 0;   ///< recursive covariance updates that failed (covariance held)
  double solve_time_s = 0.0;           ///< wall time inside ceres::Solve [s]
};

/// A keyframe's estimate (keyframes()).
struct KeyframeEstimate {
  double t = 0.0;
  factors::NavBiasState x;
};

class FactorGraphSmoother final : public legged::Estimator {
 public:
  /// Throws InputError(kBadOption) for invalid options, and std::runtime_error when Ceres lacks
  /// SuiteSparse.
  FactorGraphSmoother(std::shared_ptr<const RobotModel> model, const ImuExtrinsics& mount, const SmootherOptions& options);

  /// Overrides the initial state (as ProprioFilter::setInitialState); accelerometer bias zero.
  void setInitialState(const legged::InitialState& state);

  /// One synchronised sample. Returns false when it was rejected.
  bool update(const legged::LeggedSample& in) override;
  /// Fixed-lag: the causal estimate at the last sample. Batch: the causal pass's estimate
  /// (before finish(); the batch's output is what finish() writes).
  const legged::LeggedEstimate& estimate() const override { return estimate_; }
  legged::EstimateLayout layout() const override;
  bool outputsAtFinish() const override { return options_.mode == Mode::kBatch; }
  /// Closes the trailing interval (a final keyframe at the last sample) and solves once more.
  /// Batch: solves the whole log and writes the estimate of every accepted sample to `sink`
  /// (may be null). Call once after the last update().
  void finish(legged::EstimateSink* sink) override;
  legged::EstimatorStatistics statistics() const override;
  long long rejectedMeasurements() const override { return stats_.rejected_samples; }
  legged::ContactSource contactSource() const override { return options_.contact.source; }
  void flushStances(legged::EstimateSink& sink) override;

  /// Keyframe estimates: those that left the window (their values then), then the window's.
  std::vector<KeyframeEstimate> keyframes() const;
  const SmootherStats& stats() const { return stats_; }
  const SmootherOptions& options() const { return options_; }
  double contactThreshold() const { return contact_.epsilon(); }
  const WindowGraph& graph() const { return graph_; }

 private:
  void initialize(const legged::LeggedSample& in);
  void closeInterval(double t);
  void startInterval();
  void refreshPreintegrations();
  void solve(int max_iterations);
  factors::NavBiasState newestState() const;
  void contactStage(const legged::LeggedSample& in, const factors::NavBiasState& est);
  void legSampleStage(const factors::NavBiasState& est);
  void reweightBatch();
  void writeBatchOutputs(legged::EstimateSink& sink);
  // Terrain-aware estimation (options_.terrain.enabled).
  struct Stance;
  void terrainStage(const legged::LeggedSample& in, const factors::NavBiasState& est);
  void openStance(int leg, const factors::NavBiasState& est, double force_z, double t);
  void addHeightLink(Stance& s);
  void retireStances();
  legged::StanceEstimate stanceEstimate(const Stance& s, const double* value) const;
  Stance* findStance(long long id);

  std::shared_ptr<const RobotModel> model_;
  ImuExtrinsics mount_;
  SmootherOptions options_;
  factors::PreintegrationOptions pre_options_;
  factors::StateManifold manifold_;
  legged::ImuFrontEnd imu_;
  legged::LegKinematicsCache kin_;
  legged::ContactDetector contact_;
  WindowGraph graph_;
  IntervalAccumulator interval_;
  std::size_t per_interval_ = 0;  ///< samples reserved per interval
  double next_keyframe_t_ = 0.0;

  bool initialized_ = false;
  bool has_initial_state_ = false;
  legged::InitialState initial_state_;
  double t_ = 0.0;
  Vec3 newest_var_[5];  ///< tangent variances of the newest keyframe [θ p v bg ba]

  // Per-sample scratch (sized at construction).
  std::vector<Vec3> v_leg_;
  std::vector<double> w_leg_;
  std::vector<legged::LegEstimate> legs_;
  legged::LeggedEstimate estimate_;

  /// Batch: what finish() needs of every accepted sample besides the keyframes.
  struct BatchSample {
    double t;
    Vec3 legodom_v_b;
    int n_stance;
  };
  struct BatchLeg {
    double force_norm;
    double weight;
    bool contact;
  };
  std::vector<BatchSample> batch_samples_;
  std::vector<BatchLeg> batch_legs_;  ///< numLegs() per sample

  // Terrain-aware state.
  struct Stance {
    long long id = -1;
    int leg = -1;
    double t_touchdown = 0.0, t_last = 0.0;
    legged::RollingAccumulator rolling;   ///< the foot's rolling since touchdown
    Vec3 p_base_w = Vec3::Zero();         ///< the base position at touchdown (height-link eligibility)
    std::shared_ptr<factors::StanceSinkage> sinkage;
    double* block = nullptr;   ///< in the graph (batch: always; fixed-lag: until it is marginalized)
    bool open = true;
    bool retired = false;
    double var_fz = 0.0;       ///< foothold height variance from the frontier [m^2]
    double load_sum = 0.0;     ///< sum of the vertical force over contact samples [N]
    int contact_samples = 0;
    int leg_stance_index = 0;  ///< how many stances of its leg came before it
    std::array<double, factors::kStanceSize> value{};  ///< its value when it left the window
  };
  /// Links the batch adds between stance blocks where the causal pass had only a stand-in prior.
  struct DeferredLink {
    long long from, to;
    bool height;   ///< height continuity (else the compliance walk)
    double sigma;  ///< height: sigma_h [m]
    bool same_spot;  ///< height: without a robust loss
  };
  factors::VectorManifold stance_manifold_{factors::kStanceSize};
  legged::StanceTracker tracker_;
  legged::TerrainMap map_;
  std::vector<std::unique_ptr<Stance>> stances_;  ///< fixed-lag: those in the window; batch: all
  std::unique_ptr<bool[]> contact_flags_;         ///< per leg: the detector's flag at this sample
  std::unique_ptr<Vec3[]> feet_w_;                ///< per leg: the foot in the world at this sample
  std::vector<double> still_;                     ///< per leg: weight of its velocity sample, from the law's sinkage rate
  std::vector<long long> open_stance_;            ///< per leg: id of the open stance, or -1
  std::vector<long long> last_stance_;            ///< per leg: id of the latest stance, or -1
  std::vector<int> leg_stances_;                  ///< per leg: stances so far
  std::vector<std::array<double, factors::kStanceSize>> last_value_;  ///< per leg: its last value
  std::vector<double> last_force_t_;              ///< per leg: time of the last force sample
  std::vector<DeferredLink> deferred_;
  std::vector<legged::StanceEstimate> finished_stances_;  ///< finished, not yet flushed
  SmootherStats stats_;
};

}  // namespace proprio::smoother
