#include "proprio/legged/contact.hpp"

#include <cmath>
#include <string>

#include "proprio/core/error.hpp"

namespace proprio::legged {

namespace {
void require(bool ok, const std::string& message) {
  if (!ok) throw InputError(ErrorKind::kBadOption, "filter.contact", 0, 0, message);
}
}  // namespace

void ContactOptions::validate() const {
  require(std::isfinite(epsilon_fraction) && epsilon_fraction > 0.0,
          "epsilon_fraction must be a finite number > 0 (fraction of the static load per leg)");
  require(std::isfinite(epsilon_n) && epsilon_n >= 0.0, "epsilon_n must be >= 0 [N] (0 = use epsilon_fraction)");
  require(std::isfinite(hysteresis_n) && hysteresis_n >= 0.0, "hysteresis_n must be >= 0 [N]");
  require(std::isfinite(min_dwell_s) && min_dwell_s >= 0.0, "min_dwell_s must be >= 0 [s]");
  require(std::isfinite(qdd_cutoff_hz) && qdd_cutoff_hz > 0.0, "qdd_cutoff_hz must be a finite number > 0 [Hz]");
  require(std::isfinite(qdd_max_dt_s) && qdd_max_dt_s > 0.0, "qdd_max_dt_s must be a finite number > 0 [s]");
}

double contactThreshold(const ContactOptions& options, const RobotModel& model, double g) {
  if (options.epsilon_n > 0.0) return options.epsilon_n;
  return options.epsilon_fraction * model.totalMass() * g / static_cast<double>(model.numLegs());
}

ContactDetector::ContactDetector(const RobotModel& model, const ContactOptions& options, double g)
    : model_(&model), options_(options), own_kin_(model) {
  options_.validate();
  epsilon_ = contactThreshold(options_, model, g);
  require(epsilon_ > 0.0, "the contact threshold must be > 0 N");
  require(options_.hysteresis_n < 2.0 * epsilon_, "hysteresis_n must be < 2 epsilon (" +
                                                      std::to_string(2.0 * epsilon_) + " N)");
  legs_.resize(static_cast<std::size_t>(model.numLegs()));
  t_switch_.assign(legs_.size(), 0.0);
  qd_prev_ = Eigen::VectorXd::Zero(model.numJoints());
  qdd_ = Eigen::VectorXd::Zero(model.numJoints());
}

void ContactDetector::reset() {
  for (auto& l : legs_) l = LegContact{};
  started_ = false;
  qd_prev_.setZero();
  qdd_.setZero();
}

int ContactDetector::numStance() const {
  int n = 0;
  for (const auto& l : legs_) n += l.alpha ? 1 : 0;
  return n;
}

void ContactDetector::update(double t, const LegVectorRef& q, const LegVectorRef& qd, const LegVectorRef& tau,
                             const Vec3& omega_b, const Vec3& g_b, LegKinematicsCache* kin) {
  BaseMotion base;
  base.omega_b = omega_b;
  base.f_b = -g_b;
  update(t, q, qd, tau, base, g_b, kin);
}

void ContactDetector::update(double t, const LegVectorRef& q, const LegVectorRef& qd, const LegVectorRef& tau,
                             const BaseMotion& base, const Vec3& g_b, LegKinematicsCache* kin) {
  if (kin == nullptr) {
    own_kin_.update(q);
    kin = &own_kin_;
  }
  if (options_.inertia) {
    // qdd: first-order low-pass of the qd difference, y += a (x - y), a = dt / (dt + 1 / (2 pi fc)).
    const double dt = t - t_prev_;
    if (started_ && dt > 0.0 && dt <= options_.qdd_max_dt_s) {
      const double a = dt / (dt + 1.0 / (2.0 * 3.14159265358979323846 * options_.qdd_cutoff_hz));
      qdd_ += a * ((qd - qd_prev_) / dt - qdd_);
    } else {
      qdd_.setZero();
    }
    qd_prev_ = qd;
    t_prev_ = t;
    kin->updateDynamics(qd, qdd_, tau, base);
  } else {
    kin->updateDynamics(qd, tau, base.omega_b, g_b);
  }
  const double on = epsilon_ + 0.5 * options_.hysteresis_n;
  const double off = epsilon_ - 0.5 * options_.hysteresis_n;
  for (int i = 0; i < model_->numLegs(); ++i) {
    const auto k = static_cast<std::size_t>(i);
    LegContact& c = legs_[k];
    c.F_b_foot = kin->groundReactionForce(i);
    c.force_norm = c.F_b_foot.norm();
    // Eq. (4), with optional hysteresis (on/off thresholds) and dwell time.
    bool want = c.alpha ? (c.force_norm > off) : (c.force_norm > on);
    if (!started_) {
      want = c.force_norm > epsilon_;
      t_switch_[k] = t;
    } else if (want != c.alpha && options_.min_dwell_s > 0.0 && t - t_switch_[k] < options_.min_dwell_s) {
      want = c.alpha;
    }
    if (want != c.alpha) t_switch_[k] = t;
    c.alpha = want;
  }
  started_ = true;
}

}  // namespace proprio::legged
