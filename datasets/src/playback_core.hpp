// The replay of imu.csv and joints.csv as synchronised samples, over rows that come in chunks:
// one chunk per stream for a dataset in memory (SensorPlayback), a bounded queue of chunks for a
// dataset read from disk (SensorStream). Private to proprio::datasets.
#pragma once

#include <Eigen/Core>
#include <cstddef>

#include "proprio/core/so3.hpp"
#include "proprio/legged/sample.hpp"

namespace proprio::data::detail {

/// Consecutive IMU rows.
struct ImuRows {
  const double* t = nullptr;
  const Vec3* gyro = nullptr;
  const Vec3* acc = nullptr;
  std::size_t rows = 0;
};

/// Consecutive joint rows: row r's joint j at q[j + r * joints] (column-major joints x rows).
struct JointRows {
  const double* t = nullptr;
  const double* q = nullptr;
  const double* qd = nullptr;
  const double* tau = nullptr;
  std::size_t rows = 0;
};

/// Where the rows come from. Each next*() hands over the next chunk of that stream (false at its
/// end or at an error, which failed() then tells); a chunk stays valid until the consumer
/// releases it (the IMU chunk: at the next nextImu(); joint chunks: releaseJoints() releases the
/// oldest one held, at most two are held).
enum class Fetch { kRows, kEnd, kFailed };

/// Replays IMU rows with the joint state at each IMU time: over [max(t_imu_0, t_joint_0),
/// min(t_imu_last, t_joint_last)], linear interpolation between the joint rows around the IMU
/// time (x = (1 - a) x_j + a x_{j+1}, a = (t - t_j) / (t_{j+1} - t_j)), the joint row itself at
/// the last joint time; LeggedSample::joints_dt tells how far apart those two rows are (a hole in
/// joints.csv: the estimators do not use joints interpolated across a gap). Ends early when a
/// stream fails.
template <class Source>
class PlaybackCore {
 public:
  PlaybackCore(Source& source, int num_joints) : src_(source), nj_(num_joints) {}

  bool next(legged::LeggedSample& frame) {
    if (done_) return false;
    if (!started_ && !start()) return finishPlayback();
    for (;;) {
      if (ii_ == imu_.rows) {
        const Fetch f = src_.nextImu(imu_);
        ii_ = 0;
        if (f != Fetch::kRows) return finishPlayback();
      }
      const double t = imu_.t[ii_];
      if (t < t_begin_) {  // before the common span
        ++ii_;
        ++k_;
        continue;
      }
      // Joint rows are strictly increasing and IMU times only grow: advance j monotonically so
      // that t_j <= t < t_{j+1} (or j is the last row and t equals it).
      bool has_next = false;
      for (;;) {
        const Fetch f = nextJointRow();
        if (f == Fetch::kFailed) return finishPlayback();
        has_next = f == Fetch::kRows;
        if (!has_next || nextT() > t) break;
        advanceJoint();
      }
      const double tj = cur_.t[jj_];
      if (!has_next && t > tj) return finishPlayback();  // past the last joint row
      if (frame.q.size() != nj_ || frame.qd.size() != nj_ || frame.tau.size() != nj_) frame.resize(nj_);
      using CMap = Eigen::Map<const Eigen::VectorXd>;
      const auto col = [this](const double* base, std::size_t r) { return CMap(base + r * static_cast<std::size_t>(nj_), nj_); };
      if (has_next) {
        const JointRows& nx = jj_ + 1 < cur_.rows ? cur_ : nxt_;
        const std::size_t jn = jj_ + 1 < cur_.rows ? jj_ + 1 : 0;
        const double a = (t - tj) / (nx.t[jn] - tj);
        const double b = 1.0 - a;
        frame.q.noalias() = b * col(cur_.q, jj_) + a * col(nx.q, jn);
        frame.qd.noalias() = b * col(cur_.qd, jj_) + a * col(nx.qd, jn);
        frame.tau.noalias() = b * col(cur_.tau, jj_) + a * col(nx.tau, jn);
        frame.joints_dt = nx.t[jn] - tj;
      } else {
        frame.joints_dt = 0.0;
        frame.q = col(cur_.q, jj_);
        frame.qd = col(cur_.qd, jj_);
        frame.tau = col(cur_.tau, jj_);
      }
      frame.t = t;
      frame.gyro = imu_.gyro[ii_];
      frame.acc = imu_.acc[ii_];
      frame.has_mag = false;
      ++ii_;
      ++k_;
      return true;
    }
  }

