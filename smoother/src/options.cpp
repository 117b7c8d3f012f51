#include "proprio/smoother/options.hpp"

#include <cmath>
#include <string>

#include "proprio/core/error.hpp"
#include "proprio/core/yaml_util.hpp"
#include "proprio/legged/option_schemas.hpp"

namespace proprio::smoother {

namespace {
[[noreturn]] void bad(const std::string& what) { throw InputError(ErrorKind::kBadOption, "smoother", 0, 0, what); }
void positive(double v, const char* name) {
  if (!(std::isfinite(v) && v > 0.0)) bad(std::string(name) + " must be a finite number > 0, got " + std::to_string(v));
}
}  // namespace

SmootherOptions SmootherOptions::terrainAware(Mode mode) {
  SmootherOptions o;
  o.mode = mode;
  o.terrain.enabled = true;
  o.keyframe_rate_hz = 10.0;
  o.contact.inertia = true;
  return o;
}

void SmootherOptions::validate() const {
  if (!gravity_w.allFinite() || gravity_w.norm() <= 0.0) bad("gravity_w must be finite and non-zero");
  positive(keyframe_rate_hz, "keyframe_rate_hz");
  positive(window_s, "window_s");
  if (window_s * keyframe_rate_hz < 1.0 - 1e-9) bad("window_s must hold at least two keyframes (window_s >= 1 / keyframe_rate_hz)");
  imu_front_end.validate();
  gap.validate();
  imu.validate();
  positive(reintegrate_gyro_bias, "imu.reintegrate_gyro_bias");
  positive(reintegrate_acc_bias, "imu.reintegrate_acc_bias");
  legodom.validate();
  contact.validate();
  soft_contact.validate();
  if (!(std::isfinite(min_sample_weight) && min_sample_weight >= 0.0 && min_sample_weight < 1.0))
    bad("contact.min_sample_weight must be in [0, 1)");
  init.validate();
  positive(prior.roll_pitch_sigma, "prior.roll_pitch_sigma");
  positive(prior.yaw_sigma, "prior.yaw_sigma");
  positive(prior.position_sigma, "prior.position_sigma");
  positive(prior.velocity_sigma, "prior.velocity_sigma");
  positive(prior.gyro_bias_sigma, "prior.gyro_bias_sigma");
  positive(prior.acc_bias_sigma, "prior.acc_bias_sigma");
  terrain.compliance.validate();
  positive(terrain.sample_rate_hz, "terrain.sample_rate_hz");
  terrain.foothold.validate();
  positive(terrain.still_sinkage_m, "terrain.still_sinkage_m");
  positive(terrain.still_speed_mps, "terrain.still_speed_mps");
  if (!(std::isfinite(terrain.foothold_sigma_xy_per_sinkage) && terrain.foothold_sigma_xy_per_sinkage >= 0.0))
    bad("terrain.foothold_sigma_xy_per_sinkage must be a finite number >= 0, got " +
        std::to_string(terrain.foothold_sigma_xy_per_sinkage));
  positive(terrain.walk_sigma_log_k, "terrain.walk_sigma_log_k");
  positive(terrain.walk_sigma_log_c, "terrain.walk_sigma_log_c");
  positive(terrain.walk_loss_scale, "terrain.walk_loss_scale");
  positive(terrain.prior_stiffness, "terrain.prior_stiffness");
  positive(terrain.prior_damping, "terrain.prior_damping");
  positive(terrain.prior_sigma_log, "terrain.prior_sigma_log");
  terrain.height.validate();
  terrain.stance.validate();
  if (solver.max_iterations < 1) bad("solver.max_iterations must be >= 1");
  if (solver.batch_max_iterations < 1) bad("solver.batch_max_iterations must be >= 1");
  if (solver.batch_reweight_passes < 0) bad("solver.batch_reweight_passes must be >= 0");
}

std::vector<config::OptionEntry> smootherOptionsSchema(SmootherOptions& o) {
  using config::field;
  using config::section;
  std::vector<config::OptionEntry> imu = legged::imuFrontEndSchema(o.imu_front_end);
  for (auto&& e : std::vector<config::OptionEntry>{
           field("gyro_noise_density", &o.imu.gyro_noise_density, "[rad/s/sqrt(Hz)] gyro white noise of the factors"),
           field("acc_noise_density", &o.imu.acc_noise_density,
                 "[m/s^2/sqrt(Hz)] accelerometer white noise (a model noise that absorbs vibration)"),
           field("gyro_bias_random_walk", &o.imu.gyro_bias_random_walk, "[rad/s^2/sqrt(Hz)]"),
           field("acc_bias_random_walk", &o.imu.acc_bias_random_walk, "[m/s^3/sqrt(Hz)]"),
           field("reintegrate_gyro_bias", &o.reintegrate_gyro_bias,
                 "[rad/s] re-integrate an interval when its gyro bias moves further"),
           field("reintegrate_acc_bias", &o.reintegrate_acc_bias,
                 "[m/s^2] re-integrate when the accelerometer bias moves further")})
    imu.push_back(std::move(e));
  std::vector<config::OptionEntry> contact = legged::contactSchema(o.contact);
  for (auto&& e : legged::softContactSchema(o.soft_contact)) contact.push_back(std::move(e));
  contact.push_back(field("min_sample_weight", &o.min_sample_weight, "[-] samples with a lower weight W are left out"));
  return {
      field("gravity_w", &o.gravity_w, "[m/s^2] gravity in the world frame (z up)"),
      field("keyframe_rate_hz", &o.keyframe_rate_hz, "[Hz] keyframes per second"),
      field("window_s", &o.window_s, "[s] fixed-lag window (batch: the causal pass)"),
      section("imu", "IMU front end and preintegration noise", std::move(imu)),
      section("legodom", "leg-odometry velocity factors",
              {field("sigma", &o.legodom.sigma_v, "[m/s] per-sample sigma per base axis"),
               config::choice("loss", &o.legodom.loss,
                              {{"none", factors::RobustLoss::kNone},
                               {"huber", factors::RobustLoss::kHuber},
                               {"cauchy", factors::RobustLoss::kCauchy}},
                              "robust loss per sample"),
               field("loss_scale", &o.legodom.loss_scale, "[sigma] scale of the robust loss"),
               field("rolling_feet", &o.rolling_feet,
                     "the feet roll: add r omega_foot x up to each leg's velocity (false: eq. 8, a still foot centre)")}),
      section("contact", "GRF threshold (eq. 4, as the filter's) and soft-contact weights", std::move(contact)),
      section("init", "state at the first sample", legged::initialStateSchema(o.init)),
      section("gap", "holes in the IMU stream (one held reading, not integrated)", legged::gapSchema(o.gap)),
      section("terrain", "terrain-aware estimation: footholds, compliance, height continuity (docs/terrain.md)",
              legged::terrainSchema(o.terrain.enabled, o.terrain.compliance, o.terrain.height, o.terrain.stance,
                                    {field("sample_rate_hz", &o.terrain.sample_rate_hz,
                                           "[Hz] contact-point samples per second and foot"),
                                     field("foothold_sigma_m", &o.terrain.foothold.sigma_m,
                                           "[m] per-sample contact-point noise, each axis"),
                                     config::choice("foothold_loss", &o.terrain.foothold.loss,
                                                    {{"none", factors::RobustLoss::kNone},
                                                     {"huber", factors::RobustLoss::kHuber},
                                                     {"cauchy", factors::RobustLoss::kCauchy}},
                                                    "robust loss per contact-point sample"),
                                     field("foothold_loss_scale", &o.terrain.foothold.loss_scale, "[sigma]"),
                                     field("still_sinkage_m", &o.terrain.still_sinkage_m,
                                           "[m] leg-velocity samples weighted by 1 / (1 + (static sinkage / this)^2)"),
                                     field("foothold_sigma_xy_per_sinkage", &o.terrain.foothold_sigma_xy_per_sinkage,
                                           "[-] contact-point horizontal sigma = foothold_sigma_m + this * static sinkage"),
                                     field("still_speed_mps", &o.terrain.still_speed_mps,
                                           "[m/s] and by 1 / (1 + (vertical leg-vs-IMU velocity / this)^2)"),
                                     field("walk_sigma_log_k", &o.terrain.walk_sigma_log_k,
                                           "[-] random walk of log k from stance to stance"),
                                     field("walk_sigma_log_c", &o.terrain.walk_sigma_log_c, "[-] of log c"),
                                     field("walk_loss_scale", &o.terrain.walk_loss_scale,
                                           "[sigma] Cauchy scale of the walk (terrain changes)"),
                                     field("prior_stiffness", &o.terrain.prior_stiffness,
                                           "[N/m^n] k of the first stance's prior"),
                                     field("prior_damping", &o.terrain.prior_damping,
                                           "[N s/m^(n+1)] c of the first stance's prior"),
                                     field("prior_sigma_log", &o.terrain.prior_sigma_log,
                                           "[-] sigma of log k and log c in that prior")})),
      section("prior", "prior on the first keyframe (gauge and initial uncertainty)",
              {field("roll_pitch_sigma", &o.prior.roll_pitch_sigma, "[rad]"),
               field("yaw_sigma", &o.prior.yaw_sigma, "[rad]"),
               field("position_sigma", &o.prior.position_sigma, "[m]"),
               field("velocity_sigma", &o.prior.velocity_sigma, "[m/s]"),
               field("gyro_bias_sigma", &o.prior.gyro_bias_sigma, "[rad/s]"),
               field("acc_bias_sigma", &o.prior.acc_bias_sigma, "[m/s^2]")}),
      section("solver", "Ceres",
              {field("max_iterations", &o.solver.max_iterations, "[-] per keyframe solve"),
               field("dense", &o.solver.dense, "fixed-lag: dense normal Cholesky instead of SuiteSparse"),
               field("batch_max_iterations", &o.solver.batch_max_iterations, "[-] batch solve"),
               field("batch_reweight_passes", &o.solver.batch_reweight_passes,
                     "[-] batch: re-weight the soft contacts from the solution and solve again"),
               field("covariance", &o.solver.covariance, "output the newest keyframe's marginal covariance")}),
  };
}

SmootherOptions smootherOptionsFromYaml(const YAML::Node& section, const std::string& file, SmootherOptions base) {
  SmootherOptions o = std::move(base);
  std::string name = o.mode == Mode::kBatch ? "batch" : "smoother";
  if (o.terrain.enabled) name += "_terrain";
  config::readOptions(smootherOptionsSchema(o), section, file, name);
  try {
    o.validate();
  } catch (const InputError& e) {
    if (section.IsDefined() && !section.IsNull()) throw yaml::errorAt(section, file, ErrorKind::kBadOption, e.message());
    throw InputError(ErrorKind::kBadOption, file, 0, 0, e.message());
  }
  return o;
}

std::string smootherOptionsToYaml(const SmootherOptions& options) {
  SmootherOptions o = options;
  return config::writeOptions(smootherOptionsSchema(o));
}

}  // namespace proprio::smoother
