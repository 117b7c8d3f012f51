// SensorPlayback: IMU-rate frames with the joint state interpolated at the IMU time stamps.
#include <algorithm>

#include "proprio/datasets/io.hpp"

namespace proprio::data {

SensorPlayback::SensorPlayback(const Dataset& dataset) : ds_(dataset), progress_(dataset.joints_progress.get()) {
  const auto& ti = ds_.imu.t;
  const auto& tj = ds_.joints.t;
  joints_ready_ = tj.size();
  if (progress_) joints_ready_ = progress_->waitFor(1);  // joints.csv is still being read
  if (ti.empty() || tj.empty() || joints_ready_ == 0) return;
  const double t_begin = std::max(ti.front(), tj.front());
  const double t_end = std::min(ti.back(), progress_ ? progress_->lastTime() : tj.back());
  if (t_begin > t_end) return;
  k_begin_ = static_cast<std::size_t>(std::lower_bound(ti.begin(), ti.end(), t_begin) - ti.begin());
  k_end_ = static_cast<std::size_t>(std::upper_bound(ti.begin(), ti.end(), t_end) - ti.begin());
  k_ = k_begin_;
  j_ = 0;
}

std::size_t SensorPlayback::size() const { return k_end_ - k_begin_; }

bool SensorPlayback::next(legged::LeggedSample& frame) {
  if (k_ >= k_end_) return false;
  const double t = ds_.imu.t[k_];
  const auto& tj = ds_.joints.t;
  const std::size_t nj_samples = tj.size();
  // Joint row `row` is final (always, unless joints.csv is still being read: then wait for it;
  // false when its read failed, which ends the playback).
  const auto have = [&](std::size_t row) {
    if (row < joints_ready_) return true;
    joints_ready_ = progress_->waitFor(row + 1);
    return row < joints_ready_;
  };
  // Joint samples are strictly increasing and IMU times only grow: advance j_ monotonically so
  // that tj[j_] <= t < tj[j_ + 1] (or j_ is the last sample and t equals it).
  while (j_ + 1 < nj_samples && have(j_ + 1) && tj[j_ + 1] <= t) ++j_;
  if (j_ + 1 < nj_samples && !have(j_ + 1)) {
    k_ = k_end_;  // the read of joints.csv failed
    return false;
  }
  const auto j = static_cast<Eigen::Index>(j_);
  const auto nj = ds_.joints.q.rows();
  if (frame.q.size() != nj || frame.qd.size() != nj || frame.tau.size() != nj) frame.resize(static_cast<int>(nj));
  if (j_ + 1 < nj_samples) {
    // Linear interpolation: x(t) = (1 - a) x_j + a x_{j+1}, a = (t - t_j) / (t_{j+1} - t_j).
    const double a = (t - tj[j_]) / (tj[j_ + 1] - tj[j_]);
    const double b = 1.0 - a;
    frame.q.noalias() = b * ds_.joints.q.col(j) + a * ds_.joints.q.col(j + 1);
    frame.qd.noalias() = b * ds_.joints.qd.col(j) + a * ds_.joints.qd.col(j + 1);
    frame.tau.noalias() = b * ds_.joints.tau.col(j) + a * ds_.joints.tau.col(j + 1);
  } else {
    frame.q = ds_.joints.q.col(j);
    frame.qd = ds_.joints.qd.col(j);
    frame.tau = ds_.joints.tau.col(j);
  }
  frame.t = t;
  frame.gyro = ds_.imu.gyro[k_];
  frame.acc = ds_.imu.acc[k_];
  frame.has_mag = false;
  ++k_;
  return true;
}

}  // namespace proprio::data
