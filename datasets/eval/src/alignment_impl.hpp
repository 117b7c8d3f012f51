// The alignments of alignment.hpp over any indexable sequence of positions and attitudes
// (size(), operator[]): the vectors of the public functions, or the samples of a run kept in a
// temporary file (evaluate.cpp). One implementation, the same arithmetic in the same order.
// Private to proprio::eval; sizes are checked by the callers (equal, > 0).
#pragma once

#include <Eigen/SVD>
#include <cmath>
#include <cstddef>

#include "proprio/eval/alignment.hpp"

namespace proprio::eval::detail {

template <class P>
Vec3 meanOf(const P& p) {
  Vec3 m = Vec3::Zero();
  for (std::size_t k = 0; k < p.size(); ++k) m += p[k];
  return m / static_cast<double>(p.size());
}

inline Mat3 rotZ(double yaw) { return Eigen::AngleAxisd(yaw, Vec3::UnitZ()).toRotationMatrix(); }

template <class PE, class PG>
Similarity alignUmeyama(const PE& p_est, const PG& p_gt, bool with_scale) {
  const double n = static_cast<double>(p_est.size());
  const Vec3 mu_e = meanOf(p_est);
  const Vec3 mu_g = meanOf(p_gt);
  Mat3 Sigma = Mat3::Zero();
  double var_e = 0.0;
  for (std::size_t k = 0; k < p_est.size(); ++k) {
    const Vec3 e = p_est[k] - mu_e;
    Sigma += (p_gt[k] - mu_g) * e.transpose();
    var_e += e.squaredNorm();
  }
  Sigma /= n;
  var_e /= n;
  const Eigen::JacobiSVD<Mat3> svd(Sigma, Eigen::ComputeFullU | Eigen::ComputeFullV);
  Vec3 S = Vec3::Ones();
  if (svd.matrixU().determinant() * svd.matrixV().determinant() < 0.0) S.z() = -1.0;
  Similarity out;
  out.R = svd.matrixU() * S.asDiagonal() * svd.matrixV().transpose();
  out.s = (with_scale && var_e > 0.0) ? svd.singularValues().dot(S) / var_e : 1.0;
  out.t = mu_g - out.s * (out.R * mu_e);
  return out;
}

template <class PE, class PG>
Similarity alignYawTranslation(const PE& p_est, const PG& p_gt) {
  const Vec3 mu_e = meanOf(p_est);
  const Vec3 mu_g = meanOf(p_gt);
  double A = 0.0, B = 0.0;
  for (std::size_t k = 0; k < p_est.size(); ++k) {
    const Vec3 e = p_est[k] - mu_e;
    const Vec3 g = p_gt[k] - mu_g;
    A += g.x() * e.x() + g.y() * e.y();
    B += g.y() * e.x() - g.x() * e.y();
  }
  Similarity out;
  out.R = rotZ(std::atan2(B, A));
  out.t = mu_g - out.R * mu_e;
  return out;
}

template <class PE, class QE, class PG, class QG>
Similarity alignYawTranslationFromAttitude(const PE& p_est, const QE& q_est, const PG& p_gt, const QG& q_gt) {
  double c = 0.0, s = 0.0;
  for (std::size_t k = 0; k < q_est.size(); ++k) {
    const double yaw = yawFromRotation((q_gt[k] * q_est[k].conjugate()).toRotationMatrix());
    c += std::cos(yaw);
    s += std::sin(yaw);
  }
  Similarity out;
  out.R = rotZ(std::atan2(s, c));
  Vec3 t = Vec3::Zero();
  for (std::size_t k = 0; k < p_est.size(); ++k) t += p_gt[k] - out.R * p_est[k];
  out.t = t / static_cast<double>(p_est.size());
  return out;
}

}  // namespace proprio::eval::detail
