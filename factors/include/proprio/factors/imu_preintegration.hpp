// IMU preintegration on the manifold (Forster, Carlone, Dellaert, Scaramuzza, "On-Manifold
// Preintegration for Real-Time Visual-Inertial Odometry", IEEE T-RO 2017, sections V-VI).
//
// The accumulator only: it integrates IMU readings between two keyframes i and j, keeps the
// covariance of the preintegrated noise and the Jacobians with respect to both biases, corrects
// for a bias change to first order and re-integrates when the change is too large. The factor that
// turns it into a residual lives in imu_factor.hpp.
//
// Readings are in the IMU frame and are mapped to the base (the states are base states):
//   ω_b = R_b_imu (gyro - b_g),
//   f_b = R_b_imu (acc - b_a) - dω_b × p_b_imu - ω_b × (ω_b × p_b_imu)
// (core's baseAngularVelocity / baseSpecificForce). dω_b is supplied by the caller (e.g. the
// difference of consecutive gyro readings, or zero; it does not depend on a constant bias). The
// lever-arm term's dependence on b_g and on the gyro noise is included to first order in the bias
// Jacobians and the covariance; its second-order noise bias (E[η×(η×p)]) is not.
//
// With each reading held constant over its dt (Forster eq. 37-38; k runs over the readings):
//   ΔR_{k+1} = ΔR_k Exp(ω_k dt)
//   Δv_{k+1} = Δv_k + ΔR_k f_k dt
//   Δp_{k+1} = Δp_k + Δv_k dt + ½ ΔR_k f_k dt²
// and the keyframe states are related by (g_w gravity, Δt = t_j - t_i):
//   R_j = R_i ΔR,  v_j = v_i + g_w Δt + R_i Δv,  p_j = p_i + v_i Δt + ½ g_w Δt² + R_i Δp.
// Error state of the preintegrated measurement (order [R v p], 9): ΔR = ΔR̄ Exp(δφ),
// Δv = Δv̄ + δv, Δp = Δp̄ + δp; covariance Σ (9 x 9) propagated with Forster eq. 62-63 and the
// discrete noise covariances σ_g²/dt, σ_a²/dt (σ = white-noise density per √Hz).
// Bias Jacobians (Forster appendix B) with respect to the IMU-frame biases, 3 x 3 each:
//   ΔR(b) ≈ ΔR̄ Exp(J^R_g δb_g),  Δv(b) ≈ Δv̄ + J^v_g δb_g + J^v_a δb_a,  Δp likewise,
// with δb = b - b̄ and b̄ the linearisation bias.
#pragma once

#include <Eigen/Core>
#include <vector>

#include "proprio/core/imu.hpp"
#include "proprio/core/so3.hpp"

