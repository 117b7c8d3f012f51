#include "proprio/factors/contact_weight.hpp"

#include <cmath>
#include <string>

#include "proprio/core/error.hpp"

namespace proprio::factors {

void ContactWeightOptions::validate() const {
  auto bad = [](const std::string& what) { throw InputError(ErrorKind::kBadOption, "<options>", 0, 0, what); };
  if (!(std::isfinite(force_threshold) && force_threshold >= 0.0)) bad("contact.force_threshold must be >= 0 N");
  if (!(std::isfinite(force_scale) && force_scale > 0.0)) bad("contact.force_scale must be > 0 N");
  if (!(std::isfinite(consistency_sigma) && consistency_sigma > 0.0)) bad("contact.consistency_sigma must be > 0 m/s");
}

double forceContactProbability(double force_norm, const ContactWeightOptions& options) {
  if (!options.soft) return force_norm > options.force_threshold ? 1.0 : 0.0;
  return 1.0 / (1.0 + std::exp(-(force_norm - options.force_threshold) / options.force_scale));
}

double consistencyProbability(double velocity_error, const ContactWeightOptions& options) {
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

}  // namespace proprio::factors
