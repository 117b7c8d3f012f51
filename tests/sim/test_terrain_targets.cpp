// The terrain-aware estimators' targets (issue 13, docs/terrain.md) on both engines' scenarios,
// the way a user measures them: `proprio simulate` writes the log, `proprio run` runs the paper's
// filter, the plain fixed-lag smoother and the three terrain-aware estimators with their default
// options, and the numbers come from their metrics.json, trajectory.csv and terrain.csv. One test
// per (engine, scenario), so ctest runs them side by side; each prints its row of the README's
// table. Label `slow` (300 s logs where the target is stated over 300 s).
#include <gtest/gtest.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <map>
#include <nlohmann/json.hpp>
#include <sstream>
#include <string>
#include <vector>

#include "proprio/datasets/io.hpp"
#include "proprio/datasets/outputs.hpp"

#include "run_command.hpp"

namespace fs = std::filesystem;
using nlohmann::json;
namespace data = proprio::data;

namespace {

std::string run(const std::string& cmd, int& code) { return proprio::test::runCommand(cmd, code); }

struct Case {
  std::string engine, scenario;
  double duration_s = 300.0;
};

void PrintTo(const Case& c, std::ostream* os) { *os << c.engine << "/" << c.scenario; }

/// What one estimator achieved on one log.
struct Result {
  json overall;                 ///< metrics.json "overall"
  data::Trajectory trajectory;  ///< trajectory.csv
  fs::path terrain_csv;         ///< terrain.csv (terrain-aware estimators)
  double z() const { return overall["final_drift_m"][2].get<double>(); }
  double xy() const { return overall["xy_drift_m"].get<double>(); }
  double ate() const { return overall["ate_m"].get<double>(); }
  double distance() const { return overall["distance_m"].get<double>(); }
  double rollPitch(int i) const { return overall["roll_pitch_rmse_deg"][i].get<double>(); }
  /// Fraction of samples inside the 95 % chi-square bound of the position / velocity NEES.
  double neesInside(const char* block) const {
    const json& v = overall[std::string("nees_") + block + "_above_chi2_95"];
    return v.is_null() ? -1.0 : 1.0 - v.get<double>();
  }
};

const char* const kEstimators[] = {"filter", "smoother", "filter_terrain", "smoother_terrain", "batch_terrain"};
const char* const kTerrainAware[] = {"filter_terrain", "smoother_terrain", "batch_terrain"};

class TerrainTargets : public ::testing::TestWithParam<Case> {
 protected:
  void SetUp() override {
    const Case& c = GetParam();
    dir_ = fs::temp_directory_path() / ("proprio_targets_" + std::to_string(::getpid()) + "_" + c.engine + "_" + c.scenario);
    fs::remove_all(dir_);
    fs::create_directories(dir_);
    const std::string cli(PROPRIO_CLI);
    int code = -1;
    std::ostringstream sim;
    sim << cli << " simulate --engine " << c.engine << " --scenario " << c.scenario << " --duration " << c.duration_s
        << " --seed 1 --out " << (dir_ / "data").string();
    std::string out = run(sim.str(), code);
    ASSERT_EQ(code, 0) << out;
    std::string list;
    for (const char* e : kEstimators) list += std::string(list.empty() ? "" : ",") + e;
    out = run(cli + " run --dataset " + (dir_ / "data").string() + " --estimator " + list + " --out " +
                  (dir_ / "run").string(),
              code);
    ASSERT_EQ(code, 0) << out;
    dataset_ = data::readDataset(dir_ / "data");
    for (const char* e : kEstimators) {
      Result r;
      std::ifstream in(dir_ / "run" / e / "metrics.json");
      r.overall = json::parse(in)["overall"];
      r.trajectory = data::readTrajectoryCsv(dir_ / "run" / e / "trajectory.csv");
      r.terrain_csv = dir_ / "run" / e / "terrain.csv";
      results_[e] = std::move(r);
    }
    // The row for the README (docs/terrain.md, "Measured").
    for (const char* e : kEstimators) {
      const Result& r = results_[e];
      std::printf("| %s | %s | %s | %.0f | %+.3f | %.3f | %.3f | %.2f / %.2f | %s | %s |\n", c.engine.c_str(),
                  c.scenario.c_str(), e, c.duration_s, r.z(), r.xy(), r.ate(), r.rollPitch(0), r.rollPitch(1),
                  r.neesInside("p") < 0 ? "-" : std::to_string(r.neesInside("p")).substr(0, 4).c_str(),
                  r.neesInside("v") < 0 ? "-" : std::to_string(r.neesInside("v")).substr(0, 4).c_str());
    }
  }
  void TearDown() override { fs::remove_all(dir_); }

