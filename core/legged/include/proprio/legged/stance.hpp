// Stances: the contact detector's per-sample flags (contact.hpp) turned into stance intervals, one
// id per stance of any leg (ids increase over the run). A drop of the flag shorter than
// merge_gap_s (threshold chatter on soft ground) does not end a stance: the stance goes on, the
// samples of the gap are flagged as not in contact. A flag seen again after more than
// merge_gap_s without a sample (a hole in the data) ends the stance and opens a new one at the
// same sample (liftoff and touchdown both set). No heap allocation after construction.
#pragma once

#include <vector>

namespace proprio::legged {

struct StanceOptions {
  /// A contact drop up to this long does not end a stance [s], >= 0 (the few-ms touchdown bounce
  /// before a stance on soft ground, threshold chatter): far shorter than any swing.
  double merge_gap_s = 0.08;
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
};

class StanceTracker {
 public:
  StanceTracker(int num_legs, const StanceOptions& options);
  /// One sample at time t [s] with the detector's flags (num_legs entries).
  void update(double t, const bool* contact);
  const StanceState& leg(int i) const { return legs_[static_cast<std::size_t>(i)]; }
  int numLegs() const { return static_cast<int>(legs_.size()); }
  long long stancesStarted() const { return next_id_; }

 private:
  StanceOptions options_;
  std::vector<StanceState> legs_;
  long long next_id_ = 0;
};

}  // namespace proprio::legged
