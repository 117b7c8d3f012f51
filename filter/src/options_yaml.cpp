#include "proprio/filter/options_yaml.hpp"

#include <vector>

#include "proprio/core/error.hpp"
#include "proprio/core/option_schema.hpp"
#include "proprio/core/yaml_util.hpp"
#include "proprio/legged/option_schemas.hpp"

namespace proprio::filter {

namespace {

using config::field;
using config::section;

std::vector<config::OptionEntry> tree(FilterOptions& o) {
  return {
      field("gravity_w", &o.gravity_w, "[m/s^2] gravity in the world frame (z up)"),
      section("gap", "holes in the IMU stream (held across, not integrated)", legged::gapSchema(o.gap)),
      section("imu", "IMU at the base", legged::imuFrontEndSchema(o.imu)),
      section("init", "state at the first sample", legged::initialStateSchema(o.init)),
      section("contact", "GRF and contact, eqs. (3)-(4)", legged::contactSchema(o.contact)),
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
      section("terrain", "terrain-aware variant: footholds, compliance, height continuity (docs/terrain.md)",
              legged::terrainSchema(
                  o.terrain.enabled, o.terrain.compliance, o.terrain.height, o.terrain.stance,
                  {field("sample_rate_hz", &o.terrain.sample_rate_hz,
                         "[Hz] contact-point updates per second and foot (the law's rate)"),
                   field("foothold_sigma_m", &o.terrain.foothold_sigma_m, "[m] per contact-point update, each axis"),
                   field("touchdown_sigma_m", &o.terrain.touchdown_sigma_m, "[m] kinematic noise of a new foothold"),
                   field("slip_density", &o.terrain.slip_density, "[m/sqrt(s)] random walk of a stance foothold"),
                   field("sinkage_density", &o.terrain.sinkage_density, "[m/sqrt(s)] model noise of the sinkage"),
                   field("theta_density", &o.terrain.theta_density, "[1/sqrt(s)] random walk of log k, log c"),
                   field("theta_walk_per_stance", &o.terrain.theta_walk_per_stance,
                         "[-] added sigma of log k, log c at each touchdown"),
                   field("prior_stiffness", &o.terrain.prior_stiffness, "[N/m^n] initial k"),
                   field("prior_damping", &o.terrain.prior_damping, "[N s/m^(n+1)] initial c"),
                   field("prior_sigma_log", &o.terrain.prior_sigma_log, "[-] initial sigma of log k and log c")})),
      section("kf", "LTV Kalman filter for [p v], eq. (9)",
              {field("acc_noise_density", &o.kf.acc_noise_density, "[m/s^2/sqrt(Hz)] input noise"),
               field("legodom_noise_density", &o.kf.legodom_noise_density,
                     "[m/s/sqrt(Hz)] leg-odometry noise (sigma per sample = density sqrt(rate))"),
               field("initial_position_sigma", &o.kf.initial_position_sigma, "[m]"),
               field("initial_velocity_sigma", &o.kf.initial_velocity_sigma, "[m/s]"),
               field("legodom_gate_chi2", &o.kf.legodom_gate_chi2, "[-] innovation gate, 3 dof (0 = never)")}),
  };
}

}  // namespace

FilterOptions filterOptionsFromYaml(const YAML::Node& section_node, const std::string& file, FilterOptions base) {
  FilterOptions o = base;
  config::readOptions(tree(o), section_node, file, "filter");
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
  return config::writeOptions(tree(o));
}

}  // namespace proprio::filter