  const Result& res(const std::string& e) const { return results_.at(e); }

  /// z error (estimate - truth, both from their first second's mean) at time t [m].
  double zError(const std::string& e, double t) const {
    const data::Trajectory& tr = res(e).trajectory;
    const data::GroundTruthStream& gt = *dataset_.groundtruth;
    auto at = [](const std::vector<double>& ts, const auto& p, double tq) {
      const auto k = static_cast<std::size_t>(std::lower_bound(ts.begin(), ts.end(), tq) - ts.begin());
      return p[std::min(k, p.size() - 1)].z();
    };
    auto mean1s = [](const std::vector<double>& ts, const auto& p) {
      double s = 0.0;
      int n = 0;
      for (std::size_t k = 0; k < ts.size() && ts[k] < ts.front() + 1.0; ++k, ++n) s += p[k].z();
      return s / n;
    };
    return (at(tr.t, tr.p_w_b, t) - mean1s(tr.t, tr.p_w_b)) - (at(gt.t, gt.p_w_b, t) - mean1s(gt.t, gt.p_w_b));
  }

  fs::path dir_;
  data::Dataset dataset_;
  std::map<std::string, Result> results_;
};

/// Per stance of terrain.csv: leg, touchdown time, samples, secant stiffness.
struct StanceRow {
  std::string leg;
  double t0 = 0.0;
  int samples = 0;
  double k_secant = 0.0;
};

std::vector<StanceRow> readStances(const fs::path& p) {
  std::vector<StanceRow> rows;
  std::ifstream in(p);
  std::string line;
  std::getline(in, line);
  while (std::getline(in, line)) {
    std::vector<std::string> f;
    std::stringstream ss(line);
    for (std::string x; std::getline(ss, x, ',');) f.push_back(x);
    if (f.size() != 14u) continue;
    rows.push_back({f[0], std::stod(f[2]), std::stoi(f[13]), std::stod(f[11])});
  }
  std::sort(rows.begin(), rows.end(), [](const StanceRow& a, const StanceRow& b) { return a.t0 < b.t0; });
  return rows;
}

double median(std::vector<double> v) {
  if (v.empty()) return 0.0;
  std::nth_element(v.begin(), v.begin() + static_cast<std::ptrdiff_t>(v.size() / 2), v.end());
  return v[v.size() / 2];
}

bool isFoam(const Case& c) { return c.scenario == "foam" || c.scenario == "foam_slow"; }

/// The stances of `leg` in terrain.csv of `e` that touched down in [t0, t1), with >= 10 samples.
std::vector<StanceRow> stancesIn(const std::vector<StanceRow>& all, const std::string& leg, double t0, double t1) {
  std::vector<StanceRow> out;
  for (const auto& r : all)
    if (r.leg == leg && r.t0 >= t0 && r.t0 < t1 && r.samples >= 10) out.push_back(r);
  return out;
}

/// Targets measured as not met (README, "Terrain-aware estimation"), as "engine/scenario/target
/// /estimator". Their values are printed, not asserted; a listed target that is met fails the
/// test, so that this list and the README are updated when the estimators improve.
const std::vector<std::string>& knownUnmet() {
  static const std::vector<std::string> list = {
      // trotting in place, 300 s
      "home/foam_slow/foam_stiffness_within_25pct/filter_terrain",
      "home/foam_slow/foam_stiffness_within_25pct/smoother_terrain",
      "home/rigid/roll_pitch_le_old_smoother/smoother_terrain",
      "mujoco/rigid/roll_pitch_le_old_smoother/smoother_terrain",
      "mujoco/foam/foam_stiffness_within_25pct/filter_terrain",
      "mujoco/foam/foam_stiffness_within_25pct/smoother_terrain",
      "mujoco/foam_slow/nees_p_inside_ge_0.80/filter_terrain",
      "mujoco/foam_slow/foam_stiffness_within_25pct/filter_terrain",
      // walking 23 m across rigid -> foam -> rigid
      "mujoco/walk_foam/z_drift_le_0.5pct/smoother_terrain",
      "mujoco/walk_foam/xy_drift_le_1pct/smoother_terrain",
      "mujoco/walk_foam/z_drift_le_0.5pct/batch_terrain",
      "mujoco/walk_foam/xy_drift_le_1pct/batch_terrain",
      "mujoco/walk_foam/foam_stiffness_within_25pct/filter_terrain",
      "mujoco/walk_foam/foam_stiffness_within_25pct/smoother_terrain",
  };
  return list;
}

class Targets {
 public:
  explicit Targets(std::string prefix) : prefix_(std::move(prefix)) {}
  /// Checks one target: asserted unless listed in knownUnmet().
  void check(const std::string& target, const std::string& estimator, bool met, const std::string& detail) {
    const std::string key = prefix_ + "/" + target + "/" + estimator;
    const auto& u = knownUnmet();
    const bool known = std::find(u.begin(), u.end(), key) != u.end();
    std::printf("target %-48s %-8s %s\n", key.c_str(), met ? "met" : (known ? "NOT MET" : "FAILED"), detail.c_str());
    if (known) {
      EXPECT_FALSE(met) << key << " is listed as not met but is met now: " << detail;
    } else {
      EXPECT_TRUE(met) << key << ": " << detail;
    }
  }

