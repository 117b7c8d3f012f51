// The factor-graph smoothers (proprio::smoother::FactorGraphSmoother) as `proprio run`
// estimators: "smoother" (fixed-lag, causal) and "batch" (the whole log in one problem). Each
// reads its own YAML section (same keys), replays the dataset through SensorPlayback sample by
// sample and returns the trajectory, contacts (with the soft-contact weights) and leg odometry at
// the IMU rate.
#include <yaml-cpp/yaml.h>

#include <charconv>
#include <functional>
#include <sstream>
#include <variant>

#include "estimators.hpp"
#include "proprio/core/yaml_util.hpp"
#include "proprio/datasets/io.hpp"
#include "proprio/smoother/smoother.hpp"

namespace proprio::cli {

namespace {

using smoother::Mode;
using smoother::SmootherOptions;

struct Key {
  std::string name;
  std::variant<double*, int*, bool*, std::string*> target;
};

std::vector<Key> keysFor(SmootherOptions& o, std::string& loss) {
  return {{"keyframe_rate_hz", &o.keyframe_rate_hz},
          {"window_s", &o.window_s},
          {"domega_cutoff_hz", &o.domega_cutoff_hz},
          {"imu.gyro_noise_density", &o.imu.gyro_noise_density},
          {"imu.acc_noise_density", &o.imu.acc_noise_density},
          {"imu.gyro_bias_random_walk", &o.imu.gyro_bias_random_walk},
          {"imu.acc_bias_random_walk", &o.imu.acc_bias_random_walk},
          {"imu.reintegrate_gyro_bias", &o.reintegrate_gyro_bias},
          {"imu.reintegrate_acc_bias", &o.reintegrate_acc_bias},
          {"legodom.sigma_x", &o.legodom.sigma_v.x()},
          {"legodom.sigma_y", &o.legodom.sigma_v.y()},
          {"legodom.sigma_z", &o.legodom.sigma_v.z()},
          {"legodom.loss", &loss},
          {"legodom.loss_scale", &o.legodom.loss_scale},
          {"contact.soft", &o.contact.soft},
          {"contact.force_threshold", &o.contact.force_threshold},
          {"contact.force_scale", &o.contact.force_scale},
          {"contact.use_consistency", &o.contact.use_consistency},
          {"contact.consistency_sigma", &o.contact.consistency_sigma},
          {"contact.min_sample_weight", &o.min_sample_weight},
          {"prior.roll_pitch_sigma", &o.prior.roll_pitch_sigma},
          {"prior.yaw_sigma", &o.prior.yaw_sigma},
          {"prior.position_sigma", &o.prior.position_sigma},
          {"prior.velocity_sigma", &o.prior.velocity_sigma},
          {"prior.gyro_bias_sigma", &o.prior.gyro_bias_sigma},
          {"prior.acc_bias_sigma", &o.prior.acc_bias_sigma},
          {"solver.max_iterations", &o.solver.max_iterations},
          {"solver.batch_max_iterations", &o.solver.batch_max_iterations},
          {"solver.batch_reweight_passes", &o.solver.batch_reweight_passes},
          {"solver.covariance", &o.solver.covariance},
          {"solver.dense", &o.solver.dense}};
}

void readSection(const YAML::Node& node, const std::string& prefix, const std::vector<Key>& keys, const std::string& file) {
  if (!node.IsDefined() || node.IsNull()) return;
  if (!node.IsMap()) throw yaml::errorAt(node, file, ErrorKind::kBadValue, "'" + prefix + "': expected a map");
  for (auto it = node.begin(); it != node.end(); ++it) {
    const std::string key = it->first.as<std::string>();
    const std::string path = prefix.empty() ? key : prefix + "." + key;
    if (it->second.IsMap()) {
      readSection(it->second, path, keys, file);
      continue;
    }
    const Key* k = nullptr;
    for (const auto& c : keys)
      if (c.name == path) k = &c;
    if (k == nullptr) {
      std::string all;
      for (const auto& c : keys) all += (all.empty() ? "" : ", ") + c.name;
      throw yaml::errorAt(it->first, file, ErrorKind::kBadValue, "unknown key '" + path + "' (expected one of: " + all + ")");
    }
    const YAML::Node& v = it->second;
    if (auto* d = std::get_if<double*>(&k->target)) {
      **d = yaml::asFiniteDouble(v, file, path);
    } else if (auto* i = std::get_if<int*>(&k->target)) {
      **i = yaml::as<int>(v, file, path, "an integer");
    } else if (auto* b = std::get_if<bool*>(&k->target)) {
      **b = yaml::as<bool>(v, file, path, "true or false");
    } else if (auto* s = std::get_if<std::string*>(&k->target)) {
      **s = yaml::as<std::string>(v, file, path, "a string");
    }
  }
}

std::string toYaml(SmootherOptions o) {
  std::string loss = factors::robustLossName(o.legodom.loss);
  std::ostringstream out;
  std::string section;
  for (const auto& k : keysFor(o, loss)) {
    const auto dot = k.name.find('.');
    const std::string sec = dot == std::string::npos ? "" : k.name.substr(0, dot);
    const std::string leaf = dot == std::string::npos ? k.name : k.name.substr(dot + 1);
    if (sec != section && !sec.empty()) out << sec << ":\n";
    section = sec;
    out << (sec.empty() ? "" : "  ") << leaf << ": ";
    if (auto* d = std::get_if<double*>(&k.target)) {
      char buf[32];
      const auto res = std::to_chars(buf, buf + sizeof(buf), **d);  // shortest round-trip form
      out << std::string(buf, res.ptr);
    }
    if (auto* i = std::get_if<int*>(&k.target)) out << **i;
    if (auto* b = std::get_if<bool*>(&k.target)) out << (**b ? "true" : "false");
    if (auto* s = std::get_if<std::string*>(&k.target)) out << **s;
    out << "\n";
  }
  return out.str();
}

SmootherOptions optionsFromYaml(const YAML::Node& section, const std::string& file, Mode mode) {
  SmootherOptions o;
  o.mode = mode;
  std::string loss = factors::robustLossName(o.legodom.loss);
  readSection(section, "", keysFor(o, loss), file);
  try {
    o.legodom.loss = factors::parseRobustLoss(loss);
    o.validate();
  } catch (const InputError& e) {
    throw InputError(ErrorKind::kBadOption, file, 0, 0, e.message());
  }
  return o;
}

nlohmann::json yamlToJson(const YAML::Node& n) {
  if (n.IsMap()) {
    nlohmann::json j = nlohmann::json::object();
    for (auto it = n.begin(); it != n.end(); ++it) j[it->first.as<std::string>()] = yamlToJson(it->second);
    return j;
  }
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

EstimatorOutput runSmoother(Mode mode, const data::Dataset& ds, const YAML::Node& section, const std::string& file,
                            nlohmann::json& used_config, const std::function<void(double)>& progress) {
  const SmootherOptions options = optionsFromYaml(section, file, mode);
  used_config = yamlToJson(YAML::Load(toYaml(options)));
  ImuExtrinsics mount;
  mount.R_b_imu = ds.meta.R_b_imu;
  mount.p_b_imu = ds.meta.p_b_imu;
  smoother::FactorGraphSmoother s(ds.robot, mount, options);
  const RobotModel& model = *ds.robot;

  data::SensorPlayback playback(ds);
  const std::size_t n = playback.size();
  const std::size_t progress_every = std::max<std::size_t>(1, n / 200);
  data::SensorFrame frame;
  std::size_t k = 0;
  while (playback.next(frame)) {
    const filter::FilterInput in{frame.t,
                                 frame.gyro,
                                 frame.acc,
                                 {frame.q.data(), frame.q.size()},
                                 {frame.qd.data(), frame.qd.size()},
                                 {frame.tau.data(), frame.tau.size()},
                                 nullptr};
    s.update(in);
    if (++k % progress_every == 0 && progress) progress(0.9 * static_cast<double>(k) / static_cast<double>(n));
  }
  s.finish();
  if (progress) progress(1.0);

  EstimatorOutput out;
  data::Trajectory& traj = out.trajectory;
  traj.estimator = mode == Mode::kBatch ? "batch" : "smoother";
  const auto& est = s.outputs();
  const bool cov = mode == Mode::kFixedLag && options.solver.covariance;
  traj.reserve(est.size(), /*with_biases=*/true, cov);
  for (const auto& e : est) {
    traj.t.push_back(e.t);
    traj.p_w_b.push_back(e.x.p_w_b);
    traj.q_w_b.push_back(quaternionFromRotation(e.x.R_w_b));
    traj.v_w_b.push_back(e.x.v_w_b);
    traj.gyro_bias.push_back(e.x.b_g);
    traj.acc_bias.push_back(e.x.b_a);
    if (cov) {
      traj.var_theta.push_back(e.var.segment<3>(0));
      traj.var_p.push_back(e.var.segment<3>(3));
      traj.var_v.push_back(e.var.segment<3>(6));
      traj.var_gyro_bias.push_back(e.var.segment<3>(9));
      traj.var_acc_bias.push_back(e.var.segment<3>(12));
    }
  }

  // Contacts and leg odometry: one column per accepted sample (the same samples as outputs()).
  const auto& log = s.contactLog();
  const auto nl = static_cast<Eigen::Index>(model.numLegs());
  const auto m = static_cast<Eigen::Index>(log.size());
  data::ContactEstimates contacts;
  for (const auto& leg : model.legs()) contacts.feet.push_back(leg.name);
  contacts.alpha.resize(nl, m);
  contacts.force_norm.resize(nl, m);
  contacts.weight.resize(nl, m);
  data::LegOdometryLog legodom;
  for (Eigen::Index c = 0; c < m; ++c) {
    const auto& cs = log[static_cast<std::size_t>(c)];
    contacts.t.push_back(cs.t);
    for (Eigen::Index l = 0; l < nl; ++l) {
      const auto idx = static_cast<std::size_t>(c * nl + l);
      contacts.alpha(l, c) = s.legAlphaLog()[idx];
      contacts.force_norm(l, c) = s.legForceLog()[idx];
      contacts.weight(l, c) = s.legWeightLog()[idx];
    }
    legodom.t.push_back(cs.t);
    legodom.v_b.push_back(cs.v_b);
    const std::size_t ci = std::min(static_cast<std::size_t>(c), est.size() - 1);
    legodom.v_w.push_back(est.empty() ? cs.v_b : Vec3(est[ci].x.R_w_b * cs.v_b));
    legodom.n_stance.push_back(cs.n_stance);
  }
  out.contacts = std::move(contacts);
  out.legodom = std::move(legodom);

  const smoother::SmootherStats& st = s.stats();
  out.stats = {{"samples", st.samples},
               {"rejected_samples", st.rejected_samples},
               {"keyframes", st.keyframes},
               {"solves", st.solves},
               {"solver_iterations", st.solver_iterations},
               {"marginalizations", st.marginalizations},
               {"reintegrations", st.reintegrations},
               {"legodom_samples", st.legodom_samples},
               {"legodom_missing", st.legodom_missing},
               {"solve_time_s", st.solve_time_s},
               {"contact_threshold_n", s.contactThreshold()},
               {"rejected_measurements", st.rejected_samples}};
  return out;
}

PROPRIO_ESTIMATOR({"smoother",
                   "Fixed-lag factor-graph smoother (Ceres): IMU preintegration + soft-contact leg-odometry factors, "
                   "marginalization",
                   20,
                   [] { return toYaml(SmootherOptions{}); },
                   [](const data::Dataset& ds, const YAML::Node& section, const std::string& file, nlohmann::json& used,
                      const std::function<void(double)>& progress, OutputChannel* /*returns every row*/) {
                     return runSmoother(Mode::kFixedLag, ds, section, file, used, progress);
                   }});

PROPRIO_ESTIMATOR({"batch",
                   "Batch factor-graph smoother (Ceres, SuiteSparse): the whole log in one problem",
                   30,
                   [] {
                     SmootherOptions o;
                     o.mode = Mode::kBatch;
                     return toYaml(o);
                   },
                   [](const data::Dataset& ds, const YAML::Node& section, const std::string& file, nlohmann::json& used,
                      const std::function<void(double)>& progress, OutputChannel* /*returns every row*/) {
                     return runSmoother(Mode::kBatch, ds, section, file, used, progress);
                   }});

}  // namespace

}  // namespace proprio::cli
