#include "proprio/filter/attitude_observer.hpp"

#include <cmath>
#include <string>

#include "proprio/core/error.hpp"

namespace proprio::filter {

namespace {
void require(bool ok, const std::string& message) {
  if (!ok) throw InputError(ErrorKind::kBadOption, "filter.nlo", 0, 0, message);
}

}  // namespace

void NloOptions::validate() const {
  require(std::isfinite(k_p) && k_p > 0.0, "k_p must be > 0 [1/s]");
  require(std::isfinite(k_bias) && k_bias > 0.0, "k_bias must be > 0");
  require(std::isfinite(sigma) && sigma >= 1.0, "sigma must be >= 1");
  require(std::isfinite(bias_bound) && bias_bound > 0.0, "bias_bound must be > 0 [rad/s]");
  require(std::isfinite(bias_bound_margin) && bias_bound_margin > 0.0, "bias_bound_margin must be > 0");
  require(std::isfinite(heading_pin_weight) && heading_pin_weight > 0.0, "heading_pin_weight must be > 0");
  require(std::isfinite(second_reference_weight) && second_reference_weight > 0.0,
          "second_reference_weight must be > 0");
  require(std::isfinite(min_specific_force) && min_specific_force >= 0.0, "min_specific_force must be >= 0 [m/s^2]");
}

Vec3 biasProjection(const Vec3& b, const Vec3& tau, double M, double margin) {
  const double nb2 = b.squaredNorm();
  if (nb2 < M * M || b.dot(tau) <= 0.0) return tau;
  const double Mhat = M * (1.0 + margin);
  const double c = std::min(1.0, (nb2 - M * M) / (Mhat * Mhat - M * M));
  return tau - c * b * (b.dot(tau) / nb2);
}

AttitudeObserver::AttitudeObserver(const NloOptions& options, const Vec3& up_w) : o_(options) {
  o_.validate();
  require(up_w.allFinite() && up_w.norm() > 0.0, "the up direction must be a non-zero vector");
  up_w_ = up_w.normalized();
  h1_w_ = orthogonalUnit(up_w_, Vec3::UnitX());
  h2_w_ = up_w_.cross(h1_w_);
}

void AttitudeObserver::reset(const Mat3& R_w_b, const Vec3& bias_b) {
  R_ = R_w_b;
  R_so3_ = projectToSO3(R_);
  b_ = bias_b;
  J_.setZero();
}

bool AttitudeObserver::update(const Vec3& omega_m_b, const Vec3& f_b, double dt, const Vec3* y2_b, const Vec3* y2_w) {
  // Gyro step (exact for a constant rate over dt).
  const Mat3 dR = expSO3((omega_m_b - b_) * dt);
  const Mat3 R_pred = R_ * dR;
  const double nf = f_b.norm();
  const bool gravity_ok = nf >= o_.min_specific_force && nf > 0.0;
  J_.setZero();
  if (gravity_ok) {
    const Vec3 y1_b = f_b * (1.0 / nf);
    J_ += (up_w_ - R_pred * y1_b) * y1_b.transpose();
    if (y2_b != nullptr && y2_w != nullptr && y2_b->norm() > 0.0 && y2_w->norm() > 0.0) {
      const Vec3 yb = y2_b->normalized();
      const Vec3 yn = y2_w->normalized();
      J_ += o_.second_reference_weight * (yn - R_pred * yb) * yb.transpose();
      // The cross-product pair y_1 x y_2 makes sum y^b y^bT full rank (two vectors alone leave the
      // direction y_1 x y_2 of the matrix state uncorrected while the body is still).
      const Vec3 y3n = up_w_.cross(yn);
      const Vec3 y3b = y1_b.cross(yb);
      if (y3n.norm() > 1e-6 && y3b.norm() > 1e-6) {
        const Vec3 y3n_u = y3n.normalized();
        const Vec3 y3b_u = y3b.normalized();
        J_ += o_.second_reference_weight * (y3n_u - R_pred * y3b_u) * y3b_u.transpose();
      }
    } else {
      // Virtual heading pairs: R_ref = Q R_so3 has the measured tilt and the estimate's own twist.
      // proj(R dR) = proj(R) dR for a rotation dR (polar decomposition), so no second SVD.
      const Mat3 R_hat = R_so3_ * dR;
      const Mat3 Q = minimalRotationBetween(R_hat * y1_b, up_w_, R_hat.col(0));
      const Mat3 R_ref = Q * R_hat;
      const Vec3 h1_b = R_ref.transpose() * h1_w_;
      const Vec3 h2_b = R_ref.transpose() * h2_w_;
      J_ += o_.heading_pin_weight *
            ((h1_w_ - R_pred * h1_b) * h1_b.transpose() + (h2_w_ - R_pred * h2_b) * h2_b.transpose());
    }
  } else {
    ++rejected_gravity_;
  }
  const Mat3 KJ = o_.k_p * J_;
  // Bias: Proj(b, -k vex(P_a(sat(R)^T K_P J))).
  const Mat3 X = saturate(R_pred).transpose() * KJ;
  const Vec3 tau = -o_.k_bias * vex(X - symmetricPart(X));
  b_ += dt * biasProjection(b_, tau, o_.bias_bound, o_.bias_bound_margin);
  const double bmax = o_.bias_bound * (1.0 + o_.bias_bound_margin);
  if (b_.norm() > bmax) b_ *= bmax / b_.norm();
  R_ = R_pred + (dt * o_.sigma) * KJ;
  R_so3_ = projectToSO3(R_);
  return gravity_ok;
}

}  // namespace proprio::filter
