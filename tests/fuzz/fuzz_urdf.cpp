// libFuzzer harness: the URDF loader (core/src/robot_loader.cpp): parseUrdfString (urdfdom parses
// the XML; proprio turns its model into a RobotDescription), then RobotModel::build with a
// config derived from the description: the root link as the base and every leaf link as a
// foot (at most 8). The input is the URDF text.
#include <set>

#include "fuzz_common.hpp"
#include "proprio/core/robot_loader.hpp"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const std::string xml(proprio::fuzz::text(data, size));
  proprio::fuzz::acceptsOrRejects([&] {
    const proprio::RobotDescription d = proprio::parseUrdfString(xml, "fuzz.urdf");
    std::set<std::string> children, parents;
    for (const auto& j : d.joints) {
      children.insert(j.child_link);
      parents.insert(j.parent_link);
    }
    proprio::RobotConfig config;
    for (const auto& l : d.links) {
      if (!children.count(l.name) && config.base_link.empty()) config.base_link = l.name;
      if (!parents.count(l.name) && children.count(l.name) && config.legs.size() < 8)
        config.legs.push_back({"leg" + std::to_string(config.legs.size()), l.name, 0.02, {}});
    }
    const proprio::RobotModel model = proprio::RobotModel::build(d, config, "fuzz.urdf");
    proprio::fuzz::check(model.numLegs() == static_cast<int>(config.legs.size()), "one model leg per config leg");
  });
  return 0;
}
