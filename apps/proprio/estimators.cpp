#include "estimators.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>

#include "proprio/datasets/io.hpp"

namespace proprio::cli {

namespace {
std::vector<Estimator>& estimatorRegistry() {
  static std::vector<Estimator> estimators;
  return estimators;
}
}  // namespace

bool registerEstimator(Estimator estimator) {
  estimatorRegistry().push_back(std::move(estimator));
  return true;
}

void truncateRows(EstimatorOutput& out, std::size_t n) {
  const auto keep = [n](auto& v) {
    if (v.size() > n) v.resize(n);
  };
  data::Trajectory& t = out.trajectory;
  for (auto* v : {&t.p_w_b, &t.v_w_b, &t.gyro_bias, &t.acc_bias, &t.var_p, &t.var_v, &t.var_theta, &t.var_gyro_bias,
                  &t.var_acc_bias})
    keep(*v);
  keep(t.t);
  keep(t.q_w_b);
  if (out.contacts) {
    data::ContactEstimates& c = *out.contacts;
    const auto cols = static_cast<Eigen::Index>(std::min(n, c.t.size()));
    keep(c.t);
    if (c.alpha.cols() > cols) c.alpha.conservativeResize(Eigen::NoChange, cols);
    if (c.force_norm.cols() > cols) c.force_norm.conservativeResize(Eigen::NoChange, cols);
    if (c.weight.cols() > cols) c.weight.conservativeResize(Eigen::NoChange, cols);
  }
  if (out.legodom) {
    data::LegOdometryLog& l = *out.legodom;
    keep(l.t);
    keep(l.v_b);
    keep(l.v_w);
    keep(l.n_stance);
  }
}

nlohmann::json yamlToJson(const YAML::Node& n) {
  if (n.IsMap()) {
    nlohmann::json j = nlohmann::json::object();
    for (auto it = n.begin(); it != n.end(); ++it) j[it->first.as<std::string>()] = yamlToJson(it->second);
    return j;
  }
  if (n.IsSequence()) {
    nlohmann::json j = nlohmann::json::array();
    for (const auto& c : n) j.push_back(yamlToJson(c));
    return j;
  }
  if (!n.IsScalar()) return nullptr;
  const std::string s = n.Scalar();
  if (s == "true") return true;
  if (s == "false") return false;
  try {
    std::size_t pos = 0;
    const double v = std::stod(s, &pos);
    if (pos == s.size()) return v;
  } catch (const std::exception&) {
  }
  return s;
}

namespace {

/// Rows between two publications to the output channel.
constexpr std::size_t kPublishEvery = 8192;

/// Sizes every block of `out` that `layout` fills for n rows.
void sizeOutputs(EstimatorOutput& out, const legged::EstimateLayout& layout, std::size_t n) {
  data::Trajectory& traj = out.trajectory;
  traj.estimator = layout.estimator;
  traj.t.resize(n);
  traj.q_w_b.resize(n);
  traj.p_w_b.resize(n);
  traj.v_w_b.resize(n);
  traj.gyro_bias.resize(n);
  if (layout.acc_bias) traj.acc_bias.resize(n);
  if (layout.covariance) {
    for (auto* v : {&traj.var_p, &traj.var_v, &traj.var_theta, &traj.var_gyro_bias}) v->resize(n);
    if (layout.acc_bias_covariance) traj.var_acc_bias.resize(n);
  }
  data::ContactEstimates contacts;
  contacts.feet = layout.feet;
  const auto nl = static_cast<Eigen::Index>(layout.feet.size());
  contacts.t.resize(n);
  contacts.alpha.resize(nl, static_cast<Eigen::Index>(n));
  contacts.force_norm.resize(nl, static_cast<Eigen::Index>(n));
  if (layout.contact_weights) contacts.weight.resize(nl, static_cast<Eigen::Index>(n));
  out.contacts = std::move(contacts);
  data::LegOdometryLog legodom;
  legodom.t.resize(n);
  legodom.v_b.resize(n);
  legodom.v_w.resize(n);
  legodom.n_stance.resize(n);
  out.legodom = std::move(legodom);
}

/// The estimates as rows of an EstimatorOutput sized for `capacity` rows, published to the
/// channel (when there is one) every kPublishEvery rows and at the end.
class OutputRowsSink final : public legged::EstimateSink {
 public:
  OutputRowsSink(EstimatorOutput& rows, std::size_t capacity, OutputChannel* channel)
      : rows_(rows), capacity_(capacity), channel_(channel) {}

