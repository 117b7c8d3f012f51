#include "proprio/smoother/smoother.hpp"

#include <algorithm>
#include <array>
#include <chrono>
#include <cmath>

#include "proprio/core/error.hpp"
#include "proprio/filter/attitude_observer.hpp"

namespace proprio::smoother {

using factors::kStateSize;
using factors::NavBiasState;

struct FactorGraphSmoother::Keyframe {
  double t = 0.0;
  std::array<double, kStateSize> x{};
  double* block() { return x.data(); }
};

struct FactorGraphSmoother::Factor {
  std::unique_ptr<ceres::CostFunction> cost;        // on 16-double state blocks
  std::unique_ptr<factors::SplitStateCost> split;   // what Ceres sees: each state as (q, e)
  std::unique_ptr<factors::ImuPreintegration> pre;  // IMU factors own their preintegration
  std::vector<double*> blocks;                      // the state blocks of `cost`
  ceres::ResidualBlockId id = nullptr;
  bool is_leg = false;
  bool is_marginal = false;  // a marginalization prior (window problem only)
};

namespace {
factors::PreintegrationOptions makePreOptions(const SmootherOptions& o, const ImuExtrinsics& mount) {
  factors::PreintegrationOptions p;
  p.noise = o.imu;
  p.mount = mount;
  p.g_w = o.gravity_w;
  p.reintegrate_gyro_bias = o.reintegrate_gyro_bias;
  p.reintegrate_acc_bias = o.reintegrate_acc_bias;
  return p;
}

SmootherOptions validated(const SmootherOptions& o) {
  o.validate();
  return o;
}
}  // namespace

FactorGraphSmoother::FactorGraphSmoother(std::shared_ptr<const RobotModel> model, const ImuExtrinsics& mount,
                                         const SmootherOptions& options)
    : model_(std::move(model)),
      mount_(mount),
      options_(validated(options)),
      pre_options_(makePreOptions(options_, mount)),
      force_threshold_(options_.contact.force_threshold > 0.0
                           ? options_.contact.force_threshold
                           : filter::contactThreshold(options_.filter_contact, *model_, options_.gravity_w.norm())),
      contact_(*model_, options_.filter_contact, options_.gravity_w.norm()) {
  requireSuiteSparse();
  pre_options_.validate();
  options_.contact.force_threshold = force_threshold_;
  ceres::Problem::Options po;
  po.cost_function_ownership = ceres::DO_NOT_TAKE_OWNERSHIP;
  po.loss_function_ownership = ceres::DO_NOT_TAKE_OWNERSHIP;
  po.manifold_ownership = ceres::DO_NOT_TAKE_OWNERSHIP;
  po.enable_fast_removal = true;
  problem_ = std::make_unique<ceres::Problem>(po);
  const auto nl = static_cast<std::size_t>(model_->numLegs());
  v_leg_.resize(nl);
  w_leg_.resize(nl);
  stance_.resize(nl);
}

FactorGraphSmoother::~FactorGraphSmoother() {
  problem_.reset();  // before the cost functions it references
}

void FactorGraphSmoother::setInitialState(const Mat3& R_w_b, const Vec3& p_w_b, const Vec3& v_w_b,
                                          const Vec3& gyro_bias_imu) {
  has_initial_state_ = true;
  init_state_.R_w_b = R_w_b;
  init_state_.p_w_b = p_w_b;
  init_state_.v_w_b = v_w_b;
  init_state_.b_g = gyro_bias_imu;
  init_state_.b_a.setZero();
}

void FactorGraphSmoother::addFactor(std::unique_ptr<ceres::CostFunction> cost, std::vector<double*> blocks,
                                    std::unique_ptr<factors::ImuPreintegration> pre, bool is_leg) {
  auto f = std::make_unique<Factor>();
  f->cost = std::move(cost);
  f->pre = std::move(pre);
  f->blocks = std::move(blocks);
  f->is_leg = is_leg;
  f->split = std::make_unique<factors::SplitStateCost>(f->cost.get(), std::vector<bool>(f->blocks.size(), true));
  f->id = problem_->AddResidualBlock(f->split.get(), nullptr, f->split->outerBlocks(f->blocks));
  factors_.push_back(std::move(f));
}

void FactorGraphSmoother::addStateBlock(double* x) {
  // Two Ceres blocks over the 16 doubles (factors/split_state.hpp): Ceres then multiplies only the
  // 4 x 3 quaternion PlusJacobian; the Euclidean rest has no manifold.
  problem_->AddParameterBlock(x, factors::kQuatBlockSize, &quat_manifold_);
  problem_->AddParameterBlock(x + factors::kP, factors::kEuclidBlockSize);
}

void FactorGraphSmoother::initialize(const filter::FilterInput& in, const Vec3& omega_m_b) {
  NavBiasState x0;
  if (has_initial_state_) {
    x0 = init_state_;
  } else {
    // As the filter (ProprioFilter, InitialAttitude::kAccelerometer): the smallest rotation taking
    // the first specific force to "up", yaw 0; position and velocity from the filter's init.
    const Vec3 bias_b = mount_.R_b_imu * options_.filter.init.gyro_bias;
    const Vec3 f_b = baseSpecificForce(mount_, in.acc, omega_m_b - bias_b, Vec3::Zero());
    const Vec3 up_w = -options_.gravity_w.normalized();
    x0.R_w_b = f_b.norm() > 0.0 ? filter::minimalRotationBetween(f_b.normalized(), up_w, Vec3::UnitX()) : Mat3::Identity();
    x0.p_w_b = options_.filter.init.position;
    x0.v_w_b = options_.filter.init.velocity;
    x0.b_g = options_.filter.init.gyro_bias;
  }
  auto kf = std::make_unique<Keyframe>();
  kf->t = in.t;
  factors::packState(x0, kf->block());
  addStateBlock(kf->block());
  factors::StatePriorSigmas s;
  const auto& p = options_.prior;
  s.theta = Vec3(p.roll_pitch_sigma, p.roll_pitch_sigma, p.yaw_sigma);
  s.p = Vec3::Constant(p.position_sigma);
  s.v = Vec3::Constant(p.velocity_sigma);
  s.b_g = Vec3::Constant(p.gyro_bias_sigma);
  s.b_a = Vec3::Constant(p.acc_bias_sigma);
  double* b = kf->block();
  window_.push_back(std::move(kf));
  addFactor(factors::makeStatePrior(&manifold_, x0, s), {b});
  newest_var_ << s.theta.cwiseAbs2(), s.p.cwiseAbs2(), s.v.cwiseAbs2(), s.b_g.cwiseAbs2(), s.b_a.cwiseAbs2();
  newest_info_ = newest_var_.cwiseInverse().asDiagonal();
  next_keyframe_t_ = in.t + 1.0 / options_.keyframe_rate_hz;
  omega_m_prev_ = omega_m_b;
  domega_b_.setZero();
  startInterval();
  initialized_ = true;
  stats_.keyframes = 1;
}

void FactorGraphSmoother::startInterval() {
  const NavBiasState xi = factors::unpackState(window_.back()->block());
  pre_ = std::make_unique<factors::ImuPreintegration>(&pre_options_, xi.b_g, xi.b_a);
  const auto per_interval = static_cast<std::size_t>(std::ceil(1000.0 / options_.keyframe_rate_hz)) + 8;
  pre_->reserve(per_interval);
  leg_ = std::make_unique<factors::LegVelocityFactor>(options_.legodom, options_.gravity_w, xi.b_g, xi.b_a);
  leg_->reserve(per_interval);
}

NavBiasState FactorGraphSmoother::propagateFromNewest(factors::PredictedState* pred) const {
  const NavBiasState xi = factors::unpackState(window_.back()->block());
  const factors::PredictedState p = pre_->predict(xi.R_w_b, xi.p_w_b, xi.v_w_b, xi.b_g, xi.b_a);
  if (pred != nullptr) *pred = p;
  NavBiasState out = xi;
  out.R_w_b = p.R_w_b;
  out.p_w_b = p.p_w_b;
  out.v_w_b = p.v_w_b;
  return out;
}

void FactorGraphSmoother::closeInterval(double t) {
  double* bi = window_.back()->block();
  auto kf = std::make_unique<Keyframe>();
  kf->t = t;
  const NavBiasState xj = propagateFromNewest();
  factors::packState(xj, kf->block());
  double* bj = kf->block();
  addStateBlock(bj);
  window_.push_back(std::move(kf));
  ++stats_.keyframes;

  auto imu = std::make_unique<factors::ImuFactor>(pre_.get());
  addFactor(std::move(imu), {bi, bj}, std::move(pre_));
  if (leg_->numSamples() > 0) addFactor(std::move(leg_), {bi}, nullptr, true);
  leg_.reset();

  // Both modes run the causal fixed-lag smoother while streaming (batch: for the per-sample contact
  // model and the initial guesses; its factors are kept for the final solve).
  refreshPreintegrations();
  solveWindow(options_.solver.max_iterations);
  const double span = options_.window_s + 0.5 / options_.keyframe_rate_hz;
  while (window_.size() > 2 && window_.back()->t - window_.front()->t > span) marginalizeOldest();
  if (options_.solver.covariance) updateCovariance();
  startInterval();
}

void FactorGraphSmoother::refreshPreintegrations() {
  for (auto& f : factors_) {
    if (!f->pre) continue;
    const NavBiasState xi = factors::unpackState(f->blocks[0]);
    if (f->pre->needsReintegration(xi.b_g, xi.b_a)) {
      f->pre->reintegrate(xi.b_g, xi.b_a);
      static_cast<factors::ImuFactor*>(f->cost.get())->refresh();
      ++stats_.reintegrations;
    }
  }
}

void FactorGraphSmoother::solveWindow(int max_iterations) {
  ceres::Solver::Options so;
  so.linear_solver_type = options_.mode == Mode::kFixedLag && options_.solver.dense ? ceres::DENSE_NORMAL_CHOLESKY
                                                                                      : ceres::SPARSE_NORMAL_CHOLESKY;
  so.sparse_linear_algebra_library_type = ceres::SUITE_SPARSE;
  so.max_num_iterations = max_iterations;
  so.num_threads = 1;
  so.logging_type = ceres::SILENT;
  so.minimizer_progress_to_stdout = false;
  so.function_tolerance = 1e-10;
  so.gradient_tolerance = 1e-12;
  so.parameter_tolerance = 1e-10;
  // Warm-started, nearly linear problems: start with (almost) Gauss-Newton steps.
  so.initial_trust_region_radius = 1e10;
  ceres::Solver::Summary summary;
  const auto t0 = std::chrono::steady_clock::now();
  ceres::Solve(so, problem_.get(), &summary);
  stats_.solve_time_s += std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  ++stats_.solves;
  stats_.solver_iterations += static_cast<long long>(summary.iterations.size());
}

void FactorGraphSmoother::marginalizeOldest() {
  std::unique_ptr<Keyframe> oldest = std::move(window_.front());
  window_.pop_front();
  double* b0 = oldest->block();
  std::vector<factors::FactorRef> refs;
  std::vector<std::size_t> idx;
  for (std::size_t k = 0; k < factors_.size(); ++k) {
    const auto& f = factors_[k];
    if (std::find(f->blocks.begin(), f->blocks.end(), b0) != f->blocks.end()) {
      refs.push_back({f->cost.get(), nullptr, f->blocks});
      idx.push_back(k);
    }
  }
  const factors::ManifoldOf mof = [this](const double*) -> const factors::TangentManifold* { return &manifold_; };
  factors::MarginalizationResult m = factors::marginalize(refs, {b0}, mof);
  for (auto it = idx.rbegin(); it != idx.rend(); ++it) {
    problem_->RemoveResidualBlock(factors_[*it]->id);
    if (options_.mode == Mode::kBatch && !factors_[*it]->is_marginal) archive_.push_back(std::move(factors_[*it]));
    factors_.erase(factors_.begin() + static_cast<std::ptrdiff_t>(*it));
  }
  problem_->RemoveParameterBlock(b0);
  problem_->RemoveParameterBlock(b0 + factors::kP);
  SmootherEstimate e;
  e.t = oldest->t;
  e.x = factors::unpackState(b0);
  retired_estimates_.push_back(e);
  if (options_.mode == Mode::kBatch) retired_.push_back(std::move(oldest));
  if (m.prior) {
    addFactor(std::move(m.prior), m.kept_blocks);
    factors_.back()->is_marginal = true;
  }
  ++stats_.marginalizations;
}

void FactorGraphSmoother::updateCovariance() {
  // Recursive marginal of the newest keyframe: the previous newest keyframe's information (a
  // linear prior at its current estimate) and the new interval's IMU and leg factors, with the
  // previous keyframe eliminated by the same Schur complement as the window's marginalization.
  // It equals the window's marginal covariance of the newest keyframe up to re-linearisation of
  // the older factors, at a fraction of the cost (docs/smoother.md).
  if (window_.size() < 2) return;
  double* bi = window_[window_.size() - 2]->block();
  double* bj = window_.back()->block();
  const Eigen::LLT<Eigen::Matrix<double, 15, 15>> llt(0.5 * (newest_info_ + newest_info_.transpose()));
  if (llt.info() != Eigen::Success) return;
  factors::RowMajorMatrix S = llt.matrixU();
  std::vector<std::vector<double>> xbar{std::vector<double>(bi, bi + kStateSize)};
  factors::LinearizedPriorFactor prior_i({&manifold_}, xbar, S, Eigen::VectorXd::Zero(15));
  std::vector<factors::FactorRef> refs{{&prior_i, nullptr, {bi}}};
  for (const auto& f : factors_)
    if ((f->pre && f->blocks[0] == bi && f->blocks[1] == bj) || (f->is_leg && f->blocks[0] == bi))
      refs.push_back({f->cost.get(), nullptr, f->blocks});
  const factors::ManifoldOf mof = [this](const double*) -> const factors::TangentManifold* { return &manifold_; };
  const factors::MarginalizationResult m = factors::marginalize(refs, {bi}, mof);
  if (!m.prior || m.kept_blocks.size() != 1) return;
  const auto& Sj = m.prior->sqrtInformation();
  newest_info_ = Sj.transpose() * Sj;
  const Eigen::LDLT<Eigen::Matrix<double, 15, 15>> ldlt(newest_info_);
  newest_var_ = ldlt.solve(Eigen::Matrix<double, 15, 15>::Identity()).diagonal();
}

bool FactorGraphSmoother::update(const filter::FilterInput& in) {
  const int nj = model_->numJoints();
  const bool finite = std::isfinite(in.t) && in.gyro.allFinite() && in.acc.allFinite() && in.q.size() == nj &&
                      in.qd.size() == nj && in.tau.size() == nj && in.q.allFinite() && in.qd.allFinite() &&
                      in.tau.allFinite();
  if (!finite || (initialized_ && !(in.t > t_))) {
    ++stats_.rejected_samples;
    return false;
  }
  const Vec3 omega_m_b = mount_.R_b_imu * in.gyro;
  if (!initialized_) {
    initialize(in, omega_m_b);
  } else {
    const double dt = in.t - t_;
    const double alpha = dt / (dt + 1.0 / (2.0 * 3.14159265358979 * options_.domega_cutoff_hz));
    domega_b_ += alpha * ((omega_m_b - omega_m_prev_) / dt - domega_b_);
    omega_m_prev_ = omega_m_b;
    pre_->integrate(in.gyro, in.acc, domega_b_, dt);
    if (in.t >= next_keyframe_t_ - 1e-9) {
      closeInterval(in.t);
      next_keyframe_t_ += 1.0 / options_.keyframe_rate_hz;
      if (next_keyframe_t_ <= in.t) next_keyframe_t_ = in.t + 1.0 / options_.keyframe_rate_hz;
    }
  }
  t_ = in.t;
  ++stats_.samples;

  // Contact model and leg odometry at this sample, from the current estimate.
  factors::PredictedState pred;
  const NavBiasState est = propagateFromNewest(&pred);
  const Vec3 omega_b = mount_.R_b_imu * (in.gyro - est.b_g);
  const Vec3 g_b = pred.R_w_b.transpose() * options_.gravity_w;
  contact_.update(in.t, in.q, in.qd, in.tau, omega_b, g_b);
  const Vec3 v_hat_b = pred.R_w_b.transpose() * pred.v_w_b;
  int n_stance = 0;
  double max_force_weight = 0.0;
  const auto nl = model_->numLegs();
  for (int l = 0; l < nl; ++l) {
    const Leg& leg = model_->leg(l);
    const auto lu = static_cast<std::size_t>(l);
    v_leg_[lu] = filter::legBaseVelocity(leg, in.q.segment(leg.first_joint, leg.dof), in.qd.segment(leg.first_joint, leg.dof),
                                         omega_b, ws_);
    const filter::LegContact& c = contact_.leg(l);
    const double pf = factors::forceContactProbability(c.force_norm, options_.contact);
    const double pc = factors::consistencyProbability((v_leg_[lu] - v_hat_b).norm(), options_.contact);
    w_leg_[lu] = pf * pc;
    max_force_weight = std::max(max_force_weight, pf);
    n_stance += c.alpha ? 1 : 0;
    leg_force_log_.push_back(c.force_norm);
    leg_alpha_log_.push_back(c.alpha ? 1 : 0);
    leg_weight_log_.push_back(w_leg_[lu]);
  }
  const factors::LegVelocityCombination comb = factors::combineLegVelocities(v_leg_, w_leg_);
  // Batch re-weights from the solution, so it keeps samples whose force part alone is usable.
  const bool keep = options_.mode == Mode::kBatch ? max_force_weight >= options_.min_sample_weight && max_force_weight > 0.0
                                                  : comb.weight >= options_.min_sample_weight && comb.weight > 0.0;
  if (keep) {
    leg_->addSample(pre_->deltaTime(), pre_->deltas(), comb.v_b, comb.weight, max_force_weight);
    ++stats_.legodom_samples;
  } else {
    ++stats_.legodom_missing;
  }
  contact_log_.push_back({in.t, comb.v_b, comb.weight, n_stance});

  current_.t = in.t;
  current_.x = est;
  current_.var = newest_var_;
  if (options_.mode == Mode::kFixedLag) {
    outputs_.push_back(current_);
  } else {
    sample_t_.push_back(in.t);
  }
  return true;
}

void FactorGraphSmoother::reweightBatch() {
  // Recompute each sample's soft weight from the solution's predicted velocity. The per-leg
  // velocities are not kept; the combined velocity is, so the consistency of the combined
  // measurement with the solution replaces the consistency part (the force part is kept).
  if (!options_.contact.soft || !options_.contact.use_consistency) return;
  for (auto& f : factors_) {
    if (!f->is_leg) continue;
    auto* leg = static_cast<factors::LegVelocityFactor*>(f->cost.get());
    for (std::size_t k = 0; k < leg->numSamples(); ++k) {
      auto& s = leg->sample(k);
      const Vec3 v_hat = leg->predictedVelocity(f->blocks[0], k);
      s.weight = s.base_weight * factors::consistencyProbability((s.v_b - v_hat).norm(), options_.contact);
    }
  }
}

void FactorGraphSmoother::fillBatchOutputs() {
  outputs_.clear();
  outputs_.reserve(sample_t_.size());
  std::size_t s = 0;
  for (const auto& f : factors_) {
    if (!f->pre) continue;
    const NavBiasState xi = factors::unpackState(f->blocks[0]);
    const double ti = sample_t_.empty() ? 0.0 : sample_t_[s];
    SmootherEstimate e;
    e.t = ti;
    e.x = xi;
    outputs_.push_back(e);
    ++s;
    factors::PreintegratedDeltas d;
    const auto& readings = f->pre->readings();
    const Vec3& g = options_.gravity_w;
    // All but the last reading: the last one ends at the next keyframe, output by the next factor.
    for (std::size_t r = 0; r + 1 < readings.size() && s < sample_t_.size(); ++r) {
      const auto& rd = readings[r];
      factors::propagateDeltas(pre_options_, f->pre->biasGyroLin(), f->pre->biasAccLin(), rd.gyro, rd.acc, rd.domega_b,
                               rd.dt, d, false);
      const Vec3 dbg = xi.b_g - f->pre->biasGyroLin(), dba = xi.b_a - f->pre->biasAccLin();
      e.t = sample_t_[s];
      e.x = xi;
      e.x.R_w_b = xi.R_w_b * d.dR * expSO3(d.JRg * dbg);
      e.x.v_w_b = xi.v_w_b + g * d.dt + xi.R_w_b * (d.dv + d.Jvg * dbg + d.Jva * dba);
      e.x.p_w_b = xi.p_w_b + xi.v_w_b * d.dt + 0.5 * g * d.dt * d.dt + xi.R_w_b * (d.dp + d.Jpg * dbg + d.Jpa * dba);
      outputs_.push_back(e);
      ++s;
    }
  }
  // The last keyframe (end of the log).
  if (s < sample_t_.size()) {
    SmootherEstimate e;
    e.t = sample_t_[s];
    e.x = factors::unpackState(window_.back()->block());
    outputs_.push_back(e);
  }
}

void FactorGraphSmoother::finish() {
  if (!initialized_) return;
  // Close the trailing interval so that the final window holds every measurement (fixed-lag: the
  // causal outputs already written are not changed).
  if (pre_ && pre_->numReadings() > 0) closeInterval(t_);
  if (options_.mode == Mode::kFixedLag) return;

  // Batch: every factor of the log (archived as keyframes left the window, plus the window's),
  // without the marginalization priors, in one problem.
  for (auto& f : factors_)
    if (!f->is_marginal) archive_.push_back(std::move(f));
  factors_.clear();
  marg_prior_.reset();
  for (auto& k : window_) retired_.push_back(std::move(k));
  window_.clear();
  ceres::Problem::Options po;
  po.cost_function_ownership = ceres::DO_NOT_TAKE_OWNERSHIP;
  po.loss_function_ownership = ceres::DO_NOT_TAKE_OWNERSHIP;
  po.manifold_ownership = ceres::DO_NOT_TAKE_OWNERSHIP;
  problem_ = std::make_unique<ceres::Problem>(po);
  for (auto& k : retired_) addStateBlock(k->block());
  for (auto& f : archive_) f->id = problem_->AddResidualBlock(f->split.get(), nullptr, f->split->outerBlocks(f->blocks));
  factors_ = std::move(archive_);
  archive_.clear();
  for (auto& k : retired_) window_.push_back(std::move(k));
  retired_.clear();
  retired_estimates_.clear();
  // Time order of the IMU factors for the outputs.
  std::stable_sort(factors_.begin(), factors_.end(), [](const auto& a, const auto& b) {
    return (a->pre != nullptr) > (b->pre != nullptr);
  });
  for (int pass = 0; pass <= options_.solver.batch_reweight_passes; ++pass) {
    if (pass > 0) reweightBatch();
    refreshPreintegrations();
    solveWindow(options_.solver.batch_max_iterations);
  }
  refreshPreintegrations();
  fillBatchOutputs();
}

std::vector<SmootherEstimate> FactorGraphSmoother::keyframes() const {
  std::vector<SmootherEstimate> out = retired_estimates_;
  for (const auto& k : window_) {
    SmootherEstimate e;
    e.t = k->t;
    e.x = factors::unpackState(k->x.data());
    out.push_back(e);
  }
  return out;
}

}  // namespace proprio::smoother
