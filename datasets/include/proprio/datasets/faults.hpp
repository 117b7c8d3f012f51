// Sensor faults written into a copy of a log, to test that every estimator survives them: holes in
// either stream, a forward jump of the robot's clock, a stuck or spiking encoder, a dead torque
// channel, a saturated gyro or accelerometer. `proprio faults --spec FILE DIR OUT` drives it.
//
// Times are seconds from the log's first IMU stamp. Each fault acts on the sensor streams
// (imu.csv, joints.csv); ground truth and contact truth stay as they were, so an evaluation shows
// what the fault cost, except for the clock jump: the logging clock stamps every stream, so truth
// jumps with the sensors. Faults are applied in the order given; the spec's YAML form:
//   faults:
//     - {kind: imu_gap, t: 10, duration: 2}          # rows in [t, t + duration) removed
//     - {kind: joint_gap, t: 5, duration: 0.5}
//     - {kind: clock_jump, t: 12, jump: 1.0}         # every stamp >= t moved by +jump [s]
//     - {kind: stuck_encoder, t: 8, duration: 1, joint: lf_kfe_joint}  # q held, qd 0
//     - {kind: encoder_spike, t: 8, joint: lf_kfe_joint, value: 0.5}   # q += value [rad], one row
//     - {kind: dead_torque, t: 8, duration: 1, joint: lf_kfe_joint}    # tau 0 (joint: all = every joint)
//     - {kind: gyro_saturation, t: 3, duration: 1, value: 1.0}         # each axis clipped to ±value [rad/s]
//     - {kind: acc_saturation, t: 3, duration: 1, value: 12.0}         # each axis clipped to ±value [m/s^2]
#pragma once

#include <filesystem>
#include <string>
#include <vector>

#include "proprio/datasets/dataset.hpp"

namespace proprio::data {

enum class FaultKind {
  kImuGap,
  kJointGap,
  kClockJump,
  kStuckEncoder,
  kEncoderSpike,
  kDeadTorque,
  kGyroSaturation,
  kAccSaturation,
};

struct Fault {
  FaultKind kind = FaultKind::kImuGap;
  double t_s = 0.0;         ///< [s] start, from the first IMU stamp, >= 0
  double duration_s = 0.0;  ///< [s] gaps, stuck encoder, dead torque, saturation: > 0
  std::string joint;        ///< stuck encoder, spike, dead torque: a joint of the robot (dead torque: "all" too)
  double value = 0.0;       ///< clock jump [s] > 0; spike [rad] != 0; saturation range > 0 [rad/s or m/s^2]
};

/// The name of a kind as the spec spells it (imu_gap, ...).
const char* faultKindName(FaultKind kind);

/// Reads a spec file (the YAML form above). Throws InputError with the file, line and column of
/// a bad entry (unknown kind or key, missing or out-of-range value).
std::vector<Fault> readFaultSpec(const std::filesystem::path& file);

/// What one fault did to the copy.
struct FaultEffect {
  Fault fault;
  std::size_t imu_rows = 0;    ///< IMU rows removed, moved or changed
  std::size_t joint_rows = 0;  ///< joint rows removed, moved or changed
};

/// A copy of `in` with every fault applied in order. Throws InputError(kBadOption) for a fault
/// that does not fit the log (starts after its end, an unknown joint); `effects` (optional) gets
/// one entry per fault. Errors name `spec_name` (the spec file).
Dataset injectFaults(const Dataset& in, const std::vector<Fault>& faults, std::vector<FaultEffect>* effects = nullptr,
                     const std::string& spec_name = "fault spec");

}  // namespace proprio::data
