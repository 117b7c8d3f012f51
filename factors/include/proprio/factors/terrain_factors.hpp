// Terrain-aware factors: footholds that the leg kinematics tie to the base at every (decimated)
// stance sample, a compliance law that lets the contact point sink, and terrain heights that stay
// put. The models are proprio::legged's (compliance.hpp, terrain_map.hpp); these are their
// residuals on the smoother's variables.
//
// Stance variable (kStanceSize = 5 doubles, Euclidean): s = [f_x f_y f_z | log k  log c], with f
// the unloaded surface point under the foot (world) [m] and theta = (log k, log c) the compliance
// parameters of the ground under the foot during that stance.
//
// FootholdFactor, per stance and keyframe interval: for every sample k of the interval at which
// the leg is in contact, with the state at t_k predicted from keyframe i through the
// preintegration (tau_k = t_k - t_i, bias-corrected deltas ΔR_k, Δp_k, imu_preintegration.hpp):
//   c_k = p_i + v_i tau_k + ½ g_w tau_k² + R_i (Δp_k + ΔR_k p_b_foot,k)      (kinematic foot centre)
//   e_k = c_k - (f - d_k e_z + o_k)                                            (3, world)
//   r_k = ρ-corrected( e_k / sigma )
// where o_k is the foot's rolling since touchdown (legged/compliance.hpp rollingDisplacement, from
// the kinematics and the estimate's attitude when the sample was taken, held as data) and d_k is
// the sinkage under the stance's measured vertical force history up to sample k
// (StanceSinkage: the force binned at the law's step, initial condition the static sinkage under
// the touchdown force; contact-point samples are taken where a bin closes). Jacobians (tangent
// of keyframe i [δθ δp δv δb_g δb_a], u = Δp_k + ΔR_k p_b_foot,k):
//   ∂e/∂δθ = -R_i S(u),  ∂e/∂δp = I,  ∂e/∂δv = tau I,
//   ∂e/∂δb_g = R_i (J^p_g - ΔR_k S(p_b_foot) Jr(φ) J^R_g),  ∂e/∂δb_a = R_i J^p_a,
//   ∂e/∂f = -I,  ∂e/∂log k = e_z ∂d_k/∂log k,  ∂e/∂log c = e_z ∂d_k/∂log c.
//
// StanceWalkFactor (stance s', stance s of the same leg): r = ρ( (theta_s - theta_s') / sigma_theta ),
// the slow random walk of the ground's parameters from stance to stance (the robust loss lets them
// jump where the terrain changes).
// TerrainHeightFactor (stance a, stance b): r = ρ( (f_b,z - f_a,z) / sigma_h ), the height
// continuity of terrain_map.hpp between a new foothold and the nearest earlier one.
// StanceValuePrior (one stance): r = ρ( (s_j - s0_j) / sigma_j ) on chosen components (the first
// stance's parameters, or a foothold height from the terrain map when its stance has left the
// window).
#pragma once

#include <ceres/cost_function.h>

#include <array>
#include <memory>
#include <vector>

#include "proprio/factors/imu_preintegration.hpp"
#include "proprio/factors/robust.hpp"
#include "proprio/factors/state_manifold.hpp"
#include "proprio/legged/compliance.hpp"

namespace proprio::factors {

inline constexpr int kStanceSize = 5;
inline constexpr int kStanceF = 0, kStanceLogK = 3, kStanceLogC = 4;

/// The vertical force history of one stance, binned at the law's rate, and its sinkage trajectory
/// for a given theta (memoised for the last theta asked, so that the stance's factors share one
/// integration). Bin b holds the mean force of the samples added since the previous bin closed
/// and their total duration; the law is integrated one bin per implicit-Euler step. Not
/// thread-safe.
class StanceSinkage {
 public:
  /// step_s: the law's integration step [s], > 0 (a bin closes once its samples span it).
  StanceSinkage(const legged::ComplianceOptions& options, double step_s) : options_(options), step_s_(step_s) {}
  void reserve(std::size_t bins) {
    force_.reserve(bins);
    dt_.reserve(bins);
  }
  /// The vertical GRF of the next sample [N] and its time step since the previous sample [s]
  /// (ignored for the first). Returns true when this sample closed a bin.
  bool add(double force_z, double dt);
  /// Closed bins (0 = the touchdown sample's).
  std::size_t size() const { return force_.size(); }
  double force(std::size_t b) const { return force_[b]; }
  /// Duration of bin b [s] (0 for the touchdown bin).
  double duration(std::size_t b) const { return dt_[b]; }
  /// The sinkage at the end of bin b for theta (bin 0: the static sinkage under its force).
  const legged::SinkageState& at(std::size_t b, const legged::ComplianceParams& theta) const;
  const legged::ComplianceOptions& options() const { return options_; }

