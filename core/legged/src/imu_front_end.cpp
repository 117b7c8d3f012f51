#include "proprio/legged/imu_front_end.hpp"

#include <cmath>
#include <numbers>
#include <string>

#include "proprio/core/error.hpp"
#include "proprio/legged/initial_state.hpp"

namespace proprio::legged {

namespace {
void require(bool ok, const std::string& message) {
  if (!ok) throw InputError(ErrorKind::kBadOption, "imu", 0, 0, message);
}
}  // namespace

void ImuFrontEndOptions::validate() const {
  require(std::isfinite(domega_cutoff_hz) && domega_cutoff_hz > 0.0, "domega_cutoff_hz must be > 0 [Hz]");
}

double lowPassGain(double cutoff_hz, double dt) { return 1.0 - std::exp(-2.0 * std::numbers::pi * cutoff_hz * dt); }

ImuFrontEnd::ImuFrontEnd(const ImuExtrinsics& mount, const ImuFrontEndOptions& options)
    : mount_(mount), options_((options.validate(), options)) {}

void ImuFrontEnd::reset(const Vec3& gyro) {
  omega_m_prev_ = measuredRate(gyro);
  domega_b_.setZero();
}

void ImuFrontEnd::update(const Vec3& gyro, double dt) {
  const Vec3 omega_m_b = measuredRate(gyro);
  const double a = lowPassGain(options_.domega_cutoff_hz, dt);
  domega_b_ += a * ((omega_m_b - omega_m_prev_) * (1.0 / dt) - domega_b_);
  omega_m_prev_ = omega_m_b;
}

Vec3 ImuFrontEnd::specificForce(const Vec3& acc, const Vec3& omega_b) const {
  return options_.lever_arm ? baseSpecificForce(mount_, acc, omega_b, domega_b_) : Vec3(mount_.R_b_imu * acc);
}

Mat3 tiltFromSpecificForce(const Vec3& f_b, const Vec3& up_w) {
  if (!(f_b.norm() > 0.0)) return Mat3::Identity();
  return minimalRotationBetween(f_b.normalized(), up_w, Vec3::UnitX());
}

void InitialStateOptions::validate() const {
  if (!(rpy.allFinite() && gyro_bias.allFinite() && position.allFinite() && velocity.allFinite()))
    throw InputError(ErrorKind::kBadOption, "init", 0, 0, "every value must be finite");
}

Mat3 initialAttitude(const InitialStateOptions& options, const Vec3& f_b, const Vec3& up_w) {
  if (options.attitude == InitialAttitude::kRollPitchYaw)
    return rotationFromRollPitchYaw(options.rpy.x(), options.rpy.y(), options.rpy.z());
  return tiltFromSpecificForce(f_b, up_w);
}

}  // namespace proprio::legged
