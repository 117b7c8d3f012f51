// Terrain heights that stay put: the footholds a robot has stood on, as points of one surface.
//
// A foothold is the unloaded surface point under a stance foot (world frame, z up): the contact
// point at touchdown raised by the sinkage the compliance law gives for the touchdown load
// (compliance.hpp). Footholds of successive stances on locally flat ground lie on one surface
// whose height changes slowly with distance; the map keeps the last footholds (a fixed-capacity
// ring, no allocation after construction) and answers "which earlier foothold lies nearest to
// this point", so that an estimator can relate a new foothold's height to it:
//   z_new - z_old ~ N(0, sigma_h^2),  sigma_h^2 = sigma_0^2 + (s |Δxy|)^2 + var_old,
// with sigma_0 the height noise at one spot (placement, roughness) and s the height change per
// metre the prior tolerates before its robust loss gives way to a real step or slope
// (TerrainHeightOptions). Footholds at the same spot (closer than same_spot_m) are related
// without a robust loss: there a step cannot separate them, and a kinematic chain biased by an
// imperfect compliance model would otherwise drift away from the prior stance after stance. Absolute height is never observable from proprioception, only its
// drift: the map ties later footholds to earlier ones.
#pragma once

#include <vector>

#include "proprio/core/so3.hpp"

namespace proprio::legged {

struct TerrainHeightOptions {
  bool enabled = true;           ///< relate new footholds to earlier ones
  double radius_m = 0.25;        ///< nearest earlier foothold within this horizontal distance [m], > 0
  double sigma0_m = 0.01;        ///< height noise at one spot [m], > 0
  double slope_per_m = 0.05;     ///< height change per metre tolerated without loss [m/m], >= 0
  double loss_scale = 2.0;       ///< Cauchy scale of the height residual [sigma], > 0
  /// Footholds closer than this are the same spot of ground: no robust loss (a step cannot
  /// separate them; a robust loss would let a biased kinematic chain drift away) [m], >= 0
  double same_spot_m = 0.05;
  double max_age_s = 30.0;       ///< ignore footholds older than this [s], > 0
  /// Relate a foothold to another foot's earlier foothold only if the base has moved less than
  /// this (horizontally) between the two touchdowns [m], >= 0; the same foot's are always
  /// eligible. The attitude error δθ enters a cross-foot link as a height step (δθ x (r_A - r_B))_z,
  /// r the feet's positions in the base frame. Trotting or turning in place the steps of the links
  /// around a spot close a loop and sum to zero; walking straight the chain front -> hind never
  /// closes, the older foothold has left a fixed-lag window and comes in as a fixed prior, and
  /// the height climbs by L δθ (L the feet's separation, the base's travel between the two
  /// touchdowns) per gait cycle. docs/terrain.md, "whose footholds".
  double cross_foot_max_travel_m = 0.3;
  /// Throws InputError(kBadOption) naming the field.
  void validate() const;
  /// sigma_h^2 without the old foothold's own variance [m^2].
  double variance(double horizontal_distance_m) const {
    return sigma0_m * sigma0_m + slope_per_m * slope_per_m * horizontal_distance_m * horizontal_distance_m;
  }
};

struct MapFoothold {
  Vec3 p_w = Vec3::Zero();  ///< unloaded surface point [m]
  double var_z = 0.0;       ///< variance of its height [m^2]
  double t = 0.0;           ///< touchdown time [s]
  int leg = -1;
  long long id = -1;        ///< the estimator's stance id
  /// May be a spot's reference height (earliest()): false for footholds estimated while the
  /// estimator was still learning the ground's compliance.
  bool reference = true;
  Vec3 p_base_w = Vec3::Zero();  ///< the base position at touchdown [m] (cross-foot eligibility)
};

/// Which earlier footholds may anchor a new one of `leg`, with the base at `p_base_w`
/// (TerrainHeightOptions::cross_foot_max_travel_m): every foothold when leg < 0.
struct FootholdEligibility {
  int leg = -1;
  Vec3 p_base_w = Vec3::Zero();
  double cross_foot_max_travel_m = 0.0;
  bool operator()(int other_leg, const Vec3& other_p_base_w) const {
    return leg < 0 || other_leg == leg ||
           (other_p_base_w - p_base_w).head<2>().squaredNorm() <= cross_foot_max_travel_m * cross_foot_max_travel_m;
  }
};

class TerrainMap {
 public:
  explicit TerrainMap(std::size_t capacity = 512);
  void clear();
  /// Adds or updates (same id) a foothold.
  void put(const MapFoothold& f);
  /// The nearest foothold to p_w (horizontally) within radius, not newer than t_max and not
  /// older than t_min, other than `exclude_id`, among the eligible ones; nullptr if none.
  const MapFoothold* nearest(const Vec3& p_w, double radius_m, double t_min, double t_max, long long exclude_id,
                             const FootholdEligibility& eligible = {}) const;
  /// The earliest foothold within radius of p_w (horizontally), with the same time window and
  /// exclusion, among those that may be a reference: a spot's first foothold (its reference
  /// height); nullptr if none.
  const MapFoothold* earliest(const Vec3& p_w, double radius_m, double t_min, double t_max, long long exclude_id,
                              const FootholdEligibility& eligible = {}) const;
  std::size_t size() const { return count_; }

 private:
  std::vector<MapFoothold> ring_;
  std::size_t next_ = 0;
  std::size_t count_ = 0;
};

}  // namespace proprio::legged
