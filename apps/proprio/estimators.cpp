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

std::vector<Estimator> registeredEstimators() {
  auto out = estimatorRegistry();
  std::stable_sort(out.begin(), out.end(), [](const auto& a, const auto& b) { return a.order < b.order; });
  return out;
}

}  // namespace proprio::cli
