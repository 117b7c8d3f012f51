#include "proprio/filter/proprio_filter.hpp"

#include <algorithm>
#include <cmath>
#include <string>

#include "proprio/core/error.hpp"

namespace proprio::filter {

namespace {
void require(bool ok, const std::string& message) {
  if (!ok) throw InputError(ErrorKind::kBadOption, "filter", 0, 0, message);
}

using legged::lowPassGain;

/// Stances with fewer contact samples (a touchdown bounce) do not become a spot's reference height.
constexpr int kMinReferenceSamples = 10;
}  // namespace

FilterOptions FilterOptions::terrainAware() {
  FilterOptions o;
  o.terrain.enabled = true;
  o.contact.inertia = true;
  return o;
}

void FilterOptions::validate() const {
  require(gravity_w.allFinite() && gravity_w.norm() > 0.0, "gravity_w must be a finite non-zero vector [m/s^2]");
  gap.validate();
  imu.validate();
  init.validate();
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
  if (terrain.enabled) {
    terrain.TerrainKfOptions::validate();
    terrain.stance.validate();
    require(std::isfinite(terrain.sample_rate_hz) && terrain.sample_rate_hz > 0.0, "terrain.sample_rate_hz must be > 0 [Hz]");
  }
}

ProprioFilter::ProprioFilter(std::shared_ptr<const RobotModel> model, const ImuExtrinsics& mount,
                             const FilterOptions& options)
    : model_((options.validate(), std::move(model))),
      mount_(mount),
      options_(options),
      up_w_(-options.gravity_w.normalized()),
      g_(options.gravity_w.norm()),
      imu_(mount, options.imu),
      kin_(*model_),
      contact_(*model_, options.contact, options.gravity_w.norm()),
      legodom_(*model_),
      nlo_(options.nlo, -options.gravity_w),
      xkf_(options.xkf, -options.gravity_w, options.gravity_w.norm()),
      kf_(options.kf),
      stance_(new bool[static_cast<std::size_t>(model_->numLegs())]()),
      feet_w_(std::make_unique<Vec3[]>(static_cast<std::size_t>(model_->numLegs()))),
      tracker_(model_->numLegs(), options.terrain.stance),
      leg_terrain_(static_cast<std::size_t>(model_->numLegs())),
      leg_estimates_(static_cast<std::size_t>(model_->numLegs())) {
  estimate_.legs = leg_estimates_;
  if (options_.terrain.enabled) {
    tkf_ = std::make_unique<TerrainKalmanFilter>(model_->numLegs(), options_.terrain, options_.kf.initial_position_sigma,
                                                 options_.kf.initial_velocity_sigma, options_.kf.acc_noise_density);
    finished_.reserve(static_cast<std::size_t>(4 * model_->numLegs()));
  }
}

void ProprioFilter::setInitialState(const legged::InitialState& state) {
  has_initial_state_ = true;
  initial_state_ = state;
}

Vec3 ProprioFilter::varAttitude() const {
  return options_.xkf.enabled ? Vec3(xkf_.attitudeCovariance().diagonal()) : Vec3::Zero();
}

Vec3 ProprioFilter::varGyroBias() const {
  return options_.xkf.enabled ? Vec3(xkf_.covariance().diagonal().tail<3>()) : Vec3::Zero();
}

void ProprioFilter::initialize(const legged::LeggedSample& in) {
  imu_.reset(in.gyro);
  const Vec3 gyro_bias = has_initial_state_ ? initial_state_.gyro_bias_imu : options_.init.gyro_bias;
  const Vec3 bias_b = mount_.R_b_imu * gyro_bias;
  omega_b_ = imu_.lastMeasuredRate() - bias_b;
  f_b_ = imu_.specificForce(in.acc, omega_b_);
  const Mat3 R0 = has_initial_state_ ? initial_state_.R_w_b : legged::initialAttitude(options_.init, f_b_, up_w_);
  nlo_.reset(R0, bias_b);
  xkf_.reset(R0, bias_b);
  const Vec3 p0 = has_initial_state_ ? initial_state_.p_w_b : options_.init.position;
  const Vec3 v0 = has_initial_state_ ? initial_state_.v_w_b : options_.init.velocity;
  kf_.reset(p0, v0);
  if (tkf_) tkf_->reset(p0, v0);
  R_w_b_ = R0;
  bias_b_ = bias_b;
  initialized_ = true;
}

void ProprioFilter::legStage(const legged::LeggedSample& in) {
  const Vec3 g_b = R_w_b_.transpose() * options_.gravity_w;
  kin_.update(in.q);
  BaseMotion base;  // the base's measured motion, for the GRF with the legs' inertia (contact.inertia)
  base.omega_b = omega_b_;
  base.domega_b = imu_.angularAcceleration();
  base.f_b = f_b_;
  contact_.update(in, base, g_b, &kin_);
  for (int i = 0; i < model_->numLegs(); ++i) stance_[static_cast<std::size_t>(i)] = contact_.leg(i).alpha;
  legodom_.update(in.q, in.qd, omega_b_, stance_.get(), &kin_);
}

bool ProprioFilter::update(const legged::LeggedSample& in) {
  if (!in.valid(model_->numJoints()) || (initialized_ && !(in.t > t_))) {
    ++stats_.rejected_samples;
    return false;
  }
  if (!initialized_) {
    initialize(in);
    t_ = in.t;
    legStage(in);
    guard(in);
    ++stats_.samples;
    return true;
  }
  step(in);
  guard(in);
  ++stats_.samples;
  return true;
}

bool ProprioFilter::stateFinite() const {
  return R_w_b_.allFinite() && bias_b_.allFinite() && position().allFinite() && velocity().allFinite() &&
         varPosition().allFinite() && varVelocity().allFinite() && varAttitude().allFinite();
}

void ProprioFilter::guard(const legged::LeggedSample& in) {
  // Never a non-finite output: a state that is not finite (a numerical fault no input gate
  // caught) restarts from the last finite one, with the initial covariances, and is counted.
  if (stateFinite()) {
    good_ = {R_w_b_, bias_b_, position(), velocity()};
    return;
  }
  ++stats_.nonfinite_resets;
  imu_.reset(in.gyro);
  nlo_.reset(good_.R_w_b, good_.bias_b);
  xkf_.reset(good_.R_w_b, good_.bias_b);
  kf_.reset(good_.p_w_b, good_.v_w_b);
  if (tkf_) tkf_->reset(good_.p_w_b, good_.v_w_b);
  R_w_b_ = good_.R_w_b;
  bias_b_ = good_.bias_b;
  omega_b_ = imu_.lastMeasuredRate() - bias_b_;
  f_b_ = -(R_w_b_.transpose() * options_.gravity_w);
  a_lo_b_.setZero();
  v_lo_prev_valid_ = false;
}

void ProprioFilter::step(const legged::LeggedSample& in) {
  const double dt = in.t - t_;
  // A hole in the IMU stream is held across (legged/gap.hpp), not integrated as one step: the
  // attitude and the velocity are kept, the position moves with the velocity, the covariances
  // grow with the hold's random walks; the filtered derivatives restart after it.
  const bool gap = options_.gap.isGap(dt);
  if (gap) {
    ++stats_.time_gaps;
    stats_.gap_time_s += dt;
    stats_.longest_gap_s = std::max(stats_.longest_gap_s, dt);
    imu_.reset(in.gyro);
    v_lo_prev_valid_ = false;
  } else {
    // 1. IMU at the base: domega_b from the low-passed gyro difference, lever arm removed.
    imu_.update(in.gyro, dt);
  }
  const Vec3& omega_m_b = imu_.lastMeasuredRate();
  f_b_ = imu_.specificForce(in.acc, omega_m_b - bias_b_);
  if (!gap)
    attitudeStage(in, omega_m_b, dt);  // 2. NLO, then the XKF
  else if (options_.xkf.enabled)
    xkf_.hold(dt, options_.gap.attitude_walk);  // attitude and bias kept (the NLO's too)
  omega_b_ = omega_m_b - bias_b_;
  t_ = in.t;

  // 3-4. GRF, contact and leg odometry; none from joints interpolated across a hole in the
  // joint stream (the stances end, stance.hpp, and the KF predicts on the IMU alone).
  const bool joints = !options_.gap.isGap(in.joints_dt);
  if (joints)
    legStage(in);
  else
    ++stats_.joint_gap_samples;
  const bool lo_valid = joints && legodom_.valid();
  if (options_.nlo.remove_legodom_acceleration) {
    if (lo_valid && v_lo_prev_valid_) {
      const Vec3 a_b = (legodom_.velocity() - v_lo_prev_) / dt + omega_b_.cross(legodom_.velocity());
      a_lo_b_ += lowPassGain(options_.nlo.legodom_acceleration_cutoff_hz, dt) * (a_b - a_lo_b_);
    }
    v_lo_prev_ = legodom_.velocity();
    v_lo_prev_valid_ = lo_valid;
  }

  // 5. LTV KF: u = R f + g, z = R v_LO (terrain-aware: footholds and the contact points instead);
  // across a gap the constant-velocity hold instead of the prediction.
  const Vec3 u_w = R_w_b_ * f_b_ + options_.gravity_w;
  if (tkf_) {
    if (gap)
      tkf_->hold(dt, options_.gap.velocity_walk);
    else
      tkf_->predict(u_w, dt);
    if (joints) terrainStage(in, dt);
    return;
  }
  if (gap)
    kf_.hold(dt, options_.gap.velocity_walk);
  else
    kf_.predict(u_w, dt);
  if (lo_valid) {
    // One sample's noise: the step after a gap is one sample, not the gap's length.
    const Mat3 R_z = kf_.legOdometryCovariance(std::min(dt, options_.gap.max_dt_s));
    if (kf_.updateVelocity(R_w_b_ * legodom_.velocity(), R_z))
      ++stats_.legodom_updates;
    else
      ++stats_.legodom_rejected;
  } else {
    ++stats_.legodom_missing;
  }
}

void ProprioFilter::attitudeStage(const legged::LeggedSample& in, const Vec3& omega_m_b, double dt) {
  // 2. Attitude: NLO, then the XKF linearised about it.
  Vec3 y_gravity_b = f_b_;
  if (options_.nlo.remove_legodom_acceleration) y_gravity_b -= a_lo_b_;
  Vec3 mag_b;
  const Vec3* y2_b = nullptr;
  const Vec3* y2_w = nullptr;
  if (options_.nlo.use_magnetometer && in.has_mag) {
    mag_b = mount_.R_b_imu * in.mag;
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
}

void ProprioFilter::terrainStage(const legged::LeggedSample& in, double dt) {
  TerrainKalmanFilter& kf = *tkf_;
  const int nl = model_->numLegs();
  for (int l = 0; l < nl; ++l) feet_w_[static_cast<std::size_t>(l)] = position() + R_w_b_ * kin_.footPosition(l);
  tracker_.update(in.t, stance_.get(), feet_w_.get());
  const double bin_s = 1.0 / options_.terrain.sample_rate_hz;
  for (int l = 0; l < nl; ++l) {
    const auto lu = static_cast<std::size_t>(l);
    const legged::StanceState& ts = tracker_.leg(l);
    LegTerrain& lt = leg_terrain_[lu];
    const double force_z = (R_w_b_ * contact_.leg(l).F_b_foot).z();
    const Vec3 m_w = R_w_b_ * kin_.footPosition(l);
    if (ts.liftoff && kf.inStance(l)) {
      // The stance ends: its estimate out, its foothold into the terrain map.
      legged::StanceEstimate e;
      e.leg = l;
      e.id = ts.ended_id;
      e.t_touchdown = kf.touchdownTime(l);
      e.t_liftoff = lt.t_last_contact;
      e.foothold_w = kf.foothold(l);
      e.var_foothold_z = kf.varFootholdZ(l);
      const legged::ComplianceParams th = kf.compliance(l);
      e.stiffness = th.k();
      e.damping = th.c();
      e.samples = lt.contact_samples;
      e.mean_load_n = lt.contact_samples > 0 ? lt.load_sum / lt.contact_samples : 0.0;
      e.secant_stiffness = legged::secantStiffness(e.mean_load_n, th, options_.terrain.compliance);
      e.max_sinkage_m = lt.max_sinkage;
      if (finished_.size() < finished_.capacity()) finished_.push_back(e);
      // A touchdown bounce is not a spot's reference height, nor a stance the log began in: its
      // foothold was placed with the prior's static sinkage under the standing load, which on
      // unknown ground may be off by the whole sinkage (home engine's foam: 5 cm; as the spot's
      // reference it held the 300 s trot's z 4.7 cm low with a 1 cm sigma). (Unlike the
      // smoother, the filter keeps a leg's other first stances as references: it cannot re-solve
      // them once its compliance has converged, and the spot's later stances would otherwise
      // drift with its transient.)
      kf.liftoff(l, map_, lt.contact_samples >= kMinReferenceSamples && lt.touchdown_seen);
      ++stats_.stances;
    }
    if (ts.touchdown) {
      kf.touchdown(l, in.t, position() + m_w, force_z, map_, ts.id);
      lt = LegTerrain{};
      lt.touchdown_seen = terrain_samples_ > 0;
      lt.rolling.reset(R_w_b_ * kin_.footRotation(l));
      lt.t_last_contact = in.t;
    } else if (ts.in_stance && kf.inStance(l)) {
      lt.bin_force += force_z;
      lt.bin_dt += dt;
      ++lt.bin_n;
      if (lt.bin_dt >= bin_s - 1e-9) {
        // A closed bin: the law's step, then (in contact) the contact point.
        kf.sinkageStep(l, lt.bin_force / lt.bin_n, lt.bin_dt);
        lt.bin_force = lt.bin_dt = 0.0;
        lt.bin_n = 0;
        lt.max_sinkage = std::max(lt.max_sinkage, kf.sinkage(l));
        if (ts.contact) {
          // The foot's rolling, with the radius of a sphere sunk by the law's current sinkage.
          const Vec3& rolling = lt.rolling.update(
              R_w_b_ * kin_.footRotation(l), legged::rollingRadius(model_->leg(l).foot_radius, kf.sinkage(l)));
          kf.updateContact(l, m_w - rolling);
          ++stats_.contact_updates;
        }
      }
    }
    if (ts.contact) {
      lt.load_sum += std::max(force_z, 0.0);
      ++lt.contact_samples;
      lt.t_last_contact = in.t;
    }
  }
  stats_.height_priors = kf.heightPriors();
  stats_.height_rejected = kf.heightRejected();
  ++terrain_samples_;
}

void ProprioFilter::flushStances(legged::EstimateSink& sink) {
  for (const auto& s : finished_) sink.writeStance(s);
  finished_.clear();
}

legged::EstimateLayout ProprioFilter::layout() const {
  legged::EstimateLayout l;
  l.estimator = tkf_ ? "filter_terrain" : "filter";
  l.terrain = tkf_ != nullptr;
  for (const Leg& leg : model_->legs()) l.feet.push_back(leg.name);
  l.covariance = true;
  return l;
}

const legged::LeggedEstimate& ProprioFilter::estimate() const {
  legged::LeggedEstimate& e = estimate_;
  e.t = t_;
  e.R_w_b = R_w_b_;
  e.p_w_b = position();
  e.v_w_b = velocity();
  e.gyro_bias = gyroBiasImu();
  e.var_p = varPosition();
  e.var_v = varVelocity();
  e.var_theta = varAttitude();
  // The bias covariance rotated from the base into the IMU frame (its diagonal).
  const Mat3 P_bb = xkf_.covariance().bottomRightCorner<3, 3>();
  e.var_gyro_bias = options_.xkf.enabled ? Vec3((mount_.R_b_imu.transpose() * P_bb * mount_.R_b_imu).diagonal())
                                         : Vec3::Zero();
  e.legodom_v_b = legodom_.velocity();
  e.legodom_v_w = R_w_b_ * legodom_.velocity();
  e.n_stance = legodom_.numStance();
  for (int l = 0; l < model_->numLegs(); ++l) {
    const legged::LegContact& c = contact_.leg(l);
    legged::LegEstimate& le = leg_estimates_[static_cast<std::size_t>(l)];
    le.contact = c.alpha;
    le.force_norm = c.force_norm;
    if (tkf_ && tkf_->inStance(l)) {
      le.stiffness = tkf_->compliance(l).k();
      le.sinkage = tkf_->sinkage(l);
      le.foothold_w = tkf_->foothold(l);
    } else if (tkf_) {
      le.stiffness = le.sinkage = legged::kNotEstimated;
      le.foothold_w = Vec3::Constant(legged::kNotEstimated);
    }
  }
  return e;
}

legged::EstimatorStatistics ProprioFilter::statistics() const {
  const FilterStats& s = stats_;
  const auto d = [](long long v) { return static_cast<double>(v); };
  legged::EstimatorStatistics out{{"samples", d(s.samples)},
          {"rejected_samples", d(s.rejected_samples)},
          {"time_gaps", d(s.time_gaps)},
          {"gap_time_s", s.gap_time_s},
          {"joint_gap_samples", d(s.joint_gap_samples)},
          {"nonfinite_resets", d(s.nonfinite_resets)},
          {"longest_gap_s", s.longest_gap_s},
          {"nlo_gravity_rejected", d(s.nlo_gravity_rejected)},
          {"xkf_rejected", d(s.xkf_rejected)},
          {"xkf_resets", d(s.xkf_resets)},
          {"legodom_updates", d(s.legodom_updates)},
          {"legodom_missing", d(s.legodom_missing)},
          {"legodom_rejected", d(s.legodom_rejected)},
          {"contact_threshold_n", contact_.epsilon()},
          {"rejected_measurements", d(rejectedMeasurements())}};
  if (tkf_) {
    out.emplace_back("stances", d(s.stances));
    out.emplace_back("stance_slide_splits", d(tracker_.slideSplits()));
    out.emplace_back("contact_updates", d(s.contact_updates));
    out.emplace_back("height_priors", d(s.height_priors));
    out.emplace_back("height_rejected", d(s.height_rejected));
  }
  return out;
}

long long ProprioFilter::rejectedMeasurements() const {
  return stats_.rejected_samples + stats_.nlo_gravity_rejected + stats_.xkf_rejected + stats_.legodom_rejected;
}

}  // namespace proprio::filter
