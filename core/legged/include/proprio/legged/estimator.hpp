// The boundary every proprio estimator shares: one call per sample in, one estimate out, and a
// sink that takes the estimates as they are produced (the CLI's file writers, a test's recorder,
// a controller's state publisher).
//
// Estimate: the base state and its covariance diagonals, the IMU biases, the raw leg odometry and
// per leg the contact state and what the estimator believes about the foot and the ground.
// Frames and units (docs/conventions.md): R_w_b, p_w_b [m], v_w_b [m/s] in the world frame;
// biases in the IMU frame; variances of the tangent (attitude: right perturbation) [rad^2, m^2,
// m^2/s^2, rad^2/s^2, m^2/s^4]. A field an estimator does not provide is flagged in its
// EstimateLayout and left at its default.
#pragma once

#include <limits>
#include <span>
#include <string>
#include <utility>
#include <vector>

#include "proprio/core/so3.hpp"
#include "proprio/legged/contact.hpp"
#include "proprio/legged/sample.hpp"

namespace proprio::legged {

inline constexpr double kNotEstimated = std::numeric_limits<double>::quiet_NaN();

/// One leg's part of an estimate.
struct LegEstimate {
  bool contact = false;     ///< binary contact alpha (eq. 4)
  double force_norm = 0.0;  ///< |F| from the joint torques [N]
  double weight = 0.0;      ///< soft-contact weight in [0, 1] (EstimateLayout::contact_weights)
  // Terrain (EstimateLayout::terrain): NaN where not estimated (e.g. a swing leg).
  double stiffness = kNotEstimated;  ///< ground stiffness under the foot [N/m]
  double sinkage = kNotEstimated;    ///< vertical sinkage of the contact point since touchdown [m]
  Vec3 foothold_w = Vec3::Constant(kNotEstimated);  ///< contact point at touchdown, world [m]
};

struct LeggedEstimate {
  double t = 0.0;  ///< [s]
  Mat3 R_w_b = Mat3::Identity();
  Vec3 p_w_b = Vec3::Zero();      ///< [m]
  Vec3 v_w_b = Vec3::Zero();      ///< [m/s]
  Vec3 gyro_bias = Vec3::Zero();  ///< IMU frame [rad/s]
  Vec3 acc_bias = Vec3::Zero();   ///< IMU frame [m/s^2] (EstimateLayout::acc_bias)
  // Covariance diagonals (EstimateLayout::covariance; acc bias: acc_bias_covariance).
  Vec3 var_theta = Vec3::Zero(), var_p = Vec3::Zero(), var_v = Vec3::Zero();
  Vec3 var_gyro_bias = Vec3::Zero(), var_acc_bias = Vec3::Zero();
  // Raw leg odometry (eq. 8): the combined base velocity of the legs used, base frame [m/s]
  // (zero when n_stance = 0), and its world-frame form with the estimated attitude.
  Vec3 legodom_v_b = Vec3::Zero();
  Vec3 legodom_v_w = Vec3::Zero();
  int n_stance = 0;  ///< legs in contact (alpha = 1)
  std::span<const LegEstimate> legs;  ///< model leg order; storage owned by the estimator
};

/// What a terrain-aware estimator believes about one stance of one foot (one row of
/// terrain.csv): where the foot stood, how stiff the ground was.
struct StanceEstimate {
  int leg = -1;                 ///< model leg index
  long long id = -1;            ///< stance id (increasing over the run, all legs)
  double t_touchdown = 0.0;     ///< [s]
  double t_liftoff = 0.0;       ///< last contact sample [s]
  Vec3 foothold_w = Vec3::Zero();  ///< unloaded surface point under the foot, world [m]
  double var_foothold_z = 0.0;  ///< its height variance [m^2] (0 when not estimated)
  double stiffness = 0.0;       ///< k of the compliance law [N/m^n]
  double damping = 0.0;         ///< c [N s/m^(n+1)]
  double mean_load_n = 0.0;     ///< mean vertical GRF over the contact samples [N]
  double secant_stiffness = 0.0;  ///< F / d_static(F) at mean_load_n [N/m]
  double max_sinkage_m = 0.0;   ///< largest sinkage of the law over the stance [m]
  int samples = 0;              ///< contact samples
};

/// Which parts of LeggedEstimate an estimator fills (fixed for a run).
struct EstimateLayout {
  std::string estimator;           ///< "filter", "smoother", "batch", ...
  std::vector<std::string> feet;   ///< leg names in model order
  bool acc_bias = false;
  bool covariance = false;         ///< var_theta, var_p, var_v, var_gyro_bias
  bool acc_bias_covariance = false;
  bool contact_weights = false;    ///< LegEstimate::weight
  bool terrain = false;            ///< LegEstimate::stiffness, sinkage, foothold_w
};

/// Takes estimates as an estimator produces them, in time order.
class EstimateSink {
 public:
  virtual ~EstimateSink() = default;
  virtual void begin(const EstimateLayout& layout) = 0;
  virtual void write(const LeggedEstimate& estimate) = 0;
  /// A stance a terrain-aware estimator has finished estimating (in the order it finishes them).
  virtual void writeStance(const StanceEstimate& stance) { (void)stance; }
  /// After the last write.
  virtual void end() {}
};

/// A sink that keeps every estimate in memory (tests, short runs); the legs are copied.
class EstimateRecorder final : public EstimateSink {
 public:
  void begin(const EstimateLayout& layout) override {
    layout_ = layout;
    estimates_.clear();
    legs_.clear();
    stances_.clear();
  }
  void writeStance(const StanceEstimate& s) override { stances_.push_back(s); }
  const std::vector<StanceEstimate>& stances() const { return stances_; }
  void write(const LeggedEstimate& e) override {
    estimates_.push_back(e);
    estimates_.back().legs = {};
    legs_.insert(legs_.end(), e.legs.begin(), e.legs.end());
    num_legs_ = e.legs.size();
  }
  const EstimateLayout& layout() const { return layout_; }
  std::size_t size() const { return estimates_.size(); }
  const std::vector<LeggedEstimate>& estimates() const { return estimates_; }
  /// Estimate k with its legs.
  LeggedEstimate at(std::size_t k) const {
    LeggedEstimate e = estimates_[k];
    e.legs = std::span<const LegEstimate>(legs_.data() + k * num_legs_, num_legs_);
    return e;
  }

