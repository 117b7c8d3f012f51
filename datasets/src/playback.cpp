// SensorPlayback: IMU-rate frames with the joint state interpolated at the IMU time stamps, from a
// dataset in memory (one chunk per stream for the replay that SensorStream runs over chunks read
// from disk).
#include <algorithm>

#include "playback_core.hpp"
#include "proprio/datasets/io.hpp"

namespace proprio::data {

namespace {

/// The dataset's streams as one chunk each.
struct MemorySource {
  const Dataset& ds;
  bool imu_given = false, joints_given = false;
  detail::Fetch nextImu(detail::ImuRows& r) {
    if (imu_given || ds.imu.size() == 0) return detail::Fetch::kEnd;
    imu_given = true;
    r = {ds.imu.t.data(), ds.imu.gyro.data(), ds.imu.acc.data(), ds.imu.size()};
    return detail::Fetch::kRows;
  }
  detail::Fetch nextJoints(detail::JointRows& r) {
    if (joints_given || ds.joints.size() == 0) return detail::Fetch::kEnd;
    joints_given = true;
    r = {ds.joints.t.data(), ds.joints.q.data(), ds.joints.qd.data(), ds.joints.tau.data(), ds.joints.size()};
    return detail::Fetch::kRows;
  }
  void releaseJoints() {}
};

}  // namespace

struct SensorPlayback::Impl {
  MemorySource source;
  detail::PlaybackCore<MemorySource> core;
  const FeetStream* feet = nullptr;
  std::size_t k_feet = 0;  ///< next feet row to hold
  detail::FeetHold hold;
  explicit Impl(const Dataset& ds) : source{ds}, core(source, static_cast<int>(ds.joints.q.rows())) {
    if (ds.feet && ds.feet->size() > 0) {
      feet = &*ds.feet;
      hold.init(static_cast<int>(feet->has_force ? feet->force.rows() : feet->contact.rows()), feet->has_force, feet->has_contact);
    }
  }
};

SensorPlayback::SensorPlayback(const Dataset& dataset) : impl_(std::make_unique<Impl>(dataset)) {
  const auto& ti = dataset.imu.t;
  const auto& tj = dataset.joints.t;
  if (ti.empty() || tj.empty()) return;
  const double t_begin = std::max(ti.front(), tj.front());
  const double t_end = std::min(ti.back(), tj.back());
  if (t_begin > t_end) return;
  const auto k_begin = std::lower_bound(ti.begin(), ti.end(), t_begin);
  const auto k_end = std::upper_bound(ti.begin(), ti.end(), t_end);
  size_ = static_cast<std::size_t>(k_end - k_begin);
}

SensorPlayback::~SensorPlayback() = default;

bool SensorPlayback::next(legged::LeggedSample& frame) {
  Impl& s = *impl_;
  if (!s.core.next(frame)) return false;
  if (s.feet) {
    const FeetStream& f = *s.feet;
    while (s.k_feet < f.size() && f.t[s.k_feet] <= frame.t) {
      const auto k = static_cast<Eigen::Index>(s.k_feet);
      s.hold.take(f.t[s.k_feet], f.has_force ? f.force.col(k).data() : nullptr, f.has_contact ? f.contact.col(k).data() : nullptr);
      ++s.k_feet;
    }
    s.hold.fill(frame);
  }
  return true;
}

std::size_t SensorPlayback::imuIndex() const { return impl_->core.imuIndex(); }

}  // namespace proprio::data
