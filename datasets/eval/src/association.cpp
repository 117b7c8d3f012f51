#include "proprio/eval/association.hpp"

#include <algorithm>
#include <stdexcept>

namespace proprio::eval {

std::vector<Vec3> groundTruthVelocity(const data::GroundTruthStream& gt) {
  if (gt.hasVelocity()) return gt.v_w_b;
  const std::size_t n = gt.size();
  std::vector<Vec3> v(n, Vec3::Zero());
  if (n < 2) return v;
  for (std::size_t k = 0; k < n; ++k) {
    const std::size_t a = k == 0 ? 0 : k - 1;
    const std::size_t b = k + 1 == n ? n - 1 : k + 1;
    v[k] = (gt.p_w_b[b] - gt.p_w_b[a]) / (gt.t[b] - gt.t[a]);
  }
  return v;
}

AssociatedTrajectory associate(const data::GroundTruthStream& gt, const data::Trajectory& est, double max_gap_s) {
  if (!(max_gap_s > 0.0)) throw std::invalid_argument("associate: max_gap_s must be > 0");
  const std::size_t ne = est.size();
  if (est.p_w_b.size() != ne || est.q_w_b.size() != ne || est.v_w_b.size() != ne)
    throw std::invalid_argument("associate: trajectory blocks differ in size");
  if (gt.p_w_b.size() != gt.size() || gt.q_w_b.size() != gt.size())
    throw std::invalid_argument("associate: ground-truth blocks differ in size");
  const bool with_var_p = !est.var_p.empty();
  const bool with_var_v = !est.var_v.empty();
  if ((with_var_p && est.var_p.size() != ne) || (with_var_v && est.var_v.size() != ne))
    throw std::invalid_argument("associate: covariance blocks differ in size");

  AssociatedTrajectory a;
  a.gt_total = gt.size();
  a.gt_velocity_from_file = gt.hasVelocity();
  const std::vector<Vec3> v_gt = groundTruthVelocity(gt);
  a.t.reserve(gt.size());
  std::size_t k = 0;  // estimate index with est.t[k] <= t_g < est.t[k+1]
  for (std::size_t g = 0; g < gt.size(); ++g) {
    const double tg = gt.t[g];
    if (ne == 0 || tg < est.t.front() || tg > est.t.back()) {
      ++a.skipped_outside;
      continue;
    }
    while (k + 1 < ne && est.t[k + 1] <= tg) ++k;
    const std::size_t k1 = k + 1 < ne ? k + 1 : k;
    const double dt = est.t[k1] - est.t[k];
    if (tg != est.t[k] && dt > max_gap_s) {
      ++a.skipped_in_gap;
      continue;
    }
    const double u = (dt > 0.0 && tg != est.t[k]) ? (tg - est.t[k]) / dt : 0.0;
    auto lerp = [u](const Vec3& x0, const Vec3& x1) -> Vec3 { return (1.0 - u) * x0 + u * x1; };
    a.t.push_back(tg);
    a.p_est.push_back(lerp(est.p_w_b[k], est.p_w_b[k1]));
    a.v_est.push_back(lerp(est.v_w_b[k], est.v_w_b[k1]));
    a.q_est.push_back(est.q_w_b[k].normalized().slerp(u, est.q_w_b[k1].normalized()));
    if (with_var_p) a.var_p.push_back(lerp(est.var_p[k], est.var_p[k1]));
    if (with_var_v) a.var_v.push_back(lerp(est.var_v[k], est.var_v[k1]));
    a.p_gt.push_back(gt.p_w_b[g]);
    a.q_gt.push_back(gt.q_w_b[g].normalized());
    a.v_gt.push_back(v_gt[g]);
  }
  return a;
}

}  // namespace proprio::eval
