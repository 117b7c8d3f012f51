// The engine-neutral world (world.hpp, SIMULATION.md §5 and §10).
#include "proprio/sim/world.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

#include "proprio/core/error.hpp"

namespace proprio::sim {

namespace {
[[noreturn]] void badWorld(const std::string& msg) {
  throw InputError(ErrorKind::kBadOption, "<sim world>", 0, 0, msg);
}
}  // namespace

std::string_view toString(GroundLaw law) {
  switch (law) {
    case GroundLaw::kRigid: return "rigid";
    case GroundLaw::kFoam: return "foam";
    case GroundLaw::kFoamSlow: return "foam_slow";
  }
  return "?";
}

double SlowFoamLaw::force(double delta, double delta_rate) const {
  if (!(delta > 0.0)) return 0.0;
  const double dn = std::pow(delta, n);
  return std::max(0.0, k * dn + lambda * dn * delta_rate);
}

double SlowFoamLaw::seriesForce(double d, double d_rate, double u) const {
  const double delta = d - u;
  if (!(delta > 0.0)) return 0.0;
  const double dn = std::pow(delta, n);
  return std::max(0.0, (k * dn + lambda * dn * (d_rate + k_r * u / c_r)) / (1.0 + lambda * dn / c_r));
}

double SlowFoamLaw::staticCompression(double F) const {
  if (!(F > 0.0)) return 0.0;
  return std::pow(F / k, 1.0 / n) + F / k_r;
}

void SlowFoamLaw::validate() const {
  for (double v : {k, n, k_r, c_r})
    if (!(std::isfinite(v) && v > 0.0)) badWorld("slow foam: k, n, k_r and c_r must be finite and > 0");
  if (!(std::isfinite(lambda) && lambda >= 0.0)) badWorld("slow foam: lambda must be finite and >= 0");
}

Mat3 RigidBox::R_w_box() const { return rotationFromRollPitchYaw(0.0, pitch_rad, 0.0); }

int World::foamAt(double x, double y) const {
  for (std::size_t i = 0; i < foams.size(); ++i)
    if (foams[i].contains(x, y)) return static_cast<int>(i);
  return -1;
}

namespace {
// Height of a box's top face above (x, y), or -inf when the vertical line misses it.
double boxTopAt(const RigidBox& b, double x, double y) {
  const double c = std::cos(b.pitch_rad), s = std::sin(b.pitch_rad);
  const double dx = x - b.centre.x(), dy = y - b.centre.y();
  if (std::abs(dy) > b.half.y()) return -std::numeric_limits<double>::infinity();
  // Top face z_l = half.z in box coordinates: R^T (p - c) with R = Ry(pitch).
  const double x_l = (dx - s * b.half.z()) / c;
  if (std::abs(x_l) > b.half.x()) return -std::numeric_limits<double>::infinity();
  return b.centre.z() + (b.half.z() - s * dx) / c;
}
}  // namespace

double World::restHeight(double x, double y) const {
  double z = floor_plane ? floor_z : -std::numeric_limits<double>::infinity();
  for (const RigidBox& b : boxes) z = std::max(z, boxTopAt(b, x, y));
  const int f = foamAt(x, y);
  if (f >= 0) z = std::max(z, foams[static_cast<std::size_t>(f)].z_top);
  return z;
}

int World::kindAt(double x, double y) const {
  double z = floor_plane ? floor_z : -std::numeric_limits<double>::infinity();
  int kind = floor_kind;
  for (const RigidBox& b : boxes) {
    const double zb = boxTopAt(b, x, y);
    if (zb > z) {
      z = zb;
      kind = b.kind;
    }
  }
  const int f = foamAt(x, y);
  if (f >= 0 && foams[static_cast<std::size_t>(f)].z_top >= z) kind = foams[static_cast<std::size_t>(f)].kind;
  return kind;
}

void World::validate() const {
  if (kinds.empty()) badWorld("a world needs at least one ground kind");
  auto checkKind = [&](int k) {
    if (k < 0 || k >= static_cast<int>(kinds.size())) badWorld("ground kind index out of range");
  };
  for (const GroundKind& g : kinds) {
    if (g.label != "rigid" && g.label != "soft") badWorld("ground kind '" + g.name + "': label must be rigid or soft");
    if (!(std::isfinite(g.stiffness_npm) && g.stiffness_npm > 0.0)) badWorld("ground kind '" + g.name + "': stiffness must be > 0");
    if (!(std::isfinite(g.damping_nspm) && g.damping_nspm >= 0.0)) badWorld("ground kind '" + g.name + "': damping must be >= 0");
    if (!(std::isfinite(g.friction) && g.friction > 0.0)) badWorld("ground kind '" + g.name + "': friction must be > 0");
    if (g.law == GroundLaw::kFoamSlow) g.slow.validate();
  }
  if (floor_plane) checkKind(floor_kind);
  if (!floor_plane && boxes.empty()) badWorld("a world without a floor plane needs boxes");
  for (const RigidBox& b : boxes) {
    checkKind(b.kind);
    if (!(b.half.minCoeff() > 0.0) || !b.centre.allFinite()) badWorld("a box needs finite centre and positive half sizes");
    if (!(std::abs(b.pitch_rad) < 1.0)) badWorld("a box's pitch must be below 1 rad");
  }
  for (const FoamBlock& f : foams) {
    checkKind(f.kind);
    if (!(f.x1 > f.x0 && f.y1 > f.y0 && f.thickness > 0.0)) badWorld("a foam block needs a footprint and a thickness");
    if (kinds[static_cast<std::size_t>(f.kind)].law == GroundLaw::kRigid) badWorld("a foam block needs a foam kind");
  }
}

bool sphereBoxContact(const RigidBox& box, const Vec3& c, double r, double& depth, Vec3& n) {
  const Mat3 R = box.R_w_box();
  const Vec3 p = R.transpose() * (c - box.centre);  // sphere centre in box coordinates
  const Vec3 q = p.cwiseMax(-box.half).cwiseMin(box.half);  // closest point of the box
  const Vec3 d = p - q;
  const double dist = d.norm();
  if (dist > 0.0) {
    depth = r - dist;
    if (depth <= 0.0) return false;
    n = R * (d / dist);
    return true;
  }
  // Centre inside: the face of least depth.
  int axis = 0;
  double best = std::numeric_limits<double>::infinity();
  double sign = 1.0;
  for (int i = 0; i < 3; ++i) {
    for (double s : {1.0, -1.0}) {
      const double gap = box.half[i] - s * p[i];
      if (gap < best) {
        best = gap;
        axis = i;
        sign = s;
      }
    }
  }
  depth = r + best;
  Vec3 nl = Vec3::Zero();
  nl[axis] = sign;
  n = R * nl;
  return true;
}

}  // namespace proprio::sim
