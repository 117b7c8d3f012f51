#include "proprio/legged/terrain_map.hpp"

#include <cmath>
#include <string>

#include "proprio/core/error.hpp"

namespace proprio::legged {

void TerrainHeightOptions::validate() const {
  const auto bad = [](const std::string& m) { throw InputError(ErrorKind::kBadOption, "terrain.height", 0, 0, m); };
  if (!(std::isfinite(radius_m) && radius_m > 0.0)) bad("radius_m must be > 0 [m]");
  if (!(std::isfinite(sigma0_m) && sigma0_m > 0.0)) bad("sigma0_m must be > 0 [m]");
  if (!(std::isfinite(slope_per_m) && slope_per_m >= 0.0)) bad("slope_per_m must be >= 0 [m/m]");
  if (!(std::isfinite(loss_scale) && loss_scale > 0.0)) bad("loss_scale must be > 0");
  if (!(std::isfinite(max_age_s) && max_age_s > 0.0)) bad("max_age_s must be > 0 [s]");
  if (!(std::isfinite(same_spot_m) && same_spot_m >= 0.0)) bad("same_spot_m must be >= 0 [m]");
  if (!(cross_foot_max_travel_m >= 0.0)) bad("cross_foot_max_travel_m must be >= 0 [m]");
}

TerrainMap::TerrainMap(std::size_t capacity) : ring_(capacity == 0 ? 1 : capacity) {}

void TerrainMap::clear() {
  next_ = 0;
  count_ = 0;
}

void TerrainMap::put(const MapFoothold& f) {
  for (std::size_t i = 0; i < count_; ++i)
    if (ring_[i].id == f.id && ring_[i].leg == f.leg) {
      ring_[i] = f;
      return;
    }
  ring_[next_] = f;
  next_ = (next_ + 1) % ring_.size();
  if (count_ < ring_.size()) ++count_;
}

const MapFoothold* TerrainMap::nearest(const Vec3& p_w, double radius_m, double t_min, double t_max,
                                       long long exclude_id, const FootholdEligibility& eligible) const {
  const MapFoothold* best = nullptr;
  double best_d2 = radius_m * radius_m;
  for (std::size_t i = 0; i < count_; ++i) {
    const MapFoothold& f = ring_[i];
    if (f.id == exclude_id || f.t > t_max || f.t < t_min || !eligible(f.leg, f.p_base_w)) continue;
    const double d2 = (f.p_w.head<2>() - p_w.head<2>()).squaredNorm();
    if (d2 <= best_d2) {
      best_d2 = d2;
      best = &f;
    }
  }
  return best;
}

const MapFoothold* TerrainMap::earliest(const Vec3& p_w, double radius_m, double t_min, double t_max,
                                        long long exclude_id, const FootholdEligibility& eligible) const {
  const MapFoothold* best = nullptr;
  const double r2 = radius_m * radius_m;
  for (std::size_t i = 0; i < count_; ++i) {
    const MapFoothold& f = ring_[i];
    if (f.id == exclude_id || f.t > t_max || f.t < t_min || !f.reference || !eligible(f.leg, f.p_base_w)) continue;
    if ((f.p_w.head<2>() - p_w.head<2>()).squaredNorm() > r2) continue;
    if (best == nullptr || f.t < best->t) best = &f;
  }
  return best;
}

}  // namespace proprio::legged
