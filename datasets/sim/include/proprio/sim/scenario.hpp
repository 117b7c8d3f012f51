// Scenarios: a world (terrain), a reference motion and a one-line description, the same for both
// engines (datasets/SIMULATION.md §10). `proprio simulate --scenario NAME`; `--list-scenarios`.
// The legacy `--terrain` / `--motion` pairs are scenarios too (legacyScenario in simulator.hpp).
#pragma once

#include <string>
#include <string_view>
#include <vector>

#include "proprio/sim/world.hpp"

namespace proprio::sim {

enum class Terrain { kRigid, kSoft, kMixed };
enum class Motion { kTrotInPlace, kForwardBackward, kSideToSide, kYaw, kMixed };

/// Parsers accept the CLI spellings ("rigid", "soft", "mixed"; "trot_in_place",
/// "forward_backward", "side_to_side", "yaw", "mixed") and throw InputError(kBadOption)
/// otherwise. toString() gives the same spellings back.
Terrain parseTerrain(std::string_view s);
Motion parseMotion(std::string_view s);
std::string_view toString(Terrain t);
std::string_view toString(Motion m);

/// The planned base motion (x, y, yaw in the world) after the settling time (SIMULATION.md §2).
struct MotionSpec {
  Motion oscillation = Motion::kTrotInPlace;  ///< the legacy oscillations of §2
  bool crossing = false;        ///< legacy `mixed` terrain: the 80 s walk onto the block and back
  double crossing_x_m = 1.9;    ///< where the crossing goes [m]
  double speed_mps = 0.0;       ///< walk forward along world x at this speed [m/s]
  double yaw_rate_radps = 0.0;  ///< turn in place at this rate [rad/s]
  double ramp_s = 4.0;          ///< speed and yaw rate ramp in over this time [s]
};

/// How the shared controller follows the terrain and the plan (both engines; SIMULATION.md §3).
/// The defaults are the legacy controller's.
struct TerrainFollowing {
  double height_filter_s = 2.0;  ///< time constant of the stance-feet height low-pass [s]
  bool follow_slope = false;     ///< pitch reference from the stance feet (front minus hind height)
  /// The stance leg's damping D_st acts on the foot's velocity relative to the trunk point at it
  /// minus the velocity the plan gives that point (v_ref + w_ref x r), not on the whole relative
  /// velocity (legacy): a walking or turning robot's stance feet are then not braked.
  bool damp_relative_to_plan = false;
};

struct Scenario {
  std::string name;
  std::string description;  ///< one line, written to meta.yaml
  World world;
  MotionSpec motion;
  TerrainFollowing following;
  bool legacy = false;  ///< built from --terrain / --motion (its meta and defaults are the old ones)
  Terrain legacy_terrain = Terrain::kRigid;
};

/// Names and one-line descriptions of every scenario, in a fixed order.
std::vector<std::pair<std::string, std::string>> listScenarios();

/// The scenario `name` for a log of duration_s seconds (walking courses are built long enough).
/// Throws InputError(kBadOption) for an unknown name.
Scenario makeScenario(std::string_view name, double duration_s);

}  // namespace proprio::sim
