// Motion faults told from an estimator's own outputs (LeggedEstimate, one call per estimate, no
// allocation after construction): what the sensors cannot show one by one but the estimate
// shows. `proprio run` feeds every accepted sample with its causal estimate (Estimator::estimate(),
// also the batch smoother's streaming window) and reports flight_phases, flight_time_s,
// slip_episodes and slip_samples in run.json.
//  - flight: no leg in contact (n_stance = 0) for at least flight_s: the robot is off the ground
//    (a hop, a lift) and the leg odometry has nothing to give; one count per episode, and the
//    time spent [s]. A trot always has a foot down (duty factor > 0.5).
//  - slip: a stance foot moving in the world. Leg odometry (eq. 8) assumes the stance feet stand
//    still: each stance leg l implies the base velocity v_b^l = -(J_b_foot(q_l) qd_l + omega_b x
//    p_b_foot(q_l)); a foot that slides at v_w_f makes it read R_w_b v_b^l = v_w_b - v_w_f. So with
//    the estimate's v_w_b and R_w_b the foot's world velocity is
//        v_w_f = v_w_b - R_w_b v_b^l,   omega_b = R_b_imu (gyro - gyro_bias)       [m/s]
//    (update(estimate, sample), per stance leg of the estimate), or without the sample the stance
//    feet's mean, v_w_b - legodom_v_w (update(estimate): the combined legs' figure, a weaker test:
//    one of two stance feet sliding at v shows as v / 2). A foot whose horizontal speed (world x, y:
//    a foot sinking into soft ground moves down, legitimately) is above slip_speed_mps for at least
//    slip_s is a slip episode; the estimates with a foot above it are counted too. Touchdown
//    impacts and joint-velocity noise stay below the threshold on a healthy trot
//    (tests/cli/test_faults asserts no warning on the clean logs).
#pragma once

#include <memory>

#include "proprio/core/robot_model.hpp"
#include "proprio/legged/estimator.hpp"
#include "proprio/legged/leg_kinematics_cache.hpp"

namespace proprio::legged {

struct MotionMonitorOptions {
  double flight_s = 0.1;         ///< [s] no contact this long is a flight phase, > 0
  double slip_speed_mps = 0.25;  ///< [m/s] a stance foot's horizontal world speed above this is a slip, > 0
  double slip_s = 0.06;          ///< [s] a slip episode lasts at least this, > 0 (the plain filter on MuJoCo walks: 30 ms episodes of its own velocity error)
  void validate() const;
};

struct MotionHealth {
  long long flight_phases = 0;   ///< episodes of no contact for flight_s
  double flight_time_s = 0.0;    ///< [s] time in those episodes
  long long slip_episodes = 0;   ///< episodes of the stance feet sliding for slip_s
  long long slip_samples = 0;    ///< estimates (with a stance foot) above slip_speed_mps
};

class MotionMonitor {
 public:
  explicit MotionMonitor(const MotionMonitorOptions& options = {});
  /// Per-foot slip detection for `model` (kept by reference), IMU mounted at R_b_imu.
  MotionMonitor(const RobotModel& model, const Mat3& R_b_imu, const MotionMonitorOptions& options = {});
  /// One estimate, in time order (slip: the stance feet's mean velocity).
  void update(const LeggedEstimate& e);
  /// One estimate with the sample it estimated (slip: per stance foot; needs the model).
  void update(const LeggedEstimate& e, const LeggedSample& s);
  const MotionHealth& health() const { return health_; }

 private:
  void step(const LeggedEstimate& e, bool sliding);

  MotionMonitorOptions options_;
  const RobotModel* model_ = nullptr;
  Mat3 R_b_imu_ = Mat3::Identity();
  std::unique_ptr<LegKinematicsCache> kin_;
  MotionHealth health_;
  bool started_ = false;
  double t_prev_ = 0.0;
  bool in_flight_ = false, flight_counted_ = false;
  double flight_start_ = 0.0;
  bool in_slip_ = false, slip_counted_ = false;
  double slip_start_ = 0.0;
};

}  // namespace proprio::legged
