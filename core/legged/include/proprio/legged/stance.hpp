// Stances: the contact detector's per-sample flags (contact.hpp) turned into stance intervals, one
// id per stance of any leg (ids increase over the run). A drop of the flag shorter than
// merge_gap_s (threshold chatter on soft ground) does not end a stance: the stance goes on, the
// samples of the gap are flagged as not in contact. A flag seen again after more than
// merge_gap_s without a sample (a hole in the data) ends the stance and opens a new one at the
// same sample (liftoff and touchdown both set). A foot found again after a drop more than
// merge_max_slide_m (horizontally, world) from where it left the ground has taken a short step
// (a scuff at the start of a swing, a re-placed foot), not paused: that, too, ends the stance and
// opens a new one (when the caller gives the feet's positions). No heap allocation after
// construction.
#pragma once

#include <vector>

#include "proprio/core/so3.hpp"

namespace proprio::legged {

struct StanceOptions {
  /// A contact drop up to this long does not end a stance [s], >= 0 (the few-ms touchdown bounce
  /// before a stance on soft ground, threshold chatter): far shorter than any swing.
  double merge_gap_s = 0.08;
  /// ... unless the foot came back this far from where it left [m], >= 0 (0: never): horizontal
  /// distance between its world positions (the estimate's p_w_b + R_w_b p_b_foot) at the last
  /// contact sample before the drop and the first after it. Measured (300 s trots in place, seed
  /// 1): chatter on the home engine's foam moves the foot by at most 0.4 mm; MuJoCo's feet scuff
  /// the ground 40 ms into a swing and come back 1.0-1.6 cm away (and 1.4 cm higher), which,
  /// merged into the stance, pulled the filter's x by as much at every scuff (-0.84 m in 300 s;
  /// -0.36 m split). The smoothers keep it off (smootherStanceDefaults).
  double merge_max_slide_m = 0.005;
  /// Throws InputError(kBadOption) naming the field.
  void validate() const;
};

/// What one leg is doing at the last sample.
struct StanceState {
  bool in_stance = false;     ///< a stance is open (possibly in a short gap)
  bool contact = false;       ///< the detector's flag at this sample
  bool touchdown = false;     ///< a stance opened at this sample
  bool liftoff = false;       ///< the stance `ended_id` closed at this sample (the flag was off for merge_gap_s)
  long long id = -1;          ///< id of the open (or last) stance
  long long ended_id = -1;    ///< the stance that closed at this sample, when liftoff
  double t_touchdown = 0.0;   ///< [s]
  double t_last_contact = 0.0;  ///< last sample with the flag on [s]
  Vec3 p_w_last_contact = Vec3::Zero();  ///< the foot at that sample (when positions are given) [m]
};

class StanceTracker {
 public:
  StanceTracker(int num_legs, const StanceOptions& options);
  /// One sample at time t [s] with the detector's flags (num_legs entries) and, optionally, the
  /// feet's world positions [m] (num_legs entries; nullptr: no slide check).
  void update(double t, const bool* contact, const Vec3* p_w_foot = nullptr);
  const StanceState& leg(int i) const { return legs_[static_cast<std::size_t>(i)]; }
  int numLegs() const { return static_cast<int>(legs_.size()); }
  long long stancesStarted() const { return next_id_; }
  /// Stances ended at a re-contact because the foot came back elsewhere (merge_max_slide_m).
  long long slideSplits() const { return slide_splits_; }

 private:
  StanceOptions options_;
  std::vector<StanceState> legs_;
  long long next_id_ = 0;
  long long slide_splits_ = 0;
};

}  // namespace proprio::legged