namespace proprio::factors {

using Mat9 = Eigen::Matrix<double, 9, 9>;

/// IMU noise model (continuous time).
struct ImuNoise {
  double gyro_noise_density = 1.0e-4;    ///< gyro white noise [rad/s/√Hz]
  double acc_noise_density = 2.0e-3;     ///< accelerometer white noise [m/s²/√Hz]
  double gyro_bias_random_walk = 1.0e-5; ///< gyro bias random walk [rad/s²/√Hz]
  double acc_bias_random_walk = 1.0e-4;  ///< accelerometer bias random walk [m/s³/√Hz]
  void validate() const;
};

struct PreintegrationOptions {
  ImuNoise noise;
  ImuExtrinsics mount;                                 ///< R_b_imu, p_b_imu [m]
  Vec3 g_w = Vec3(0.0, 0.0, -kStandardGravity);        ///< gravity in the world [m/s²]
  /// Re-integrate when the bias moves from the linearisation point by more than these
  /// (first-order correction is used below them).
  double reintegrate_gyro_bias = 2.0e-3;  ///< [rad/s]
  double reintegrate_acc_bias = 5.0e-2;   ///< [m/s²]
  /// Random walks of a held reading (a hole in the IMU stream, legged/gap.hpp): attitude
  /// [rad/√s] and velocity [m/s/√s].
  double hold_attitude_walk = 0.02;
  double hold_velocity_walk = 0.5;
  void validate() const;
};

/// Navigation state predicted by preintegration (no biases).
struct PredictedState {
  Mat3 R_w_b = Mat3::Identity();
  Vec3 p_w_b = Vec3::Zero();
  Vec3 v_w_b = Vec3::Zero();
};

/// The preintegrated quantities of an interval (everything but the readings).
struct PreintegratedDeltas {
  double dt = 0.0;  ///< Δt [s]
  Mat3 dR = Mat3::Identity();
  Vec3 dv = Vec3::Zero();  ///< [m/s]
  Vec3 dp = Vec3::Zero();  ///< [m]
  Mat9 cov = Mat9::Zero();  ///< covariance of [δφ δv δp]
  Mat3 JRg = Mat3::Zero(), Jvg = Mat3::Zero(), Jva = Mat3::Zero(), Jpg = Mat3::Zero(), Jpa = Mat3::Zero();
};

// ----------------------------------------------------------------------------------------------
// The bias-corrected prediction, written once (the preintegration, the IMU factor, the leg
// factors and the smoothers' outputs all call these).
// ----------------------------------------------------------------------------------------------

/// The deltas corrected to first order for the biases b = b̄ + δb (Forster eq. 44):
///   ΔR(b_g) = ΔR̄ Exp(φ),  φ = J^R_g δb_g,
///   Δv(b)   = Δv̄ + J^v_g δb_g + J^v_a δb_a,   Δp(b) = Δp̄ + J^p_g δb_g + J^p_a δb_a.
struct CorrectedDeltas {
  Mat3 dR = Mat3::Identity();
  Vec3 dv = Vec3::Zero();   ///< [m/s]
  Vec3 dp = Vec3::Zero();   ///< [m]
  Vec3 phi = Vec3::Zero();  ///< J^R_g δb_g [rad]
};

/// Their derivatives with respect to the bias change (ΔR with the right perturbation:
/// ΔR(b_g + ε) ≈ ΔR(b_g) Exp(dR_dbg ε)), 3 x 3 each.
struct CorrectedDeltasJacobians {
  Mat3 dR_dbg = Mat3::Zero();  ///< Jr(φ) J^R_g
  Mat3 dv_dbg = Mat3::Zero(), dv_dba = Mat3::Zero();  ///< J^v_g, J^v_a
  Mat3 dp_dbg = Mat3::Zero(), dp_dba = Mat3::Zero();  ///< J^p_g, J^p_a
};

/// Only ΔR and Δv (what a velocity measurement between keyframes needs) from their parts; dp is
/// left zero. `jac` (optional) receives dR_dbg, dv_dbg and dv_dba.
CorrectedDeltas correctRotationVelocity(const Mat3& dR, const Vec3& dv, const Mat3& JRg, const Mat3& Jvg,
                                        const Mat3& Jva, const Vec3& dbg, const Vec3& dba,
                                        CorrectedDeltasJacobians* jac = nullptr);
/// All three, from an interval's deltas, for δb_g = dbg, δb_a = dba.
CorrectedDeltas correctDeltas(const PreintegratedDeltas& d, const Vec3& dbg, const Vec3& dba,
                              CorrectedDeltasJacobians* jac = nullptr);

/// The state at t_j from the state at t_i and corrected deltas over Δt (g_w gravity):
///   R_j = R_i ΔR,  v_j = v_i + g_w Δt + R_i Δv,  p_j = p_i + v_i Δt + ½ g_w Δt² + R_i Δp.
PredictedState predictState(const CorrectedDeltas& c, double dt, const Mat3& R_w_bi, const Vec3& p_w_bi,
                            const Vec3& v_w_bi, const Vec3& g_w);

/// One step of the recursion above: adds a reading (gyro, acc [IMU frame], domega_b, dt) to `d`
/// about the linearisation bias (b_g_lin, b_a_lin). The covariance is propagated only when
/// with_covariance is set.
void propagateDeltas(const PreintegrationOptions& options, const Vec3& b_g_lin, const Vec3& b_a_lin,
                     const Vec3& gyro, const Vec3& acc, const Vec3& domega_b, double dt, PreintegratedDeltas& d,
                     bool with_covariance = true);

/// A held reading across a hole in the IMU stream (legged/gap.hpp): the base does not turn
/// (ΔR_k = I) and feels f_b_held [m/s², base frame: the specific force of a base at rest], over
/// dt, with the noise of the hold's random walks (rotation Var q_θ dt, velocity Var q_v dt). No
/// sensor reading enters, so the step adds no bias dependence of its own (the earlier deltas'
/// Jacobians are carried through).
void propagateHeld(const PreintegrationOptions& options, const Vec3& f_b_held, double dt, PreintegratedDeltas& d,
                   bool with_covariance = true);

/// One preintegration interval. Holds the readings so that it can re-integrate; reserve() once
/// and no per-reading allocation happens while the reserve lasts.
class ImuPreintegration {
 public:
  struct Reading {
    Vec3 gyro;      ///< [rad/s], IMU frame
    Vec3 acc;       ///< [m/s²], IMU frame
    Vec3 domega_b;  ///< angular acceleration of the base [rad/s²] (lever-arm term)
    double dt;      ///< [s]
    bool held = false;  ///< a hold across a gap: acc is the held specific force in the base frame (propagateHeld)
  };
  /// Adds the reading (integrate() or integrateHeld() as r.held says) to `d` about (b_g_lin, b_a_lin).
  static void propagate(const PreintegrationOptions& options, const Vec3& b_g_lin, const Vec3& b_a_lin, const Reading& r,
                        PreintegratedDeltas& d, bool with_covariance = true);