 private:
  EstimateLayout layout_;
  std::vector<LeggedEstimate> estimates_;
  std::vector<LegEstimate> legs_;
  std::vector<StanceEstimate> stances_;
  std::size_t num_legs_ = 0;
};

/// Named counters of a run (rejected measurements, faults, solver work), for run summaries.
using EstimatorStatistics = std::vector<std::pair<std::string, double>>;

/// A streaming estimator: update() once per sample (no heap allocation, no I/O), estimate() the
/// causal estimate at the last accepted sample, finish() once after the last sample.
class Estimator {
 public:
  virtual ~Estimator() = default;
  virtual EstimateLayout layout() const = 0;
  /// Processes one sample; false when it was rejected (and counted).
  virtual bool update(const LeggedSample& sample) = 0;
  /// The estimate at the last accepted sample (valid after the first accepted update()).
  virtual const LeggedEstimate& estimate() const = 0;
  /// True for estimators whose output is not the causal estimate of each sample but a smoothed
  /// trajectory delivered by finish() (the batch smoother).
  virtual bool outputsAtFinish() const { return false; }
  /// Ends the run; an estimator with outputsAtFinish() writes every output estimate to `sink`.
  virtual void finish(EstimateSink* sink) { (void)sink; }
  /// Hands the stances finished since the last call to `sink` (terrain-aware estimators; called
  /// after every accepted update and after finish()).
  virtual void flushStances(EstimateSink& sink) { (void)sink; }
  virtual EstimatorStatistics statistics() const = 0;
  /// The number of rejected measurements and faults (for a one-line summary).
  virtual long long rejectedMeasurements() const = 0;
  /// Where its contact comes from (contact.hpp): which streams a run must provide (torque:
  /// joints.csv .tau; foot_force: feet.csv <leg>.force; given: feet.csv <leg>.contact).
  virtual ContactSource contactSource() const { return ContactSource::kTorque; }
};

/// Runs an estimator over a source of samples: `next(sample)` fills the next sample and returns
/// false at the end. Causal estimators' estimates go to the sink as they are produced, the batch
/// smoother's at finish(). Returns the number of accepted samples.
template <class NextSample>
long long runEstimator(Estimator& estimator, LeggedSample& sample, NextSample&& next, EstimateSink& sink) {
  sink.begin(estimator.layout());
  const bool streaming = !estimator.outputsAtFinish();
  long long accepted = 0;
  while (next(sample)) {
    if (!estimator.update(sample)) continue;
    ++accepted;
    if (streaming) sink.write(estimator.estimate());
    estimator.flushStances(sink);
  }
  estimator.finish(&sink);
  estimator.flushStances(sink);
  sink.end();
  return accepted;
}

}  // namespace proprio::legged
