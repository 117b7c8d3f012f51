// The scenario matrix (scenario.hpp, SIMULATION.md §10).
#include "proprio/sim/scenario.hpp"

#include <cmath>
#include <functional>

#include "proprio/core/error.hpp"

namespace proprio::sim {

namespace {

constexpr double kPi = 3.14159265358979323846;

[[noreturn]] void badOption(const std::string& msg) { throw InputError(ErrorKind::kBadOption, "<sim options>", 0, 0, msg); }

// ---- ground kinds of the scenarios (SIMULATION.md §10.1) -----------------------------------
GroundKind rigidKind(const char* name = "rigid", double friction = 0.9) {
  GroundKind g;
  g.name = name;
  g.label = "rigid";
  g.law = GroundLaw::kRigid;
  // About 1 mm of give at the mean stance load (~330 N): floor plus rubber foot pad.
  g.stiffness_npm = 3e5;
  g.damping_nspm = 2000.0;
  g.friction = friction;
  return g;
}

GroundKind foamKind() {
  GroundKind g;
  g.name = "foam";
  g.label = "soft";
  g.law = GroundLaw::kFoam;
  // MuJoCo's linear stand-in for the home engine's foam (§5.1): that foam's secant stiffness at
  // 400 N, a trot's mean stance load (0.10 m). The home engine uses the SimOptions foam law.
  g.stiffness_npm = 4000.0;
  g.damping_nspm = 200.0;
  g.friction = 0.8;
  return g;
}

GroundKind foamSlowKind() {
  GroundKind g;
  g.name = "foam_slow";
  g.label = "soft";
  g.law = GroundLaw::kFoamSlow;
  g.friction = 0.8;
  return g;  // SlowFoamLaw defaults
}

constexpr double kCourseHalfWidth = 4.0;  // y extent of walking courses [m]

// A flat rigid slab whose top is at z = 0 from x0 to x1, sitting on a plane at z = -0.2.
RigidBox slab(double x0, double x1, int kind) {
  RigidBox b;
  b.centre = Vec3(0.5 * (x0 + x1), 0.0, -0.1);
  b.half = Vec3(0.5 * (x1 - x0), kCourseHalfWidth, 0.1);
  b.kind = kind;
  return b;
}

// Course length for a log: the robot walks at `speed` after settling; 12 m to spare.
double courseEnd(double speed, double duration_s) { return speed * duration_s + 12.0; }

Scenario inPlace(const char* name, const char* desc) {
  Scenario s;
  s.name = name;
  s.description = desc;
  s.following.damp_relative_to_plan = true;
  s.world.kinds = {rigidKind()};
  return s;
}

void addFoamBlock(Scenario& s, GroundKind kind) {
  s.world.kinds.push_back(std::move(kind));
  FoamBlock f;
  f.x0 = -0.8;
  f.x1 = 0.8;
  f.y0 = -0.6;
  f.y1 = 0.6;
  f.z_top = 0.2;
  f.thickness = 0.2;
  f.kind = static_cast<int>(s.world.kinds.size()) - 1;
  s.world.foams.push_back(f);
}

Scenario walking(const char* name, const char* desc) {
  Scenario s;
  s.name = name;
  s.description = desc;
  s.motion.speed_mps = 0.3;
  s.motion.ramp_s = 4.0;
  s.following.height_filter_s = 0.5;
  s.following.damp_relative_to_plan = true;
  s.following.follow_slope = true;
  return s;
}

struct Entry {
  const char* name;
  const char* description;
  std::function<Scenario(const Entry&, double)> make;
};

const std::vector<Entry>& entries() {
  static const std::vector<Entry> kEntries = {
      {"rigid", "trot in place on rigid ground (about 1 mm of give per stance)",
       [](const Entry& e, double) { return inPlace(e.name, e.description); }},
      {"foam", "trot in place on a 1.6 x 1.2 x 0.2 m foam block (home: the SLS foam of section 5.1; MuJoCo: linear compliant contact)",
       [](const Entry& e, double) {
         Scenario s = inPlace(e.name, e.description);
         addFoamBlock(s, foamKind());
         return s;
       }},
      {"foam_slow", "trot in place on a 0.2 m Hunt-Crossley foam block that recovers slowly (tau 0.4 s)",
       [](const Entry& e, double) {
         Scenario s = inPlace(e.name, e.description);
         addFoamBlock(s, foamSlowKind());
         return s;
       }},
      {"walk_rigid", "walk forward at 0.3 m/s on flat rigid ground (the walking scenarios' reference)",
       [](const Entry& e, double) {
         Scenario s = walking(e.name, e.description);
         s.world.kinds = {rigidKind()};
         return s;
       }},
      {"walk_foam", "walk forward at 0.3 m/s across rigid -> foam -> rigid (foam pits flush with the floor, 8 m of every 24 m)",
       [](const Entry& e, double duration) {
         Scenario s = walking(e.name, e.description);
         World& w = s.world;
         w.kinds = {rigidKind(), foamKind()};
         w.floor_z = -0.2;  // pit bottom; slabs carry the rigid floor at z = 0
         const double end = courseEnd(s.motion.speed_mps, duration);
         double x = -6.0;
         for (double x0 = 6.0; x < end; x0 += 24.0) {
           w.boxes.push_back(slab(x, x0, 0));
           FoamBlock f;
           f.x0 = x0;
           f.x1 = x0 + 8.0;
           f.y0 = -kCourseHalfWidth;
           f.y1 = kCourseHalfWidth;
           f.z_top = 0.0;
           f.thickness = 0.2;
           f.kind = 1;
           w.foams.push_back(f);
           x = x0 + 8.0;
         }
         w.boxes.push_back(slab(x, x + 16.0, 0));
         return s;
       }},
      {"platform", "walk forward at 0.3 m/s, step up onto a 0.10 m platform, walk 2 m on it, step down (every 6 m)",
       [](const Entry& e, double duration) {
         Scenario s = walking(e.name, e.description);
         World& w = s.world;
         w.kinds = {rigidKind(), rigidKind("platform")};
         const double end = courseEnd(s.motion.speed_mps, duration);
         for (double x0 = 3.0; x0 < end; x0 += 6.0) {
           RigidBox b;
           b.centre = Vec3(x0 + 1.0, 0.0, 0.05);
           b.half = Vec3(1.0, kCourseHalfWidth, 0.05);
           b.kind = 1;
           w.boxes.push_back(b);
         }
         return s;
       }},
      {"slope", "walk forward at 0.3 m/s up a 10 degree slope (2 m), across 1 m of top, down 10 degrees (every 10 m)",
       [](const Entry& e, double duration) {
         Scenario s = walking(e.name, e.description);
         World& w = s.world;
         w.kinds = {rigidKind(), rigidKind("slope")};
         const double end = courseEnd(s.motion.speed_mps, duration);
         const double th = 10.0 * kPi / 180.0, run = 2.0, rise = run * std::tan(th), t = 0.1;
         for (double x0 = 3.0; x0 < end; x0 += 10.0) {
           for (int dir : {1, -1}) {  // up ramp from x0, down ramp ending at x0 + 5
             RigidBox r;
             r.pitch_rad = -dir * th;
             const double xm = dir > 0 ? x0 + 0.5 * run : x0 + run + 1.0 + 0.5 * run;  // middle of the top line
             const Vec3 n(std::sin(r.pitch_rad), 0.0, std::cos(r.pitch_rad));        // top-face normal
             r.centre = Vec3(xm, 0.0, 0.5 * rise) - 0.5 * t * n;
             r.half = Vec3(0.5 * run / std::cos(th), kCourseHalfWidth, 0.5 * t);
             r.kind = 1;
             w.boxes.push_back(r);
           }
           RigidBox top;
           top.centre = Vec3(x0 + run + 0.5, 0.0, 0.5 * rise);
           top.half = Vec3(0.5, kCourseHalfWidth, 0.5 * rise);
           top.kind = 1;
           w.boxes.push_back(top);
         }
         return s;
       }},
      {"low_friction", "walk forward at 0.3 m/s across low-friction patches (mu 0.2, 3 m of every 8 m) where feet slip",
       [](const Entry& e, double duration) {
         Scenario s = walking(e.name, e.description);
         World& w = s.world;
         w.kinds = {rigidKind(), rigidKind("ice", 0.2)};
         w.floor_z = -0.2;
         const double end = courseEnd(s.motion.speed_mps, duration);
         double x = -6.0;
         for (double x0 = 3.0; x < end; x0 += 8.0) {
           w.boxes.push_back(slab(x, x0, 0));
           w.boxes.push_back(slab(x0, x0 + 3.0, 1));
           x = x0 + 3.0;
         }
         w.boxes.push_back(slab(x, x + 16.0, 0));
         return s;
       }},
      {"turn_rigid", "turn in place at 0.2 rad/s on rigid ground",
       [](const Entry& e, double) {
         Scenario s = inPlace(e.name, e.description);
         s.motion.yaw_rate_radps = 0.2;
         return s;
       }},
      {"turn_foam", "turn in place at 0.2 rad/s on the foam block of `foam`",
       [](const Entry& e, double) {
         Scenario s = inPlace(e.name, e.description);
         addFoamBlock(s, foamKind());
         s.motion.yaw_rate_radps = 0.2;
         return s;
       }},
  };
  return kEntries;
}

}  // namespace

Terrain parseTerrain(std::string_view s) {
  if (s == "rigid") return Terrain::kRigid;
  if (s == "soft") return Terrain::kSoft;
  if (s == "mixed") return Terrain::kMixed;
  badOption("terrain '" + std::string(s) + "': expected rigid, soft or mixed");
}
Motion parseMotion(std::string_view s) {
  if (s == "trot_in_place") return Motion::kTrotInPlace;
  if (s == "forward_backward") return Motion::kForwardBackward;
  if (s == "side_to_side") return Motion::kSideToSide;
  if (s == "yaw") return Motion::kYaw;
  if (s == "mixed") return Motion::kMixed;
  badOption("motion '" + std::string(s) + "': expected trot_in_place, forward_backward, side_to_side, yaw or mixed");
}
std::string_view toString(Terrain t) {
  switch (t) {
    case Terrain::kRigid: return "rigid";
    case Terrain::kSoft: return "soft";
    case Terrain::kMixed: return "mixed";
  }
  return "?";
}
std::string_view toString(Motion m) {
  switch (m) {
    case Motion::kTrotInPlace: return "trot_in_place";
    case Motion::kForwardBackward: return "forward_backward";
    case Motion::kSideToSide: return "side_to_side";
    case Motion::kYaw: return "yaw";
    case Motion::kMixed: return "mixed";
  }
  return "?";
}

std::vector<std::pair<std::string, std::string>> listScenarios() {
  std::vector<std::pair<std::string, std::string>> out;
  for (const Entry& e : entries()) out.emplace_back(e.name, e.description);
  return out;
}

Scenario makeScenario(std::string_view name, double duration_s) {
  for (const Entry& e : entries())
    if (name == e.name) {
      Scenario s = e.make(e, duration_s);
      s.world.validate();
      return s;
    }
  std::string names;
  for (const Entry& e : entries()) names += std::string(names.empty() ? "" : ", ") + e.name;
  badOption("scenario '" + std::string(name) + "': expected one of " + names);
}

}  // namespace proprio::sim
