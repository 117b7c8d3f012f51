#include "proprio/filter/proprio_filter.hpp"

#include <cmath>
#include <string>

#include "proprio/core/error.hpp"

namespace proprio::filter {

namespace {
void require(bool ok, const std::string& message) {
  if (!ok) throw InputError(ErrorKind::kBadOption, "filter", 0, 0, message);
}

// Gain of a first-order low-pass with cut-off fc [Hz] for one step of dt [s].
double lowPassGain(double fc, double dt) { return 1.0 - std::exp(-2.0 * M_PI * fc * dt); }
}  // namespace

void FilterOptions::validate() const {
  require(gravity_w.allFinite() && gravity_w.norm() > 0.0, "gravity_w must be a finite non-zero vector [m/s^2]");
  require(std::isfinite(max_dt) && max_dt > 0.0, "max_dt must be > 0 [s]");
  require(std::isfinite(imu.domega_cutoff_hz) && imu.domega_cutoff_hz > 0.0, "imu.domega_cutoff_hz must be > 0 [Hz]");
  require(init.rpy.allFinite() && init.gyro_bias.allFinite() && init.position.allFinite() &&
              init.velocity.allFinite(),
          "init: every value must be finite");
  require(std::isfinite(nlo.legodom_acceleration_cutoff_hz) && nlo.legodom_acceleration_cutoff_hz > 0.0,
          "nlo.legodom_acceleration_cutoff_hz must be > 0 [Hz]");
  require(nlo.magnetic_field_w.allFinite() && nlo.magnetic_field_w.norm() > 0.0,
          "nlo.magnetic_field_w must be a finite non-zero vector");
  require(!nlo.use_magnetometer || nlo.magnetic_field_w.normalized().cross(gravity_w.normalized()).norm() > 0.1,
          "nlo.magnetic_field_w must not be (nearly) parallel to gravity");
  contact.validate();
  nlo.validate();
  xkf.validate();
  kf.validate();
}

ProprioFilter::ProprioFilter(std::shared_ptr<const RobotModel> model, const ImuExtrinsics& mount,
                             const FilterOptions& options)
    : model_((options.validate(), std::move(model))),
      mount_(mount),
      options_(options),
      up_w_(-options.gravity_w.normalized()),
      g_(options.gravity_w.norm()),
      kin_(*model_),
      contact_(*model_, options.contact, options.gravity_w.norm()),
      legodom_(*model_),
      nlo_(options.nlo, -options.gravity_w),
      xkf_(options.xkf, -options.gravity_w, options.gravity_w.norm()),
      kf_(options.kf),
      stance_(new bool[static_cast<std::size_t>(model_->numLegs())]()) {}

void ProprioFilter::setInitialState(const Mat3& R_w_b, const Vec3& p_w_b, const Vec3& v_w_b,
                                    const Vec3& gyro_bias_imu) {
  has_initial_state_ = true;
  init_R_ = R_w_b;
  options_.init.position = p_w_b;
  options_.init.velocity = v_w_b;
  options_.init.gyro_bias = gyro_bias_imu;
}

Vec3 ProprioFilter::varAttitude() const {
  return options_.xkf.enabled ? Vec3(xkf_.attitudeCovariance().diagonal()) : Vec3::Zero();
}

Vec3 ProprioFilter::varGyroBias() const {
  return options_.xkf.enabled ? Vec3(xkf_.covariance().diagonal().tail<3>()) : Vec3::Zero();
}

void ProprioFilter::initialize(const FilterInput& in, const Vec3& omega_m_b) {
  const Vec3 bias_b = mount_.R_b_imu * options_.init.gyro_bias;
  omega_b_ = omega_m_b - bias_b;
  domega_b_.setZero();
  f_b_ = options_.imu.lever_arm ? baseSpecificForce(mount_, in.acc, omega_b_, domega_b_) : Vec3(mount_.R_b_imu * in.acc);
  Mat3 R0;
  if (has_initial_state_) {
    R0 = init_R_;
  } else if (options_.init.attitude == InitialAttitude::kRollPitchYaw) {
    R0 = rotationFromRollPitchYaw(options_.init.rpy.x(), options_.init.rpy.y(), options_.init.rpy.z());
  } else {
    R0 = f_b_.norm() > 0.0 ? minimalRotationBetween(f_b_.normalized(), up_w_, Vec3::UnitX()) : Mat3::Identity();
  }
  nlo_.reset(R0, bias_b);
  xkf_.reset(R0, bias_b);
  kf_.reset(options_.init.position, options_.init.velocity);
  R_w_b_ = R0;
  bias_b_ = bias_b;
  omega_m_prev_ = omega_m_b;
  initialized_ = true;
}

void ProprioFilter::legStage(const FilterInput& in, double t) {
  const Vec3 g_b = R_w_b_.transpose() * options_.gravity_w;
  kin_.update(in.q);
  contact_.update(t, in.q, in.qd, in.tau, omega_b_, g_b, &kin_);
  for (int i = 0; i < model_->numLegs(); ++i) stance_[static_cast<std::size_t>(i)] = contact_.leg(i).alpha;
  legodom_.update(in.q, in.qd, omega_b_, stance_.get(), &kin_);
}

bool ProprioFilter::update(const FilterInput& in) {
  const int nj = model_->numJoints();
  const bool finite = std::isfinite(in.t) && in.gyro.allFinite() && in.acc.allFinite() && in.q.size() == nj &&
                      in.qd.size() == nj && in.tau.size() == nj && in.q.allFinite() && in.qd.allFinite() &&
                      in.tau.allFinite() && (in.mag == nullptr || in.mag->allFinite());
  if (!finite || (initialized_ && !(in.t > t_))) {
    ++stats_.rejected_samples;
    return false;
  }
  const Vec3 omega_m_b = baseAngularVelocity(mount_, in.gyro);
  if (!initialized_) {
    initialize(in, omega_m_b);
    t_ = in.t;
    legStage(in, in.t);
    ++stats_.samples;
    return true;
  }
  const double dt = in.t - t_;
  if (dt > options_.max_dt) ++stats_.time_gaps;

  // 1. IMU at the base: domega_b from the low-passed gyro difference, lever arm removed.
  const double a_w = lowPassGain(options_.imu.domega_cutoff_hz, dt);
  domega_b_ += a_w * ((omega_m_b - omega_m_prev_) * (1.0 / dt) - domega_b_);
  omega_m_prev_ = omega_m_b;
  const Vec3 omega_prior = omega_m_b - bias_b_;
  f_b_ = options_.imu.lever_arm ? baseSpecificForce(mount_, in.acc, omega_prior, domega_b_)
                                : Vec3(mount_.R_b_imu * in.acc);

  // 2. Attitude: NLO, then the XKF linearised about it.
  Vec3 y_gravity_b = f_b_;
  if (options_.nlo.remove_legodom_acceleration) y_gravity_b -= a_lo_b_;
  Vec3 mag_b;
  const Vec3* y2_b = nullptr;
  const Vec3* y2_w = nullptr;
  if (options_.nlo.use_magnetometer && in.mag != nullptr) {
    mag_b = mount_.R_b_imu * (*in.mag);
    y2_b = &mag_b;
    y2_w = &options_.nlo.magnetic_field_w;
  }
  if (!nlo_.update(omega_m_b, y_gravity_b, dt, y2_b, y2_w)) ++stats_.nlo_gravity_rejected;
  if (options_.xkf.enabled) {
    if (!xkf_.update(omega_m_b, y_gravity_b, dt, nlo_.rotation(), nlo_.bias())) ++stats_.xkf_rejected;
    stats_.xkf_resets = xkf_.resets();
    R_w_b_ = xkf_.rotation();
    bias_b_ = xkf_.bias();
  } else {
    R_w_b_ = nlo_.rotation();
    bias_b_ = nlo_.bias();
  }
  omega_b_ = omega_m_b - bias_b_;
  t_ = in.t;

  // 3-4. GRF, contact and leg odometry.
  legStage(in, in.t);
  if (options_.nlo.remove_legodom_acceleration) {
    if (legodom_.valid() && v_lo_prev_valid_) {
      const Vec3 a_b = (legodom_.velocity() - v_lo_prev_) / dt + omega_b_.cross(legodom_.velocity());
      a_lo_b_ += lowPassGain(options_.nlo.legodom_acceleration_cutoff_hz, dt) * (a_b - a_lo_b_);
    }
    v_lo_prev_ = legodom_.velocity();
    v_lo_prev_valid_ = legodom_.valid();
  }

  // 5. LTV KF: u = R f + g, z = R v_LO.
  kf_.predict(R_w_b_ * f_b_ + options_.gravity_w, dt);
  if (legodom_.valid()) {
    const Mat3 R_z = kf_.legOdometryCovariance(dt);
    if (kf_.updateVelocity(R_w_b_ * legodom_.velocity(), R_z))
      ++stats_.legodom_updates;
    else
      ++stats_.legodom_rejected;
  } else {
    ++stats_.legodom_missing;
  }
  ++stats_.samples;
  return true;
}

}  // namespace proprio::filter
