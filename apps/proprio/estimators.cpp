#include "estimators.hpp"

#include <algorithm>

namespace proprio::cli {

namespace {
std::vector<Estimator>& estimatorRegistry() {
  static std::vector<Estimator> estimators;
  return estimators;
}
}  // namespace

bool registerEstimator(Estimator estimator) {
  estimatorRegistry().push_back(std::move(estimator));
  return true;
}

void truncateRows(EstimatorOutput& out, std::size_t n) {
  const auto keep = [n](auto& v) {
    if (v.size() > n) v.resize(n);
  };
  data::Trajectory& t = out.trajectory;
  for (auto* v : {&t.p_w_b, &t.v_w_b, &t.gyro_bias, &t.acc_bias, &t.var_p, &t.var_v, &t.var_theta, &t.var_gyro_bias,
                  &t.var_acc_bias})
    keep(*v);
  keep(t.t);
  keep(t.q_w_b);
  if (out.contacts) {
    data::ContactEstimates& c = *out.contacts;
    const auto cols = static_cast<Eigen::Index>(std::min(n, c.t.size()));
    keep(c.t);
    if (c.alpha.cols() > cols) c.alpha.conservativeResize(Eigen::NoChange, cols);
    if (c.force_norm.cols() > cols) c.force_norm.conservativeResize(Eigen::NoChange, cols);
    if (c.weight.cols() > cols) c.weight.conservativeResize(Eigen::NoChange, cols);
  }
  if (out.legodom) {
    data::LegOdometryLog& l = *out.legodom;
    keep(l.t);
    keep(l.v_b);
    keep(l.v_w);
    keep(l.n_stance);
  }
}

std::vector<Estimator> registeredEstimators() {
  auto out = estimatorRegistry();
  std::stable_sort(out.begin(), out.end(), [](const auto& a, const auto& b) { return a.order < b.order; });
  return out;
}

}  // namespace proprio::cli
