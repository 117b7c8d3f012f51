// Filter vs fixed-lag vs batch on 300 s simulated trot-in-place logs (rigid ground and foam),
// default options everywhere, one fixture for the whole binary (two simulations, five runs).
// Targets (issue 6): with soft-contact weights the fixed-lag smoother's z drift on soft terrain
// is at most 1/3 of the filter's; batch is at least as good as fixed-lag (on ATE, the overall
// accuracy); on rigid neither smoother is worse than the filter on ATE. The table (with the z
// drifts) is printed for the README.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>

#include "proprio/filter/proprio_filter.hpp"
#include "smoother_sim_utils.hpp"

namespace proprio::smoother {
namespace {

struct Row {
  double z_drift = 0.0;  // final drift, z [m] (start alignment)
  double ate = 0.0;      // [m] (yaw + translation alignment)
};

struct Results {
  Row filter, fixed_lag, batch;
};

Row metricsOf(const data::Dataset& ds, const data::Trajectory& t) {
  const nlohmann::json j = eval::evaluateRun(ds, t, nullptr);
  return {j["overall"]["final_drift_m"][2].get<double>(), j["overall"]["ate_m"].get<double>()};
}

Results runAll(sim::Terrain terrain) {
  sim::SimOptions so;
  so.terrain = terrain;
  so.duration_s = 300.0;
  so.seed = 1;
  const sim::SimResult sim = sim::simulate(so);
  const data::Dataset& ds = sim.dataset;
  Results r;
  filter::ProprioFilter f(ds.robot, test::mountOf(ds), filter::FilterOptions{});
  r.filter = metricsOf(ds, test::toTrajectory(test::record(f, ds), "filter"));
  SmootherOptions o;
  r.fixed_lag = metricsOf(ds, test::toTrajectory(test::runSmoother(ds, o).outputs, "smoother"));
  o.mode = Mode::kBatch;
  r.batch = metricsOf(ds, test::toTrajectory(test::runSmoother(ds, o).outputs, "batch"));
  return r;
}

const Results& results(sim::Terrain terrain) {
  static const Results rigid = runAll(sim::Terrain::kRigid);
  static const Results soft = [] {
    Results s = runAll(sim::Terrain::kSoft);
    std::printf("\n| terrain | estimator | z drift [m] | ATE [m] |\n|---|---|---|---|\n");
    for (const auto& [name, res] : {std::pair<const char*, const Results*>{"rigid", &rigid}, {"soft", &s}}) {
      std::printf("| %s | filter | %.3f | %.3f |\n", name, res->filter.z_drift, res->filter.ate);
      std::printf("| %s | fixed-lag | %.3f | %.3f |\n", name, res->fixed_lag.z_drift, res->fixed_lag.ate);
      std::printf("| %s | batch | %.3f | %.3f |\n", name, res->batch.z_drift, res->batch.ate);
    }
    return s;
  }();
  return terrain == sim::Terrain::kRigid ? rigid : soft;
}

TEST(Smoother300s, SoftTerrainZDriftAtMostAThirdOfTheFilters) {
  const Results& s = results(sim::Terrain::kSoft);
  EXPECT_LE(std::abs(s.fixed_lag.z_drift), std::abs(s.filter.z_drift) / 3.0)
      << "fixed-lag " << s.fixed_lag.z_drift << " m, filter " << s.filter.z_drift << " m";
  EXPECT_GT(std::abs(s.filter.z_drift), 0.1);  // the foam really makes the filter drift
}

TEST(Smoother300s, BatchAtLeastAsGoodAsFixedLag) {
  for (sim::Terrain t : {sim::Terrain::kRigid, sim::Terrain::kSoft}) {
    const Results& r = results(t);
    EXPECT_LE(r.batch.ate, r.fixed_lag.ate) << sim::toString(t) << ": batch " << r.batch.ate << " m, fixed-lag "
                                            << r.fixed_lag.ate << " m";
  }
}

TEST(Smoother300s, RigidTerrainNeitherWorseThanTheFilterOnAte) {
  const Results& r = results(sim::Terrain::kRigid);
  EXPECT_LE(r.fixed_lag.ate, r.filter.ate) << "fixed-lag " << r.fixed_lag.ate << " m, filter " << r.filter.ate << " m";
  EXPECT_LE(r.batch.ate, r.filter.ate) << "batch " << r.batch.ate << " m, filter " << r.filter.ate << " m";
}

}  // namespace
}  // namespace proprio::smoother
