// proprio export iit DATASET --out OUT [--vicon-rate HZ]
//
// Writes a proprio dataset in another group's layout: export iit, the IIT DLS layout
// (sensors.csv, vicon.csv; datasets/IIT.md), by proprio::data::writeIit, atomically. What the
// layout cannot carry is refused (exit code 2, nothing written) or, for what is simply left out
// (contact truth, ground-truth velocity), printed as a note.
#include <cstdio>
#include <memory>
#include <string>

#include "commands.hpp"
#include "proprio/datasets/iit.hpp"
#include "proprio/datasets/io.hpp"

namespace {

struct ExportIitArgs {
  std::string dataset;
  std::string out;
  proprio::data::IitExportOptions options;
};

void runExportIit(const ExportIitArgs& a) {
  a.options.validate();
  const proprio::data::Dataset ds = proprio::data::readDataset(a.dataset);
  const std::vector<std::string> notes = proprio::data::writeIit(ds, a.out, a.options);
  std::printf("exported %s to %s (IIT DLS layout): sensors.csv %zu rows (IMU %s)%s\n", a.dataset.c_str(), a.out.c_str(), ds.imu.size(),
              ds.meta.imu_name.c_str(), ds.groundtruth ? ", vicon.csv" : "");
  for (const auto& n : notes) std::printf("  note: %s\n", n.c_str());
}

PROPRIO_COMMAND({"export", "Write a dataset in another layout (export iit: the IIT DLS CSV layout)", 17, [](CLI::App& sub) {
                   sub.require_subcommand(1);
                   CLI::App* iit = sub.add_subcommand("iit", "A dataset folder as an IIT DLS sequence folder (sensors.csv, vicon.csv; datasets/IIT.md)");
                   auto a = std::make_shared<ExportIitArgs>();
                   iit->add_option("DATASET", a->dataset, "Dataset folder to export")->required();
                   iit->add_option("--out", a->out, "Folder to write (replaced atomically)")->required();
                   iit->add_option("--vicon-rate", a->options.vicon_rate_hz, "vicon.csv rate [Hz]: the ground truth must be sampled at it")->capture_default_str();
                   iit->callback([a] { runExportIit(*a); });
                 }});

}  // namespace
