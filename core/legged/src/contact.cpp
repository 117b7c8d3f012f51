#include "proprio/legged/contact.hpp"

#include <algorithm>
#include <cmath>
#include <string>

#include "proprio/core/error.hpp"

namespace proprio::legged {

namespace {
void require(bool ok, const std::string& message) {
  if (!ok) throw InputError(ErrorKind::kBadOption, "filter.contact", 0, 0, message);
}
}  // namespace

const char* toString(ContactSource source) {
  switch (source) {
    case ContactSource::kTorque: return "torque";
    case ContactSource::kFootForce: return "foot_force";
    case ContactSource::kGiven: return "given";
  }
  return "?";
}

void ContactOptions::validate() const {
  require(!foot.scale.empty() && !foot.offset.empty(), "foot_force.scale and foot_force.offset need at least one value");
  for (const double v : foot.scale) require(std::isfinite(v) && v > 0.0, "foot_force.scale must be finite numbers > 0 [N per sensor unit]");
  for (const double v : foot.offset) require(std::isfinite(v), "foot_force.offset must be finite numbers [sensor units]");
  require(std::isfinite(foot.on_fraction) && foot.on_fraction > 0.0, "foot_force.on_fraction must be a finite number > 0");
  require(std::isfinite(foot.off_fraction) && foot.off_fraction >= 0.0, "foot_force.off_fraction must be a finite number >= 0");
  require(std::isfinite(foot.on_n) && foot.on_n >= 0.0, "foot_force.on_n must be >= 0 [N] (0 = use on_fraction)");
  require(std::isfinite(foot.off_n) && foot.off_n >= 0.0, "foot_force.off_n must be >= 0 [N] (0 = use off_fraction)");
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
  const int nl = model.numLegs();
  const double load = model.totalMass() * g / static_cast<double>(nl);
  weight_n_ = model.totalMass() * g;
  foot_on_ = options_.foot.on_n > 0.0 ? options_.foot.on_n : options_.foot.on_fraction * load;
  foot_off_ = options_.foot.off_n > 0.0 ? options_.foot.off_n : options_.foot.off_fraction * load;
  const auto perLeg = [&](const std::vector<double>& v, const char* key) {
    require(v.size() == 1 || v.size() == static_cast<std::size_t>(nl),
            std::string("foot_force.") + key + " needs one value or one per leg (" + std::to_string(nl) + ")");
    std::vector<double> out(static_cast<std::size_t>(nl));
    for (std::size_t l = 0; l < out.size(); ++l) out[l] = v.size() == 1 ? v[0] : v[l];
    return out;
  };
  scale_ = perLeg(options_.foot.scale, "scale");
  offset_ = perLeg(options_.foot.offset, "offset");
  if (options_.source == ContactSource::kFootForce) {
    require(foot_on_ > foot_off_, "foot_force: the on threshold (" + std::to_string(foot_on_) +
                                       " N) must be above the off threshold (" + std::to_string(foot_off_) + " N)");
    epsilon_ = 0.5 * (foot_on_ + foot_off_);
  }
  legs_.resize(static_cast<std::size_t>(nl));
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
    switchLeg(k, c.force_norm, on, off, t);
  }
  started_ = true;
}

void ContactDetector::switchLeg(std::size_t k, double force_norm, double on, double off, double t) {
  LegContact& c = legs_[k];
  bool want = c.alpha ? (force_norm > off) : (force_norm > on);
  if (!started_) {
    want = force_norm > epsilon_;
    t_switch_[k] = t;
  } else if (want != c.alpha && options_.min_dwell_s > 0.0 && t - t_switch_[k] < options_.min_dwell_s) {
    want = c.alpha;
  }
  if (want != c.alpha) t_switch_[k] = t;
  c.alpha = want;
}

double ContactDetector::calibratedForce(int leg, double raw) const {
  const auto k = static_cast<std::size_t>(leg);
  return std::max(0.0, scale_[k] * (raw - offset_[k]));
}

void ContactDetector::update(const LeggedSample& in, const BaseMotion& base, const Vec3& g_b, LegKinematicsCache* kin) {
  switch (options_.source) {
    case ContactSource::kTorque: update(in.t, in.q, in.qd, in.tau, base, g_b, kin); return;
    case ContactSource::kFootForce: updateFromFeet(in.t, in.foot_force, g_b); return;
    case ContactSource::kGiven: updateFromFeet(in.t, in.foot_contact, g_b); return;
  }
}

void ContactDetector::updateFromFeet(double t, const Eigen::VectorXd& feet, const Vec3& g_b) {
  const int nl = model_->numLegs();
  const bool have = feet.size() == nl;
  const double gn = g_b.norm();
  const Vec3 n_b = gn > 0.0 ? Vec3(-g_b / gn) : Vec3::UnitZ();  // the estimated vertical (up) in b
  if (options_.source == ContactSource::kGiven) {
    int n_stance = 0;
    for (int i = 0; i < nl; ++i) n_stance += have && feet[i] >= 0.5 ? 1 : 0;
    // The static share of the weight per stance leg, along the estimated vertical.
    const double share = n_stance > 0 ? weight_n_ / n_stance : 0.0;
    for (int i = 0; i < nl; ++i) {
      LegContact& c = legs_[static_cast<std::size_t>(i)];
      c.alpha = have && feet[i] >= 0.5;
      c.force_norm = c.alpha ? share : 0.0;
      c.F_b_foot = c.force_norm * n_b;
    }
    started_ = true;
    return;
  }
  for (int i = 0; i < nl; ++i) {
    const auto k = static_cast<std::size_t>(i);
    LegContact& c = legs_[k];
    c.force_norm = have ? calibratedForce(i, feet[i]) : 0.0;
    c.F_b_foot = c.force_norm * n_b;
    // Hysteresis: on above F_on, off at or below F_off; the first sample against their centre.
    switchLeg(k, c.force_norm, foot_on_, foot_off_, t);
  }
  started_ = true;
}

}  // namespace proprio::legged