  /// `options` must outlive this object.
  explicit ImuPreintegration(const PreintegrationOptions* options, const Vec3& b_g_lin = Vec3::Zero(),
                             const Vec3& b_a_lin = Vec3::Zero());

  void reserve(std::size_t readings) { readings_.reserve(readings); }
  /// Clears the interval and sets a new linearisation bias.
  void reset(const Vec3& b_g_lin, const Vec3& b_a_lin);
  /// Adds one reading held over dt > 0 [s].
  void integrate(const Vec3& gyro, const Vec3& acc, const Vec3& domega_b, double dt);
  /// Adds a hold over dt > 0 [s] across a hole in the IMU stream (propagateHeld).
  void integrateHeld(const Vec3& f_b_held, double dt);
  /// Re-integrates all readings about a new linearisation bias.
  void reintegrate(const Vec3& b_g_lin, const Vec3& b_a_lin);
  /// True when (b_g, b_a) are beyond the re-integration thresholds.
  bool needsReintegration(const Vec3& b_g, const Vec3& b_a) const;

  double deltaTime() const { return d_.dt; }
  std::size_t numReadings() const { return readings_.size(); }
  const std::vector<Reading>& readings() const { return readings_; }
  const PreintegratedDeltas& deltas() const { return d_; }
  const Mat3& deltaR() const { return d_.dR; }
  const Vec3& deltaV() const { return d_.dv; }
  const Vec3& deltaP() const { return d_.dp; }
  /// Covariance of [δφ δv δp] (9 x 9).
  const Mat9& covariance() const { return d_.cov; }
  const Mat3& dR_dbg() const { return d_.JRg; }
  const Mat3& dv_dbg() const { return d_.Jvg; }
  const Mat3& dv_dba() const { return d_.Jva; }
  const Mat3& dp_dbg() const { return d_.Jpg; }
  const Mat3& dp_dba() const { return d_.Jpa; }
  /// The deltas as they would be after one more reading held over dt >= 0, without storing it
  /// (covariance not propagated). Used for measurements between IMU samples.
  PreintegratedDeltas extrapolated(const Vec3& gyro, const Vec3& acc, const Vec3& domega_b, double dt) const;
  const Vec3& biasGyroLin() const { return bg_lin_; }
  const Vec3& biasAccLin() const { return ba_lin_; }
  const PreintegrationOptions& options() const { return *options_; }

  /// correctDeltas for the biases (b_g, b_a) (absolute, IMU frame).
  CorrectedDeltas corrected(const Vec3& b_g, const Vec3& b_a, CorrectedDeltasJacobians* jac = nullptr) const {
    return correctDeltas(d_, b_g - bg_lin_, b_a - ba_lin_, jac);
  }

  /// State at t_j from the state at t_i and the biases: predictState(corrected(b_g, b_a), ...).
  PredictedState predict(const Mat3& R_w_bi, const Vec3& p_w_bi, const Vec3& v_w_bi, const Vec3& b_g,
                         const Vec3& b_a) const;

 private:
  const PreintegrationOptions* options_;
  std::vector<Reading> readings_;
  Vec3 bg_lin_, ba_lin_;
  PreintegratedDeltas d_;
};

}  // namespace proprio::factors
