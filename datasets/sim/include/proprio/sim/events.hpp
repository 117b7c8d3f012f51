// Physical scenario events (SIMULATION.md §13): things that happen to the robot, simulated by
// both engines with consistent ground truth (the truth is the simulated state, so it shows what
// the event did). One schedule, shared by the engines (EventSchedule); each engine applies it in
// its own physics:
//  - push: an external force on the base at the whole robot's centre of mass, world frame,
//    constant over [t, t + duration): F_w = m_robot dv_w / duration, the impulse m_robot dv_w.
//    The base velocity steps by about dv_w (the stance legs' compliance and the trunk controller
//    take part of it back). Home engine and MuJoCo (xfrc_applied on the base body).
//  - slip: the ground under one foot slides (a rug, a loose plate) by `distance` (world x, y) over
//    `duration`, at the constant velocity v_g = distance / duration, from the foot's first
//    touchdown at or after t; the foot, held by friction, goes with it. Home engine: the
//    tangential stick anchors of the foot move at v_g and the contact law sees the foot's
//    velocity relative to the moving ground. Not in MuJoCo (its ground is one static geometry).
//    Or, with `friction` instead of `distance`: a slippery patch, the foot's contacts get the
//    friction coefficient mu_s for `duration` from that touchdown and the foot slides under the
//    leg's own tangential force. MuJoCo only (the friction of the foot's contacts).
//  - lift: a hoist (or a person) lifts the robot by the base and sets it back down, a flight phase
//    with no foot loaded. A vertical force at the centre of mass, a PD on the base height toward
//    a raised setpoint plus weight compensation, all ramped by w(t) (SIMULATION.md §13):
//      F_z = w(t) m_robot [g + kp (z_sp(t) - z) + kd (dz_sp(t) - v_z)],
//      z_sp = z_0 + height s(t), z_0 the base height at t; s, w: 0 -> 1 over [t, t + T_r]
//      (smoothstep), 1 over the hold `duration`, 1 -> 0 over the next T_r; T_r = 0.25 s,
//      kp = (2 pi 1.5 Hz)^2 [1/s^2], kd = 2 0.7 (2 pi 1.5 Hz) [1/s]. Both engines.
//
// CLI form (`proprio simulate --event SPEC`, repeatable): KIND:key=value,... with vectors as
// comma-separated numbers: push:t=10,dv=0.5,0,0[,duration=0.02]
//                          slip:t=10,leg=LF,distance=0.1,0[,duration=0.25]   (home)
//                          slip:t=10,leg=LF,friction=0.05[,duration=0.25]    (MuJoCo)
//                          lift:t=10[,duration=0.5][,height=0.1]
// YAML form (`proprio simulate --events FILE`):
//   events:
//     - {kind: push, t: 10, dv: [0.5, 0, 0], duration: 0.02}
//     - {kind: slip, t: 10, leg: LF, distance: [0.1, 0], duration: 0.25}
//     - {kind: lift, t: 10, duration: 0.5, height: 0.1}
#pragma once

#include <filesystem>
#include <string>
#include <string_view>
#include <vector>

#include "proprio/core/so3.hpp"

namespace proprio::sim {

enum class EventKind { kPush, kSlip, kLift };

/// lift: the ramp time T_r [s] and the PD's natural frequency [Hz] and damping ratio.
inline constexpr double kLiftRampS = 0.25, kLiftFreqHz = 1.5, kLiftDamping = 0.7;

struct SimEvent {
  EventKind kind = EventKind::kPush;
  double t_s = 0.0;            ///< [s] start (slip: the first touchdown at or after it), >= 0
  double duration_s = 0.02;    ///< [s] push: (0, 0.2], default 0.02; slip: (0, 0.4], default 0.25;
                               ///< lift: the hold at the raised height, (0, 2], default 0.5
  Vec3 dv_w_mps = Vec3::Zero();  ///< push: base velocity step, world [m/s], 0 < |dv| <= 3
  std::string leg;             ///< slip: a leg of the robot (model leg name)
  Vec3 distance_w_m = Vec3::Zero();  ///< slip: how far the ground slides, world x, y (z = 0) [m], 0 < |d| <= 0.5
  double friction = 0.0;       ///< slip on a patch (instead of distance): mu_s in [0.01, 0.5]; 0: not set
  double height_m = 0.1;       ///< lift: how far the base is raised [m], (0, 0.3], default 0.1
};

const char* eventKindName(EventKind k);

/// "" when the event's fields are in range, else what is wrong (the robot's legs are checked by
/// the engine).
std::string eventProblem(const SimEvent& e);

/// The CLI form above; throws InputError(kBadOption) naming `--event` and the spec.
SimEvent parseEvent(std::string_view spec);

/// The YAML form above; throws InputError with the file, line and column of a bad entry.
std::vector<SimEvent> readEventSpec(const std::filesystem::path& file);

/// The events of a run, for one robot. Stateful (slip latches the touchdown): one per run.
class EventSchedule {
 public:
  /// leg_names: the model's legs, in model order. Throws InputError(kBadOption) for an event out
  /// of range or a slip of an unknown leg.
  EventSchedule(std::vector<SimEvent> events, const std::vector<std::string>& leg_names);
  bool empty() const { return events_.empty(); }
  bool hasSlip() const;
  /// External force on the base at the centre of mass at time t, world [N] (push and lift);
  /// g [m/s^2] > 0, z and v_z: the base height [m] and vertical velocity [m/s], world. Call in
  /// time order (a lift latches the base height at its start).
  Vec3 baseForce_w(double t, double robot_mass_kg, double g_mps2, double z_w_m, double vz_w_mps);
  /// Velocity of the ground under leg `leg` at time t, world [m/s]; `in_contact`: the foot
  /// touches the ground now (a slip starts at the first touchdown at or after its t). Call once
  /// per engine step and leg, in time order.
  Vec3 groundVelocity_w(int leg, double t, bool in_contact);
  /// A slippery patch under leg `leg` at time t: its friction coefficient, or NaN when none
  /// (same latch and call order as groundVelocity_w; an engine calls one of the two).
  double patchFriction(int leg, double t, bool in_contact);

 private:
  struct Slip {
    int leg = -1;
    double t_s = 0.0, duration_s = 0.0;
    Vec3 v_w = Vec3::Zero();
    double friction = 0.0;  ///< > 0: a patch of this friction instead of a sliding ground
    bool was_in_contact = true;  ///< at the previous call (a touchdown is false -> true)
    double start = -1.0;         ///< [s] touchdown that started it (< 0: not yet)
  };
  std::vector<SimEvent> events_;
  std::vector<Slip> slips_;
  std::vector<double> lift_z0_;
  static bool active(Slip& s, double t, bool in_contact);  ///< per event: the base height at a lift's start (NaN: not yet)
};

}  // namespace proprio::sim
