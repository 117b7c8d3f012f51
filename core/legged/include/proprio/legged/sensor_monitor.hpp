// Sensor health from the samples themselves: faults that pass every range check but no healthy
// sensor produces. Fed the same samples as an estimator (one call per sample, no allocation after
// construction); counts events, one per fault episode and channel:
//  - saturation: a gyro or accelerometer axis reading its largest magnitude so far on
//    saturation_repeats samples in a row, exactly (a clipped reading: a live sensor's peak is not
//    repeated to the last digit, a quantised sensor at rest does not sit at its extreme);
//  - dead torque: a joint torque exactly 0 for at least flat_s after it read non-zero (a channel
//    that died or a driver that stopped reporting; a loaded leg never reads exactly 0);
//  - encoder spike: a joint angle step that would need more than max_joint_rate (a corrupt count;
//    actuators of legged robots turn at most about 30 rad/s).
//  - stuck encoder: a joint angle reading exactly one value for at least stuck_s although the
//    joint was moving when the run began (its recent motion m_j >= stuck_own_motion_rad, m_j the
//    sum of |dq_j| with weights exp(-age / stuck_s)) and the other joints of its leg together
//    move by at least stuck_leg_motion_rad over the run (sum of |dq|): a quantised encoder on a
//    still joint reads one value for seconds (HyQ's HAA joints in a trot in place: 5 counts over
//    20 s), a moving joint at a reversal for a few tens of ms. Needs the joints' legs (the
//    constructor's joint_leg); without it, not detected.
#pragma once

#include <Eigen/Core>
#include <vector>

#include "proprio/legged/sample.hpp"

namespace proprio::legged {

struct SensorMonitorOptions {
  double flat_s = 0.05;           ///< [s] a torque exactly 0 this long is a dead channel, > 0
  int saturation_repeats = 3;     ///< samples in a row at an axis' extreme: saturated, >= 2
  double warmup_s = 1.0;          ///< [s] no saturation counted before (the extremes are still forming), >= 0
  double max_joint_rate = 200.0;  ///< [rad/s] a larger q step per second is a spike, > 0
  double stuck_s = 0.2;           ///< [s] one exact q value this long (its leg moving) is a stuck encoder, > 0
  double stuck_leg_motion_rad = 0.05;  ///< [rad] the leg's other joints' motion (sum of |dq|) over that run, > 0
  double stuck_own_motion_rad = 0.02;  ///< [rad] the joint's own recent motion when the run began, > 0
  void validate() const;
};

struct SensorHealth {
  long long imu_saturations = 0;  ///< episodes of a gyro or accelerometer axis clipped
  long long dead_torques = 0;     ///< episodes of a joint torque reading exactly 0
  long long encoder_spikes = 0;   ///< joint angle steps faster than max_joint_rate
  long long stuck_encoders = 0;   ///< episodes of a joint angle frozen while its leg moves
};

class SensorMonitor {
 public:
  SensorMonitor(int num_joints, const SensorMonitorOptions& options = {});
  /// joint_leg[j]: the leg of joint j (-1: none); a stuck encoder is told by its leg's motion.
  SensorMonitor(int num_joints, std::vector<int> joint_leg, const SensorMonitorOptions& options = {});
  /// One sample (valid ones only: LeggedSample::valid).
  void update(const LeggedSample& s);
  const SensorHealth& health() const { return health_; }

 private:
  struct Channel {
    double last = 0.0;
    double max_abs = 0.0;
    double run_start = 0.0;  ///< [s] when the current run of one exact value began
    bool in_run = false;
    bool reported = false;   ///< the current run was counted
    int repeats = 0;         ///< samples in a row at the extreme
  };
  /// A run of samples where `flat` holds (an exact repeat) long enough: true once per run.
  bool flatRun(Channel& c, double t, bool flat);

  SensorMonitorOptions options_;
  int nj_;
  bool started_ = false;
  double t_prev_ = 0.0, t_first_ = 0.0;
  Channel imu_[6];
  std::vector<Channel> tau_;
  Eigen::VectorXd q_prev_;
  std::vector<int> joint_leg_;
  std::vector<double> leg_motion_;   ///< per joint: the other joints of its leg, sum of |dq| since its run began [rad]
  std::vector<double> dq_abs_;       ///< per joint: |dq| of this sample [rad]
  std::vector<double> stuck_start_;  ///< per joint: [s] when its current exact value began
  std::vector<double> recent_;       ///< per joint: sum of |dq| weighted by exp(-age / stuck_s) [rad]
  std::vector<double> recent_at_start_;  ///< per joint: recent_ when its current run began [rad]
  std::vector<bool> stuck_reported_;
  std::vector<bool> tau_seen_;
  SensorHealth health_;
};

}  // namespace proprio::legged
