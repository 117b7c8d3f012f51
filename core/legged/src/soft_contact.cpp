#include "proprio/legged/soft_contact.hpp"

#include <algorithm>
#include <cmath>
#include <string>

#include "proprio/core/error.hpp"

namespace proprio::legged {

void SoftContactOptions::validate() const {
  auto bad = [](const std::string& what) { throw InputError(ErrorKind::kBadOption, "contact", 0, 0, what); };
  if (!(std::isfinite(force_scale) && force_scale > 0.0)) bad("force_scale must be a finite number > 0 [N]");
  if (!(std::isfinite(consistency_sigma) && consistency_sigma > 0.0))
    bad("consistency_sigma must be a finite number > 0 [m/s]");
}

double forceContactProbability(double force_norm, double epsilon, const SoftContactOptions& options) {
  if (!options.soft) return force_norm > epsilon ? 1.0 : 0.0;
  return 1.0 / (1.0 + std::exp(-(force_norm - epsilon) / options.force_scale));
}

double consistencyProbability(double velocity_error, const SoftContactOptions& options) {
  if (!options.soft || !options.use_consistency) return 1.0;
  const double z = velocity_error / options.consistency_sigma;
  return std::exp(-0.5 * z * z);
}

LegVelocityCombination combineLegVelocities(std::span<const Vec3> v_b_leg, std::span<const double> w_leg) {
  LegVelocityCombination out;
  double sum = 0.0;
  for (std::size_t l = 0; l < v_b_leg.size(); ++l) {
    const double w = w_leg[l];
    if (!(w > 0.0)) continue;
    out.v_b += w * v_b_leg[l];
    sum += w;
    out.weight = std::max(out.weight, w);
  }
  if (sum > 0.0) out.v_b /= sum;
  return out;
}

}  // namespace proprio::legged