  void begin(const legged::EstimateLayout& layout) override {
    layout_ = layout;
    sizeOutputs(rows_, layout, capacity_);
  }

  void write(const legged::LeggedEstimate& e) override {
    if (done_ == capacity_) throw std::logic_error("an estimator wrote more rows than the samples it was given");
    const std::size_t i = done_++;
    data::Trajectory& traj = rows_.trajectory;
    traj.t[i] = e.t;
    traj.p_w_b[i] = e.p_w_b;
    traj.q_w_b[i] = quaternionFromRotation(e.R_w_b);
    traj.v_w_b[i] = e.v_w_b;
    traj.gyro_bias[i] = e.gyro_bias;
    if (layout_.acc_bias) traj.acc_bias[i] = e.acc_bias;
    if (layout_.covariance) {
      traj.var_p[i] = e.var_p;
      traj.var_v[i] = e.var_v;
      traj.var_theta[i] = e.var_theta;
      traj.var_gyro_bias[i] = e.var_gyro_bias;
      if (layout_.acc_bias_covariance) traj.var_acc_bias[i] = e.var_acc_bias;
    }
    data::ContactEstimates& contacts = *rows_.contacts;
    const auto col = static_cast<Eigen::Index>(i);
    contacts.t[i] = e.t;
    for (std::size_t l = 0; l < e.legs.size(); ++l) {
      const auto row = static_cast<Eigen::Index>(l);
      contacts.alpha(row, col) = e.legs[l].contact ? 1 : 0;
      contacts.force_norm(row, col) = e.legs[l].force_norm;
      if (layout_.contact_weights) contacts.weight(row, col) = e.legs[l].weight;
    }
    data::LegOdometryLog& legodom = *rows_.legodom;
    legodom.t[i] = e.t;
    legodom.v_b[i] = e.legodom_v_b;
    legodom.v_w[i] = e.legodom_v_w;
    legodom.n_stance[i] = e.n_stance;
    if (channel_ && done_ % kPublishEvery == 0) channel_->publish(done_);
  }

  void end() override {
    if (channel_) channel_->publish(done_, /*last=*/true);
  }

  std::size_t rows() const { return done_; }

 private:
  EstimatorOutput& rows_;
  std::size_t capacity_;
  OutputChannel* channel_;
  legged::EstimateLayout layout_;
  std::size_t done_ = 0;
};

}  // namespace

EstimatorOutput runOverDataset(legged::Estimator& estimator, const data::Dataset& dataset,
                               const std::function<void(double)>& progress, OutputChannel* channel) {
  data::SensorPlayback playback(dataset);
  const std::size_t n = playback.size();
  EstimatorOutput local;
  OutputRowsSink sink(channel ? channel->storage() : local, n, channel);
  legged::LeggedSample sample(dataset.robot->numJoints());
  const std::size_t progress_every = std::max<std::size_t>(1, n / 200);
  std::size_t k = 0;
  const auto next = [&](legged::LeggedSample& s) {
    if (!playback.next(s)) return false;
    if (++k % progress_every == 0 && progress) progress(static_cast<double>(k) / static_cast<double>(n));
    return true;
  };
  legged::runEstimator(estimator, sample, next, sink);
  if (progress) progress(1.0);
  EstimatorOutput out;  // the rows (without a channel) and the stats
  if (!channel) {
    out = std::move(local);
    truncateRows(out, sink.rows());
  }
  out.stats = nlohmann::json::object();
  for (const auto& [name, value] : estimator.statistics()) {
    // Counters as integers (run.json), everything else as numbers.
    if (std::isfinite(value) && value == std::floor(value) && std::abs(value) < 9.0e15)
      out.stats[name] = static_cast<long long>(value);
    else
      out.stats[name] = value;
  }
  return out;
}

std::vector<Estimator> registeredEstimators() {
  auto out = estimatorRegistry();
  std::stable_sort(out.begin(), out.end(), [](const auto& a, const auto& b) { return a.order < b.order; });
  return out;
}

}  // namespace proprio::cli
