// Leg-odometry velocity factor: every leg-odometry sample between keyframe i and the next
// keyframe, predicted from state i through the IMU preintegrated up to the sample.
//
// Sample k at time t_k ∈ [t_i, t_j), with the preintegrated deltas from t_i to t_k
// (ΔR_k, Δv_k, J^R_g,k, J^v_g,k, J^v_a,k about the bias b̄, imu_preintegration.hpp) and the
// measured base velocity in the base frame v_b,k (leg odometry, docs/conventions.md):
//   R_k  = R_i ΔR_k(b_g),   v_k = v_i + g_w τ_k + R_i Δv_k(b_g, b_a),   τ_k = t_k - t_i
//   e_k  = R_kᵀ v_k - v_b,k = ΔR_k(b_g)ᵀ [ R_iᵀ (v_i + g_w τ_k) + Δv_k ] - v_b,k       (3)
//   r_k  = ρ-corrected( sqrt(W_k) · diag(1/σ) e_k )
// with W_k ∈ [0, 1] the sample weight of the contact model (contact_weight.hpp), σ [m/s] the
// leg-odometry noise per axis (base frame) and ρ an optional robust loss (robust.hpp) applied per
// sample on the whitened residual, as a separate residual block with that loss would be.
// One parameter block (state i, 16). Per sample 3 rows, with Jacobians (tangent of state i):
//   ∂e/∂δθ_i = ΔR̃ᵀ S(R_iᵀ (v_i + g τ)),   ∂e/∂δv_i = ΔR̃ᵀ R_iᵀ,   ∂e/∂δb_a = ΔR̃ᵀ J^v_a,
//   ∂e/∂δb_g = ΔR̃ᵀ J^v_g + S(ΔR̃ᵀ u) Jr(J^R_g δb_g) J^R_g,   u = R_iᵀ (v_i + g τ) + Δv_k.
// The ω × p_foot term of the measured velocity is taken as given (its gyro-bias dependence is
// neglected).
//
// Compressed form (what Evaluate returns to Ceres; evaluateSamples gives the 3 N rows above).
// The samples touch only the 12 tangent directions y = [δθ δv δb_g δb_a] of state i, not δp.
// With e (3 N) and A (3 N x 12) the stacked per-sample residuals r_k and their Jacobians with
// respect to y (after the per-sample robust correction), and the 13 x 13 Gram matrix
//   G = [A e]ᵀ [A e] = [AᵀA  Aᵀe; eᵀA  eᵀe],
// the factor returns [J̃ r̃] = R, a square root Rᵀ R = G (pivoted Cholesky; rows past a pivot
// ≤ 13 ε max diag G are zero): kCompressedResiduals = 13 rows, J̃ 13 x 12 (δp columns 0). Then
//   J̃ᵀ J̃ = AᵀA,   J̃ᵀ r̃ = Aᵀe,   |r̃|² = eᵀe
// (up to rounding): the factor's cost, gradient and Gauss-Newton matrix are those of the 3 N-row
// form, so the Levenberg-Marquardt steps (which use only JᵀJ, Jᵀr, |r|² and diag(JᵀJ) for the
// Jacobi scaling), the marginalization and the covariances are unchanged, while Ceres multiplies,
// checks and accumulates 13 rows instead of 3 N (~150 per 50 ms interval). As with the robust
// correction, J̃ is not the derivative of r̃; tests/factors checks the identities above and the
// per-sample Jacobian numerically. With an isotropic σ (the default) G is accumulated with the
// rotation cancelled: each sample's rows are ΔR̃_kᵀ times rows that do not contain it (see
// gramIsotropic in the source), which saves about half of the per-sample arithmetic. Every
// evaluation computes J̃ (r̃ needs G) and is memoised (evaluation_cache.hpp): a factor is not
// thread-safe for concurrent evaluation.
#pragma once

#include <ceres/cost_function.h>

#include <memory>
#include <vector>

#include "proprio/factors/evaluation_cache.hpp"
#include "proprio/factors/imu_preintegration.hpp"
#include "proprio/factors/robust.hpp"
#include "proprio/factors/state_manifold.hpp"

namespace proprio::factors {

struct LegOdometryFactorOptions {
  Vec3 sigma_v = Vec3::Constant(0.05);  ///< σ of the leg-odometry velocity per base axis [m/s]
  RobustLoss loss = RobustLoss::kCauchy;
  double loss_scale = 3.0;  ///< in whitened units (σ multiples)
  void validate() const;
};

class LegVelocityFactor final : public ceres::CostFunction {
 public:
  static constexpr int kCompressedResiduals = 13;

  struct Sample {
    double tau;      ///< t_k - t_i [s]
    Mat3 dR;         ///< ΔR_k about b̄
    Vec3 dv;         ///< Δv_k about b̄ [m/s]
    Mat3 JRg, Jvg, Jva;
    Vec3 v_b;        ///< measured base velocity, base frame [m/s]
    double weight;   ///< W_k in [0, 1]
    double base_weight;  ///< the part of W_k that does not depend on the estimate (re-weighting keeps it)
  };

  /// (b_g_lin, b_a_lin): the bias the deltas were integrated about. `g_w` gravity [m/s²].
  LegVelocityFactor(const LegOdometryFactorOptions& options, const Vec3& g_w, const Vec3& b_g_lin, const Vec3& b_a_lin);

  void reserve(std::size_t n) { samples_.reserve(n); }
  /// Adds a sample (the residual count stays kCompressedResiduals).
  void addSample(double tau, const PreintegratedDeltas& d, const Vec3& v_b, double weight, double base_weight = -1.0);
  std::size_t numSamples() const { return samples_.size(); }
  /// Mutable access (re-weighting) drops the memoised evaluation.
  Sample& sample(std::size_t k) {
    cache_.invalidate();
    return samples_[k];
  }
  const Sample& sample(std::size_t k) const { return samples_[k]; }

  /// Predicted base velocity in the base frame at sample k from state i: R_kᵀ v_k.
  Vec3 predictedVelocity(const double* x_i, std::size_t k) const;

  /// The per-sample form: e (3 N: whitened, weighted, robust-corrected r_k) and, when J_tangent
  /// is not null, its Jacobian with respect to the tangent of state i (3 N x 15, row-major).
  void evaluateSamples(const double* x_i, double* e, double* J_tangent) const;

  /// The compressed form above (kCompressedResiduals rows; Jacobian 13 x 16 ambient, row-major).
  bool Evaluate(double const* const* parameters, double* residuals, double** jacobians) const override;

 private:
  template <typename Sink>
  void forEachSample(const double* x_i, bool with_jacobian, Sink&& sink) const;
  /// G (13 x 13, column-major) from the per-sample rows (any σ).
  void gramGeneric(const double* x_i, double* G) const;
  /// The same with the rotation cancelled (isotropic σ, scalar robust correction); false (G not
  /// written completely) when a sample's correction is not scalar.
  bool gramIsotropic(const double* x_i, double* G) const;

  LegOdometryFactorOptions options_;
  Vec3 g_w_, bg_lin_, ba_lin_;
  Vec3 inv_sigma_;
  std::unique_ptr<ceres::LossFunction> loss_;
  std::vector<Sample> samples_;
  bool isotropic_ = false;  ///< σ equal on the three axes: Evaluate uses gramIsotropic
  mutable EvaluationCache cache_;
};

}  // namespace proprio::factors
