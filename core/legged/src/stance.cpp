#include "proprio/legged/stance.hpp"

#include <cmath>

#include "proprio/core/error.hpp"

namespace proprio::legged {

void StanceOptions::validate() const {
  if (!(std::isfinite(merge_gap_s) && merge_gap_s >= 0.0))
    throw InputError(ErrorKind::kBadOption, "terrain.stance", 0, 0, "merge_gap_s must be >= 0 [s]");
}

StanceTracker::StanceTracker(int num_legs, const StanceOptions& options)
    : options_((options.validate(), options)), legs_(static_cast<std::size_t>(num_legs)) {}

void StanceTracker::update(double t, const bool* contact) {
  for (std::size_t l = 0; l < legs_.size(); ++l) {
    StanceState& s = legs_[l];
    s.touchdown = false;
    s.liftoff = false;
    s.contact = contact[l];
    if (contact[l]) {
      if (s.in_stance && t - s.t_last_contact > options_.merge_gap_s) {
        // The flag was not seen for longer than a stance may pause (a hole in the data): what
        // the foot did in between is unknown, so the stance ends and a new one opens here.
        s.in_stance = false;
        s.liftoff = true;
        s.ended_id = s.id;
      }
      if (!s.in_stance) {
        s.in_stance = true;
        s.touchdown = true;
        s.id = next_id_++;
        s.t_touchdown = t;
      }
      s.t_last_contact = t;
    } else if (s.in_stance && t - s.t_last_contact > options_.merge_gap_s) {
      s.in_stance = false;
      s.liftoff = true;
      s.ended_id = s.id;
    }
  }
}

}  // namespace proprio::legged
