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
#include <vector>

#include "proprio/datasets/dataset.hpp"
#include "proprio/datasets/outputs.hpp"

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

/// Ground-truth velocity [m/s] at each sample: the file's when present, else central differences.
std::vector<Vec3> groundTruthVelocity(const data::GroundTruthStream& gt);

}  // namespace proprio::eval
