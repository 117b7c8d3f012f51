#include "proprio/legged/motion_monitor.hpp"

#include <cmath>

#include "proprio/core/error.hpp"

namespace proprio::legged {

void MotionMonitorOptions::validate() const {
  const auto positive = [](double v, const char* what) {
    if (!(std::isfinite(v) && v > 0.0))
      throw InputError(ErrorKind::kBadOption, "motion_monitor", 0, 0, std::string(what) + " must be > 0");
  };
  positive(flight_s, "flight_s [s]");
  positive(slip_speed_mps, "slip_speed_mps [m/s]");
  positive(slip_s, "slip_s [s]");
}

MotionMonitor::MotionMonitor(const MotionMonitorOptions& options) : options_((options.validate(), options)) {}

MotionMonitor::MotionMonitor(const RobotModel& model, const Mat3& R_b_imu, const MotionMonitorOptions& options)
    : options_((options.validate(), options)),
      model_(&model),
      R_b_imu_(R_b_imu),
      kin_(std::make_unique<LegKinematicsCache>(model)) {}

void MotionMonitor::update(const LeggedEstimate& e) {
  step(e, e.n_stance > 0 && (e.v_w_b - e.legodom_v_w).head<2>().norm() > options_.slip_speed_mps);
}

void MotionMonitor::update(const LeggedEstimate& e, const LeggedSample& s) {
  if (kin_ == nullptr || s.q.size() != model_->numJoints() || e.legs.size() != static_cast<std::size_t>(model_->numLegs())) {
    update(e);
    return;
  }
  bool sliding = false;
  if (e.n_stance > 0) {
    kin_->update(s.q);
    kin_->updateBaseVelocities(s.qd, R_b_imu_ * (s.gyro - e.gyro_bias));
    for (int l = 0; l < model_->numLegs(); ++l) {
      if (!e.legs[static_cast<std::size_t>(l)].contact) continue;
      const Vec3 v_w_f = e.v_w_b - e.R_w_b * kin_->baseVelocity(l);
      if (v_w_f.head<2>().norm() > options_.slip_speed_mps) sliding = true;
    }
  }
  step(e, sliding);
}

void MotionMonitor::step(const LeggedEstimate& e, bool sliding) {
  const double dt = started_ ? e.t - t_prev_ : 0.0;
  // Flight: n_stance = 0 from flight_start_ on.
  if (e.n_stance == 0) {
    if (!in_flight_) {
      in_flight_ = true;
      flight_counted_ = false;
      flight_start_ = e.t;
    } else if (dt > 0.0 && flight_counted_) {
      health_.flight_time_s += dt;
    }
    if (!flight_counted_ && e.t - flight_start_ >= options_.flight_s) {
      flight_counted_ = true;
      ++health_.flight_phases;
      health_.flight_time_s += e.t - flight_start_;
    }
  } else {
    in_flight_ = false;
  }
  if (sliding) {
    ++health_.slip_samples;
    if (!in_slip_) {
      in_slip_ = true;
      slip_counted_ = false;
      slip_start_ = e.t;
    }
    if (!slip_counted_ && e.t - slip_start_ >= options_.slip_s) {
      slip_counted_ = true;
      ++health_.slip_episodes;
    }
  } else {
    in_slip_ = false;
  }
  t_prev_ = e.t;
  started_ = true;
}

}  // namespace proprio::legged
