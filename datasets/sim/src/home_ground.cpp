// The home-made engine's ground (home_ground.hpp; SIMULATION.md §4-5, §10).
#include "home_ground.hpp"

#include <algorithm>
#include <cmath>

namespace proprio::sim::detail {

HomeGround::HomeGround(const SimOptions& o, const Scenario& scenario)
    : o_(o), scenario_(scenario), legacy_(scenario.legacy) {
  has_foam_ = legacy_ && scenario.legacy_terrain != Terrain::kRigid;
  centre_ = Vec2(legacy_ && scenario.legacy_terrain == Terrain::kMixed ? 1.9 : 0.0, 0.0);
  for (const RigidBox& b : scenario.world.boxes) box_radius_.push_back(b.half.norm());
}

bool HomeGround::overFoam(const Vec3& x) const {
  if (legacy_)
    return has_foam_ && std::abs(x.x() - centre_.x()) < 0.5 * o_.foam_size_x_m &&
           std::abs(x.y() - centre_.y()) < 0.5 * o_.foam_size_y_m;
  return scenario_.world.foamAt(x.x(), x.y()) >= 0;
}

double HomeGround::surfaceHeight(const Vec3& x) const {
  if (legacy_) return overFoam(x) ? o_.foam_height_m : 0.0;
  return scenario_.world.restHeight(x.x(), x.y());
}

double HomeGround::touchdownZ(const Vec3& target, double r) const {
  if (legacy_) return overFoam(target) ? o_.foam_height_m + r - 0.01 : r - 0.003;
  const double z = surfaceHeight(target);
  return overFoam(target) ? z + r - 0.01 : z + r - 0.003;
}

/// Elastic foam force f(d) = k0 d (1 + a xi^3 / (1 - xi)), xi = d / H; linear continuation
/// beyond xi = 0.95 (the floor takes over at xi = 1).
double HomeGround::foamElastic(double d, double H) const {
  if (d <= 0.0) return 0.0;
  const double a = o_.foam_densification;
  const double xi_max = 0.95;
  const double xi = d / H;
  auto f = [&](double x) { return o_.foam_stiffness_npm * x * H * (1 + a * x * x * x / (1 - x)); };
  if (xi <= xi_max) return f(xi);
  const double e = 1e-6;
  const double slope = (f(xi_max) - f(xi_max - e)) / (e * H);
  return f(xi_max) + slope * (d - xi_max * H);
}

double HomeGround::foamCompressionFor(double force, double H) const {
  double lo = 0.0, hi = H;
  for (int i = 0; i < 200; ++i) {
    const double mid = 0.5 * (lo + hi);
    (foamElastic(mid, H) < force ? lo : hi) = mid;
  }
  return 0.5 * (lo + hi);
}

/// Compression of the free surface for Maxwell state u: the d in [0, u] with
/// f(d) + k1 (d - u) = 0 (monotone in d). Newton from `guess`, bisection as the fallback.
double HomeGround::freeSurface(double u, double guess, double H) const {
  const double k1 = o_.foam_relaxing_stiffness_npm;
  auto g = [&](double d) { return foamElastic(d, H) + k1 * (d - u); };
  double d = std::clamp(guess, 0.0, u);
  for (int i = 0; i < 4; ++i) {
    const double e = 1e-7;
    const double slope = (g(d + e) - g(d)) / e;
    d = std::clamp(d - g(d) / slope, 0.0, u);
  }
  if (std::abs(g(d)) < 1e-9 * (1.0 + k1 * u)) return d;
  double lo = 0.0, hi = u;
  for (int i = 0; i < 60; ++i) {
    const double mid = 0.5 * (lo + hi);
    (g(mid) < 0.0 ? lo : hi) = mid;
  }
  return 0.5 * (lo + hi);
}

void HomeGround::relaxFree(FootGround& g, double h, double H) const {
  if (g.y <= 1e-9) {
    g.y = 0.0;
    return;
  }
  const double ds = freeSurface(g.y, g.free_d, H);
  g.free_d = ds;
  g.y += h * o_.foam_relaxing_stiffness_npm * (ds - g.y) / o_.foam_relaxing_damping_nspm;
}

// Foam (§5.1): standard linear solid, F = f(d) + k1 (d - u) + c_c d', with the Maxwell branch
// state u (k1 (d - u) = c1 u'). A free surface sits where F = 0 and recovers slowly. The caller
// has checked that the foot is over the block.
void HomeGround::foamSls(const Vec3& x, const Vec3& v, double r, double h, FootGround& g, double z_top, double H,
                         double friction, GroundCounters& c, Vec3& F) const {
  const double d = z_top - (x.z() - r);  // compression at the foot's bottom
  const Vec2 xy = x.head<2>();
  if (!g.foam_contact && (xy - g.dent_xy).norm() > 2 * r + 0.01) {
    g.y = 0.0;  // a fresh spot: the old dent is elsewhere
    g.dent_xy = xy;
  }
  // A foot that is not yet in foam contact and is already deeper than the dent under it (by
  // more than 2 cm) came in from the side below the top: the side faces are not modelled, so
  // it feels no foam (rather than the top's law at a large compression).
  if (!g.foam_contact && d > g.y + 0.02) {
    g.foam_stuck = false;
    relaxFree(g, h, H);
    return;
  }
  const double k1 = o_.foam_relaxing_stiffness_npm;
  const double ddot = -v.z();
  const double F_el = d > 0.0 ? foamElastic(d, H) + k1 * (d - g.y) : 0.0;
  if (d > 0.0 && F_el > 0.0) {
    const double Fn = std::max(0.0, F_el + o_.foam_compression_damping_nspm * ddot);
    g.y += h * k1 * (d - g.y) / o_.foam_relaxing_damping_nspm;
    g.dent_xy = xy;
    g.foam_contact = Fn > 0.0;
    c.max_foam_compression_m = std::max(c.max_foam_compression_m, d);
    if (!g.foam_stuck) {
      g.foam_anchor = xy;
      g.foam_stuck = true;
    }
    Vec2 Ft = -o_.foam_shear_stiffness_npm * (xy - g.foam_anchor) - o_.foam_shear_damping_nspm * v.head<2>();
    const double lim = friction * Fn;
    if (Ft.norm() > lim) {
      Ft *= (lim > 0.0 ? lim / Ft.norm() : 0.0);
      g.foam_anchor = xy + (Ft + o_.foam_shear_damping_nspm * v.head<2>()) / o_.foam_shear_stiffness_npm;
      if (lim > 0.0) ++c.friction_slips;
    }
    F += Vec3(Ft.x(), Ft.y(), Fn);
  } else {
    g.foam_contact = false;
    g.foam_stuck = false;
    relaxFree(g, h, H);
  }
}

// Legacy terrains (§4-5): the floor at z = 0 and the SimOptions foam block, as before the
// scenarios (bit-identical logs for the existing options).
Vec3 HomeGround::forceLegacy(const Vec3& x, const Vec3& v, double r, double h, FootGround& g, GroundCounters& c) const {
  Vec3 F = Vec3::Zero();
  // Rigid floor (also under the foam).
  const double pen = r - x.z();
  if (pen > 0.0) {
    c.max_ground_penetration_m = std::max(c.max_ground_penetration_m, pen);
    const double Fn = std::max(0.0, o_.ground_stiffness_npm * pen - o_.ground_damping_nspm * v.z());
    const Vec2 xy = x.head<2>();
    if (!g.floor_stuck) {
      g.floor_anchor = xy;
      g.floor_stuck = true;
    }
    Vec2 Ft = -o_.ground_shear_stiffness_npm * (xy - g.floor_anchor) - o_.ground_shear_damping_nspm * v.head<2>();
    const double lim = o_.ground_friction * Fn;
    if (Ft.norm() > lim) {
      Ft *= lim / Ft.norm();
      g.floor_anchor = xy + (Ft + o_.ground_shear_damping_nspm * v.head<2>()) / o_.ground_shear_stiffness_npm;
      ++c.friction_slips;
    }
    F += Vec3(Ft.x(), Ft.y(), Fn);
  } else {
    g.floor_stuck = false;
  }
  if (!overFoam(x)) {
    g.foam_contact = false;
    g.foam_stuck = false;
    relaxFree(g, h, o_.foam_height_m);
    return F;
  }
  foamSls(x, v, r, h, g, o_.foam_height_m, o_.foam_height_m, o_.foam_friction, c, F);
  return F;
}

// §10: penalty contact F_n = max(0, K depth - B v.n) along the normal, a stick anchor in the
// tangent plane (k_t, c_t of SimOptions' ground_shear_*) with the Coulomb limit mu F_n.
Vec3 HomeGround::rigidContact(const Vec3& x, const Vec3& v, const Vec3& n, double depth, const GroundKind& kind,
                              FootGround& g, std::size_t i, GroundCounters& c) const {
  c.max_ground_penetration_m = std::max(c.max_ground_penetration_m, depth);
  const double Fn = std::max(0.0, kind.stiffness_npm * depth - kind.damping_nspm * v.dot(n));
  const Mat3 P = Mat3::Identity() - n * n.transpose();  // tangent-plane projector
  if (!g.stuck[i]) {
    g.anchor[i] = x;
    g.stuck[i] = 1;
  }
  const Vec3 v_t = P * v;
  Vec3 Ft = -o_.ground_shear_stiffness_npm * (P * (x - g.anchor[i])) - o_.ground_shear_damping_nspm * v_t;
  const double lim = kind.friction * Fn;
  if (Ft.norm() > lim) {
    Ft *= lim > 0.0 ? lim / Ft.norm() : 0.0;
    g.anchor[i] = x + (Ft + o_.ground_shear_damping_nspm * v_t) / o_.ground_shear_stiffness_npm;
    if (lim > 0.0) ++c.friction_slips;
  }
  return Fn * n + Ft;
}

// §5.2 slow foam: d = z_top - (z - r), the fast layer's compression delta = d - u, the fast
// layer massless: F = SlowFoamLaw::seriesForce(d, d', u); the dent u integrates c_r u' = F - k_r u.
Vec3 HomeGround::foamSlow(const Vec3& x, const Vec3& v, double r, double h, FootGround& g, const FoamBlock& block,
                          const GroundKind& kind, GroundCounters& c) const {
  const SlowFoamLaw& law = kind.slow;
  Vec3 F = Vec3::Zero();
  const double d = block.z_top - (x.z() - r);
  const Vec2 xy = x.head<2>();
  if (!g.foam_contact && (xy - g.dent_xy).norm() > 2 * r + 0.01) {
    g.y = 0.0;  // a fresh spot
    g.dent_xy = xy;
  }
  const double delta = d - g.y;
  if ((!g.foam_contact && delta > 0.02) || !(delta > 0.0)) {  // in from the side, or above the surface
    g.foam_contact = false;
    g.foam_stuck = false;
    relaxSlow(g, h, law);
    return F;
  }
  const double Fn = law.seriesForce(d, -v.z(), g.y);
  g.y += h * law.dentRate(Fn, g.y);
  g.y = std::max(0.0, g.y);
  g.dent_xy = xy;
  g.foam_contact = Fn > 0.0;
  if (!g.foam_contact) {
    g.foam_stuck = false;
    return F;
  }
  c.max_foam_compression_m = std::max(c.max_foam_compression_m, d);
  if (!g.foam_stuck) {
    g.foam_anchor = xy;
    g.foam_stuck = true;
  }
  Vec2 Ft = -o_.foam_shear_stiffness_npm * (xy - g.foam_anchor) - o_.foam_shear_damping_nspm * v.head<2>();
  const double lim = kind.friction * Fn;
  if (Ft.norm() > lim) {
    Ft *= lim / Ft.norm();
    g.foam_anchor = xy + (Ft + o_.foam_shear_damping_nspm * v.head<2>()) / o_.foam_shear_stiffness_npm;
    ++c.friction_slips;
  }
  return Vec3(Ft.x(), Ft.y(), Fn);
}

void HomeGround::relaxSlow(FootGround& g, double h, const SlowFoamLaw& law) const {
  g.y = std::max(0.0, g.y + h * law.dentRate(0.0, g.y));
}

Vec3 HomeGround::forceWorld(const Vec3& x, const Vec3& v, double r, double h, FootGround& g, GroundCounters& c) const {
  const World& w = scenario_.world;
  const std::size_t n_geoms = 1 + w.boxes.size();
  if (g.stuck.size() != n_geoms) {
    g.stuck.assign(n_geoms, 0);
    g.anchor.assign(n_geoms, Vec3::Zero());
  }
  Vec3 F = Vec3::Zero();
  if (w.floor_plane) {
    const double depth = r - (x.z() - w.floor_z);
    if (depth > 0.0)
      F += rigidContact(x, v, Vec3::UnitZ(), depth, w.kinds[static_cast<std::size_t>(w.floor_kind)], g, 0, c);
    else
      g.stuck[0] = 0;
  }
  for (std::size_t i = 0; i < w.boxes.size(); ++i) {
    const RigidBox& b = w.boxes[i];
    double depth = 0.0;
    Vec3 n;
    if ((x - b.centre).norm() < box_radius_[i] + r && sphereBoxContact(b, x, r, depth, n))
      F += rigidContact(x, v, n, depth, w.kinds[static_cast<std::size_t>(b.kind)], g, 1 + i, c);
    else
      g.stuck[1 + i] = 0;
  }
  const int f = w.foamAt(x.x(), x.y());
  if (f < 0) {
    g.foam_contact = false;
    g.foam_stuck = false;
    g.y = 0.0;  // off the foam: the next foam touchdown meets a fresh spot
    g.free_d = 0.0;
    return F;
  }
  const FoamBlock& block = w.foams[static_cast<std::size_t>(f)];
  const GroundKind& kind = w.kinds[static_cast<std::size_t>(block.kind)];
  if (kind.law == GroundLaw::kFoamSlow) return F + foamSlow(x, v, r, h, g, block, kind, c);
  foamSls(x, v, r, h, g, block.z_top, block.thickness, kind.friction, c, F);
  return F;
}

Vec3 HomeGround::force(const Vec3& x, const Vec3& v, double r, double h, FootGround& g, GroundCounters& c) const {
  return legacy_ ? forceLegacy(x, v, r, h, g, c) : forceWorld(x, v, r, h, g, c);
}

double HomeGround::restingFootZ(const Vec3& x, double r, double load, FootGround& g) const {
  if (legacy_) {
    if (scenario_.legacy_terrain == Terrain::kSoft) {
      const double d0 = foamCompressionFor(load, o_.foam_height_m);
      const double z = o_.foam_height_m - d0 + r;
      g.y = o_.foam_height_m - (z - r);  // relaxed: u = d
      return z;
    }
    return r - load / o_.ground_stiffness_npm;
  }
  const World& w = scenario_.world;
  const int f = w.foamAt(x.x(), x.y());
  if (f >= 0) {
    const FoamBlock& block = w.foams[static_cast<std::size_t>(f)];
    const GroundKind& kind = w.kinds[static_cast<std::size_t>(block.kind)];
    g.foam_contact = true;  // sunk in at rest, in contact (not a foot arriving from the side)
    if (kind.law == GroundLaw::kFoamSlow) {
      g.y = load / kind.slow.k_r;  // the slow layer at rest under the load
      return block.z_top - kind.slow.staticCompression(load) + r;
    }
    const double d0 = foamCompressionFor(load, block.thickness);
    g.y = d0;
    return block.z_top - d0 + r;
  }
  const GroundKind& kind = w.kinds[static_cast<std::size_t>(w.kindAt(x.x(), x.y()))];
  return w.restHeight(x.x(), x.y()) + r - load / kind.stiffness_npm;
}

double HomeGround::deformedSurface(const Vec3& x, double r, const FootGround& g, bool in_contact) const {
  if (in_contact) return x.z() - r;
  const double rest = surfaceHeight(x);
  if (!overFoam(x)) return rest;
  bool slow = false;
  if (!legacy_) {
    const World& w = scenario_.world;
    const FoamBlock& block = w.foams[static_cast<std::size_t>(w.foamAt(x.x(), x.y()))];
    slow = w.kinds[static_cast<std::size_t>(block.kind)].law == GroundLaw::kFoamSlow;
  }
  if (slow) return rest - g.y;                   // the dent u (the fast layer is relaxed)
  return rest - (g.y > 1e-9 ? g.free_d : 0.0);   // SLS: the free surface f(d) + k1 (d - u) = 0
}

}  // namespace proprio::sim::detail
