// The simulated world, engine-neutral: rigid geometry (a floor plane and boxes, possibly pitched
// for slopes), foam blocks, and the ground kinds (contact laws with their parameters) they are
// made of. Both engines build their ground from the same World, so that a scenario means the same
// terrain in both (datasets/SIMULATION.md §5 and §10).
//
// Frames: world w, z up. Lengths [m], forces [N], stiffness [N/m] (Hunt-Crossley: [N/m^n]),
// damping [N s/m] (Hunt-Crossley: [N s/m^(n+1)]).
#pragma once

#include <string>
#include <vector>

#include "proprio/core/so3.hpp"

namespace proprio::sim {

/// Contact laws (SIMULATION.md §4, §5, §10).
enum class GroundLaw {
  /// Stiff spring-damper contact F_n = K delta + B delta' (delta = penetration): the "rigid" floor
  /// that gives by about a millimetre per stance. Home engine: penalty contact; MuJoCo: soft
  /// constraint converted to K, B (SIMULATION.md §10.3).
  kRigid,
  /// "Foam as today": home engine: the standard-linear-solid foam of §5 (SimOptions foam_*);
  /// MuJoCo: compliant contact, linear K, B, recovering instantly.
  kFoam,
  /// Foam with a nonlinear Hunt-Crossley layer in series with a slow Kelvin-Voigt layer (slow
  /// surface recovery): SlowFoamLaw. Home engine: one state per foot; MuJoCo: tiles on slide joints.
  kFoamSlow,
};

std::string_view toString(GroundLaw law);

/// Hunt-Crossley layer in series with a slow layer (SIMULATION.md §5.2):
///   d = delta + u                         total compression below the rest surface [m]
///   F = k delta^n + lambda delta^n delta'  fast (Hunt-Crossley) layer, F >= 0, contact while delta > 0
///   c_r u' = F - k_r u                    slow (Kelvin-Voigt) layer: the dent u
/// Without load the dent recovers as u(t) = u0 exp(-t / tau_r), tau_r = c_r / k_r, and the free
/// surface sits at d = u (a foot lands on a surface that has not recovered, with no force jump).
/// Static: d(F) = (F / k)^(1/n) + F / k_r.
struct SlowFoamLaw {
  double k = 41250.0;        ///< fast-layer stiffness [N/m^n]
  double n = 1.5;            ///< Hunt-Crossley exponent [-]
  double lambda = 18750.0;   ///< Hunt-Crossley damping [N s/m^(n+1)]
  double k_r = 16500.0;      ///< slow-layer stiffness [N/m]
  double c_r = 6600.0;       ///< slow-layer damping [N s/m] (tau_r = 0.4 s)

  /// Fast-layer force for compression delta [m] and its rate [m/s]: max(0, k delta^n (1 + (lambda / k) delta')), 0 for delta <= 0.
  double force(double delta, double delta_rate) const;
  /// The force with a massless fast layer in series with the slow one (the home engine), for the
  /// total compression d [m], its rate d' [m/s] and the dent u [m]: from F = k delta^n +
  /// lambda delta^n (d' - u') and c_r u' = F - k_r u,
  ///   F = (k delta^n + lambda delta^n (d' + k_r u / c_r)) / (1 + lambda delta^n / c_r),  delta = d - u,
  /// clipped at 0; 0 for delta <= 0.
  double seriesForce(double d, double d_rate, double u) const;
  /// Rate of the dent, u' = (F - k_r u) / c_r [m/s].
  double dentRate(double force, double u) const { return (force - k_r * u) / c_r; }
  /// Recovery time constant tau_r = c_r / k_r [s].
  double recoveryTau() const { return c_r / k_r; }
  /// Static total compression under load F [N]: (F / k)^(1/n) + F / k_r [m].
  double staticCompression(double F) const;
  /// Secant stiffness F / staticCompression(F) [N/m].
  double secantStiffness(double F) const { return F / staticCompression(F); }
  void validate() const;
};

/// One kind of ground with its contact law and parameters.
struct GroundKind {
  std::string name;           ///< e.g. "rigid", "foam", "foam_slow", "ice"
  std::string label;          ///< meta.yaml segment label: "rigid" or "soft"
  GroundLaw law = GroundLaw::kRigid;
  double stiffness_npm = 3e5;   ///< K of kRigid / kFoam (MuJoCo's linear foam) [N/m]
  double damping_nspm = 2000.0; ///< B of kRigid / kFoam [N s/m]
  SlowFoamLaw slow;           ///< kFoamSlow parameters
  double friction = 0.9;      ///< Coulomb coefficient [-]
};

/// A rigid box: centre, half sizes along its own axes, turned by `pitch_rad` about the world y
/// axis (a slope rising along +x for negative pitch); `kind` indexes World::kinds.
struct RigidBox {
  Vec3 centre = Vec3::Zero();
  Vec3 half = Vec3::Ones();
  double pitch_rad = 0.0;
  int kind = 0;
  Mat3 R_w_box() const;
};

/// A foam block, axis-aligned: footprint [x0, x1] x [y0, y1], top surface at rest at z_top,
/// thickness H (the rigid floor below it at z_top - H). `kind` indexes World::kinds.
struct FoamBlock {
  double x0 = 0, x1 = 0, y0 = 0, y1 = 0;
  double z_top = 0.2;
  double thickness = 0.2;
  int kind = 1;
  bool contains(double x, double y) const { return x > x0 && x < x1 && y > y0 && y < y1; }
};

struct World {
  std::vector<GroundKind> kinds;
  bool floor_plane = true;   ///< an infinite plane at floor_z (false: only boxes and foam)
  double floor_z = 0.0;
  int floor_kind = 0;
  std::vector<RigidBox> boxes;
  std::vector<FoamBlock> foams;

  /// The foam block whose footprint holds (x, y), or -1.
  int foamAt(double x, double y) const;
  /// Height of the undeformed top surface under (x, y) [m]: the highest of the floor, the boxes'
  /// top faces and the foam tops.
  double restHeight(double x, double y) const;
  /// The ground kind of that top surface (index into kinds).
  int kindAt(double x, double y) const;
  void validate() const;
};

/// Closest-point contact of a sphere (centre c, radius r) with a rigid box: depth = r - distance
/// (> 0 when penetrating), n the unit normal from the box towards the sphere. A centre inside the
/// box takes the face of least depth. Returns false when depth <= 0.
bool sphereBoxContact(const RigidBox& box, const Vec3& c, double r, double& depth, Vec3& n);

}  // namespace proprio::sim
