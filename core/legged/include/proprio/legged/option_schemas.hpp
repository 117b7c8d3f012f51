// The configuration keys of the shared measurement models (core/option_schema.hpp), used by every
// estimator's schema so that each model's options have one spelling and one documentation.
#pragma once

#include <vector>

#include "proprio/core/option_schema.hpp"
#include "proprio/legged/contact.hpp"
#include "proprio/legged/gap.hpp"
#include "proprio/legged/imu_front_end.hpp"
#include "proprio/legged/initial_state.hpp"
#include "proprio/legged/compliance.hpp"
#include "proprio/legged/soft_contact.hpp"
#include "proprio/legged/stance.hpp"
#include "proprio/legged/terrain_map.hpp"

namespace proprio::legged {

/// lever_arm, domega_cutoff_hz.
std::vector<config::OptionEntry> imuFrontEndSchema(ImuFrontEndOptions& o);
/// source, foot_force: {...}, epsilon_fraction, epsilon_n, hysteresis_n, min_dwell_s, inertia, qdd_*.
std::vector<config::OptionEntry> contactSchema(ContactOptions& o);
/// soft, force_scale, use_consistency, consistency_sigma.
std::vector<config::OptionEntry> softContactSchema(SoftContactOptions& o);
/// max_dt_s, velocity_walk, attitude_walk.
std::vector<config::OptionEntry> gapSchema(GapOptions& o);
/// attitude, rpy, gyro_bias, position, velocity.
std::vector<config::OptionEntry> initialStateSchema(InitialStateOptions& o);
/// The terrain section shared by the terrain-aware estimators: enabled, law, exponent,
/// merge_gap_s, height: {...}, then the estimator's own `extra` keys.
std::vector<config::OptionEntry> terrainSchema(bool& enabled, ComplianceOptions& compliance,
                                               TerrainHeightOptions& height, StanceOptions& stance,
                                               std::vector<config::OptionEntry> extra);

}  // namespace proprio::legged
