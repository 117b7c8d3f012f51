#include "proprio/filter/options_yaml.hpp"

#include <charconv>
#include <variant>
#include <vector>

#include "proprio/core/error.hpp"
#include "proprio/core/yaml_util.hpp"

namespace proprio::filter {

namespace {

using Target = std::variant<std::monostate, double*, bool*, Vec3*, InitialAttitude*>;

struct Entry {
  std::string key;
  std::string doc;  ///< "[unit] meaning"
  Target target;
  std::vector<Entry> children;
};

Entry section(std::string key, std::string doc, std::vector<Entry> children) {
  return Entry{std::move(key), std::move(doc), std::monostate{}, std::move(children)};
}
template <typename T>
Entry field(std::string key, T* target, std::string doc) {
  return Entry{std::move(key), std::move(doc), Target{target}, {}};
}

std::vector<Entry> tree(FilterOptions& o) {
  return {
      field("gravity_w", &o.gravity_w, "[m/s^2] gravity in the world frame (z up)"),
      field("max_dt", &o.max_dt, "[s] longer IMU steps are counted as time gaps"),
      section("imu", "IMU at the base",
              {field("lever_arm", &o.imu.lever_arm, "remove the IMU lever arm from the accelerometer"),
               field("domega_cutoff_hz", &o.imu.domega_cutoff_hz,
                     "[Hz] low-pass of the gyro difference giving the angular acceleration")}),
      section("init", "state at the first sample",
              {field("attitude", &o.init.attitude, "accelerometer (tilt from the first sample, yaw 0) | rpy"),
               field("rpy", &o.init.rpy, "[rad] roll, pitch, yaw when attitude = rpy"),
               field("gyro_bias", &o.init.gyro_bias, "[rad/s] initial gyro bias, IMU frame"),
               field("position", &o.init.position, "[m] p_w_b"),
               field("velocity", &o.init.velocity, "[m/s] v_w_b")}),
      section("contact", "GRF and contact, eqs. (3)-(4)",
              {field("epsilon_fraction", &o.contact.epsilon_fraction,
                     "[-] threshold as a fraction of the static load per leg m g / n_legs"),
               field("epsilon_n", &o.contact.epsilon_n, "[N] absolute threshold; > 0 overrides epsilon_fraction"),
               field("hysteresis_n", &o.contact.hysteresis_n, "[N] hysteresis band (0 = off, the paper)"),
               field("min_dwell_s", &o.contact.min_dwell_s, "[s] minimum contact-state duration (0 = off)")}),
      section("nlo", "nonlinear attitude observer, eq. (5) (Grip et al. 2015)",
              {field("k_p", &o.nlo.k_p, "[1/s] K_P = k_p I"),
               field("k_bias", &o.nlo.k_bias, "[-] bias gain k"),
               field("sigma", &o.nlo.sigma, "[-] scaling sigma >= 1"),
               field("bias_bound", &o.nlo.bias_bound, "[rad/s] M_b, bound on the gyro bias norm"),
               field("bias_bound_margin", &o.nlo.bias_bound_margin, "[-] projection acts on M_b..M_b(1+margin)"),
               field("heading_pin_weight", &o.nlo.heading_pin_weight,
                     "[-] weight of the virtual heading pairs (no second reference)"),
               field("second_reference_weight", &o.nlo.second_reference_weight,
                     "[-] weight of the magnetometer pair"),
               field("min_specific_force", &o.nlo.min_specific_force,
                     "[m/s^2] below this |f| the gravity pair is rejected"),
               field("remove_legodom_acceleration", &o.nlo.remove_legodom_acceleration,
                     "subtract the leg-odometry base acceleration from the gravity measurement"),
               field("legodom_acceleration_cutoff_hz", &o.nlo.legodom_acceleration_cutoff_hz,
                     "[Hz] low-pass of that acceleration"),
               field("use_magnetometer", &o.nlo.use_magnetometer,
                     "second vector pair from a magnetometer column (when the log has one)"),
               field("magnetic_field_w", &o.nlo.magnetic_field_w, "[any unit] reference field in the world")}),
      section("xkf", "exogenous Kalman filter, eq. (6) (Johansen et al. 2017)",
              {field("enabled", &o.xkf.enabled, "false: output the NLO's attitude"),
               field("gyro_noise_density", &o.xkf.gyro_noise_density, "[rad/s/sqrt(Hz)]"),
               field("gyro_bias_rw_density", &o.xkf.gyro_bias_rw_density, "[rad/s^2/sqrt(Hz)]"),
               field("specific_force_noise_density", &o.xkf.specific_force_noise_density,
                     "[m/s^2/sqrt(Hz)] accelerometer incl. unmodelled base acceleration"),
               field("specific_force_gate", &o.xkf.specific_force_gate,
                     "[m/s^2] reject when ||f| - g| exceeds this (0 = never)"),
               field("initial_attitude_sigma", &o.xkf.initial_attitude_sigma, "[rad]"),
               field("initial_bias_sigma", &o.xkf.initial_bias_sigma, "[rad/s]"),
               field("reset_tilt_residual", &o.xkf.reset_tilt_residual,
                     "[rad] restart from the NLO while its low-passed gravity residual exceeds this"),
               field("reset_time_constant_s", &o.xkf.reset_time_constant_s, "[s] time constant of that low-pass")}),
      section("kf", "LTV Kalman filter for [p v], eq. (9)",
              {field("acc_noise_density", &o.kf.acc_noise_density, "[m/s^2/sqrt(Hz)] input noise"),
               field("legodom_noise_density", &o.kf.legodom_noise_density,
                     "[m/s/sqrt(Hz)] leg-odometry noise (sigma per sample = density sqrt(rate))"),
               field("initial_position_sigma", &o.kf.initial_position_sigma, "[m]"),
               field("initial_velocity_sigma", &o.kf.initial_velocity_sigma, "[m/s]"),
               field("legodom_gate_chi2", &o.kf.legodom_gate_chi2, "[-] innovation gate, 3 dof (0 = never)")}),
  };
}

std::string keysOf(const std::vector<Entry>& entries) {
  std::string s;
  for (const auto& e : entries) s += (s.empty() ? "" : ", ") + e.key;
  return s;
}

void readInto(const std::vector<Entry>& entries, const YAML::Node& node, const std::string& file,
              const std::string& path) {
  if (!node.IsDefined() || node.IsNull()) return;
  if (!node.IsMap()) throw yaml::errorAt(node, file, ErrorKind::kBadValue, "'" + path + "': expected a map");
  for (auto it = node.begin(); it != node.end(); ++it) {
    const std::string key = it->first.as<std::string>();
    const Entry* e = nullptr;
    for (const auto& c : entries)
      if (c.key == key) e = &c;
    const std::string what = path + "." + key;
    if (e == nullptr)
      throw yaml::errorAt(it->first, file, ErrorKind::kBadValue,
                          "unknown key '" + what + "' (expected one of: " + keysOf(entries) + ")");
    const YAML::Node& v = it->second;
    if (!e->children.empty()) {
      readInto(e->children, v, file, what);
    } else if (auto* d = std::get_if<double*>(&e->target)) {
      **d = yaml::asFiniteDouble(v, file, what);
    } else if (auto* b = std::get_if<bool*>(&e->target)) {
      **b = yaml::as<bool>(v, file, what, "true or false");
    } else if (auto* vec = std::get_if<Vec3*>(&e->target)) {
      double x[3];
      yaml::asVec3(v, file, what, x);
      **vec = Vec3(x[0], x[1], x[2]);
    } else if (auto* a = std::get_if<InitialAttitude*>(&e->target)) {
      const std::string s = yaml::as<std::string>(v, file, what, "a string");
      if (s == "accelerometer")
        **a = InitialAttitude::kAccelerometer;
      else if (s == "rpy")
        **a = InitialAttitude::kRollPitchYaw;
      else
        throw yaml::errorAt(v, file, ErrorKind::kBadValue, "'" + what + "': expected accelerometer or rpy");
    }
  }
}

// Shortest round-trip decimal form, so that reading the YAML back gives the same double.
std::string number(double v) {
  char buf[32];
  const auto r = std::to_chars(buf, buf + sizeof buf, v);
  return std::string(buf, r.ptr);
}

void write(const std::vector<Entry>& entries, int indent, std::string& out) {
  const std::string pad(static_cast<std::size_t>(indent), ' ');
  for (const auto& e : entries) {
    if (!e.children.empty()) {
      out += pad + e.key + ":  # " + e.doc + "\n";
      write(e.children, indent + 2, out);
      continue;
    }
    std::string value;
    if (auto* d = std::get_if<double*>(&e.target)) {
      value = number(**d);
    } else if (auto* b = std::get_if<bool*>(&e.target)) {
      value = **b ? "true" : "false";
    } else if (auto* vec = std::get_if<Vec3*>(&e.target)) {
      value = "[" + number((**vec).x()) + ", " + number((**vec).y()) + ", " + number((**vec).z()) + "]";
    } else if (auto* a = std::get_if<InitialAttitude*>(&e.target)) {
      value = **a == InitialAttitude::kAccelerometer ? "accelerometer" : "rpy";
    }
    out += pad + e.key + ": " + value + "  # " + e.doc + "\n";
  }
}

}  // namespace

FilterOptions filterOptionsFromYaml(const YAML::Node& section_node, const std::string& file, FilterOptions base) {
  FilterOptions o = base;
  readInto(tree(o), section_node, file, "filter");
  try {
    o.validate();
  } catch (const InputError& e) {
    if (section_node.IsDefined() && !section_node.IsNull())
      throw yaml::errorAt(section_node, file, ErrorKind::kBadOption, e.message());
    throw;
  }
  return o;
}

std::string filterOptionsToYaml(const FilterOptions& options) {
  FilterOptions o = options;
  std::string out;
  write(tree(o), 0, out);
  return out;
}

}  // namespace proprio::filter
