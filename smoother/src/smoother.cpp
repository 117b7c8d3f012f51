#include "proprio/smoother/smoother.hpp"

#include <algorithm>
#include <cmath>

#include "proprio/legged/soft_contact.hpp"

namespace proprio::smoother {

using factors::kStateSize;
using factors::NavBiasState;

namespace {

/// The state part of an estimate at time t.
void putState(legged::LeggedEstimate& e, double t, const NavBiasState& x) {
  e.t = t;
  e.R_w_b = x.R_w_b;
  e.p_w_b = x.p_w_b;
  e.v_w_b = x.v_w_b;
  e.gyro_bias = x.b_g;
  e.acc_bias = x.b_a;
}
factors::PreintegrationOptions makePreOptions(const SmootherOptions& o, const ImuExtrinsics& mount) {
  factors::PreintegrationOptions p;
  p.noise = o.imu;
  p.mount = mount;
  if (!o.imu_front_end.lever_arm) p.mount.p_b_imu.setZero();  // the lever arm is not removed
  p.g_w = o.gravity_w;
  p.reintegrate_gyro_bias = o.reintegrate_gyro_bias;
  p.reintegrate_acc_bias = o.reintegrate_acc_bias;
  p.hold_attitude_walk = o.gap.attitude_walk;
  p.hold_velocity_walk = o.gap.velocity_walk;
  p.validate();
  return p;
}

SmootherOptions validated(const SmootherOptions& o) {
  o.validate();
  requireSuiteSparse();
  return o;
}

NavBiasState unpack(const double* x) { return factors::unpackState(x); }

/// Stances with fewer contact samples do not anchor a later foothold's height.
constexpr int kMinLinkSamples = 10;
/// A leg's first stances: the compliance is still being learnt from its prior while they are
/// estimated, so they do not become a spot's reference height and the window is solved to
/// convergence meanwhile.
constexpr int kWarmupStances = 3;
}  // namespace

FactorGraphSmoother::FactorGraphSmoother(std::shared_ptr<const RobotModel> model, const ImuExtrinsics& mount,
                                         const SmootherOptions& options)
    : model_(std::move(model)),
      mount_(mount),
      options_(validated(options)),
      pre_options_(makePreOptions(options_, mount)),
      imu_(mount, options_.imu_front_end),
      kin_(*model_),
      contact_(*model_, options_.contact, options_.gravity_w.norm()),
      graph_(options_.mode == Mode::kBatch),
      interval_(&pre_options_, options_.legodom),
      tracker_(model_->numLegs(), options_.terrain.stance) {
  const auto nl = static_cast<std::size_t>(model_->numLegs());
  v_leg_.resize(nl);
  w_leg_.resize(nl);
  legs_.resize(nl);
  open_stance_.assign(nl, -1);
  still_.assign(nl, 1.0);
  contact_flags_ = std::make_unique<bool[]>(nl);
  feet_w_ = std::make_unique<Vec3[]>(static_cast<std::size_t>(nl));
  last_stance_.assign(nl, -1);
  leg_stances_.assign(nl, 0);
  last_value_.resize(nl);
  last_force_t_.assign(nl, 0.0);
  estimate_.legs = legs_;
  per_interval_ = static_cast<std::size_t>(std::ceil(1000.0 / options_.keyframe_rate_hz)) + 8;
  for (auto& v : newest_var_) v.setZero();
}

void FactorGraphSmoother::setInitialState(const legged::InitialState& state) {
  has_initial_state_ = true;
  initial_state_ = state;
}

legged::EstimateLayout FactorGraphSmoother::layout() const {
  legged::EstimateLayout l;
  l.estimator = options_.mode == Mode::kBatch ? "batch" : "smoother";
  for (const Leg& leg : model_->legs()) l.feet.push_back(leg.name);
  l.acc_bias = true;
  l.covariance = options_.mode == Mode::kFixedLag && options_.solver.covariance;
  l.acc_bias_covariance = l.covariance;
  l.contact_weights = true;
  l.terrain = options_.terrain.enabled;
  return l;
}

NavBiasState FactorGraphSmoother::newestState() const { return unpack(graph_.newest()); }

void FactorGraphSmoother::initialize(const legged::LeggedSample& in) {
  imu_.reset(in.gyro);
  NavBiasState x0;
  if (has_initial_state_) {
    x0.R_w_b = initial_state_.R_w_b;
    x0.p_w_b = initial_state_.p_w_b;
    x0.v_w_b = initial_state_.v_w_b;
    x0.b_g = initial_state_.gyro_bias_imu;
  } else {
    // As the filter: the initial state options (tilt from the first specific force, or rpy).
    const Vec3 omega_b = imu_.lastMeasuredRate() - mount_.R_b_imu * options_.init.gyro_bias;
    const Vec3 f_b = imu_.specificForce(in.acc, omega_b);
    x0.R_w_b = legged::initialAttitude(options_.init, f_b, -options_.gravity_w.normalized());
    x0.p_w_b = options_.init.position;
    x0.v_w_b = options_.init.velocity;
    x0.b_g = options_.init.gyro_bias;
  }
  double x[kStateSize];
  factors::packState(x0, x);
  double* b = graph_.addKeyframe(in.t, &manifold_, x, /*split_state=*/true);
  factors::StatePriorSigmas s;
  const auto& p = options_.prior;
  s.theta = Vec3(p.roll_pitch_sigma, p.roll_pitch_sigma, p.yaw_sigma);
  s.p = Vec3::Constant(p.position_sigma);
  s.v = Vec3::Constant(p.velocity_sigma);
  s.b_g = Vec3::Constant(p.gyro_bias_sigma);
  s.b_a = Vec3::Constant(p.acc_bias_sigma);
  graph_.addFactor(PriorTerm{factors::makeStatePrior(&manifold_, x0, s)}, {b});
  if (options_.solver.covariance && graph_.updateRecursiveInformation()) {
    const Eigen::VectorXd d = graph_.newestCovariance().diagonal();
    for (int k = 0; k < 5; ++k) newest_var_[k] = d.segment<3>(3 * k);
  }
  next_keyframe_t_ = in.t + 1.0 / options_.keyframe_rate_hz;
  startInterval();
  initialized_ = true;
  stats_.keyframes = 1;
}

void FactorGraphSmoother::startInterval() { interval_.start(newestState(), per_interval_); }

void FactorGraphSmoother::refreshPreintegrations() {
  for (const auto& f : graph_.factors()) {
    auto* imu = std::get_if<ImuTerm>(&f->term);
    if (imu == nullptr) continue;
    const NavBiasState xi = unpack(f->blocks[0]);
    if (imu->preintegration->needsReintegration(xi.b_g, xi.b_a)) {
      imu->preintegration->reintegrate(xi.b_g, xi.b_a);
      imu->factor->refresh();
      ++stats_.reintegrations;
    }
  }
}

void FactorGraphSmoother::solve(int max_iterations) {
  SolveOptions so;
  so.max_iterations = max_iterations;
  so.dense = options_.mode == Mode::kFixedLag && options_.solver.dense;
  const SolveSummary s = graph_.solve(so);
  ++stats_.solves;
  stats_.solver_iterations += s.iterations;
  stats_.solve_time_s += s.seconds;
}

void FactorGraphSmoother::closeInterval(double t) {
  double* bi = graph_.newest();
  double xj[kStateSize];
  factors::packState(interval_.predict(unpack(bi)), xj);
  double* bj = graph_.addKeyframe(t, &manifold_, xj, /*split_state=*/true);
  ++stats_.keyframes;
  IntervalAccumulator::Terms terms = interval_.close();
  graph_.addFactor(std::move(terms.imu), {bi, bj});
  if (terms.leg) graph_.addFactor(std::move(*terms.leg), {bi});
  for (auto& [id, term] : terms.footholds) {
    Stance* st = findStance(id);
    if (st == nullptr || st->block == nullptr) continue;  // cannot happen: a stance stays while it has samples
    stats_.foothold_samples += static_cast<long long>(term.factor->numSamples());
    graph_.addFactor(std::move(term), {bi, st->block});
    graph_.setAnchor(st->block, bi);  // marginalized with the last keyframe it is tied to
  }

  // Both modes run the causal fixed-lag smoother while streaming (batch: for the per-sample contact
  // model and the initial guesses; its factors are kept for the final solve).
  refreshPreintegrations();
  // Terrain-aware: while a leg's compliance is still being learnt from its prior (its first
  // stances), the window is solved to convergence, so that the marginalization does not freeze a
  // linearisation far from it (the sinkage depends strongly on the stiffness).
  bool warmup = false;
  if (options_.terrain.enabled)
    for (int n : leg_stances_) warmup = warmup || n <= kWarmupStances;
  solve(warmup ? std::max(options_.solver.max_iterations, 10) : options_.solver.max_iterations);
  // The recursive information before the marginalization: the step's factors are all still there.
  const bool covariance = options_.solver.covariance && graph_.updateRecursiveInformation();
  if (options_.solver.covariance && !covariance) ++stats_.covariance_failures;
  if (covariance) {
    const Eigen::VectorXd d = graph_.newestCovariance().diagonal();
    for (int k = 0; k < 5; ++k) newest_var_[k] = d.segment<3>(3 * k);
    for (auto& st : stances_) {
      if (st->block == nullptr || st->retired) continue;
      const Eigen::MatrixXd C = graph_.frontierCovariance(st->block);
      if (C.size() > 0) st->var_fz = C(2, 2);
    }
  }
  const double span = options_.window_s + 0.5 / options_.keyframe_rate_hz;
  while (graph_.numKeyframes() > 2 && graph_.keyframeTime(graph_.numKeyframes() - 1) - graph_.keyframeTime(0) > span)
    graph_.marginalizeOldest();
  if (options_.terrain.enabled) retireStances();
  startInterval();
}

void FactorGraphSmoother::contactStage(const legged::LeggedSample& in, const NavBiasState& est) {
  // Contact and each leg's leg-odometry velocity at this sample from the current estimate (the
  // shared models).
  const Vec3 omega_b = mount_.R_b_imu * (in.gyro - est.b_g);
  const Vec3 g_b = est.R_w_b.transpose() * options_.gravity_w;
  kin_.update(in.q);
  BaseMotion base;  // the base's measured motion, for the GRF with the legs' inertia (contact.inertia)
  base.omega_b = omega_b;
  base.domega_b = imu_.angularAcceleration();
  base.f_b = imu_.specificForce(in.acc - est.b_a, omega_b);
  contact_.update(in, base, g_b, &kin_);
  if (options_.rolling_feet)
    kin_.updateBaseVelocities(in.qd, omega_b, Vec3(-g_b.normalized()));
  else
    kin_.updateBaseVelocities(in.qd, omega_b);
  for (int l = 0; l < model_->numLegs(); ++l) v_leg_[static_cast<std::size_t>(l)] = kin_.baseVelocity(l);
}

void FactorGraphSmoother::legSampleStage(const NavBiasState& est) {
  // Soft weights against the IMU-predicted velocity, one combined sample for the interval.
  const Vec3 v_hat_b = est.R_w_b.transpose() * est.v_w_b;
  const Vec3 up_b = est.R_w_b.transpose().col(2);
  const double eps = contact_.epsilon();
  int n_stance = 0;
  double max_force_weight = 0.0;
  for (int l = 0; l < model_->numLegs(); ++l) {
    const auto lu = static_cast<std::size_t>(l);
    const legged::LegContact& c = contact_.leg(l);
    const double pf = legged::forceContactProbability(c.force_norm, eps, options_.soft_contact);
    const double pc = legged::consistencyProbability((v_leg_[lu] - v_hat_b).norm(), options_.soft_contact);
    double still = 1.0;
    if (options_.terrain.enabled) {
      // A still foot (terrainStage) whose leg velocity agrees vertically with the IMU's prediction.
      const double dv_up = (v_leg_[lu] - v_hat_b).dot(up_b) / options_.terrain.still_speed_mps;
      still = still_[lu] / (1.0 + dv_up * dv_up);
    }
    w_leg_[lu] = pf * pc * still;
    max_force_weight = std::max(max_force_weight, pf * still);
    n_stance += c.alpha ? 1 : 0;
    legs_[lu].contact = c.alpha;
    legs_[lu].force_norm = c.force_norm;
    legs_[lu].weight = w_leg_[lu];
  }
  const legged::LegVelocityCombination comb = legged::combineLegVelocities(v_leg_, w_leg_);
  // Batch re-weights from the solution, so it keeps samples whose force part alone is usable.
  const bool keep = options_.mode == Mode::kBatch ? max_force_weight >= options_.min_sample_weight && max_force_weight > 0.0
                                                  : comb.weight >= options_.min_sample_weight && comb.weight > 0.0;
  if (keep) {
    interval_.addLegSample(comb.v_b, comb.weight, max_force_weight);
    ++stats_.legodom_samples;
  } else {
    ++stats_.legodom_missing;
  }
  estimate_.legodom_v_b = comb.v_b;
  estimate_.legodom_v_w = est.R_w_b * comb.v_b;
  estimate_.n_stance = n_stance;
}

bool FactorGraphSmoother::update(const legged::LeggedSample& in) {
  if (!in.valid(model_->numJoints()) || (initialized_ && !(in.t > t_))) {
    ++stats_.rejected_samples;
    return false;
  }
  if (!initialized_) {
    initialize(in);
  } else {
    const double dt = in.t - t_;
    if (options_.gap.isGap(dt)) {
      // A hole in the IMU stream: one held reading (legged/gap.hpp) with the specific force of
      // the base at rest in the attitude predicted at the hole's start; the derivatives restart.
      ++stats_.time_gaps;
      stats_.gap_time_s += dt;
      stats_.longest_gap_s = std::max(stats_.longest_gap_s, dt);
      const NavBiasState before = interval_.predict(newestState());
      interval_.integrateHeld(legged::heldSpecificForce(before.R_w_b, options_.gravity_w), dt);
      imu_.reset(in.gyro);
    } else {
      imu_.update(in.gyro, dt);
      interval_.integrate(in.gyro, in.acc, imu_.angularAcceleration(), dt);
    }
    if (in.t >= next_keyframe_t_ - 1e-9) {
      closeInterval(in.t);
      next_keyframe_t_ += 1.0 / options_.keyframe_rate_hz;
      if (next_keyframe_t_ <= in.t) next_keyframe_t_ = in.t + 1.0 / options_.keyframe_rate_hz;
    }
  }
  t_ = in.t;
  ++stats_.samples;

  const NavBiasState est = interval_.predict(newestState());
  if (!options_.gap.isGap(in.joints_dt)) {
    contactStage(in, est);
    if (options_.terrain.enabled) terrainStage(in, est);  // also corrects the legs' velocities for the sinkage
    legSampleStage(est);
  } else {
    // Joints interpolated across a hole in the joint stream: no contact, leg velocity or
    // foothold from them (the stances end when the joints return, stance.hpp).
    ++stats_.joint_gap_samples;
    ++stats_.legodom_missing;
  }
  putState(estimate_, in.t, est);
  estimate_.var_theta = newest_var_[0];
  estimate_.var_p = newest_var_[1];
  estimate_.var_v = newest_var_[2];
  estimate_.var_gyro_bias = newest_var_[3];
  estimate_.var_acc_bias = newest_var_[4];
  if (options_.mode == Mode::kBatch) {
    batch_samples_.push_back({in.t, estimate_.legodom_v_b, estimate_.n_stance});
    for (const auto& l : legs_) batch_legs_.push_back({l.force_norm, l.weight, l.contact});
  }
  return true;
}

void FactorGraphSmoother::reweightBatch() {
  // Recompute each sample's soft weight from the solution's predicted velocity. The per-leg
  // velocities are not kept; the combined velocity is, so the consistency of the combined
  // measurement with the solution replaces the consistency part (the force part is kept).
  if (!options_.soft_contact.soft || !options_.soft_contact.use_consistency) return;
  for (const auto& f : graph_.factors()) {
    auto* leg = std::get_if<LegVelocityTerm>(&f->term);
    if (leg == nullptr) continue;
    factors::LegVelocityFactor& factor = *leg->factor;
    for (std::size_t k = 0; k < factor.numSamples(); ++k) {
      auto& s = factor.sample(k);
      const Vec3 v_hat = factor.predictedVelocity(f->blocks[0], k);
      s.weight = s.base_weight * legged::consistencyProbability((s.v_b - v_hat).norm(), options_.soft_contact);
    }
  }
}

void FactorGraphSmoother::writeBatchOutputs(legged::EstimateSink& sink) {
  const auto nl = static_cast<std::size_t>(model_->numLegs());
  std::vector<legged::LegEstimate> legs(nl);
  legged::LeggedEstimate e;
  e.legs = legs;
  const auto put = [&](std::size_t s, const NavBiasState& x) {
    const BatchSample& b = batch_samples_[s];
    putState(e, b.t, x);
    e.legodom_v_b = b.legodom_v_b;
    e.legodom_v_w = x.R_w_b * b.legodom_v_b;
    e.n_stance = b.n_stance;
    for (std::size_t l = 0; l < nl; ++l) {
      const BatchLeg& bl = batch_legs_[s * nl + l];
      legs[l].contact = bl.contact;
      legs[l].force_norm = bl.force_norm;
      legs[l].weight = bl.weight;
    }
    sink.write(e);
  };
  std::size_t s = 0;
  for (const auto& f : graph_.factors()) {  // in time order (WindowGraph::restoreFullProblem)
    const auto* imu = std::get_if<ImuTerm>(&f->term);
    if (imu == nullptr || s >= batch_samples_.size()) continue;
    const NavBiasState xi = unpack(f->blocks[0]);
    put(s++, xi);
    // The keyframe propagated to the samples of its interval; the last reading ends at the next
    // keyframe, which the next factor writes.
    const factors::ImuPreintegration& pre = *imu->preintegration;
    factors::PreintegratedDeltas d;
    const Vec3 dbg = xi.b_g - pre.biasGyroLin(), dba = xi.b_a - pre.biasAccLin();
    const auto& readings = pre.readings();
    for (std::size_t r = 0; r + 1 < readings.size() && s < batch_samples_.size(); ++r) {
      const auto& rd = readings[r];
      factors::ImuPreintegration::propagate(pre_options_, pre.biasGyroLin(), pre.biasAccLin(), rd, d, false);
      const factors::PredictedState p =
          factors::predictState(factors::correctDeltas(d, dbg, dba), d.dt, xi.R_w_b, xi.p_w_b, xi.v_w_b, options_.gravity_w);
      NavBiasState x = xi;
      x.R_w_b = p.R_w_b;
      x.p_w_b = p.p_w_b;
      x.v_w_b = p.v_w_b;
      put(s++, x);
    }
  }
  // The last keyframe (end of the log).
  if (s < batch_samples_.size()) put(s, newestState());
}

void FactorGraphSmoother::finish(legged::EstimateSink* sink) {
  if (!initialized_) return;
  // Close the trailing interval so that the final window holds every measurement (fixed-lag: the
  // causal outputs already written are not changed).
  if (interval_.numReadings() > 0) closeInterval(t_);
  if (options_.mode == Mode::kFixedLag) {
    // The stances still in the window: their estimates now.
    for (const auto& st : stances_) {
      if (st->block == nullptr || st->retired) continue;
      finished_stances_.push_back(stanceEstimate(*st, st->block));
    }
    return;
  }

  // Batch: every factor of the log, without the marginalization priors, in one problem.
  graph_.restoreFullProblem();
  for (const DeferredLink& l : deferred_) {
    Stance* a = findStance(l.from);
    Stance* b = findStance(l.to);
    if (a == nullptr || b == nullptr) continue;
    const auto& t = options_.terrain;
    if (l.height)
      graph_.addFactor(TerrainTerm{std::make_unique<factors::TerrainHeightFactor>(
                           l.sigma, l.same_spot ? factors::RobustLoss::kNone : factors::RobustLoss::kCauchy,
                           t.height.loss_scale)},
                       {a->block, b->block});
    else
      graph_.addFactor(TerrainTerm{std::make_unique<factors::StanceWalkFactor>(
                           t.walk_sigma_log_k, t.walk_sigma_log_c, factors::RobustLoss::kCauchy, t.walk_loss_scale)},
                       {a->block, b->block});
  }
  for (int pass = 0; pass <= options_.solver.batch_reweight_passes; ++pass) {
    if (pass > 0) reweightBatch();
    refreshPreintegrations();
    solve(options_.solver.batch_max_iterations);
  }
  refreshPreintegrations();
  if (sink != nullptr) writeBatchOutputs(*sink);
  for (const auto& st : stances_) {
    if (st->block == nullptr) continue;
    finished_stances_.push_back(stanceEstimate(*st, st->block));
  }
}

std::vector<KeyframeEstimate> FactorGraphSmoother::keyframes() const {
  std::vector<KeyframeEstimate> out;
  for (const auto& r : graph_.retired()) out.push_back({r.t, unpack(r.x.data())});
  for (std::size_t i = 0; i < graph_.numKeyframes(); ++i) out.push_back({graph_.keyframeTime(i), unpack(graph_.keyframe(i))});
  return out;
}

// ------------------------------------------------------------------------------------------------
// Terrain-aware estimation
// ------------------------------------------------------------------------------------------------

FactorGraphSmoother::Stance* FactorGraphSmoother::findStance(long long id) {
  for (auto it = stances_.rbegin(); it != stances_.rend(); ++it)
    if ((*it)->id == id) return it->get();
  return nullptr;
}


void FactorGraphSmoother::openStance(int leg, const NavBiasState& est, double force_z, double t) {
  const auto l = static_cast<std::size_t>(leg);
  const auto& o = options_.terrain;
  auto st = std::make_unique<Stance>();
  st->id = tracker_.leg(leg).id;
  st->leg = leg;
  st->leg_stance_index = leg_stances_[l]++;
  st->t_touchdown = t;
  st->p_base_w = est.p_w_b;
  st->t_last = t;
  st->rolling.reset(est.R_w_b * kin_.footRotation(leg));
  st->sinkage = std::make_shared<factors::StanceSinkage>(o.compliance, 1.0 / o.sample_rate_hz);
  st->sinkage->reserve(static_cast<std::size_t>(2.0 * o.sample_rate_hz));
  // Initial value: the compliance of the leg's last stance (or the prior), the foothold where the
  // kinematics put the contact point, raised by the static sinkage under the touchdown load.
  const bool first = last_stance_[l] < 0;
  std::array<double, factors::kStanceSize> x{};
  if (first) {
    x[factors::kStanceLogK] = std::log(o.prior_stiffness);
    x[factors::kStanceLogC] = std::log(o.prior_damping);
  } else {
    const Stance* prev = findStance(last_stance_[l]);
    const double* v = prev != nullptr && prev->block != nullptr ? prev->block : last_value_[l].data();
    x[factors::kStanceLogK] = v[factors::kStanceLogK];
    x[factors::kStanceLogC] = v[factors::kStanceLogC];
  }
  legged::ComplianceParams theta;
  theta.log_k = x[factors::kStanceLogK];
  theta.log_c = x[factors::kStanceLogC];
  const Vec3 f = est.p_w_b + est.R_w_b * kin_.footPosition(leg) +
                 Vec3(0.0, 0.0, legged::staticSinkage(force_z, theta, o.compliance).d);
  x[0] = f.x();
  x[1] = f.y();
  x[2] = f.z();
  st->block = graph_.addVariable(&stance_manifold_, x.data());
  // The compliance: a prior on the first stance of the leg, else the walk from the leg's last one.
  const bool batch = options_.mode == Mode::kBatch;
  if (first) {
    std::array<double, factors::kStanceSize> mean = x, sigma{};
    sigma[factors::kStanceLogK] = o.prior_sigma_log;
    sigma[factors::kStanceLogC] = o.prior_sigma_log;
    graph_.addFactor(TerrainTerm{std::make_unique<factors::StanceValuePrior>(mean, sigma, factors::RobustLoss::kNone, 1.0)},
                     {st->block});
  } else {
    Stance* prev = findStance(last_stance_[l]);
    if (prev != nullptr && prev->block != nullptr && !prev->retired) {
      graph_.addFactor(TerrainTerm{std::make_unique<factors::StanceWalkFactor>(o.walk_sigma_log_k, o.walk_sigma_log_c,
                                                                              factors::RobustLoss::kCauchy,
                                                                              o.walk_loss_scale)},
                       {prev->block, st->block});
    } else {
      // The previous stance has left the window: its last value as a stand-in prior (the batch
      // links the two blocks instead).
      std::array<double, factors::kStanceSize> mean = last_value_[l], sigma{};
      sigma[factors::kStanceLogK] = o.walk_sigma_log_k;
      sigma[factors::kStanceLogC] = o.walk_sigma_log_c;
      graph_.addFactor(TerrainTerm{std::make_unique<factors::StanceValuePrior>(mean, sigma, factors::RobustLoss::kCauchy,
                                                                              o.walk_loss_scale)},
                       {st->block}, /*causal_only=*/batch);
      if (batch) deferred_.push_back({last_stance_[l], st->id, false, 0.0, false});
    }
  }
  Stance& ref = *st;
  stances_.push_back(std::move(st));
  open_stance_[l] = ref.id;
  last_stance_[l] = ref.id;
  last_force_t_[l] = t;
  ++stats_.stances;
  if (o.height.enabled) addHeightLink(ref);
}

void FactorGraphSmoother::addHeightLink(Stance& s) {
  // Terrain heights that stay put. A new foothold at a spot the window already holds a foothold
  // of (closer than same_spot_m) is tied to the spot's first foothold, without a robust loss, and
  // that foothold is kept in the window while the spot is in use (re-anchored to the newest
  // keyframe): every stance at the spot constrains one height, so a kinematic chain biased by an
  // imperfect compliance model cannot creep from stance to stance. Elsewhere the new foothold is
  // related to the nearest earlier one within the radius, with a robust loss (a real step or slope
  // wins). An earlier foothold that has left the window comes from the terrain map as a prior (the
  // batch links the two blocks instead).
  const auto& h = options_.terrain.height;
  const Vec3 f(s.block[0], s.block[1], s.block[2]);
  const double same2 = h.same_spot_m * h.same_spot_m;
  const legged::FootholdEligibility eligible{s.leg, s.p_base_w, h.cross_foot_max_travel_m};
  Stance* spot = nullptr;     // the earliest in-window foothold at the same spot
  Stance* nearest = nullptr;  // the nearest in-window foothold within the radius
  double nearest_d2 = h.radius_m * h.radius_m;
  for (const auto& o : stances_) {
    if (o.get() == &s || o->block == nullptr || o->retired || o->t_touchdown >= s.t_touchdown) continue;
    if (o->t_touchdown < s.t_touchdown - h.max_age_s) continue;
    if (o->contact_samples < kMinLinkSamples) continue;  // a touchdown bounce, not a foothold
    if (!eligible(o->leg, o->p_base_w)) continue;
    const double d2 = (Eigen::Map<const Eigen::Vector2d>(o->block) - f.head<2>()).squaredNorm();
    if (d2 < same2 && o->leg_stance_index >= kWarmupStances && (spot == nullptr || o->t_touchdown < spot->t_touchdown))
      spot = o.get();
    if (d2 <= nearest_d2) {
      nearest_d2 = d2;
      nearest = o.get();
    }
  }
  // From the map: the spot's reference (same spot), else the nearest within the radius.

  const legged::MapFoothold* m = map_.earliest(f, h.same_spot_m, s.t_touchdown - h.max_age_s, s.t_touchdown, s.id, eligible);
  if (m == nullptr) m = map_.nearest(f, h.radius_m, s.t_touchdown - h.max_age_s, s.t_touchdown, s.id, eligible);
  const double dm2 = m != nullptr ? (m->p_w.head<2>() - f.head<2>()).squaredNorm() : 1e300;
  const bool batch = options_.mode == Mode::kBatch;
  if (spot != nullptr) {
    const double d2 = (Eigen::Map<const Eigen::Vector2d>(spot->block) - f.head<2>()).squaredNorm();
    graph_.addFactor(TerrainTerm{std::make_unique<factors::TerrainHeightFactor>(std::sqrt(h.variance(std::sqrt(d2))),
                                                                                 factors::RobustLoss::kNone,
                                                                                 h.loss_scale)},
                     {spot->block, s.block});
    graph_.setAnchor(spot->block, graph_.newest());  // the spot stays in the window while in use
  } else if (nearest != nullptr && nearest_d2 <= dm2) {
    graph_.addFactor(TerrainTerm{std::make_unique<factors::TerrainHeightFactor>(
                         std::sqrt(h.variance(std::sqrt(nearest_d2))), factors::RobustLoss::kCauchy, h.loss_scale)},
                     {nearest->block, s.block});
  } else if (m != nullptr) {
    const double var = h.variance(std::sqrt(dm2));
    const bool same_spot = dm2 < same2;
    std::array<double, factors::kStanceSize> mean{}, sigma{};
    mean[2] = m->p_w.z();
    sigma[2] = std::sqrt(var + m->var_z);
    graph_.addFactor(TerrainTerm{std::make_unique<factors::StanceValuePrior>(
                         mean, sigma, same_spot ? factors::RobustLoss::kNone : factors::RobustLoss::kCauchy,
                         h.loss_scale)},
                     {s.block}, /*causal_only=*/batch);
    if (batch) deferred_.push_back({m->id, s.id, true, std::sqrt(var), same_spot});
  } else {
    return;
  }
  ++stats_.height_links;
}

void FactorGraphSmoother::terrainStage(const legged::LeggedSample& in, const NavBiasState& est) {
  const int nl = model_->numLegs();
  for (int l = 0; l < nl; ++l) contact_flags_[static_cast<std::size_t>(l)] = contact_.leg(l).alpha;
  const auto& o = options_.terrain;
  // The feet's world positions only where the tracker uses them (merge_max_slide_m > 0; off by
  // default in the smoothers, smootherStanceDefaults).
  const bool slide_check = o.stance.merge_max_slide_m > 0.0;
  if (slide_check)
    for (int l = 0; l < nl; ++l) feet_w_[static_cast<std::size_t>(l)] = est.p_w_b + est.R_w_b * kin_.footPosition(l);
  tracker_.update(in.t, contact_flags_.get(), slide_check ? feet_w_.get() : nullptr);
  for (int l = 0; l < nl; ++l) {
    const auto lu = static_cast<std::size_t>(l);
    const legged::StanceState& ts = tracker_.leg(l);
    still_[lu] = 0.0;  // no stance (or no law yet): the velocity sample is not used
    // Vertical GRF in the world with the estimated attitude.
    const double force_z = (est.R_w_b * contact_.leg(l).F_b_foot).z();
    // A stance that ends closes before one that opens at the same sample (after a hole in the data).
    if (ts.liftoff) {
      if (Stance* ended = findStance(ts.ended_id); ended != nullptr) ended->open = false;
      open_stance_[lu] = -1;
    }
    if (ts.touchdown) openStance(l, est, force_z, in.t);
    legged::LegEstimate& le = legs_[lu];
    le.stiffness = legged::kNotEstimated;
    le.sinkage = legged::kNotEstimated;
    le.foothold_w = Vec3::Constant(legged::kNotEstimated);
    Stance* st = ts.in_stance ? findStance(ts.id) : nullptr;
    if (st != nullptr && ts.in_stance) {
      // The force into the law's bins; a contact-point sample where a bin closes.
      const bool closed = st->sinkage->add(force_z, ts.touchdown ? 0.0 : in.t - last_force_t_[lu]);
      last_force_t_[lu] = in.t;
      const std::size_t n = st->sinkage->size() - 1;
      // The stance's law as the graph has it now (none before its block is in the graph): the
      // sinkage at this sample and the static sinkage under the current load.
      const bool have_law = st->block != nullptr;
      legged::ComplianceParams theta;
      double d = 0.0, d_static = 0.0;
      if (have_law) {
        theta.log_k = st->block[factors::kStanceLogK];
        theta.log_c = st->block[factors::kStanceLogC];
        d = st->sinkage->at(n, theta).d;
        d_static = legged::staticSinkage(force_z, theta, o.compliance).d;
      }
      if (ts.contact) {
        st->t_last = in.t;
        st->load_sum += std::max(force_z, 0.0);
        ++st->contact_samples;
        if (closed) {
          // The foot's rolling, with the radius of a sphere sunk by the current estimate's sinkage.
          const Vec3& rolling = st->rolling.update(est.R_w_b * kin_.footRotation(l),
                                                   legged::rollingRadius(model_->leg(l).foot_radius, d));
          // Ground that gives vertically gives sideways too: the horizontal sigma grows with the
          // law's static sinkage under the current load (options.hpp).
          const double sigma_xy_scale = 1.0 + o.foothold_sigma_xy_per_sinkage * d_static / o.foothold.sigma_m;
          interval_.addFootholdSample(st->id, st->sinkage, o.foothold, kin_.footPosition(l), rolling, n,
                                      sigma_xy_scale);
        }
      }
      if (have_law) {
        le.stiffness = theta.k();
        le.sinkage = d;
        le.foothold_w = Vec3(st->block[0], st->block[1], st->block[2]);
        // The leg-odometry velocity assumes the foot is still: it is where the ground barely gives
        // (the law's static sinkage under the current load is small: rigid ground, rubber pads),
        // not on soft ground (a foot sinking at ḋ reads as the base rising at ḋ). The velocity
        // sample is weighted by 1 / (1 + (d_static / d_still)^2).
        const double z = d_static / o.still_sinkage_m;
        still_[lu] = 1.0 / (1.0 + z * z);
      }
    }
  }
}

legged::StanceEstimate FactorGraphSmoother::stanceEstimate(const Stance& s, const double* v) const {
  legged::StanceEstimate e;
  e.leg = s.leg;
  e.id = s.id;
  e.t_touchdown = s.t_touchdown;
  e.t_liftoff = s.t_last;
  e.foothold_w = Vec3(v[0], v[1], v[2]);
  e.var_foothold_z = s.var_fz;
  legged::ComplianceParams theta;
  theta.log_k = v[factors::kStanceLogK];
  theta.log_c = v[factors::kStanceLogC];
  e.stiffness = theta.k();
  e.damping = theta.c();
  e.samples = s.contact_samples;
  e.mean_load_n = s.contact_samples > 0 ? s.load_sum / s.contact_samples : 0.0;
  e.secant_stiffness = legged::secantStiffness(e.mean_load_n, theta, options_.terrain.compliance);
  double dmax = 0.0;
  for (std::size_t n = 0; n < s.sinkage->size(); ++n) dmax = std::max(dmax, s.sinkage->at(n, theta).d);
  e.max_sinkage_m = dmax;
  return e;
}

void FactorGraphSmoother::retireStances() {
  for (const WindowGraph::RetiredAux& r : graph_.takeRetiredAux()) {
    for (auto& st : stances_) {
      if (st->block != r.block || st->retired) continue;
      std::copy(r.x.begin(), r.x.end(), st->value.begin());
      st->retired = true;
      if (st->contact_samples >= kMinLinkSamples)
        map_.put({Vec3(r.x[0], r.x[1], r.x[2]), st->var_fz, st->t_touchdown, st->leg, st->id,
                  st->leg_stance_index >= kWarmupStances, st->p_base_w});
      if (last_stance_[static_cast<std::size_t>(st->leg)] == st->id)
        last_value_[static_cast<std::size_t>(st->leg)] = st->value;
      if (options_.mode == Mode::kFixedLag) {
        finished_stances_.push_back(stanceEstimate(*st, st->value.data()));
        st->block = nullptr;
      }
    }
  }
  if (options_.mode == Mode::kFixedLag)
    std::erase_if(stances_, [](const auto& st) { return st->retired; });
}

void FactorGraphSmoother::flushStances(legged::EstimateSink& sink) {
  for (const auto& s : finished_stances_) sink.writeStance(s);
  finished_stances_.clear();
}

legged::EstimatorStatistics FactorGraphSmoother::statistics() const {
  const auto d = [](long long v) { return static_cast<double>(v); };
  return {{"samples", d(stats_.samples)},
          {"rejected_samples", d(stats_.rejected_samples)},
          {"time_gaps", d(stats_.time_gaps)},
          {"gap_time_s", stats_.gap_time_s},
          {"joint_gap_samples", d(stats_.joint_gap_samples)},
          {"longest_gap_s", stats_.longest_gap_s},
          {"keyframes", d(stats_.keyframes)},
          {"solves", d(stats_.solves)},
          {"solver_iterations", d(stats_.solver_iterations)},
          {"marginalizations", d(graph_.marginalizations())},
          {"reintegrations", d(stats_.reintegrations)},
          {"legodom_samples", d(stats_.legodom_samples)},
          {"legodom_missing", d(stats_.legodom_missing)},
          {"solve_time_s", stats_.solve_time_s},
          {"stances", d(stats_.stances)},
          {"stance_slide_splits", d(tracker_.slideSplits())},
          {"foothold_samples", d(stats_.foothold_samples)},
          {"height_links", d(stats_.height_links)},
          {"covariance_failures", d(stats_.covariance_failures)},
          {"contact_threshold_n", contact_.epsilon()},
          {"rejected_measurements", d(rejectedMeasurements())}};
}

}  // namespace proprio::smoother
