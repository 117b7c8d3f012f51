#include "proprio/legged/stance.hpp"

#include <cmath>

#include "proprio/core/error.hpp"

namespace proprio::legged {

void StanceOptions::validate() const {
  if (!(std::isfinite(merge_gap_s) && merge_gap_s >= 0.0))
    throw InputError(ErrorKind::kBadOption, "terrain.stance", 0, 0, "merge_gap_s must be >= 0 [s]");
  if (!(std::isfinite(merge_max_slide_m) && merge_max_slide_m >= 0.0))
    throw InputError(ErrorKind::kBadOption, "terrain.stance", 0, 0, "merge_max_slide_m must be >= 0 [m] (0: never)");
}

StanceTracker::StanceTracker(int num_legs, const StanceOptions& options)
    : options_((options.validate(), options)), legs_(static_cast<std::size_t>(num_legs)) {}

void StanceTracker::update(double t, const bool* contact, const Vec3* p_w_foot) {
  for (std::size_t l = 0; l < legs_.size(); ++l) {
    StanceState& s = legs_[l];
    const bool was_contact = s.contact;
    s.touchdown = false;
    s.liftoff = false;
    s.contact = contact[l];
    if (contact[l]) {
      const bool hole = s.in_stance && t - s.t_last_contact > options_.merge_gap_s;
      // Back after a drop, elsewhere: the foot stepped, it did not pause.
      const bool slid = s.in_stance && !was_contact && p_w_foot != nullptr && options_.merge_max_slide_m > 0.0 &&
                        (p_w_foot[l].head<2>() - s.p_w_last_contact.head<2>()).norm() > options_.merge_max_slide_m;
      if (hole || slid) {
        // The flag was not seen for longer than a stance may pause (a hole in the data), or the
        // foot came back elsewhere: the stance ends and a new one opens here.
        s.in_stance = false;
        s.liftoff = true;
        s.ended_id = s.id;
        if (slid && !hole) ++slide_splits_;
      }
      if (!s.in_stance) {
        s.in_stance = true;
        s.touchdown = true;
        s.id = next_id_++;
        s.t_touchdown = t;
      }
      s.t_last_contact = t;
      if (p_w_foot != nullptr) s.p_w_last_contact = p_w_foot[l];
    } else if (s.in_stance && t - s.t_last_contact > options_.merge_gap_s) {
      s.in_stance = false;
      s.liftoff = true;
      s.ended_id = s.id;
    }
  }
}

}  // namespace proprio::legged
