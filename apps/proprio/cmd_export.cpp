// proprio export iit DATASET --out OUT [--layout benchmark|dls] [--vicon-rate HZ]
//
// Writes a proprio dataset in another group's layout: export iit, the IIT state-estimation
// benchmark layout (sensor_data.csv, groundtruth.csv; writeIitBenchmark) or the IIT DLS layout
// (sensors.csv, vicon.csv; writeIit), atomically (datasets/IIT.md). What the
// layout cannot carry is refused (exit code 2, nothing written) or, for what is simply left out
// (contact truth, ground-truth velocity), printed as a note.
#include <cstdio>
#include <memory>
#include <string>

#include "commands.hpp"
#include "proprio/core/error.hpp"
#include "proprio/datasets/iit.hpp"
#include "proprio/datasets/io.hpp"

namespace {

struct ExportIitArgs {
  std::string dataset;
  std::string out;
  std::string layout = "benchmark";
  proprio::data::IitExportOptions options;
  bool vicon_given = false;
};

void runExportIitBenchmark(const ExportIitArgs& a) {
  if (a.vicon_given)
    throw proprio::InputError(proprio::ErrorKind::kBadOption, "--vicon-rate", 0, 0, "only with --layout dls (the benchmark's groundtruth.csv has a time column)");
  const proprio::data::Dataset ds = proprio::data::readDataset(a.dataset);
  const std::vector<std::string> notes = proprio::data::writeIitBenchmark(ds, a.out);
  std::printf("exported %s to %s (IIT state-estimation benchmark layout): sensor_data.csv %zu rows%s\n", a.dataset.c_str(), a.out.c_str(),
              ds.imu.size(), ds.groundtruth && ds.groundtruth->hasVelocity() ? ", groundtruth.csv" : "");
  for (const auto& n : notes) std::printf("  note: %s\n", n.c_str());
}

void runExportIit(const ExportIitArgs& a) {
  if (a.layout != "benchmark" && a.layout != "dls")
    throw proprio::InputError(proprio::ErrorKind::kBadOption, "--layout", 0, 0, "'" + a.layout + "': expected benchmark or dls");
  a.options.validate();
  if (a.layout == "benchmark") return runExportIitBenchmark(a);
  const proprio::data::Dataset ds = proprio::data::readDataset(a.dataset);
  const std::vector<std::string> notes = proprio::data::writeIit(ds, a.out, a.options);
  std::printf("exported %s to %s (IIT DLS layout): sensors.csv %zu rows (IMU %s)%s\n", a.dataset.c_str(), a.out.c_str(), ds.imu.size(),
              ds.meta.imu_name.c_str(), ds.groundtruth ? ", vicon.csv" : "");
  for (const auto& n : notes) std::printf("  note: %s\n", n.c_str());
}

PROPRIO_COMMAND({"export", "Write a dataset in another layout (export iit: the IIT benchmark or DLS CSV layouts)", 17, [](CLI::App& sub) {
                   sub.require_subcommand(1);
                   CLI::App* iit = sub.add_subcommand("iit", "A dataset folder in an IIT layout (datasets/IIT.md): the state-estimation benchmark (default) or the DLS dataset");
                   auto a = std::make_shared<ExportIitArgs>();
                   iit->add_option("DATASET", a->dataset, "Dataset folder to export")->required();
                   iit->add_option("--out", a->out, "Folder to write (replaced atomically)")->required();
                   iit->add_option("--layout", a->layout, "benchmark (sensor_data.csv, groundtruth.csv: iit-DLSLab/state_estimation_benchmark) or dls (sensors.csv, vicon.csv)")->capture_default_str();
                   iit->add_option("--vicon-rate", a->options.vicon_rate_hz, "--layout dls: vicon.csv rate [Hz]: the ground truth must be sampled at it")->capture_default_str();
                   iit->callback([a, iit] {
                     a->vicon_given = iit->count("--vicon-rate") > 0;
                     runExportIit(*a);
                   });
                 }});

}  // namespace
