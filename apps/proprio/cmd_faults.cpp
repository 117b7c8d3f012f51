// proprio faults --spec FILE DIR OUT: a copy of the dataset DIR with the sensor faults of FILE
// (datasets/faults.hpp) written to OUT, atomically, with faults.json saying what each fault did.
#include <cstdio>
#include <memory>
#include <nlohmann/json.hpp>

#include "commands.hpp"
#include "proprio/datasets/faults.hpp"
#include "proprio/datasets/io.hpp"

namespace {

struct FaultsArgs {
  std::string spec, dir, out;
};

void runFaults(const FaultsArgs& a) {
  const std::vector<proprio::data::Fault> faults = proprio::data::readFaultSpec(a.spec);
  const proprio::data::Dataset in = proprio::data::readDataset(a.dir);
  std::vector<proprio::data::FaultEffect> effects;
  const proprio::data::Dataset out = proprio::data::injectFaults(in, faults, &effects, a.spec);
  nlohmann::json j = {{"source", a.dir}, {"spec", a.spec}, {"faults", nlohmann::json::array()}};
  for (const auto& e : effects) {
    const auto& f = e.fault;
    j["faults"].push_back({{"kind", proprio::data::faultKindName(f.kind)},
                           {"t_s", f.t_s},
                           {"duration_s", f.duration_s},
                           {"joint", f.joint},
                           {"value", f.value},
                           {"imu_rows", e.imu_rows},
                           {"joint_rows", e.joint_rows}});
  }
  proprio::data::writeDataset(out, a.out, {{"faults.json", j.dump(2) + "\n"}});
  std::printf("wrote %s: %s with %zu fault%s\n", a.out.c_str(), a.dir.c_str(), effects.size(), effects.size() == 1 ? "" : "s");
  for (const auto& e : effects)
    std::printf("  %-16s t = %8.3f s  %8.3f s  %-16s imu rows %zu, joint rows %zu\n",
                proprio::data::faultKindName(e.fault.kind), e.fault.t_s, e.fault.duration_s, e.fault.joint.c_str(),
                e.imu_rows, e.joint_rows);
}

PROPRIO_COMMAND({"faults", "Write a copy of a dataset with injected sensor faults (gaps, clock jump, encoder, torque, saturation)",
                 45, [](CLI::App& sub) {
                   auto a = std::make_shared<FaultsArgs>();
                   sub.add_option("--spec", a->spec, "Fault spec YAML (datasets/FORMAT.md, 'Fault specs')")->required();
                   sub.add_option("DIR", a->dir, "Dataset folder to copy")->required();
                   sub.add_option("OUT", a->out, "Folder to write (replaced atomically)")->required();
                   sub.callback([a] { runFaults(*a); });
                 }});

}  // namespace
