// What both engines write (log.hpp).
#include "log.hpp"

#include <charconv>
#include <cmath>
#include <sstream>

namespace proprio::sim::detail {

void allocateLog(SimResult& res, std::shared_ptr<const RobotModel> model, std::size_t n_samples) {
  SimTruth& tr = res.truth;
  data::Dataset& ds = res.dataset;
  const int L = model->numLegs();
  const int nj = model->numJoints();
  const auto NL = static_cast<std::size_t>(L);
  tr.t.resize(n_samples);
  tr.p_w_b.resize(n_samples);
  tr.R_w_b.resize(n_samples);
  tr.v_w_b.resize(n_samples);
  tr.omega_b.resize(n_samples);
  tr.domega_b.resize(n_samples);
  tr.a_w_b.resize(n_samples);
  tr.mount_deflection_m.resize(n_samples);
  tr.mount_deflection_rate_mps.resize(n_samples);
  tr.q.resize(nj, static_cast<Eigen::Index>(n_samples));
  tr.qd.resize(nj, static_cast<Eigen::Index>(n_samples));
  tr.qdd.resize(nj, static_cast<Eigen::Index>(n_samples));
  for (auto* v : {&tr.p_w_foot, &tr.v_w_foot, &tr.F_w_foot}) v->assign(NL, std::vector<Vec3>(n_samples));
  for (auto* v : {&tr.contact, &tr.on_foam, &tr.scheduled_stance, &tr.terrain})
    v->assign(NL, std::vector<std::uint8_t>(n_samples));
  for (auto* v : {&tr.sinkage_m, &tr.surface_z_m}) v->assign(NL, std::vector<double>(n_samples));
  ds.robot = model;
  ds.imu.t.resize(n_samples);
  ds.imu.gyro.resize(n_samples);
  ds.imu.acc.resize(n_samples);
  ds.joints.t.resize(n_samples);
  ds.joints.q.resize(nj, static_cast<Eigen::Index>(n_samples));
  ds.joints.qd.resize(nj, static_cast<Eigen::Index>(n_samples));
  ds.joints.tau.resize(nj, static_cast<Eigen::Index>(n_samples));
  ds.groundtruth.emplace();
  ds.contacts.emplace();
  data::ContactStream& cs = *ds.contacts;
  for (const Leg& leg : model->legs()) cs.feet.push_back(leg.name);
  cs.t.resize(n_samples);
  cs.contact.resize(L, static_cast<Eigen::Index>(n_samples));
  cs.force_w.resize(3 * L, static_cast<Eigen::Index>(n_samples));
}

std::string shortest(double v) {
  char buf[64];
  const auto end = std::to_chars(buf, buf + sizeof buf, v).ptr;  // shortest round trip
  return std::string(buf, end);
}

double secantStiffness(const GroundKind& kind, double F, Engine engine, const std::function<double(double)>& sls_compression) {
  if (!(F > 0.0)) return 0.0;
  switch (kind.law) {
    case GroundLaw::kRigid: return kind.stiffness_npm;
    case GroundLaw::kFoam: return engine == Engine::kHome ? F / sls_compression(F) : kind.stiffness_npm;
    case GroundLaw::kFoamSlow: return kind.slow.secantStiffness(F);
  }
  return 0.0;
}

void groundStats(SimResult& res, Engine engine, const std::function<double(double)>& sls_compression) {
  const SimTruth& tr = res.truth;
  const auto& kinds = res.scenario.world.kinds;
  res.ground.assign(kinds.size(), GroundStats{});
  std::vector<double> sum_f(kinds.size(), 0.0), sum_d(kinds.size(), 0.0);
  for (std::size_t l = 0; l < tr.contact.size(); ++l)
    for (std::size_t k = 0; k < tr.t.size(); ++k) {
      if (!tr.contact[l][k]) continue;
      const std::size_t g = tr.terrain[l][k];
      if (g >= kinds.size()) continue;
      ++res.ground[g].stance_samples;
      sum_f[g] += tr.F_w_foot[l][k].z();
      sum_d[g] += tr.sinkage_m[l][k];
    }
  for (std::size_t g = 0; g < kinds.size(); ++g) {
    GroundStats& s = res.ground[g];
    if (s.stance_samples == 0) continue;
    s.mean_stance_load_n = sum_f[g] / static_cast<double>(s.stance_samples);
    s.mean_sinkage_m = sum_d[g] / static_cast<double>(s.stance_samples);
    s.secant_stiffness_npm = secantStiffness(kinds[g], s.mean_stance_load_n, engine, sls_compression);
  }
}

void footSensorLog(SimResult& res, const SimOptions& o) {
  const SimTruth& tr = res.truth;
  const std::size_t n = tr.t.size();
  const auto nl = static_cast<Eigen::Index>(tr.F_w_foot.size());
  data::FeetStream& f = res.dataset.feet.emplace();
  f.t = tr.t;
  f.has_force = true;
  f.has_contact = true;
  f.force.resize(nl, static_cast<Eigen::Index>(n));
  f.contact.resize(nl, static_cast<Eigen::Index>(n));
  FootForceSensor sensor(sensorSpec(o), o.seed);
  for (std::size_t k = 0; k < n; ++k)
    for (Eigen::Index l = 0; l < nl; ++l) {
      const auto lu = static_cast<std::size_t>(l);
      f.force(l, static_cast<Eigen::Index>(k)) = sensor.read(tr.F_w_foot[lu][k].norm());
      f.contact(l, static_cast<Eigen::Index>(k)) = tr.contact[lu][k] ? 1.0 : 0.0;
    }
}

namespace {

// The segment fields of ground kind g (name, law, parameters, measured load).
data::TerrainSegment kindSegment(const SimResult& res, const SimOptions& o, std::size_t g, double t0, double t1) {
  const GroundKind& kind = res.scenario.world.kinds[g];
  const GroundStats& st = res.ground[g];
  const Engine engine = o.engine;
  data::TerrainSegment s;
  s.t_begin = t0;
  s.t_end = t1;
  s.label = kind.label;
  s.name = kind.name;
  auto add = [&](const char* k, double v) { s.params.emplace_back(k, v); };
  switch (kind.law) {
    case GroundLaw::kRigid:
      s.law = "kelvin_voigt";
      add("stiffness", kind.stiffness_npm);
      add("damping", kind.damping_nspm);
      add("exponent", 1.0);
      add("recovery_tau_s", 0.0);
      break;
    case GroundLaw::kFoam:
      if (engine == Engine::kHome) {
        // §5.1: f(d) + k1 (d - u) + c_c d', densifying f with low-strain stiffness k0.
        s.law = "sls_densifying";
        add("stiffness", o.foam_stiffness_npm);
        add("damping", o.foam_compression_damping_nspm);
        add("exponent", 1.0);
        add("slow_stiffness_npm", o.foam_relaxing_stiffness_npm);
        add("slow_damping_nspm", o.foam_relaxing_damping_nspm);
        add("recovery_tau_s", o.foam_relaxing_damping_nspm * (o.foam_stiffness_npm + o.foam_relaxing_stiffness_npm) /
                                  (o.foam_stiffness_npm * o.foam_relaxing_stiffness_npm));
      } else {
        s.law = "kelvin_voigt";
        add("stiffness", kind.stiffness_npm);
        add("damping", kind.damping_nspm);
        add("exponent", 1.0);
        add("recovery_tau_s", 0.0);
      }
      break;
    case GroundLaw::kFoamSlow:
      s.law = "hunt_crossley_slow";
      add("stiffness", kind.slow.k);
      add("damping", kind.slow.lambda);
      add("exponent", kind.slow.n);
      add("slow_stiffness_npm", kind.slow.k_r);
      add("slow_damping_nspm", kind.slow.c_r);
      add("recovery_tau_s", kind.slow.recoveryTau());
      break;
  }
  add("friction", kind.friction);
  if (st.stance_samples > 0) {
    add("secant_stiffness_npm", st.secant_stiffness_npm);
    add("mean_stance_load_n", st.mean_stance_load_n);
    add("mean_sinkage_m", st.mean_sinkage_m);
  }
  return s;
}

// Segments of a per-sample kind sequence: a new segment at every change.
std::vector<data::TerrainSegment> segmentsOf(const SimResult& res, const SimOptions& o, const std::vector<std::uint8_t>& kind) {
  std::vector<data::TerrainSegment> out;
  const auto& t = res.truth.t;
  std::size_t begin = 0;
  for (std::size_t k = 1; k <= t.size(); ++k) {
    if (k < t.size() && kind[k] == kind[begin]) continue;
    const double t1 = k < t.size() ? t[k] : t.back() + kSampleDt;
    out.push_back(kindSegment(res, o, kind[begin], t[begin], t1));
    begin = k;
  }
  return out;
}

}  // namespace

void scenarioMeta(SimResult& res, const SimOptions& o, const std::string& imu_name, const data::DatasetMeta& base_meta) {
  data::DatasetMeta& meta = res.dataset.meta;
  meta = base_meta;
  const World& w = res.scenario.world;
  const SimTruth& tr = res.truth;
  // The kind under the base origin, per sample.
  std::vector<std::uint8_t> base_kind(tr.t.size());
  for (std::size_t k = 0; k < tr.t.size(); ++k)
    base_kind[k] = static_cast<std::uint8_t>(w.kindAt(tr.p_w_b[k].x(), tr.p_w_b[k].y()));
  meta.segments = segmentsOf(res, o, base_kind);
  bool any_rigid = false, any_soft = false;
  for (const auto& s : meta.segments) (s.label == "soft" ? any_soft : any_rigid) = true;
  meta.terrain = any_soft && any_rigid ? "mixed" : any_soft ? "soft" : "rigid";
  meta.foot_segments.clear();
  for (std::size_t l = 0; l < tr.terrain.size(); ++l)
    meta.foot_segments.emplace_back(res.dataset.robot->leg(static_cast<int>(l)).name, segmentsOf(res, o, tr.terrain[l]));
  const std::string engine(toString(o.engine));
  std::ostringstream desc;
  desc << "proprio simulate --engine " << engine << " --scenario " << res.scenario.name << ": " << res.scenario.description
       << "; " << res.dataset.robot->name() << ", " << o.step_frequency_hz << " Hz trot, duty " << o.duty_factor << ", "
       << o.duration_s << " s, seed " << o.seed;
  meta.description = desc.str();
  meta.source = {{"generator", "proprio simulate"},
                 {"engine", engine},
                 {"scenario", res.scenario.name},
                 {"duration_s", shortest(o.duration_s)},
                 {"seed", std::to_string(o.seed)},
                 {"imu", imu_name},
                 {"sensor_noise", o.sensor_noise ? "true" : "false"},
                 {"step_frequency_hz", shortest(o.step_frequency_hz)},
                 {"duty_factor", shortest(o.duty_factor)},
                 {"step_height_m", shortest(o.step_height_m)},
                 {"joint_limit_violations", std::to_string(res.stats.joint_limit_violations)}};
  if (o.engine == Engine::kMujoco) {
    meta.source.emplace_back("mujoco_timestep_s", shortest(o.mujoco.timestep_s));
    meta.source.emplace_back("mujoco_contact_impedance", shortest(o.mujoco.contact_impedance));
  }
}

}  // namespace proprio::sim::detail