 private:
  legged::ComplianceOptions options_;
  double step_s_;
  std::vector<double> force_, dt_;  ///< per closed bin: mean force [N], duration [s]
  double open_sum_ = 0.0, open_dt_ = 0.0;
  int open_n_ = 0;
  mutable std::vector<legged::SinkageState> d_;
  mutable legged::ComplianceParams theta_{0.0, 0.0};
  mutable std::size_t valid_ = 0;  ///< d_[0, valid_) hold the integration for theta_
};

struct FootholdFactorOptions {
  /// Per-sample contact-point noise, each world axis [m], > 0: kinematics, foot rolling and the
  /// compliance law's own error, which is correlated over a stance (docs/terrain.md).
  double sigma_m = 0.02;
  RobustLoss loss = RobustLoss::kCauchy;
  double loss_scale = 3.0;  ///< [sigma]
  void validate() const;
};

class FootholdFactor final : public ceres::CostFunction {
 public:
  struct Sample {
    double tau;     ///< t_k - t_i [s]
    Mat3 dR;        ///< ΔR_k about b̄
    Vec3 dp;        ///< Δp_k about b̄ [m]
    Mat3 JRg, Jpg, Jpa;
    Vec3 p_b_foot;  ///< FK of the sample's joint angles [m]
    Vec3 rolling;   ///< o_k: the foot centre's rolling since touchdown, world [m]
    std::size_t n;  ///< the stance's force bin that ends at this sample
    double sigma_xy_scale;  ///< the horizontal axes' sigma is options.sigma_m times this (>= 1)
  };

  FootholdFactor(const FootholdFactorOptions& options, std::shared_ptr<const StanceSinkage> sinkage, const Vec3& g_w,
                 const Vec3& b_g_lin, const Vec3& b_a_lin);
  void reserve(std::size_t n) { samples_.reserve(n); }
  /// Adds a sample; call finalize() once after the last one (sets the residual count).
  /// sigma_xy_scale >= 1 widens the horizontal sigma of this sample (ground that gives sideways).
  void addSample(double tau, const PreintegratedDeltas& d, const Vec3& p_b_foot, const Vec3& rolling,
                 std::size_t force_index, double sigma_xy_scale = 1.0);
  void finalize();
  std::size_t numSamples() const { return samples_.size(); }
  /// Parameter blocks: keyframe i (16), stance (5).
  bool Evaluate(double const* const* parameters, double* residuals, double** jacobians) const override;
  /// Unwhitened e_k (3 N) and tangent Jacobians (3N x 15 and 3N x 5, row-major) for tests.
  void evaluateTangent(const double* x_i, const double* stance, double* e, double* J_i, double* J_s) const;

 private:
  FootholdFactorOptions options_;
  std::shared_ptr<const StanceSinkage> sinkage_;
  Vec3 g_w_, bg_lin_, ba_lin_;
  std::unique_ptr<ceres::LossFunction> loss_;
  std::vector<Sample> samples_;
};

class StanceWalkFactor final : public ceres::CostFunction {
 public:
  /// sigma for (log k, log c); robust loss scale in sigma units.
  StanceWalkFactor(double sigma_log_k, double sigma_log_c, RobustLoss loss, double loss_scale);
  bool Evaluate(double const* const* parameters, double* residuals, double** jacobians) const override;

 private:
  double w_k_, w_c_;
  std::unique_ptr<ceres::LossFunction> loss_;
};

class TerrainHeightFactor final : public ceres::CostFunction {
 public:
  /// sigma_h [m]: the height difference's standard deviation (terrain_map.hpp).
  TerrainHeightFactor(double sigma_h, RobustLoss loss, double loss_scale);
  /// Blocks: stance a (earlier), stance b (new).
  bool Evaluate(double const* const* parameters, double* residuals, double** jacobians) const override;

 private:
  double w_;
  std::unique_ptr<ceres::LossFunction> loss_;
};

class StanceValuePrior final : public ceres::CostFunction {
 public:
  /// A prior on the components with sigma > 0 (others free) of one stance block.
  StanceValuePrior(const std::array<double, kStanceSize>& mean, const std::array<double, kStanceSize>& sigma,
                   RobustLoss loss, double loss_scale);
  bool Evaluate(double const* const* parameters, double* residuals, double** jacobians) const override;

 private:
  std::vector<int> index_;
  std::vector<double> mean_, w_;
  std::unique_ptr<ceres::LossFunction> loss_;
};

}  // namespace proprio::factors
