#include "proprio/eval/alignment.hpp"

#include "alignment_impl.hpp"

#include <cmath>
#include <stdexcept>

namespace proprio::eval {

namespace {

void checkSizes(std::size_t a, std::size_t b) {
  if (a != b) throw std::invalid_argument("alignment: estimate and ground truth differ in size");
  if (a == 0) throw std::invalid_argument("alignment: no positions");
}

}  // namespace

Similarity alignUmeyama(const std::vector<Vec3>& p_est, const std::vector<Vec3>& p_gt, bool with_scale) {
  checkSizes(p_est.size(), p_gt.size());
  return detail::alignUmeyama(p_est, p_gt, with_scale);
}

Similarity alignYawTranslation(const std::vector<Vec3>& p_est, const std::vector<Vec3>& p_gt) {
  checkSizes(p_est.size(), p_gt.size());
  return detail::alignYawTranslation(p_est, p_gt);
}

Similarity alignYawTranslationFromAttitude(const std::vector<Vec3>& p_est, const std::vector<Quat>& q_est,
                                           const std::vector<Vec3>& p_gt, const std::vector<Quat>& q_gt) {
  checkSizes(p_est.size(), p_gt.size());
  checkSizes(q_est.size(), p_est.size());
  checkSizes(q_gt.size(), p_est.size());
  return detail::alignYawTranslationFromAttitude(p_est, q_est, p_gt, q_gt);
}

double alignedRmse(const Similarity& S, const std::vector<Vec3>& p_est, const std::vector<Vec3>& p_gt) {
  checkSizes(p_est.size(), p_gt.size());
  double sum = 0.0;
  for (std::size_t k = 0; k < p_est.size(); ++k) sum += (p_gt[k] - S.apply(p_est[k])).squaredNorm();
  return std::sqrt(sum / static_cast<double>(p_est.size()));
}

}  // namespace proprio::eval