  /// Index (in imu.csv) of the next IMU row.
  std::size_t imuIndex() const { return k_; }

 private:
  bool start() {
    started_ = true;
    if (src_.nextImu(imu_) != Fetch::kRows || src_.nextJoints(cur_) != Fetch::kRows) return false;
    ii_ = 0;
    jj_ = 0;
    t_begin_ = std::max(imu_.t[0], cur_.t[0]);
    return true;
  }
  bool finishPlayback() {
    done_ = true;
    return false;
  }
  /// Makes row j + 1 available (in cur_ or nxt_): kRows, kEnd (j is the last row) or kFailed.
  Fetch nextJointRow() {
    if (jj_ + 1 < cur_.rows || have_nxt_) return Fetch::kRows;
    if (joints_ended_) return Fetch::kEnd;
    const Fetch f = src_.nextJoints(nxt_);
    if (f == Fetch::kRows) {
      have_nxt_ = true;
      return f;
    }
    joints_ended_ = true;
    return f;
  }
  double nextT() const { return jj_ + 1 < cur_.rows ? cur_.t[jj_ + 1] : nxt_.t[0]; }
  void advanceJoint() {
    if (jj_ + 1 < cur_.rows) {
      ++jj_;
      return;
    }
    src_.releaseJoints();  // the chunk of row j
    cur_ = nxt_;
    have_nxt_ = false;
    jj_ = 0;
  }

  Source& src_;
  int nj_;
  bool started_ = false, done_ = false;
  ImuRows imu_;
  std::size_t ii_ = 0;  ///< next row in imu_
  std::size_t k_ = 0;   ///< its index in the file
  double t_begin_ = 0.0;
  JointRows cur_, nxt_;  ///< the chunk of row j, and the next one when j is cur_'s last row
  bool have_nxt_ = false, joints_ended_ = false;
  std::size_t jj_ = 0;  ///< row j in cur_
};

/// The zero-order hold of feet.csv rows onto the samples: advance(t, next_t, take) moves to the
/// latest row at or before t; fill() writes the held row into a sample.
struct FeetHold {
  int legs = 0;
  bool has_force = false, has_contact = false;
  bool held = false;
  double t_row = 0.0;
  Eigen::VectorXd force, contact;  ///< the held row
  void init(int num_legs, bool with_force, bool with_contact) {
    legs = num_legs;
    has_force = with_force;
    has_contact = with_contact;
    force.setZero(with_force ? num_legs : 0);
    contact.setZero(with_contact ? num_legs : 0);
  }
  /// Holds row (t, force[l], contact[l]) (pointers to `legs` values, or null).
  void take(double t, const double* f, const double* c) {
    held = true;
    t_row = t;
    for (int l = 0; l < legs; ++l) {
      if (has_force) force[l] = f[l];
      if (has_contact) contact[l] = c[l];
    }
  }
  void fill(legged::LeggedSample& s) const {
    if (!held) {
      if (s.foot_force.size() != 0) s.foot_force.resize(0);
      if (s.foot_contact.size() != 0) s.foot_contact.resize(0);
      s.feet_dt = 0.0;
      return;
    }
    s.foot_force = force;  // sized once: no allocation after the first held row
    s.foot_contact = contact;
    s.feet_dt = s.t - t_row;
  }
};

}  // namespace proprio::data::detail
