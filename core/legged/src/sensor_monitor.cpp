#include "proprio/legged/sensor_monitor.hpp"

#include <algorithm>
#include <cmath>
#include <utility>

#include "proprio/core/error.hpp"

namespace proprio::legged {

void SensorMonitorOptions::validate() const {
  if (!(std::isfinite(flat_s) && flat_s > 0.0))
    throw InputError(ErrorKind::kBadOption, "sensor_monitor", 0, 0, "flat_s must be > 0 [s]");
  if (!(std::isfinite(max_joint_rate) && max_joint_rate > 0.0))
    throw InputError(ErrorKind::kBadOption, "sensor_monitor", 0, 0, "max_joint_rate must be > 0 [rad/s]");
  if (!(std::isfinite(warmup_s) && warmup_s >= 0.0))
    throw InputError(ErrorKind::kBadOption, "sensor_monitor", 0, 0, "warmup_s must be >= 0 [s]");
  if (!(std::isfinite(stuck_s) && stuck_s > 0.0))
    throw InputError(ErrorKind::kBadOption, "sensor_monitor", 0, 0, "stuck_s must be > 0 [s]");
  if (!(std::isfinite(stuck_own_motion_rad) && stuck_own_motion_rad > 0.0))
    throw InputError(ErrorKind::kBadOption, "sensor_monitor", 0, 0, "stuck_own_motion_rad must be > 0 [rad]");
  if (!(std::isfinite(stuck_leg_motion_rad) && stuck_leg_motion_rad > 0.0))
    throw InputError(ErrorKind::kBadOption, "sensor_monitor", 0, 0, "stuck_leg_motion_rad must be > 0 [rad]");
  if (saturation_repeats < 2)
    throw InputError(ErrorKind::kBadOption, "sensor_monitor", 0, 0, "saturation_repeats must be >= 2");
}

SensorMonitor::SensorMonitor(int num_joints, const SensorMonitorOptions& options)
    : SensorMonitor(num_joints, std::vector<int>(static_cast<std::size_t>(std::max(num_joints, 0)), -1), options) {}

SensorMonitor::SensorMonitor(int num_joints, std::vector<int> joint_leg, const SensorMonitorOptions& options)
    : options_((options.validate(), options)),
      nj_(num_joints),
      tau_(static_cast<std::size_t>(num_joints)),
      q_prev_(Eigen::VectorXd::Zero(num_joints)),
      joint_leg_(std::move(joint_leg)),
      leg_motion_(static_cast<std::size_t>(num_joints), 0.0),
      dq_abs_(static_cast<std::size_t>(num_joints), 0.0),
      stuck_start_(static_cast<std::size_t>(num_joints), 0.0),
      recent_(static_cast<std::size_t>(num_joints), 0.0),
      recent_at_start_(static_cast<std::size_t>(num_joints), 0.0),
      stuck_reported_(static_cast<std::size_t>(num_joints), false),
      tau_seen_(static_cast<std::size_t>(num_joints), false) {
  if (joint_leg_.size() != static_cast<std::size_t>(num_joints))
    throw InputError(ErrorKind::kBadOption, "sensor_monitor", 0, 0, "joint_leg must have one entry per joint");
}

bool SensorMonitor::flatRun(Channel& c, double t, bool flat) {
  if (!flat) {
    c.in_run = false;
    c.reported = false;
    return false;
  }
  if (!c.in_run) {
    c.in_run = true;
    c.reported = false;
    c.run_start = t;
  }
  if (!c.reported && t - c.run_start >= options_.flat_s) {
    c.reported = true;
    return true;
  }
  return false;
}

void SensorMonitor::update(const LeggedSample& s) {
  if (s.q.size() != nj_ || s.tau.size() != nj_) return;
  for (int a = 0; a < 6; ++a) {
    Channel& c = imu_[a];
    const double v = a < 3 ? s.gyro[a] : s.acc[a - 3];
    // Repeats of the previous value at the axis' largest magnitude so far.
    // (Not in the first warmup_s: the largest magnitude so far is still the first readings'.)
    const bool at_extreme = started_ && s.t - t_first_ >= options_.warmup_s && v == c.last && v != 0.0 &&
                            std::abs(v) >= c.max_abs;
    c.repeats = at_extreme ? c.repeats + 1 : 1;
    if (c.repeats == options_.saturation_repeats) ++health_.imu_saturations;
    c.last = v;
    c.max_abs = std::max(c.max_abs, std::abs(v));
  }
  const double dt = s.t - t_prev_;
  for (int j = 0; j < nj_; ++j) {
    const auto ju = static_cast<std::size_t>(j);
    const double tau = s.tau[j];
    if (flatRun(tau_[ju], s.t, tau_seen_[ju] && tau == 0.0)) ++health_.dead_torques;
    if (tau != 0.0) tau_seen_[ju] = true;
    // A spike: a step in q no actuator makes, over a step that is not a hole in the data.
    if (started_ && dt > 0.0 && s.joints_dt <= 0.05 && std::abs(s.q[j] - q_prev_[j]) > options_.max_joint_rate * std::max(dt, 1e-3))
      ++health_.encoder_spikes;
  }
  // Stuck encoder: q_j exactly as at the previous sample, for stuck_s, after the joint was moving
  // (recent motion at the run's start) while the other joints of its leg moved by
  // stuck_leg_motion_rad (a hole in the joint stream restarts every run).
  const bool joints_ok = started_ && dt > 0.0 && s.joints_dt <= 0.05;
  const double decay = joints_ok ? std::exp(-dt / options_.stuck_s) : 0.0;
  for (int j = 0; j < nj_; ++j) {
    const auto ju = static_cast<std::size_t>(j);
    dq_abs_[ju] = joints_ok ? std::abs(s.q[j] - q_prev_[j]) : 0.0;
  }
  for (int j = 0; j < nj_; ++j) {
    const auto ju = static_cast<std::size_t>(j);
    if (joint_leg_[ju] < 0) continue;
    if (!joints_ok || s.q[j] != q_prev_[j]) {
      recent_[ju] = decay * recent_[ju] + dq_abs_[ju];
      recent_at_start_[ju] = recent_[ju];
      stuck_start_[ju] = s.t;
      leg_motion_[ju] = 0.0;
      stuck_reported_[ju] = false;
      continue;
    }
    recent_[ju] *= decay;
    for (int i = 0; i < nj_; ++i)
      if (i != j && joint_leg_[static_cast<std::size_t>(i)] == joint_leg_[ju]) leg_motion_[ju] += dq_abs_[static_cast<std::size_t>(i)];
    if (!stuck_reported_[ju] && s.t - stuck_start_[ju] >= options_.stuck_s &&
        recent_at_start_[ju] >= options_.stuck_own_motion_rad && leg_motion_[ju] >= options_.stuck_leg_motion_rad) {
      stuck_reported_[ju] = true;
      ++health_.stuck_encoders;
    }
  }
  q_prev_ = s.q;
  t_prev_ = s.t;
  if (!started_) t_first_ = s.t;
  started_ = true;
}

}  // namespace proprio::legged
