// The home-made engine's ground (SIMULATION.md §4-5, §10): penalty contact of a foot sphere with
// the rigid floor, boxes and foam blocks. Two modes: the legacy terrains (a floor at z = 0 and
// the foam block of SimOptions, exactly as before the scenarios existed: the existing options give
// bit-identical logs) and a scenario World. Internal header of proprio::sim.
#pragma once

#include <vector>

#include "proprio/sim/simulator.hpp"
#include "trot.hpp"

namespace proprio::sim::detail {

/// Contact state of one foot.
struct FootGround {
  bool floor_stuck = false;   // tangential anchor valid on the floor
  Vec2 floor_anchor = Vec2::Zero();
  bool foam_stuck = false;
  Vec2 foam_anchor = Vec2::Zero();
  double y = 0.0;             // foam state under this foot: SLS Maxwell state u / slow-foam dent u [m]
  double free_d = 0.0;        // last free-surface compression (Newton warm start) [m]
  Vec2 dent_xy = Vec2::Zero();
  bool foam_contact = false;
  // Scenario worlds: one tangential anchor per rigid geometry (0 = the floor plane, 1 + i = box i).
  std::vector<std::uint8_t> stuck;
  std::vector<Vec3> anchor;
};

/// Counters the ground updates (SimStats fields).
struct GroundCounters {
  std::size_t friction_slips = 0;
  double max_ground_penetration_m = 0.0;
  double max_foam_compression_m = 0.0;
};

class HomeGround {
 public:
  /// Legacy mode when scenario.legacy (floor at z = 0, the SimOptions foam block), else the world.
  HomeGround(const SimOptions& o, const Scenario& scenario);

  /// The foot is over a foam block's footprint.
  bool overFoam(const Vec3& x) const;
  /// Height of the unloaded surface under (x, y) [m].
  double surfaceHeight(const Vec3& x) const;
  /// Height of a swing's touchdown target at (x, y) (SIMULATION.md §3): 3 mm into rigid
  /// ground, 1 cm into foam, above the foot centre's contact height.
  double touchdownZ(const Vec3& target, double r) const;
  /// Compression at which the SLS foam (§5.1) of thickness H carries `force` statically.
  double foamCompressionFor(double force, double H) const;
  /// The initial foot-centre height for a foot at (x, y) carrying `load` [N] statically, and
  /// the foam state there (relaxed).
  double restingFootZ(const Vec3& x, double r, double load, FootGround& g) const;

  /// Force of the ground on a foot sphere (centre x, velocity v, radius r), world frame.
  /// Updates the contact state over one step h.
  Vec3 force(const Vec3& x, const Vec3& v, double r, double h, FootGround& g, GroundCounters& c) const;

  /// Truth: the surface actually under the foot (deformed; SimTruth::surface_z_m).
  double deformedSurface(const Vec3& x, double r, const FootGround& g, bool in_contact) const;

 private:
  // §5.1 SLS foam (the foam of the legacy terrains and GroundLaw::kFoam).
  double foamElastic(double d, double H) const;
  double freeSurface(double u, double guess, double H) const;
  void relaxFree(FootGround& g, double h, double H) const;
  /// Adds the foam's force to F (F += ... only while in contact, as the legacy code did).
  void foamSls(const Vec3& x, const Vec3& v, double r, double h, FootGround& g, double z_top, double H,
               double friction, GroundCounters& c, Vec3& F) const;
  // §5.2 slow foam (GroundLaw::kFoamSlow).
  Vec3 foamSlow(const Vec3& x, const Vec3& v, double r, double h, FootGround& g, const FoamBlock& block,
                const GroundKind& kind, GroundCounters& c) const;
  void relaxSlow(FootGround& g, double h, const SlowFoamLaw& law) const;
  // §10 rigid contact with one geometry (normal n, depth), kind parameters, anchor slot i.
  Vec3 rigidContact(const Vec3& x, const Vec3& v, const Vec3& n, double depth, const GroundKind& kind, FootGround& g,
                    std::size_t i, GroundCounters& c) const;
  Vec3 forceLegacy(const Vec3& x, const Vec3& v, double r, double h, FootGround& g, GroundCounters& c) const;
  Vec3 forceWorld(const Vec3& x, const Vec3& v, double r, double h, FootGround& g, GroundCounters& c) const;

  const SimOptions& o_;
  const Scenario& scenario_;
  bool legacy_;
  bool has_foam_;
  Vec2 centre_;
  std::vector<double> box_radius_;  // bounding radius of each box [m]
};

}  // namespace proprio::sim::detail
