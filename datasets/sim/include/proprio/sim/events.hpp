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
// A flight phase (no foot loaded): the trot controller has no hop; an upward push (a hop,
// SIMULATION.md §13) takes every foot off the home engine's rigid ground for about 0.15 s.
//
// CLI form (`proprio simulate --event SPEC`, repeatable): KIND:key=value,... with vectors as
// comma-separated numbers: push:t=10,dv=0.5,0,0[,duration=0.02]
//                          slip:t=10,leg=LF,distance=0.1,0[,duration=0.25]
// YAML form (`proprio simulate --events FILE`):
//   events:
//     - {kind: push, t: 10, dv: [0.5, 0, 0], duration: 0.02}
//     - {kind: slip, t: 10, leg: LF, distance: [0.1, 0], duration: 0.25}
#pragma once

#include <filesystem>
#include <string>
#include <string_view>
#include <vector>

#include "proprio/core/so3.hpp"

namespace proprio::sim {

enum class EventKind { kPush, kSlip };

struct SimEvent {
  EventKind kind = EventKind::kPush;
  double t_s = 0.0;            ///< [s] start (slip: the first touchdown at or after it), >= 0
  double duration_s = 0.02;    ///< [s] push: (0, 0.2], default 0.02; slip: (0, 0.4], default 0.25
  Vec3 dv_w_mps = Vec3::Zero();  ///< push: base velocity step, world [m/s], 0 < |dv| <= 3
  std::string leg;             ///< slip: a leg of the robot (model leg name)
  Vec3 distance_w_m = Vec3::Zero();  ///< slip: how far the ground slides, world x, y (z = 0) [m], 0 < |d| <= 0.5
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
  /// External force on the base at the centre of mass at time t, world [N].
  Vec3 baseForce_w(double t, double robot_mass_kg) const;
  /// Velocity of the ground under leg `leg` at time t, world [m/s]; `in_contact`: the foot
  /// touches the ground now (a slip starts at the first touchdown at or after its t). Call once
  /// per engine step and leg, in time order.
  Vec3 groundVelocity_w(int leg, double t, bool in_contact);

 private:
  struct Slip {
    int leg = -1;
    double t_s = 0.0, duration_s = 0.0;
    Vec3 v_w = Vec3::Zero();
    bool was_in_contact = true;  ///< at the previous call (a touchdown is false -> true)
    double start = -1.0;         ///< [s] touchdown that started it (< 0: not yet)
  };
  std::vector<SimEvent> events_;
  std::vector<Slip> slips_;
};

}  // namespace proprio::sim
