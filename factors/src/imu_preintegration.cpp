#include "proprio/factors/imu_preintegration.hpp"

#include <cmath>
#include <string>

#include "proprio/core/error.hpp"

namespace proprio::factors {

namespace {
void requirePositive(double v, const char* name) {
  if (!(std::isfinite(v) && v > 0.0))
    throw InputError(ErrorKind::kBadOption, "<options>", 0, 0,
                     std::string(name) + " must be a finite number > 0, got " + std::to_string(v));
}
}  // namespace

void ImuNoise::validate() const {
  requirePositive(gyro_noise_density, "imu.gyro_noise_density");
  requirePositive(acc_noise_density, "imu.acc_noise_density");
  requirePositive(gyro_bias_random_walk, "imu.gyro_bias_random_walk");
  requirePositive(acc_bias_random_walk, "imu.acc_bias_random_walk");
}

void PreintegrationOptions::validate() const {
  noise.validate();
  requirePositive(reintegrate_gyro_bias, "imu.reintegrate_gyro_bias");
  requirePositive(reintegrate_acc_bias, "imu.reintegrate_acc_bias");
  requirePositive(hold_attitude_walk, "gap.attitude_walk");
  requirePositive(hold_velocity_walk, "gap.velocity_walk");
  if (!g_w.allFinite()) throw InputError(ErrorKind::kBadOption, "<options>", 0, 0, "gravity must be finite");
  const Mat3& R = mount.R_b_imu;
  if (!R.allFinite() || (R.transpose() * R - Mat3::Identity()).norm() > 1e-6 || R.determinant() < 0.0)
    throw InputError(ErrorKind::kBadOption, "<options>", 0, 0, "R_b_imu must be a rotation matrix");
  if (!mount.p_b_imu.allFinite()) throw InputError(ErrorKind::kBadOption, "<options>", 0, 0, "p_b_imu must be finite");
}

void propagateDeltas(const PreintegrationOptions& options, const Vec3& b_g_lin, const Vec3& b_a_lin, const Vec3& gyro,
                     const Vec3& acc, const Vec3& domega_b, double dt, PreintegratedDeltas& d, bool with_covariance) {
  const ImuExtrinsics& mount = options.mount;
  const Mat3& Rbi = mount.R_b_imu;
  const Vec3 omega_b = baseAngularVelocity(mount, gyro - b_g_lin);
  const Vec3 f_b = baseSpecificForce(mount, acc - b_a_lin, omega_b, domega_b);

  const Vec3 phi = omega_b * dt;
  const Mat3 dRk = expSO3(phi);  // ΔR_{k,k+1}
  const Mat3 Jr = rightJacobianSO3(phi);
  const Mat3 dR_f_skew = d.dR * skew(f_b);
  const Mat3 dR_Rbi = d.dR * Rbi;
  // Lever arm: f_b depends on b_g through -ω×(ω×p); d[ω×(ω×p)]/dω = (ω·p) I + ω pᵀ - 2 p ωᵀ and
  // dω/db_g = -R_b_imu, so df_b/db_g = ((ω·p) I + ω pᵀ - 2 p ωᵀ) R_b_imu. (dω_b from differenced
  // gyro readings does not depend on a constant bias.)
  const Vec3& lever = mount.p_b_imu;
  const Mat3 Fg = (omega_b.dot(lever) * Mat3::Identity() + omega_b * lever.transpose() -
                   2.0 * lever * omega_b.transpose()) * Rbi;
  const Mat3 dR_Fg = d.dR * Fg;

  if (with_covariance) {
    // Forster eq. 62-63, error order [δφ δv δp]; the noise enters through R_b_imu.
    Mat9 A = Mat9::Identity();
    A.block<3, 3>(0, 0) = dRk.transpose();
    A.block<3, 3>(3, 0) = -dR_f_skew * dt;
    A.block<3, 3>(6, 0) = -0.5 * dR_f_skew * dt * dt;
    A.block<3, 3>(6, 3) = Mat3::Identity() * dt;
    Eigen::Matrix<double, 9, 6> B = Eigen::Matrix<double, 9, 6>::Zero();
    B.block<3, 3>(0, 0) = Jr * Rbi * dt;
    B.block<3, 3>(3, 0) = -dR_Fg * dt;  // gyro noise through the lever arm (first order)
    B.block<3, 3>(6, 0) = -0.5 * dR_Fg * dt * dt;
    B.block<3, 3>(3, 3) = dR_Rbi * dt;
    B.block<3, 3>(6, 3) = 0.5 * dR_Rbi * dt * dt;
    const double sg2 = options.noise.gyro_noise_density * options.noise.gyro_noise_density / dt;
    const double sa2 = options.noise.acc_noise_density * options.noise.acc_noise_density / dt;
    Eigen::Matrix<double, 6, 1> q;
    q << sg2, sg2, sg2, sa2, sa2, sa2;
    // Coefficient-based products: at 9 x 9 Eigen's blocked GEMM path costs several times more.
    const Mat9 AC = A.lazyProduct(d.cov);
    const Eigen::Matrix<double, 9, 6> Bq = B * q.asDiagonal();
    d.cov = AC.lazyProduct(A.transpose()) + Bq.lazyProduct(B.transpose());
  }

  // Bias Jacobians (Forster appendix B) w.r.t. IMU-frame biases: dω_b/db_g = df_b/db_a = -R_b_imu.
  d.Jpa += d.Jva * dt - 0.5 * dR_Rbi * dt * dt;
  d.Jpg += d.Jvg * dt + 0.5 * (dR_Fg - dR_f_skew * d.JRg) * dt * dt;
  d.Jva += -dR_Rbi * dt;
  d.Jvg += (dR_Fg - dR_f_skew * d.JRg) * dt;
  d.JRg = dRk.transpose() * d.JRg - Jr * Rbi * dt;

  // Deltas (Forster eq. 37-38).
  d.dp += d.dv * dt + 0.5 * d.dR * f_b * dt * dt;
  d.dv += d.dR * f_b * dt;
  d.dR = d.dR * dRk;
  d.dt += dt;
}

void propagateHeld(const PreintegrationOptions& options, const Vec3& f_b_held, double dt, PreintegratedDeltas& d,
                   bool with_covariance) {
  const Mat3 dR_f_skew = d.dR * skew(f_b_held);
  if (with_covariance) {
    // propagateDeltas' recursion with ΔR_k = I and the hold's noise entering in the base frame.
    Mat9 A = Mat9::Identity();
    A.block<3, 3>(3, 0) = -dR_f_skew * dt;
    A.block<3, 3>(6, 0) = -0.5 * dR_f_skew * dt * dt;
    A.block<3, 3>(6, 3) = Mat3::Identity() * dt;
    Eigen::Matrix<double, 9, 6> B = Eigen::Matrix<double, 9, 6>::Zero();
    B.block<3, 3>(0, 0) = Mat3::Identity() * dt;
    B.block<3, 3>(3, 3) = d.dR * dt;
    B.block<3, 3>(6, 3) = 0.5 * d.dR * dt * dt;
    const double sg2 = options.hold_attitude_walk * options.hold_attitude_walk / dt;
    const double sa2 = options.hold_velocity_walk * options.hold_velocity_walk / dt;
    Eigen::Matrix<double, 6, 1> q;
    q << sg2, sg2, sg2, sa2, sa2, sa2;
    const Mat9 AC = A.lazyProduct(d.cov);
    const Eigen::Matrix<double, 9, 6> Bq = B * q.asDiagonal();
    d.cov = AC.lazyProduct(A.transpose()) + Bq.lazyProduct(B.transpose());
  }
  // The earlier deltas' bias dependence carried through (f_b_held itself has none).
  d.Jpa += d.Jva * dt;
  d.Jpg += d.Jvg * dt - 0.5 * dR_f_skew * d.JRg * dt * dt;
  d.Jvg += -dR_f_skew * d.JRg * dt;
  d.dp += d.dv * dt + 0.5 * d.dR * f_b_held * dt * dt;
  d.dv += d.dR * f_b_held * dt;
  d.dt += dt;
}

void ImuPreintegration::propagate(const PreintegrationOptions& options, const Vec3& b_g_lin, const Vec3& b_a_lin,
                                  const Reading& r, PreintegratedDeltas& d, bool with_covariance) {
  if (r.held)
    propagateHeld(options, r.acc, r.dt, d, with_covariance);
  else
    propagateDeltas(options, b_g_lin, b_a_lin, r.gyro, r.acc, r.domega_b, r.dt, d, with_covariance);
}

ImuPreintegration::ImuPreintegration(const PreintegrationOptions* options, const Vec3& b_g_lin, const Vec3& b_a_lin)
    : options_(options), bg_lin_(b_g_lin), ba_lin_(b_a_lin) {}

void ImuPreintegration::reset(const Vec3& b_g_lin, const Vec3& b_a_lin) {
  readings_.clear();
  bg_lin_ = b_g_lin;
  ba_lin_ = b_a_lin;
  d_ = PreintegratedDeltas{};
}

void ImuPreintegration::integrate(const Vec3& gyro, const Vec3& acc, const Vec3& domega_b, double dt) {
  readings_.push_back(Reading{gyro, acc, domega_b, dt});
  propagateDeltas(*options_, bg_lin_, ba_lin_, gyro, acc, domega_b, dt, d_);
  // Keep ΔR orthonormal over long intervals (batch intervals may hold thousands of readings).
  if (readings_.size() % 256 == 0) d_.dR = projectToSO3(d_.dR);
}

void ImuPreintegration::integrateHeld(const Vec3& f_b_held, double dt) {
  readings_.push_back(Reading{Vec3::Zero(), f_b_held, Vec3::Zero(), dt, true});
  propagateHeld(*options_, f_b_held, dt, d_);
}

void ImuPreintegration::reintegrate(const Vec3& b_g_lin, const Vec3& b_a_lin) {
  bg_lin_ = b_g_lin;
  ba_lin_ = b_a_lin;
  d_ = PreintegratedDeltas{};
  std::size_t n = 0;
  for (const Reading& r : readings_) {
    propagate(*options_, bg_lin_, ba_lin_, r, d_);
    if (++n % 256 == 0) d_.dR = projectToSO3(d_.dR);
  }
}

bool ImuPreintegration::needsReintegration(const Vec3& b_g, const Vec3& b_a) const {
  return (b_g - bg_lin_).norm() > options_->reintegrate_gyro_bias ||
         (b_a - ba_lin_).norm() > options_->reintegrate_acc_bias;
}

PreintegratedDeltas ImuPreintegration::extrapolated(const Vec3& gyro, const Vec3& acc, const Vec3& domega_b,
                                                    double dt) const {
  PreintegratedDeltas d = d_;
  if (dt > 0.0) propagateDeltas(*options_, bg_lin_, ba_lin_, gyro, acc, domega_b, dt, d, false);
  return d;
}

CorrectedDeltas correctRotationVelocity(const Mat3& dR, const Vec3& dv, const Mat3& JRg, const Mat3& Jvg,
                                        const Mat3& Jva, const Vec3& dbg, const Vec3& dba,
                                        CorrectedDeltasJacobians* jac) {
  CorrectedDeltas c;
  c.phi = JRg * dbg;
  c.dR = dR * expSO3(c.phi);
  c.dv = dv + Jvg * dbg + Jva * dba;
  if (jac != nullptr) {
    jac->dR_dbg = rightJacobianSO3(c.phi) * JRg;
    jac->dv_dbg = Jvg;
    jac->dv_dba = Jva;
  }
  return c;
}

CorrectedDeltas correctDeltas(const PreintegratedDeltas& d, const Vec3& dbg, const Vec3& dba,
                              CorrectedDeltasJacobians* jac) {
  CorrectedDeltas c = correctRotationVelocity(d.dR, d.dv, d.JRg, d.Jvg, d.Jva, dbg, dba, jac);
  c.dp = d.dp + d.Jpg * dbg + d.Jpa * dba;
  if (jac != nullptr) {
    jac->dp_dbg = d.Jpg;
    jac->dp_dba = d.Jpa;
  }
  return c;
}

PredictedState predictState(const CorrectedDeltas& c, double dt, const Mat3& R_w_bi, const Vec3& p_w_bi,
                            const Vec3& v_w_bi, const Vec3& g_w) {
  PredictedState out;
  out.R_w_b = R_w_bi * c.dR;
  out.v_w_b = v_w_bi + g_w * dt + R_w_bi * c.dv;
  out.p_w_b = p_w_bi + v_w_bi * dt + 0.5 * g_w * dt * dt + R_w_bi * c.dp;
  return out;
}

PredictedState ImuPreintegration::predict(const Mat3& R_w_bi, const Vec3& p_w_bi, const Vec3& v_w_bi,
                                          const Vec3& b_g, const Vec3& b_a) const {
  return predictState(corrected(b_g, b_a), d_.dt, R_w_bi, p_w_bi, v_w_bi, options_->g_w);
}

}  // namespace proprio::factors
