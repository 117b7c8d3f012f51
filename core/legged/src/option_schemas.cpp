#include "proprio/legged/option_schemas.hpp"

namespace proprio::legged {

using config::field;

std::vector<config::OptionEntry> imuFrontEndSchema(ImuFrontEndOptions& o) {
  return {field("lever_arm", &o.lever_arm, "remove the IMU lever arm from the accelerometer"),
          field("domega_cutoff_hz", &o.domega_cutoff_hz,
                "[Hz] low-pass of the gyro difference giving the angular acceleration")};
}

std::vector<config::OptionEntry> contactSchema(ContactOptions& o) {
  return {config::choice("source", &o.source,
                         {{"torque", ContactSource::kTorque}, {"foot_force", ContactSource::kFootForce}, {"given", ContactSource::kGiven}},
                         "torque: GRF from joint torques, eqs. (3)-(4) (needs joints.csv .tau); foot_force: feet.csv <leg>.force; "
                         "given: feet.csv <leg>.contact flags"),
          config::section("foot_force", "foot force sensors (source foot_force): F = max(0, scale (raw - offset)), hysteresis",
                          {field("scale", &o.foot.scale, "[N/unit] gain, one value or one per leg (model order)"),
                           field("offset", &o.foot.offset, "[unit] reading at zero load, one value or one per leg"),
                           field("on_fraction", &o.foot.on_fraction, "[-] contact on above this fraction of m g / n_legs"),
                           field("off_fraction", &o.foot.off_fraction, "[-] contact off at or below this fraction of m g / n_legs"),
                           field("on_n", &o.foot.on_n, "[N] absolute on threshold; > 0 overrides on_fraction"),
                           field("off_n", &o.foot.off_n, "[N] absolute off threshold; > 0 overrides off_fraction")}),
          field("epsilon_fraction", &o.epsilon_fraction,
                "[-] GRF threshold as a fraction of the static load per leg m g / n_legs"),
          field("epsilon_n", &o.epsilon_n, "[N] absolute threshold; > 0 overrides epsilon_fraction"),
          field("hysteresis_n", &o.hysteresis_n, "[N] hysteresis band (0 = off, the paper)"),
          field("min_dwell_s", &o.min_dwell_s, "[s] minimum contact-state duration (0 = off)"),
          field("inertia", &o.inertia,
                "remove the legs' inertial torques (qdd, base acceleration) from the GRF (false = the paper's h)"),
          field("qdd_cutoff_hz", &o.qdd_cutoff_hz, "[Hz] low-pass of the qd difference giving qdd (inertia)"),
          field("qdd_max_dt_s", &o.qdd_max_dt_s, "[s] longer sample steps reset qdd to zero (inertia)")};
}

std::vector<config::OptionEntry> softContactSchema(SoftContactOptions& o) {
  return {field("soft", &o.soft, "soft-contact weights (false: the binary threshold)"),
          field("force_scale", &o.force_scale, "[N] width of the GRF logistic about the threshold"),
          field("use_consistency", &o.use_consistency, "weight by the consistency with the IMU prediction"),
          field("consistency_sigma", &o.consistency_sigma, "[m/s] width of that consistency term")};
}

std::vector<config::OptionEntry> gapSchema(GapOptions& o) {
  return {field("max_dt_s", &o.max_dt_s, "[s] a longer IMU step is a gap: held across (constant velocity), not integrated"),
          field("velocity_walk", &o.velocity_walk, "[m/s/sqrt(s)] velocity random walk across a gap"),
          field("attitude_walk", &o.attitude_walk, "[rad/sqrt(s)] attitude random walk across a gap")};
}

std::vector<config::OptionEntry> initialStateSchema(InitialStateOptions& o) {
  return {config::choice("attitude", &o.attitude,
                         {{"accelerometer", InitialAttitude::kAccelerometer}, {"rpy", InitialAttitude::kRollPitchYaw}},
                         "tilt from the first accelerometer sample with yaw 0, or rpy"),
          field("rpy", &o.rpy, "[rad] roll, pitch, yaw when attitude = rpy"),
          field("gyro_bias", &o.gyro_bias, "[rad/s] initial gyro bias, IMU frame"),
          field("position", &o.position, "[m] p_w_b"),
          field("velocity", &o.velocity, "[m/s] v_w_b")};
}

std::vector<config::OptionEntry> terrainSchema(bool& enabled, ComplianceOptions& compliance,
                                               TerrainHeightOptions& height, StanceOptions& stance,
                                               std::vector<config::OptionEntry> extra) {
  std::vector<config::OptionEntry> out{
      field("enabled", &enabled, "terrain-aware estimation"),
      config::choice("law", &compliance.law,
                     {{"kelvin_voigt", ComplianceLaw::kKelvinVoigt}, {"hunt_crossley", ComplianceLaw::kHuntCrossley}},
                     "compliance law: F = k d + c d' or F = k d^n + c d^n d'"),
      field("exponent", &compliance.exponent, "[-] n of the Hunt-Crossley law"),
      field("merge_gap_s", &stance.merge_gap_s, "[s] a contact drop this short does not end a stance"),
      field("merge_max_slide_m", &stance.merge_max_slide_m,
            "[m] ... unless the foot comes back this far (horizontally) from where it left (0: never)"),
      config::section("height", "terrain height continuity between footholds",
                      {field("enabled", &height.enabled, "relate new footholds to the nearest earlier one"),
                       field("radius_m", &height.radius_m, "[m] search radius for the earlier foothold"),
                       field("sigma0_m", &height.sigma0_m, "[m] height noise at one spot"),
                       field("slope_per_m", &height.slope_per_m, "[m/m] height change per metre tolerated"),
                       field("loss_scale", &height.loss_scale, "[sigma] Cauchy scale (steps win over the prior)"),
                       field("same_spot_m", &height.same_spot_m, "[m] closer footholds are the same spot: no robust loss"),
                       field("max_age_s", &height.max_age_s, "[s] older footholds are ignored"),
                       field("cross_foot_max_travel_m", &height.cross_foot_max_travel_m,
                             "[m] another foot's foothold is eligible only if the base moved less than this since (docs/terrain.md)")})};
  for (auto& e : extra) out.push_back(std::move(e));
  return out;
}

}  // namespace proprio::legged
