// The paper's causal estimator (proprio::filter::ProprioFilter) as a `proprio run` estimator:
// reads the `filter:` section of the configuration, replays the dataset through SensorPlayback
// sample by sample and collects the trajectory, contacts and raw leg odometry at the IMU rate,
// into `proprio run`'s output channel (written out while the filter runs) when it has one.
#include <yaml-cpp/yaml.h>

#include <stdexcept>

#include "estimators.hpp"
#include "proprio/datasets/io.hpp"
#include "proprio/filter/options_yaml.hpp"
#include "proprio/filter/proprio_filter.hpp"

namespace proprio::cli {

namespace {

// A YAML tree as JSON: maps and sequences kept, scalars as bool, number or string.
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

/// Rows between two publications to the output channel.
constexpr std::size_t kPublishEvery = 8192;

/// Sizes every output of the filter for n samples (the contact feet in model order).
void sizeOutputs(EstimatorOutput& out, const RobotModel& model, std::size_t n) {
  data::Trajectory& traj = out.trajectory;
  traj.estimator = "filter";
  for (auto* v : {&traj.p_w_b, &traj.v_w_b, &traj.gyro_bias, &traj.var_p, &traj.var_v, &traj.var_theta, &traj.var_gyro_bias})
    v->resize(n);
  traj.t.resize(n);
  traj.q_w_b.resize(n);
  data::ContactEstimates contacts;
  for (const auto& leg : model.legs()) contacts.feet.push_back(leg.name);
  const auto nl = static_cast<Eigen::Index>(model.numLegs());
  contacts.alpha.resize(nl, static_cast<Eigen::Index>(n));
  contacts.force_norm.resize(nl, static_cast<Eigen::Index>(n));
  contacts.t.resize(n);
  out.contacts = std::move(contacts);
  data::LegOdometryLog legodom;
  legodom.t.resize(n);
  legodom.v_b.resize(n);
  legodom.v_w.resize(n);
  legodom.n_stance.resize(n);
  out.legodom = std::move(legodom);
}

EstimatorOutput runFilter(const data::Dataset& ds, const YAML::Node& section, const std::string& file,
                          nlohmann::json& used_config, const std::function<void(double)>& progress,
                          OutputChannel* channel) {
  const filter::FilterOptions options = filter::filterOptionsFromYaml(section, file);
  used_config = yamlToJson(YAML::Load(filter::filterOptionsToYaml(options)));
  ImuExtrinsics mount;
  mount.R_b_imu = ds.meta.R_b_imu;
  mount.p_b_imu = ds.meta.p_b_imu;
  filter::ProprioFilter f(ds.robot, mount, options);
  const RobotModel& model = *ds.robot;

  data::SensorPlayback playback(ds);
  const std::size_t n = playback.size();
  EstimatorOutput local;
  EstimatorOutput& rows = channel ? channel->storage() : local;
  sizeOutputs(rows, model, n);
  data::Trajectory& traj = rows.trajectory;
  data::ContactEstimates& contacts = *rows.contacts;
  data::LegOdometryLog& legodom = *rows.legodom;
  const auto nl = static_cast<Eigen::Index>(model.numLegs());

  data::SensorFrame frame;
  std::size_t k = 0;      // frames
  std::size_t done = 0;   // rows written (samples the filter accepted)
  const std::size_t progress_every = std::max<std::size_t>(1, n / 200);
  while (playback.next(frame)) {
    const filter::FilterInput in{frame.t,
                                 frame.gyro,
                                 frame.acc,
                                 {frame.q.data(), frame.q.size()},
                                 {frame.qd.data(), frame.qd.size()},
                                 {frame.tau.data(), frame.tau.size()},
                                 nullptr};
    if (f.update(in)) {
      if (done == n) throw std::logic_error("SensorPlayback yielded more frames than its size()");
      const std::size_t i = done++;
      traj.t[i] = frame.t;
      traj.p_w_b[i] = f.position();
      traj.q_w_b[i] = quaternionFromRotation(f.rotation());
      traj.v_w_b[i] = f.velocity();
      traj.gyro_bias[i] = f.gyroBiasImu();
      traj.var_p[i] = f.varPosition();
      traj.var_v[i] = f.varVelocity();
      traj.var_theta[i] = f.varAttitude();
      // Bias covariance rotated from the base into the IMU frame (only its diagonal is stored).
      const Mat3 P_bb = f.xkf().covariance().bottomRightCorner<3, 3>();
      traj.var_gyro_bias[i] =
          options.xkf.enabled ? Vec3((mount.R_b_imu.transpose() * P_bb * mount.R_b_imu).diagonal()) : Vec3::Zero();
      const auto col = static_cast<Eigen::Index>(i);
      contacts.t[i] = frame.t;
      for (Eigen::Index l = 0; l < nl; ++l) {
        const auto& c = f.contacts().leg(static_cast<int>(l));
        contacts.alpha(l, col) = c.alpha ? 1 : 0;
        contacts.force_norm(l, col) = c.force_norm;
      }
      legodom.t[i] = frame.t;
      legodom.v_b[i] = f.legOdometry().velocity();
      legodom.v_w[i] = f.rotation() * f.legOdometry().velocity();
      legodom.n_stance[i] = f.legOdometry().numStance();
      if (channel && done % kPublishEvery == 0) channel->publish(done);
    }
    if (++k % progress_every == 0 && progress) progress(static_cast<double>(k) / static_cast<double>(n));
  }
  EstimatorOutput out;  // the rows (without a channel) and the stats
  if (channel) {
    channel->publish(done, /*last=*/true);
  } else {
    out = std::move(local);
    truncateRows(out, done);
  }

  const filter::FilterStats& s = f.stats();
  out.stats = {{"samples", s.samples},
               {"rejected_samples", s.rejected_samples},
               {"time_gaps", s.time_gaps},
               {"nlo_gravity_rejected", s.nlo_gravity_rejected},
               {"xkf_rejected", s.xkf_rejected},
               {"xkf_resets", s.xkf_resets},
               {"legodom_updates", s.legodom_updates},
               {"legodom_missing", s.legodom_missing},
               {"legodom_rejected", s.legodom_rejected},
               {"contact_threshold_n", f.contacts().epsilon()},
               {"rejected_measurements", s.rejected_samples + s.nlo_gravity_rejected + s.xkf_rejected + s.legodom_rejected}};
  return out;
}

PROPRIO_ESTIMATOR({"filter",
                   "The paper's causal estimator: GRF contact, leg odometry, NLO + XKF attitude, LTV KF",
                   10,
                   [] { return filter::filterOptionsToYaml(filter::FilterOptions{}); },
                   runFilter});

}  // namespace

}  // namespace proprio::cli
