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

Associator::Associator(data::GroundTruthSource& gt, double max_gap_s, std::function<void(const AssociatedSample&)> emit)
    : gt_(gt), max_gap_s_(max_gap_s), emit_(std::move(emit)) {
  if (!(max_gap_s > 0.0)) throw std::invalid_argument("associate: max_gap_s must be > 0");
}

bool Associator::advanceGroundTruth() {
  if (!started_) {
    started_ = true;
    have_next_ = gt_.next(next_);
  }
  if (have_cur_) {
    prev_ = cur_;
    have_prev_ = true;
  }
  have_cur_ = have_next_;
  if (!have_cur_) return false;
  cur_ = next_;
  ++gt_total_;
  have_next_ = gt_.next(next_);
  return true;
}

Vec3 Associator::groundTruthVelocity() const {
  if (gt_.hasVelocity()) return cur_.v_w_b;
  // Central difference, one-sided at the ends; zero for a single sample.
  if (!have_prev_ && !have_next_) return Vec3::Zero();
  const data::GroundTruthSample& a = have_prev_ ? prev_ : cur_;
  const data::GroundTruthSample& b = have_next_ ? next_ : cur_;
  return (b.p_w_b - a.p_w_b) / (b.t - a.t);
}

// The ground-truth stamp cur_ with t_k <= t_g < t_k1 (or t_g = t_k, k the last estimate sample:
// then k1 = k).
void Associator::settle(const EstimateSample& k, const EstimateSample& k1) {
  const double tg = cur_.t;
  const double dt = k1.t - k.t;
  if (tg != k.t && dt > max_gap_s_) {
    ++skipped_in_gap_;
    return;
  }
  const double u = (dt > 0.0 && tg != k.t) ? (tg - k.t) / dt : 0.0;
  auto lerp = [u](const Vec3& x0, const Vec3& x1) -> Vec3 { return (1.0 - u) * x0 + u * x1; };
  AssociatedSample a;
  a.t = tg;
  a.p_est = lerp(k.p_w_b, k1.p_w_b);
  a.v_est = lerp(k.v_w_b, k1.v_w_b);
  a.q_est = k.q_w_b.normalized().slerp(u, k1.q_w_b.normalized());
  a.var_p = lerp(k.var_p, k1.var_p);
  a.var_v = lerp(k.var_v, k1.var_v);
  a.p_gt = cur_.p_w_b;
  a.q_gt = cur_.q_w_b.normalized();
  a.v_gt = groundTruthVelocity();
  ++used_;
  emit_(a);
}

void Associator::add(const EstimateSample& e) {
  // Every ground-truth stamp before e: outside the estimate before its first sample, else
  // between the previous sample and e.
  if (!started_ && !advanceGroundTruth()) {
    last_ = e;
    have_est_ = true;
    return;
  }
  while (have_cur_ && cur_.t < e.t) {
    if (!have_est_)
      ++skipped_outside_;
    else
      settle(last_, e);
    advanceGroundTruth();
  }
  last_ = e;
  have_est_ = true;
}

void Associator::finish() {
  if (!started_) advanceGroundTruth();
  while (have_cur_) {
    if (have_est_ && cur_.t == last_.t)
      settle(last_, last_);
    else
      ++skipped_outside_;
    advanceGroundTruth();
  }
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
  a.gt_velocity_from_file = gt.hasVelocity();
  a.t.reserve(gt.size());
  data::GroundTruthStreamSource source(gt);
  Associator assoc(source, max_gap_s, [&](const AssociatedSample& s) {
    a.t.push_back(s.t);
    a.p_est.push_back(s.p_est);
    a.v_est.push_back(s.v_est);
    a.q_est.push_back(s.q_est);
    if (with_var_p) a.var_p.push_back(s.var_p);
    if (with_var_v) a.var_v.push_back(s.var_v);
    a.p_gt.push_back(s.p_gt);
    a.q_gt.push_back(s.q_gt);
    a.v_gt.push_back(s.v_gt);
  });
  EstimateSample e;
  for (std::size_t k = 0; k < ne; ++k) {
    e.t = est.t[k];
    e.p_w_b = est.p_w_b[k];
    e.v_w_b = est.v_w_b[k];
    e.q_w_b = est.q_w_b[k];
    if (with_var_p) e.var_p = est.var_p[k];
    if (with_var_v) e.var_v = est.var_v[k];
    assoc.add(e);
  }
  assoc.finish();
  a.gt_total = assoc.gtTotal();
  a.skipped_outside = assoc.skippedOutside();
  a.skipped_in_gap = assoc.skippedInGap();
  return a;
}

}  // namespace proprio::eval
