#include "proprio/eval/alignment.hpp"

#include <Eigen/SVD>
#include <cmath>
#include <stdexcept>

namespace proprio::eval {

namespace {

void checkSizes(std::size_t a, std::size_t b) {
  if (a != b) throw std::invalid_argument("alignment: estimate and ground truth differ in size");
  if (a == 0) throw std::invalid_argument("alignment: no positions");
}

Vec3 mean(const std::vector<Vec3>& p) {
  Vec3 m = Vec3::Zero();
  for (const auto& x : p) m += x;
  return m / static_cast<double>(p.size());
}

Mat3 rotZ(double yaw) { return Eigen::AngleAxisd(yaw, Vec3::UnitZ()).toRotationMatrix(); }

}  // namespace

Similarity alignUmeyama(const std::vector<Vec3>& p_est, const std::vector<Vec3>& p_gt, bool with_scale) {
  checkSizes(p_est.size(), p_gt.size());
  const double n = static_cast<double>(p_est.size());
  const Vec3 mu_e = mean(p_est);
  const Vec3 mu_g = mean(p_gt);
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

Similarity alignYawTranslation(const std::vector<Vec3>& p_est, const std::vector<Vec3>& p_gt) {
  checkSizes(p_est.size(), p_gt.size());
  const Vec3 mu_e = mean(p_est);
  const Vec3 mu_g = mean(p_gt);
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

Similarity alignYawTranslationFromAttitude(const std::vector<Vec3>& p_est, const std::vector<Quat>& q_est,
                                           const std::vector<Vec3>& p_gt, const std::vector<Quat>& q_gt) {
  checkSizes(p_est.size(), p_gt.size());
  checkSizes(q_est.size(), p_est.size());
  checkSizes(q_gt.size(), p_est.size());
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

double alignedRmse(const Similarity& S, const std::vector<Vec3>& p_est, const std::vector<Vec3>& p_gt) {
  checkSizes(p_est.size(), p_gt.size());
  double sum = 0.0;
  for (std::size_t k = 0; k < p_est.size(); ++k) sum += (p_gt[k] - S.apply(p_est[k])).squaredNorm();
  return std::sqrt(sum / static_cast<double>(p_est.size()));
}

}  // namespace proprio::eval
