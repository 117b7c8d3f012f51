// proprio validate DIR: reads a dataset strictly (datasets/FORMAT.md) and prints its summary —
// robot, terrain, segments, and per stream the rows, columns, span, median rate, largest step and
// gaps — or every file's first error (`file:line:column: error [kind]: ...`, exit code 2).
#include <cstdio>
#include <iostream>
#include <memory>

#include "commands.hpp"
#include "proprio/core/error.hpp"
#include "proprio/datasets/io.hpp"

namespace {

constexpr std::size_t kMaxGapsShown = 5;

void printSummary(const proprio::data::Dataset& ds, const proprio::data::DatasetSummary& s) {
  const auto& m = ds.meta;
  std::printf("dataset %s (format v%d)\n", ds.dir.string().c_str(), m.format_version);
  std::printf("  robot    %s%s%s: %d legs, %d joints\n", ds.robot->name().c_str(), m.robot_config.empty() ? "" : " from ",
              m.robot_config.c_str(), ds.robot->numLegs(), ds.robot->numJoints());
  std::printf("  imu      %s at (%.4f, %.4f, %.4f) m in the base frame\n", m.imu_name.empty() ? "(unnamed)" : m.imu_name.c_str(),
              m.p_b_imu.x(), m.p_b_imu.y(), m.p_b_imu.z());
  std::printf("  terrain  %s", m.terrain.c_str());
  if (!m.segments.empty()) {
    std::printf(", %zu segments:", m.segments.size());
    for (const auto& seg : m.segments) std::printf(" [%.3f, %.3f) %s", seg.t_begin, seg.t_end, seg.label.c_str());
  }
  std::printf("\n");
  if (!m.description.empty()) std::printf("  about    %s\n", m.description.c_str());
  std::printf("\n  %-16s %9s %7s %12s %12s %10s %10s %11s %6s\n", "stream", "rows", "columns", "t_first [s]", "t_last [s]",
              "span [s]", "rate [Hz]", "max dt [ms]", "gaps");
  for (const auto& st : s.streams)
    std::printf("  %-16s %9zu %7zu %12.4f %12.4f %10.3f %10.2f %11.3f %6zu\n", st.file.c_str(), st.rows, st.columns.size(),
                st.t_first, st.t_last, st.t_last - st.t_first, st.rate_hz, st.max_dt * 1e3, st.gaps.size());
  const double span = s.t_end - s.t_begin;
  std::printf("\n  common span (imu, joints): %.4f .. %.4f s (%.3f s)\n", s.t_begin, s.t_end, span > 0 ? span : 0.0);
  for (const auto& st : s.streams) {
    if (st.gaps.empty()) continue;
    std::printf("  gaps in %s (steps > 1.5 x the median):", st.file.c_str());
    for (std::size_t i = 0; i < st.gaps.size() && i < kMaxGapsShown; ++i)
      std::printf(" %.4f..%.4f", st.gaps[i].first, st.gaps[i].second);
    if (st.gaps.size() > kMaxGapsShown) std::printf(" (and %zu more)", st.gaps.size() - kMaxGapsShown);
    std::printf("\n");
  }
}

PROPRIO_COMMAND({"validate", "Check a dataset folder strictly and print its summary (exit 2 on bad input)", 20,
                 [](CLI::App& sub) {
                   auto dir = std::make_shared<std::string>();
                   sub.add_option("DIR", *dir, "Dataset folder (meta.yaml, imu.csv, joints.csv, ...)")->required();
                   sub.callback([dir] {
                     const auto errors = proprio::data::validateDataset(*dir);
                     if (!errors.empty()) {
                       // Every error is printed once; the last is rethrown so the CLI exits 2.
                       for (std::size_t i = 0; i + 1 < errors.size(); ++i) std::cerr << errors[i].what() << "\n";
                       throw errors.back();
                     }
                     const proprio::data::Dataset ds = proprio::data::readDataset(*dir);
                     printSummary(ds, proprio::data::summarize(ds));
                   });
                 }});

}  // namespace
