#include <cmath>
#include <string>

#include "proprio/core/error.hpp"
#include "proprio/smoother/smoother.hpp"

namespace proprio::smoother {

namespace {
[[noreturn]] void bad(const std::string& what) { throw InputError(ErrorKind::kBadOption, "<options>", 0, 0, what); }
void positive(double v, const char* name) {
  if (!(std::isfinite(v) && v > 0.0)) bad(std::string(name) + " must be a finite number > 0, got " + std::to_string(v));
}
}  // namespace

void SmootherOptions::validate() const {
  if (!gravity_w.allFinite() || gravity_w.norm() <= 0.0) bad("gravity_w must be finite and non-zero");
  positive(keyframe_rate_hz, "keyframe_rate_hz");
  positive(window_s, "window_s");
  if (window_s * keyframe_rate_hz < 1.0 - 1e-9) bad("window_s must hold at least two keyframes (window_s >= 1 / keyframe_rate_hz)");
  positive(domega_cutoff_hz, "domega_cutoff_hz");
  imu.validate();
  positive(reintegrate_gyro_bias, "reintegrate_gyro_bias");
  positive(reintegrate_acc_bias, "reintegrate_acc_bias");
  legodom.validate();
  {
    factors::ContactWeightOptions c = contact;
    if (c.force_threshold <= 0.0) c.force_threshold = 0.0;  // resolved from filter_contact
    c.validate();
  }
  filter_contact.validate();
  if (!(std::isfinite(min_sample_weight) && min_sample_weight >= 0.0 && min_sample_weight < 1.0))
    bad("min_sample_weight must be in [0, 1)");
  positive(prior.roll_pitch_sigma, "prior.roll_pitch_sigma");
  positive(prior.yaw_sigma, "prior.yaw_sigma");
  positive(prior.position_sigma, "prior.position_sigma");
  positive(prior.velocity_sigma, "prior.velocity_sigma");
  positive(prior.gyro_bias_sigma, "prior.gyro_bias_sigma");
  positive(prior.acc_bias_sigma, "prior.acc_bias_sigma");
  if (solver.max_iterations < 1) bad("solver.max_iterations must be >= 1");
  if (solver.batch_max_iterations < 1) bad("solver.batch_max_iterations must be >= 1");
  if (solver.batch_reweight_passes < 0) bad("solver.batch_reweight_passes must be >= 0");
  filter.validate();
}

void requireSuiteSparse() {
  if (!ceres::IsSparseLinearAlgebraLibraryTypeAvailable(ceres::SUITE_SPARSE))
    throw std::runtime_error(
        "this Ceres build has no SuiteSparse: SPARSE_NORMAL_CHOLESKY with SUITE_SPARSE is required by the "
        "smoothers (install libsuitesparse-dev and a Ceres built against it)");
}

}  // namespace proprio::smoother
