// The figure renderer (notebooks_export/render.py) on a short run folder, and the exported
// trajectory files read from the evaluation's side.
#include <gtest/gtest.h>

#include <cstdio>
#include <fstream>
#include <sstream>

#include "run_folder_fixture.hpp"

namespace proprio::eval {
namespace {

namespace fs = std::filesystem;
using nlohmann::json;

std::string readText(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

/// Runs a command line, returning its exit status and standard output.
int run(const std::string& cmd, std::string* out = nullptr) {
  FILE* p = ::popen(cmd.c_str(), "r");
  if (!p) return -1;
  std::string text;
  char buf[4096];
  while (std::size_t n = std::fread(buf, 1, sizeof buf, p)) text.append(buf, n);
  const int status = ::pclose(p);
  if (out) *out = text;
  return WIFEXITED(status) ? WEXITSTATUS(status) : -1;
}

const json* findFigure(const json& manifest, const std::string& name) {
  for (const auto& f : manifest["figures"])
    if (f["name"] == name) return &f;
  return nullptr;
}

TEST(Render, EveryFigureIsDrawnWithTheExpectedSeries) {
  test::TempDir tmp;
  const fs::path out = test::writeFixtureRun(tmp.path());
  const fs::path script = fs::path(PROPRIO_SOURCE_DIR) / "notebooks_export" / "render.py";
  const fs::path figdir = out / "figures";
  fs::create_directories(figdir);
  std::ofstream(figdir / "stale.png") << "an older figure";  // replaced as a whole
  std::string log;
  ASSERT_EQ(run("/usr/bin/python3 '" + script.string() + "' '" + out.string() + "' --out '" + figdir.string() + "' 2>&1",
                &log),
            0)
      << log;
  const json manifest = json::parse(readText(figdir / "manifest.json"));
  EXPECT_TRUE(manifest["skipped"].empty()) << manifest["skipped"].dump();

  struct Expect {
    std::string name;
    std::size_t axes;
  };
  const std::vector<Expect> expected{{"fig2_accz_grf", 2 * (1 + 4)}, {"fig3_posvel_run", 9}, {"error_run", 6}, {"drift_bars", 3},
                                     {"terrain_run", 1}};
  std::string pngs;
  for (const auto& e : expected) {
    const json* f = findFigure(manifest, e.name);
    ASSERT_NE(f, nullptr) << e.name;
    ASSERT_EQ((*f)["axes"].size(), e.axes) << e.name;
    for (const std::string ext : {".png", ".pdf"}) {
      const fs::path p = figdir / (e.name + ext);
      ASSERT_TRUE(fs::exists(p)) << p;
      EXPECT_GT(fs::file_size(p), 15000u) << p;  // a blank 110 dpi figure is a few kB
    }
    pngs += " '" + (figdir / (e.name + ".png")).string() + "'";
  }
  // Pixel variance of each PNG, measured independently of the renderer.
  std::string stds;
  ASSERT_EQ(run("/usr/bin/python3 -c \"import sys, numpy, matplotlib.image as m; "
                "print(' '.join(str(float(numpy.std(m.imread(p)[..., :3]))) for p in sys.argv[1:]))\"" + pngs,
                &stds),
            0);
  std::istringstream ss(stds);
  for (const auto& e : expected) {
    double s = 0.0;
    ASSERT_TRUE(ss >> s) << stds;
    EXPECT_GT(s, 0.05) << e.name << " looks blank";
  }

  // Fig. 2: rigid and soft columns (one mixed run); per column the specific force, then per foot
  // the true vertical force and the filter's |F|.
  const json& fig2 = (*findFigure(manifest, "fig2_accz_grf"))["axes"];
  EXPECT_EQ(fig2[0]["series"], 1);
  EXPECT_NE(fig2[0]["title"].get<std::string>().find("rigid"), std::string::npos);
  EXPECT_NE(fig2[1]["title"].get<std::string>().find("soft"), std::string::npos);
  for (std::size_t i = 2; i < fig2.size(); ++i) EXPECT_EQ(fig2[i]["series"], 2) << i;
  // Fig. 3: truth, filter, smoother, leg odometry in every axes.
  for (const auto& ax : (*findFigure(manifest, "fig3_posvel_run"))["axes"]) EXPECT_EQ(ax["series"], 4);
  // Errors: two estimators, one 3-sigma band (only the filter has covariances).
  for (const auto& ax : (*findFigure(manifest, "error_run"))["axes"]) {
    EXPECT_EQ(ax["series"], 2);
    EXPECT_EQ(ax["bands"], 1);
  }
  // Terrain: the smoother's stances, one series per foot, and the simulator's stiffness of each
  // of the two segments.
  EXPECT_EQ((*findFigure(manifest, "terrain_run"))["axes"][0]["series"], 4 + 2);
  // Drift bars: one bar group per estimator.
  for (const auto& ax : (*findFigure(manifest, "drift_bars"))["axes"]) EXPECT_EQ(ax["bar_groups"], 2);

  // The older folder was replaced as a whole; no staging folder is left behind.
  EXPECT_FALSE(fs::exists(figdir / "stale.png"));
  for (const auto& e : fs::directory_iterator(out))
    EXPECT_EQ(e.path().filename().string().rfind(".figures", 0), std::string::npos) << e.path();
}

TEST(Render, BadRunFolderExitsWithTwoAndWritesNothing) {
  test::TempDir tmp;
  fs::create_directories(tmp.path() / "run");
  std::ofstream(tmp.path() / "run" / "run.json") << "{\"dataset\": \"/nonexistent/dataset\"}";
  const fs::path script = fs::path(PROPRIO_SOURCE_DIR) / "notebooks_export" / "render.py";
  std::string log;
  EXPECT_EQ(run("/usr/bin/python3 '" + script.string() + "' '" + (tmp.path() / "run").string() + "' 2>&1", &log), 2);
  EXPECT_NE(log.find("meta.yaml"), std::string::npos) << log;
  EXPECT_FALSE(fs::exists(tmp.path() / "run" / "figures"));
}

TEST(Notebooks, AreCurrentAndRunOnARunFolder) {
  // The committed notebooks are what build_notebooks.py writes, and every code cell runs (in
  // order, one namespace, as a kernel would) on a run folder. No Jupyter kernel is needed.
  const fs::path dir = fs::path(PROPRIO_SOURCE_DIR) / "notebooks_export";
  std::string log;
  ASSERT_EQ(run("/usr/bin/python3 '" + (dir / "build_notebooks.py").string() + "' --check 2>&1", &log), 0) << log;
  test::TempDir tmp;
  const fs::path out = test::writeFixtureRun(tmp.path());
  const std::string cmd =
      "cd '" + dir.string() + "' && PROPRIO_RUNS='" + out.string() +
      "' MPLBACKEND=Agg /usr/bin/python3 -c \"import nbformat\n"
      "for name in ('figures.ipynb', 'metrics.ipynb'):\n"
      "    nb = nbformat.read(name, as_version=4)\n"
      "    nbformat.validate(nb)\n"
      "    ns = {'__name__': '__main__'}\n"
      "    for c in nb.cells:\n"
      "        if c.cell_type == 'code':\n"
      "            exec(compile(c.source, name, 'exec'), ns)\n"
      "    print('NOTEBOOK OK', name)\n\" 2>&1";
  ASSERT_EQ(run(cmd, &log), 0) << log;
  EXPECT_NE(log.find("NOTEBOOK OK figures.ipynb"), std::string::npos) << log;
  EXPECT_NE(log.find("NOTEBOOK OK metrics.ipynb"), std::string::npos) << log;
  EXPECT_NE(log.find("filter soft [4.0, 9.0) s z drift 0.6 m/min"), std::string::npos) << log;
}

TEST(Exports, TumAndCsvCarryTheEvaluatedTrajectory) {
  test::TempDir tmp;
  const fs::path out = test::writeFixtureRun(tmp.path());
  const data::Trajectory tr = data::readTrajectoryCsv(out / "filter" / "trajectory.csv");
  // TUM: `t tx ty tz qx qy qz qw`, one line per sample, the same numbers as trajectory.csv.
  std::istringstream tum(readText(out / "filter" / "trajectory.tum"));
  std::string line;
  std::size_t k = 0;
  while (std::getline(tum, line)) {
    std::istringstream ls(line);
    double t, x, y, z, qx, qy, qz, qw;
    ASSERT_TRUE(ls >> t >> x >> y >> z >> qx >> qy >> qz >> qw) << line;
    std::string rest;
    EXPECT_FALSE(ls >> rest) << "extra field in: " << line;
    ASSERT_LT(k, tr.size());
    EXPECT_EQ(t, tr.t[k]);
    EXPECT_EQ(Vec3(x, y, z), tr.p_w_b[k]);
    // The same 12-decimal text in both files; readTrajectoryCsv normalises the quaternion, which
    // moves a component by at most about 1e-12 (datasets/FORMAT.md, "Output precision").
    EXPECT_NEAR(qw, tr.q_w_b[k].w(), 1.5e-12);
    EXPECT_NEAR(qx, tr.q_w_b[k].x(), 1.5e-12);
    EXPECT_NEAR(qz, tr.q_w_b[k].z(), 1.5e-12);
    ++k;
  }
  EXPECT_EQ(k, tr.size());
  EXPECT_EQ(tr.var_p.size(), tr.size());
  // Metrics from the files equal the metrics of the trajectory in memory: the export loses
  // nothing the evaluation uses.
  const data::Dataset ds = data::readDataset(tmp.path() / "data");
  const json from_file = json::parse(readText(out / "filter" / "metrics.json"));
  const json again = evaluateEstimatorFolder(ds, out, "filter");
  EXPECT_EQ(from_file["overall"]["ate_m"], again["overall"]["ate_m"]);
  EXPECT_EQ(from_file["overall"]["nees_p_mean"], again["overall"]["nees_p_mean"]);
  // 15 ms late contact detection, seen by the metrics.
  // (the fixture's stance edges come from fmod of decimal times: an edge may land 1 ms off)
  EXPECT_NEAR(from_file["overall"]["touchdown_latency_ms"].get<double>(), 15.0, 0.2);
  EXPECT_NEAR(from_file["terrains"]["soft"]["liftoff_latency_ms"].get<double>(), 15.0, 0.2);
  // Drift: 0.01 m/s up, i.e. 0.6 m/min, on both terrains.
  EXPECT_NEAR(from_file["terrains"]["rigid"]["z_drift_rate_m_per_min"].get<double>(), 0.6, 1e-9);
  EXPECT_NEAR(from_file["terrains"]["soft"]["z_drift_rate_m_per_min"].get<double>(), 0.6, 1e-9);
}

}  // namespace
}  // namespace proprio::eval
