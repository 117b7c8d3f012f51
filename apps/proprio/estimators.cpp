#include "estimators.hpp"

#include <algorithm>
#include <cmath>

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

nlohmann::json yamlToJson(const YAML::Node& n) {
  if (n.IsMap()) {
    nlohmann::json j = nlohmann::json::object();
    for (auto it = n.begin(); it != n.end(); ++it) j[it->first.as<std::string>()] = yamlToJson(it->second);
    return j;
  }
  if (n.IsSequence()) {
    nlohmann::json j = nlohmann::json::array();
    for (const auto& c : n) j.push_back(yamlToJson(c));
    return j;
  }
  if (!n.IsScalar()) return nullptr;
  const std::string s = n.Scalar();
  if (s == "true") return true;
  if (s == "false") return false;
  try {
    std::size_t pos = 0;
    const double v = std::stod(s, &pos);
    if (pos == s.size()) return v;
  } catch (const std::exception&) {
  }
  return s;
}

nlohmann::json statisticsJson(const legged::Estimator& estimator) {
  nlohmann::json stats = nlohmann::json::object();
  for (const auto& [name, value] : estimator.statistics()) {
    // Counters as integers (run.json), everything else as numbers.
    if (std::isfinite(value) && value == std::floor(value) && std::abs(value) < 9.0e15)
      stats[name] = static_cast<long long>(value);
    else
      stats[name] = value;
  }
  return stats;
}

std::vector<Estimator> registeredEstimators() {
  auto out = estimatorRegistry();
  std::stable_sort(out.begin(), out.end(), [](const auto& a, const auto& b) { return a.order < b.order; });
  return out;
}

}  // namespace proprio::cli
