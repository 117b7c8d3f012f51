// Tests of the scenario matrix (issue 12, section 2) in both engines, of the terrain truth an
// evaluator reads (SimTruth per foot, meta.yaml segments with ground parameters), and of the
// slow-recovery foam law (hand-computed cases, recovery time constant). Fixed seeds.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <map>
#include <unistd.h>

#include "proprio/core/error.hpp"
#include "proprio/core/leg_kinematics.hpp"
#include "proprio/datasets/io.hpp"
#include "proprio/legged/compliance.hpp"
#include "sim_metrics.hpp"
#include "sim_test_utils.hpp"

namespace proprio::sim {
namespace {

using test::name;
using test::scenarioLog;

// In-place scenarios 20 s; walking ones 80 s (>= 20 m at 0.3 m/s after the ramp).
double durationOf(const std::string& scenario) { return scenario.rfind("walk", 0) == 0 || scenario == "platform" || scenario == "slope" || scenario == "low_friction" ? 80.0 : 20.0; }

const SimResult& run(Engine engine, const std::string& scenario, double duration = 0.0) {
  return scenarioLog(engine, scenario, duration == 0.0 ? durationOf(scenario) : duration, false);
}

// ---------------------------------------------------------------------------------------------
// The slow-recovery foam law (world.hpp, SIMULATION.md §5.2), by hand.
// ---------------------------------------------------------------------------------------------
TEST(SlowFoamLaw, HandComputedForceSinkageRateCases) {
  const SlowFoamLaw law;  // k 41250 N/m^1.5, n 1.5, lambda 18750 N s/m^2.5, k_r 16500 N/m, c_r 6600 N s/m
  // delta = 0.04 m: delta^1.5 = 0.008, k delta^n = 330 N, lambda delta^n = 150 N s/m.
  EXPECT_NEAR(law.force(0.04, 0.0), 330.0, 1e-9);
  EXPECT_NEAR(law.force(0.04, 0.1), 345.0, 1e-9);   // + 150 * 0.1
  EXPECT_NEAR(law.force(0.04, -0.1), 315.0, 1e-9);  // unloading: hysteresis
  EXPECT_EQ(law.force(0.04, -10.0), 0.0);            // fast withdrawal: the foam does not pull
  EXPECT_EQ(law.force(-0.01, 1.0), 0.0);             // above the surface
  // Static: d(330 N) = (330 / 41250)^(2/3) + 330 / 16500 = 0.04 + 0.02 m; secant 5500 N/m.
  EXPECT_NEAR(law.staticCompression(330.0), 0.06, 1e-12);
  EXPECT_NEAR(law.secantStiffness(330.0), 5500.0, 1e-6);
  EXPECT_NEAR(law.recoveryTau(), 0.4, 1e-12);
  // Series coupling (home engine): at the static point (u = F / k_r) the force is the static one.
  EXPECT_NEAR(law.seriesForce(0.06, 0.0, 0.02), 330.0, 1e-9);
  // d = 0.05, d' = 0.2 m/s, u = 0.01: F = (330 + 150 (0.2 + 16500 * 0.01 / 6600)) / (1 + 150 / 6600)
  //   = 363.75 / 1.0227272... = 355.666... N; and it is the Hunt-Crossley force at the rate
  //   delta' = d' - u', u' = (F - k_r u) / c_r.
  const double F = law.seriesForce(0.05, 0.2, 0.01);
  EXPECT_NEAR(F, 363.75 / (1.0 + 150.0 / 6600.0), 1e-9);
  const double u_rate = law.dentRate(F, 0.01);
  EXPECT_NEAR(F, law.force(0.04, 0.2 - u_rate), 1e-9);
  EXPECT_EQ(law.seriesForce(0.03, 0.0, 0.04), 0.0);  // the surface (u) is below the foot
  EXPECT_THROW((SlowFoamLaw{0.0}.validate()), InputError);
}

// The dent under a lifted foot recovers with tau_r: fit log(rest - surface) over each swing of
// the slow foam (from 30 ms after lift-off to 5 ms before touchdown), median over the swings.
TEST(SlowFoamLaw, SurfaceRecoversWithItsTimeConstantInBothEngines) {
  for (Engine e : {Engine::kHome, Engine::kMujoco}) {
    const SimResult& r = run(e, "foam_slow");
    const double rest = r.scenario.world.foams.front().z_top;
    std::vector<double> taus;
    double unrecovered = 0.0;
    for (std::size_t l = 0; l < r.truth.contact.size(); ++l) {
      const auto& c = r.truth.contact[l];
      const std::size_t n = c.size();
      for (std::size_t k = 3000; k < n; ++k) {
        if (!(c[k - 1] && !c[k])) continue;
        std::size_t td = k;
        while (td < n && !c[td]) ++td;
        if (td >= n) break;
        if (td < k + 100) {
          k = td;
          continue;
        }
        double sx = 0, sy = 0, sxx = 0, sxy = 0, m = 0;
        for (std::size_t j = k + 30; j + 5 < td; ++j) {
          const double u = rest - r.truth.surface_z_m[l][j];
          if (u <= 1e-6) continue;
          sx += r.truth.t[j], sy += std::log(u), sxx += r.truth.t[j] * r.truth.t[j], sxy += r.truth.t[j] * std::log(u), m += 1;
        }
        taus.push_back(-(m * sxx - sx * sx) / (m * sxy - sx * sy));
        unrecovered += rest - r.truth.surface_z_m[l][td - 1];
        k = td;
      }
    }
    ASSERT_GE(taus.size(), 40u) << name(e);
    std::sort(taus.begin(), taus.end());
    const double tau = taus[taus.size() / 2];
    std::printf("%s: slow foam surface recovery tau median %.4f s over %zu swings (law %.3f s); dent at the next "
                "touchdown %.1f mm on average\n",
                name(e), tau, taus.size(), SlowFoamLaw{}.recoveryTau(), 1e3 * unrecovered / static_cast<double>(taus.size()));
    // Home: the law itself (massless layers). MuJoCo: the tiles' slow joint (a mass on MuJoCo's
    // spring-damper) with the fast layer riding on it.
    EXPECT_NEAR(tau, 0.4, e == Engine::kHome ? 0.004 : 0.06) << name(e);
    // A foot lands on a surface that has not recovered: more than 2 mm of dent left.
    EXPECT_GT(unrecovered / static_cast<double>(taus.size()), 0.002) << name(e);
  }
}

// ---------------------------------------------------------------------------------------------
// Every scenario in both engines: upright, following its plan, within the joint limits.
// ---------------------------------------------------------------------------------------------
struct Case {
  Engine engine;
  std::string scenario;
};
// ctest's test names print the parameter; without this gtest would dump its bytes.
void PrintTo(const Case& c, std::ostream* os) { *os << name(c.engine) << "/" << c.scenario; }

class Scenarios : public ::testing::TestWithParam<Case> {};

TEST_P(Scenarios, StaysUprightAndFollowsThePlan) {
  const Case c = GetParam();
  const SimResult& r = run(c.engine, c.scenario);
  const SimTruth& tr = r.truth;
  double tilt = 0.0;
  for (std::size_t k = 0; k < tr.t.size(); ++k) {
    ASSERT_TRUE(tr.p_w_b[k].allFinite()) << k;
    const Vec3 rpy = rollPitchYawFromRotation(tr.R_w_b[k]);
    tilt = std::max({tilt, std::abs(rpy.x()), std::abs(rpy.y())});
  }
  const MotionSpec& m = r.scenario.motion;
  const double t_end = tr.t.back(), tm = t_end - SimOptions{}.settle_s;
  // The plan's x and yaw at the end (ramp in over ramp_s: x = v (tm - ramp / 2)).
  const double x_plan = m.speed_mps * (tm - 0.5 * m.ramp_s), yaw_plan = m.yaw_rate_radps * (tm - 0.5 * m.ramp_s);
  const Vec3 rpy_end = rollPitchYawFromRotation(tr.R_w_b.back());
  const double yaw_err = std::remainder(rpy_end.z() - yaw_plan, 2 * 3.14159265358979323846);
  const double joint_samples = static_cast<double>(tr.q.size());
  std::printf("%s/%s: %.0f s, x %.2f m (plan %.2f), yaw error %.3f rad, worst tilt %.3f rad, joint-limit samples %.3f %%\n",
              name(c.engine), c.scenario.c_str(), t_end, tr.p_w_b.back().x(), x_plan, yaw_err, tilt,
              100.0 * static_cast<double>(r.stats.joint_limit_violations) / joint_samples);
  EXPECT_LT(tilt, 0.25);
  EXPECT_NEAR(tr.p_w_b.back().x(), x_plan, 0.3);
  EXPECT_NEAR(tr.p_w_b.back().y(), 0.0, 0.1);
  EXPECT_LT(std::abs(yaw_err), 0.1);
  EXPECT_LT(static_cast<double>(r.stats.joint_limit_violations), 0.01 * joint_samples);
  EXPECT_EQ(r.stats.ik_failures, 0u);
  if (m.speed_mps > 0.0) {
    EXPECT_GE(tr.p_w_b.back().x(), 20.0);  // issue 12: over at least 20 m
  }
}

TEST_P(Scenarios, TerrainTruthAndSegmentsDescribeTheWorld) {
  const Case c = GetParam();
  const SimResult& r = run(c.engine, c.scenario);
  const SimTruth& tr = r.truth;
  const World& w = r.scenario.world;
  // Per foot and sample: the kind of the ground under the foot, its sinkage below the rest
  // surface, and (in contact) the deformed surface at the foot's bottom.
  const double r_foot = r.dataset.robot->leg(0).foot_radius;
  std::size_t contacts = 0;
  for (std::size_t l = 0; l < tr.terrain.size(); ++l)
    for (std::size_t k = 0; k < tr.t.size(); k += 7) {
      const Vec3& x = tr.p_w_foot[l][k];
      ASSERT_EQ(tr.terrain[l][k], w.kindAt(x.x(), x.y()));
      ASSERT_NEAR(tr.sinkage_m[l][k], w.restHeight(x.x(), x.y()) - (x.z() - r_foot), 1e-12);
      if (tr.contact[l][k]) {
        ++contacts;
        ASSERT_NEAR(tr.surface_z_m[l][k], x.z() - r_foot, 1e-12);
        // A foot in contact touches a surface within its radius (an edge of a step counts):
        // its bottom is at most 1 cm above the highest rest surface around it, and never deeper
        // below the rest surface than the foam it stands on plus 1 cm.
        double top = w.restHeight(x.x(), x.y());
        for (double dx : {-r_foot, r_foot}) top = std::max({top, w.restHeight(x.x() + dx, x.y()), w.restHeight(x.x(), x.y() + dx)});
        ASSERT_GT(top - (x.z() - r_foot), -0.01) << l << " " << tr.t[k];
        ASSERT_LT(tr.sinkage_m[l][k], 0.21) << l << " " << tr.t[k];
      }
    }
  EXPECT_GT(contacts, tr.t.size() / 7);
  // meta.yaml: the segments (the ground under the base) carry each kind's parameters; every
  // kind a foot touched is in the feet's segments; the file writes and reads back.
  const data::DatasetMeta& meta = r.dataset.meta;
  ASSERT_FALSE(meta.segments.empty());
  EXPECT_NEAR(meta.segments.front().t_begin, 0.0, 1e-12);
  EXPECT_NEAR(meta.segments.back().t_end, tr.t.back() + 1e-3, 1e-9);
  for (const auto& s : meta.segments) {
    EXPECT_FALSE(s.name.empty());
    EXPECT_FALSE(s.law.empty());
    EXPECT_GT(s.param("stiffness", -1.0), 0.0) << s.name;
    EXPECT_GE(s.param("recovery_tau_s", -1.0), 0.0) << s.name;
    EXPECT_GT(s.param("friction", -1.0), 0.0) << s.name;
  }
  ASSERT_EQ(meta.foot_segments.size(), tr.terrain.size());
  for (std::size_t l = 0; l < tr.terrain.size(); ++l) {
    EXPECT_EQ(meta.foot_segments[l].first, r.dataset.robot->leg(static_cast<int>(l)).name);
    for (const auto& s : meta.foot_segments[l].second) {
      const std::size_t k = static_cast<std::size_t>(std::llround(0.5 * (s.t_begin + s.t_end) * 1000.0));
      ASSERT_EQ(s.name, w.kinds[tr.terrain[l][std::min(k, tr.t.size() - 1)]].name);
    }
  }
  for (std::size_t g = 0; g < w.kinds.size(); ++g) {
    if (r.ground[g].stance_samples == 0) continue;
    // The secant stiffness at the mean stance load: the law's (K for the linear laws).
    const GroundKind& kind = w.kinds[g];
    const double F = r.ground[g].mean_stance_load_n;
    if (kind.law == GroundLaw::kFoamSlow) {
      EXPECT_NEAR(r.ground[g].secant_stiffness_npm, kind.slow.secantStiffness(F), 1e-6);
    }
    if (kind.law == GroundLaw::kRigid) {
      EXPECT_EQ(r.ground[g].secant_stiffness_npm, kind.stiffness_npm);
    }
    EXPECT_GT(F, 100.0);
  }
}

std::vector<Case> allCases() {
  std::vector<Case> out;
  for (Engine e : {Engine::kHome, Engine::kMujoco})
    for (const auto& [n, d] : listScenarios()) out.push_back({e, n});
  return out;
}

INSTANTIATE_TEST_SUITE_P(Both, Scenarios, ::testing::ValuesIn(allCases()),
                         [](const auto& p) { return std::string(name(p.param.engine)) + "_" + p.param.scenario; });

// ---------------------------------------------------------------------------------------------
// What the scenarios are: the terrain under the robot changes as the scenario says.
// ---------------------------------------------------------------------------------------------
TEST(ScenarioContent, WalkFoamCrossesRigidFoamRigidAndTheFeetSink) {
  for (Engine e : {Engine::kHome, Engine::kMujoco}) {
    const SimResult& r = run(e, "walk_foam");
    const auto& seg = r.dataset.meta.segments;
    ASSERT_GE(seg.size(), 3u);
    EXPECT_EQ(seg[0].label, "rigid");
    EXPECT_EQ(seg[1].label, "soft");
    EXPECT_EQ(seg[2].label, "rigid");
    EXPECT_EQ(r.dataset.meta.terrain, "mixed");
    // Feet sink into the foam pit (its top is flush with the floor), not into the floor.
    const auto& gs = r.ground;
    std::printf("%s/walk_foam: mean stance sinkage rigid %.4f m, foam %.4f m; secant stiffness %.0f N/m at %.0f N\n", name(e),
                gs[0].mean_sinkage_m, gs[1].mean_sinkage_m, gs[1].secant_stiffness_npm, gs[1].mean_stance_load_n);
    EXPECT_LT(gs[0].mean_sinkage_m, 0.003);
    EXPECT_GT(gs[1].mean_sinkage_m, 0.04);
  }
}

TEST(ScenarioContent, StanceFeetRollWithoutSlippingAndNoJointChattersAtItsTorqueLimit) {
  // On the rigid walk, in both engines, each stance foot's centre moves by the rolling of its
  // sphere (legged rollingDisplacement from the truth's foot rotation, the estimators' model)
  // and its contact point stays put: |x_foot(t) - rolling(t) - x_foot(td)| small over the middle
  // of every stance. Free legs do not chatter between the URDF effort limits: MuJoCo's stance
  // law on a foot that had come off the ground did (2.5 % of all joint samples of this walk at a
  // limit, 0.05 % since the law acts through the ground only).
  for (Engine e : {Engine::kHome, Engine::kMujoco}) {
    const SimResult& r = run(e, "walk_rigid", 30.0);
    const RobotModel& m = *r.dataset.robot;
    const SimTruth& T = r.truth;
    const std::size_t n = T.t.size();
    LegWorkspace ws;
    auto footRotation = [&](int l, std::size_t k) {
      const Leg& leg = m.leg(l);
      legForwardKinematics(leg, T.q.col(static_cast<Eigen::Index>(k)).segment(leg.first_joint, leg.dof), ws);
      return Mat3(T.R_w_b[k] * ws.R_b_i[static_cast<std::size_t>(leg.dof - 1)] * leg.T_last_foot.linear());
    };
    double sum_rolled = 0.0, worst_contact = 0.0;
    int stances = 0;
    for (int l = 0; l < m.numLegs(); ++l) {
      const auto lu = static_cast<std::size_t>(l);
      std::size_t k = n / 5;
      while (k < n) {
        while (k < n && !T.contact[lu][k]) ++k;
        const std::size_t a = k;
        while (k < n && T.contact[lu][k]) ++k;
        if (k >= n || k - a < 200) continue;
        // Middle 80 % of the stance (touchdown impacts and lift-off excluded).
        const std::size_t a2 = a + (k - a) / 10, b2 = k - (k - a) / 10;
        const Mat3 R_td = footRotation(l, a2);
        for (std::size_t j = a2; j < b2; j += 10) {
          const Vec3 o = legged::rollingDisplacement(R_td, footRotation(l, j), m.leg(l).foot_radius);
          const Vec3 d = T.p_w_foot[lu][j] - o - T.p_w_foot[lu][a2];
          worst_contact = std::max(worst_contact, d.head<2>().norm());
        }
        sum_rolled += (T.p_w_foot[lu][b2] - T.p_w_foot[lu][a2]).x();
        ++stances;
      }
    }
    int saturated = 0, joint_samples = 0;
    for (int l = 0; l < m.numLegs(); ++l)
      for (int i = 0; i < m.leg(l).dof; ++i) {
        const double effort = m.leg(l).links[static_cast<std::size_t>(i)].effort;
        const auto& tau = r.dataset.joints.tau.row(m.leg(l).first_joint + i);
        joint_samples += static_cast<int>(tau.size());
        // In the air (no ground force on the foot): where a free leg's control would chatter.
        for (Eigen::Index k = 0; k < tau.size(); ++k)
          saturated += effort > 0.0 && std::abs(tau[k]) >= 0.99 * effort &&
                       !T.contact[static_cast<std::size_t>(l)][static_cast<std::size_t>(k)];
      }
    std::printf("%s/walk_rigid: %d stances, foot centre rolls %.2f mm forward per stance; contact point moves <= %.2f mm; "
                "%d of %d joint samples at the effort limit with the foot in the air\n",
                name(e), stances, 1e3 * sum_rolled / stances, 1e3 * worst_contact, saturated, joint_samples);
    ASSERT_GT(stances, 100);
    EXPECT_GT(sum_rolled / stances, 0.002);  // the shank turns ~0.2 rad: 2 cm x 0.2 = 4 mm
    EXPECT_LT(worst_contact, 0.0015);
    EXPECT_LT(saturated, 1e-3 * joint_samples);
  }
}

TEST(ScenarioContent, PlatformAndSlopeRaiseTheBaseAndTheTrunkFollowsTheSlope) {
  for (Engine e : {Engine::kHome, Engine::kMujoco}) {
    const SimResult& p = run(e, "platform");
    const SimResult& s = run(e, "slope");
    double p_rise = 0.0, s_rise = 0.0, s_pitch_up = 0.0, s_pitch_down = 0.0;
    const double z0 = p.truth.p_w_b[900].z();
    for (std::size_t k = 0; k < p.truth.t.size(); ++k) p_rise = std::max(p_rise, p.truth.p_w_b[k].z() - z0);
    for (std::size_t k = 0; k < s.truth.t.size(); ++k) {
      s_rise = std::max(s_rise, s.truth.p_w_b[k].z() - z0);
      const double pitch = rollPitchYawFromRotation(s.truth.R_w_b[k]).y();
      s_pitch_up = std::min(s_pitch_up, pitch);
      s_pitch_down = std::max(s_pitch_down, pitch);
    }
    std::printf("%s: platform raises the base by %.3f m; slope by %.3f m, trunk pitch %.3f .. %.3f rad (slope 0.175)\n", name(e),
                p_rise, s_rise, s_pitch_up, s_pitch_down);
    EXPECT_NEAR(p_rise, 0.10, 0.03);
    EXPECT_NEAR(s_rise, 2.0 * std::tan(10.0 * 3.14159265358979323846 / 180.0), 0.05);
    EXPECT_LT(s_pitch_up, -0.08);   // nose up going up
    EXPECT_GT(s_pitch_down, 0.08);  // nose down going down
  }
}

TEST(ScenarioContent, LowFrictionPatchesAreIceInTheTruth) {
  for (Engine e : {Engine::kHome, Engine::kMujoco}) {
    const SimResult& r = run(e, "low_friction");
    // Contact samples at the friction limit |F_t| >= 0.95 mu F_n, per kind.
    std::size_t sat[2] = {0, 0}, tot[2] = {0, 0};
    for (std::size_t l = 0; l < r.truth.contact.size(); ++l)
      for (std::size_t k = 6000; k < r.truth.t.size(); ++k) {
        if (!r.truth.contact[l][k]) continue;
        const int kind = r.truth.terrain[l][k];
        const Vec3& F = r.truth.F_w_foot[l][k];
        ++tot[kind];
        if (F.head<2>().norm() >= 0.95 * r.scenario.world.kinds[static_cast<std::size_t>(kind)].friction * F.z()) ++sat[kind];
      }
    std::printf("%s/low_friction: contact samples at the friction limit: rigid %.2f %%, ice (mu 0.2) %.2f %%\n", name(e),
                100.0 * static_cast<double>(sat[0]) / static_cast<double>(tot[0]),
                100.0 * static_cast<double>(sat[1]) / static_cast<double>(tot[1]));
    ASSERT_GT(tot[1], 10000u);
    // The ground's force never leaves the ice's friction cone while the foot is clear of the
    // seams with the rigid floor (a foot on a seam touches both; 5 % band).
    const World& w = r.scenario.world;
    for (std::size_t l = 0; l < r.truth.contact.size(); ++l)
      for (std::size_t k = 6000; k < r.truth.t.size(); ++k) {
        const Vec3& x = r.truth.p_w_foot[l][k];
        const bool on_ice = w.kindAt(x.x() - 0.03, x.y()) == 1 && w.kindAt(x.x() + 0.03, x.y()) == 1;
        if (r.truth.contact[l][k] && on_ice) {
          ASSERT_LE(r.truth.F_w_foot[l][k].head<2>().norm(), 0.2 * r.truth.F_w_foot[l][k].z() * 1.05 + 1e-6) << name(e);
        }
      }
  }
}

TEST(ScenarioOptions, UnknownScenarioAndTerrainConflictsAreRejected) {
  SimOptions o;
  o.scenario = "mud";
  EXPECT_THROW(o.validate(), InputError);
  EXPECT_THROW(makeScenario("mud", 10.0), InputError);
  const auto list = listScenarios();
  EXPECT_GE(list.size(), 10u);
  for (const auto& [n, d] : list) {
    EXPECT_FALSE(d.empty()) << n;
    EXPECT_NO_THROW(makeScenario(n, 300.0).world.validate()) << n;
  }
  EXPECT_EQ(parseEngine("mujoco"), Engine::kMujoco);
  EXPECT_THROW(parseEngine("bullet"), InputError);
}

}  // namespace
}  // namespace proprio::sim