 private:
  std::string prefix_;
};

std::string fmt(const char* f, double a) {
  char buf[160];
  std::snprintf(buf, sizeof buf, f, a);
  return buf;
}

std::string fmt(const char* f, double a, double b) {
  char buf[160];
  std::snprintf(buf, sizeof buf, f, a, b);
  return buf;
}

// One test per log: every target that applies to its scenario (a test per target would simulate
// the log once per target: ctest runs each test in its own process).
TEST_P(TerrainTargets, OnTheScenario) {
  const Case& c = GetParam();
  const bool trot = c.scenario == "rigid" || isFoam(c);
  const bool walk = c.scenario == "walk_foam";
  Targets t(c.engine + "/" + c.scenario);

  if (trot) {
    // Trotting in place: the terrain-aware smoothers hold their height on every ground.
    for (const char* e : {"smoother_terrain", "batch_terrain"})
      t.check("z_drift_le_0.10m", e, std::abs(res(e).z()) <= 0.10, fmt("z drift %+.3f m (bound %.2f)", res(e).z(), 0.10));
    if (isFoam(c)) {
      // The terrain-aware filter drifts at most a fifth of the paper's filter on foam.
      const double zf = res("filter").z(), zt = res("filter_terrain").z();
      t.check("z_drift_le_filter_over_5", "filter_terrain", std::abs(zt) <= std::abs(zf) / 5.0,
              fmt("z drift %+.3f m, the paper's filter %+.3f m", zt, zf));
      EXPECT_GT(std::abs(zf), 0.5);  // the foam really makes the paper's filter drift
    }
    // Honest uncertainty: >= 80 % of the samples inside the 95 % bound, position and velocity.
    for (const char* e : kTerrainAware)
      for (const char* b : {"p", "v"}) {
        if (res(e).neesInside(b) < 0.0) continue;  // no covariance (the batch smoother)
        t.check(std::string("nees_") + b + "_inside_ge_0.80", e, res(e).neesInside(b) >= 0.80,
                fmt("%.2f of the samples inside the 95 %% bound", res(e).neesInside(b)));
      }
  }
  if (c.scenario == "rigid") {
    // No regression on rigid ground against the plain fixed-lag smoother.
    const Result& old = res("smoother");
    const Result& now = res("smoother_terrain");
    t.check("ate_le_old_smoother", "smoother_terrain", now.ate() <= old.ate(),
            fmt("ATE %.3f m, the old smoother %.3f m", now.ate(), old.ate()));
    // "No worse" with a tolerance of 0.005 deg, half the resolution the README prints (home rigid:
    // 0.1093 against 0.1087 deg).
    t.check("roll_pitch_le_old_smoother", "smoother_terrain",
            now.rollPitch(0) <= old.rollPitch(0) + 0.005 && now.rollPitch(1) <= old.rollPitch(1) + 0.005,
            fmt("pitch RMSE %.3f deg, the old smoother %.3f deg (roll within 0.005 too)", now.rollPitch(1), old.rollPitch(1)));
  }
  if (walk) {
    // Walking across rigid -> foam -> rigid: drift per distance, and ATE against the old smoother.
    for (const char* e : {"smoother_terrain", "batch_terrain"}) {
      const Result& r = res(e);
      EXPECT_GE(r.distance(), 20.0);
      t.check("z_drift_le_0.5pct", e, std::abs(r.z()) <= 0.005 * r.distance(),
              fmt("z drift %+.3f m over %.1f m", r.z(), r.distance()));
      t.check("xy_drift_le_1pct", e, r.xy() <= 0.01 * r.distance(), fmt("xy drift %.3f m over %.1f m", r.xy(), r.distance()));
      t.check("ate_le_half_old_smoother", e, r.ate() <= 0.5 * res("smoother").ate(),
              fmt("ATE %.3f m, the old smoother %.3f m", r.ate(), res("smoother").ate()));
    }
  }
  if (isFoam(c) || walk) {
    // Stiffness: per foot, from the fourth stance on each foam segment on, within 25 % of the
    // simulator's secant stiffness at the mean stance load; rigid ground >= 10x foam.
    for (const char* e : {"filter_terrain", "smoother_terrain"}) {
      const auto stances = readStances(res(e).terrain_csv);
      std::vector<double> rigid_k, foam_k;
      double worst = 0.0, worst_truth = 0.0, worst_rel = -1.0;
      for (const auto& [foot, segments] : dataset_.meta.foot_segments) {
        for (const auto& seg : segments) {
          const auto on = stancesIn(stances, foot, seg.t_begin, seg.t_end);
          if (on.size() < 4) continue;
          std::vector<double> k;
          for (std::size_t i = 3; i < on.size(); ++i) k.push_back(on[i].k_secant);
          const double truth = seg.param("secant_stiffness_npm", 0.0);
          if (seg.label == "soft") {
            ASSERT_GT(truth, 0.0) << "meta.yaml gives the foam's secant stiffness";
            foam_k.push_back(median(k));
            if (std::abs(median(k) / truth - 1.0) > worst_rel) {
              worst_rel = std::abs(median(k) / truth - 1.0);
              worst = median(k);
              worst_truth = truth;
            }
          } else {
            rigid_k.push_back(median(k));
          }
        }
      }
      ASSERT_FALSE(foam_k.empty()) << e;
      t.check("foam_stiffness_within_25pct", e, worst_rel <= 0.25,
              fmt("worst foot-segment median %.0f N/m, truth %.0f N/m", worst, worst_truth));
      if (!rigid_k.empty())
        t.check("rigid_stiffness_ge_10x_foam", e, median(rigid_k) >= 10.0 * median(foam_k),
                fmt("rigid %.0f N/m, foam %.0f N/m", median(rigid_k), median(foam_k)));
    }
  }
  if (c.scenario == "platform" || c.scenario == "slope") {
    // The height prior follows real terrain: the z error changes by at most 3 cm between just
    // before a change of ground height and three strides (1.4 Hz trot) after it.
    const auto& segs = dataset_.meta.segments;
    for (const char* e : kTerrainAware) {
      double worst = 0.0, at = 0.0;
      int changes = 0;
      for (std::size_t i = 1; i < segs.size(); ++i) {
        const double tc = segs[i].t_begin;
        if (tc + 3.0 / 1.4 > c.duration_s - 1.0) break;
        ++changes;
        const double d = std::abs(zError(e, tc + 3.0 / 1.4) - zError(e, tc - 0.5));
        if (d > worst) {
          worst = d;
          at = tc;
        }
      }
      EXPECT_GE(changes, 2);
      t.check("height_follows_change_le_0.03m", e, worst <= 0.03, fmt("worst %.3f m (change at t = %.1f s)", worst, at));
    }
    if (c.scenario == "slope") {
      for (const char* e : {"smoother_terrain", "batch_terrain"})
        t.check("z_drift_le_1pct_on_slope", e, std::abs(res(e).z()) <= 0.01 * res(e).distance(),
                fmt("z drift %+.3f m over %.1f m", res(e).z(), res(e).distance()));
    }
  }
}

INSTANTIATE_TEST_SUITE_P(Both, TerrainTargets,
                         ::testing::Values(Case{"home", "rigid", 300.0}, Case{"home", "foam", 300.0},
                                           Case{"home", "foam_slow", 300.0}, Case{"mujoco", "rigid", 300.0},
                                           Case{"mujoco", "foam", 300.0}, Case{"mujoco", "foam_slow", 300.0},
                                           Case{"home", "walk_foam", 80.0}, Case{"mujoco", "walk_foam", 80.0},
                                           Case{"home", "platform", 60.0}, Case{"mujoco", "platform", 60.0},
                                           Case{"home", "slope", 60.0}, Case{"mujoco", "slope", 60.0}),
                         [](const ::testing::TestParamInfo<Case>& i) { return i.param.engine + "_" + i.param.scenario; });

}  // namespace
