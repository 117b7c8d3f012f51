// Associating an estimate with ground truth by time (docs/evaluation.md, "Association").
//
// Ground truth (250 Hz) is the reference grid: the estimate (1 kHz) is interpolated at every
// ground-truth stamp t_g that lies inside the estimate's span [t_est_first, t_est_last]:
//   with t_k <= t_g <= t_k+1 and u = (t_g - t_k) / (t_k+1 - t_k),
//   p, v, variances: linear  x = (1 - u) x_k + u x_k+1;  attitude: slerp(q_k, q_k+1, u).
// A stamp equal to an estimate stamp takes that sample as it is. A stamp whose enclosing estimate
// step is longer than max_gap_s is skipped (counted in `skipped_in_gap`): nothing is
// interpolated across a hole in the estimate.
// Ground-truth velocity is the file's v_w_b when present, otherwise the central difference of
// the ground-truth positions (one-sided at the ends).
#pragma once

#include <cstddef>
#include <functional>
#include <vector>

#include "proprio/datasets/dataset.hpp"
#include "proprio/datasets/outputs.hpp"
#include "proprio/datasets/stream.hpp"

namespace proprio::eval {

struct AssociatedTrajectory {
  std::vector<double> t;  ///< ground-truth stamps used [s]
  std::vector<Vec3> p_est, v_est, p_gt, v_gt;  ///< world frames of the estimate / of the truth
  std::vector<Quat> q_est, q_gt;
  std::vector<Vec3> var_p, var_v;  ///< interpolated covariance diagonals (empty when absent)
  bool gt_velocity_from_file = false;
  std::size_t gt_total = 0;            ///< ground-truth samples in the file
  std::size_t skipped_outside = 0;     ///< outside the estimate's span
  std::size_t skipped_in_gap = 0;      ///< inside a gap of the estimate longer than max_gap_s
  std::size_t size() const { return t.size(); }
};

/// Interpolates `est` at the stamps of `gt` as described above. Throws std::invalid_argument on
/// inconsistent sizes or max_gap_s <= 0.
AssociatedTrajectory associate(const data::GroundTruthStream& gt, const data::Trajectory& est, double max_gap_s);

/// One sample of an estimate, as the association reads it (var_p, var_v: zero when absent).
struct EstimateSample {
  double t = 0.0;
  Vec3 p_w_b = Vec3::Zero(), v_w_b = Vec3::Zero();
  Quat q_w_b = Quat::Identity();
  Vec3 var_p = Vec3::Zero(), var_v = Vec3::Zero();
};

/// One associated sample (a row of AssociatedTrajectory).
struct AssociatedSample {
  double t = 0.0;
  Vec3 p_est = Vec3::Zero(), v_est = Vec3::Zero(), p_gt = Vec3::Zero(), v_gt = Vec3::Zero();
  Quat q_est = Quat::Identity(), q_gt = Quat::Identity();
  Vec3 var_p = Vec3::Zero(), var_v = Vec3::Zero();
};

/// associate() over streams: the estimate's samples are added in time order, the ground truth is
/// pulled from `gt` as far as they reach (one sample ahead), and every associated sample goes to
/// `emit` as soon as it is settled (a ground-truth stamp t_g once an estimate after t_g has
/// arrived, the rest at finish()). The same samples, bit for bit, as associate(). Memory: O(1).
class Associator {
 public:
  Associator(data::GroundTruthSource& gt, double max_gap_s, std::function<void(const AssociatedSample&)> emit);
  void add(const EstimateSample& e);
  /// After the last estimate: settles the ground truth left (reading it to its end).
  void finish();
  std::size_t gtTotal() const { return gt_total_; }
  std::size_t used() const { return used_; }
  std::size_t skippedOutside() const { return skipped_outside_; }
  std::size_t skippedInGap() const { return skipped_in_gap_; }
  bool gtVelocityFromFile() const { return gt_.hasVelocity(); }

 private:
  /// Makes cur_ the next ground-truth sample (with next_ one ahead for the central difference);
  /// false at the end.
  bool advanceGroundTruth();
  Vec3 groundTruthVelocity() const;
  void settle(const EstimateSample& k, const EstimateSample& k1);

  data::GroundTruthSource& gt_;
  double max_gap_s_;
  std::function<void(const AssociatedSample&)> emit_;
  data::GroundTruthSample prev_, cur_, next_;
  bool have_prev_ = false, have_cur_ = false, have_next_ = false, started_ = false;
  EstimateSample last_;  ///< the latest estimate sample
  bool have_est_ = false;
  std::size_t gt_total_ = 0, used_ = 0, skipped_outside_ = 0, skipped_in_gap_ = 0;
};

/// Ground-truth velocity [m/s] at each sample: the file's when present, else central differences.
std::vector<Vec3> groundTruthVelocity(const data::GroundTruthStream& gt);

}  // namespace proprio::eval
