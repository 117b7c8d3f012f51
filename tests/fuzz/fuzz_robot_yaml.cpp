// libFuzzer harness: a robot config (robot.yaml, core/include/proprio/core/robot_loader.hpp),
// parsed by parseRobotConfig and, when it parses, built into a model against the shipped HyQ
// URDF (RobotModel::build: legs, foot frames, nominal stance, IMU frames). The input is the
// file's text; the URDF it names is not read.
#include "fuzz_common.hpp"
#include "proprio/core/robot_loader.hpp"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  static const proprio::fuzz::InputFile file("robot.yaml");
  static const proprio::RobotDescription hyq = proprio::parseUrdfFile(proprio::shippedRobotsDir() / "hyq" / "hyq.urdf");
  file.write(data, size);
  proprio::fuzz::acceptsOrRejects([&] {
    std::filesystem::path urdf;
    const proprio::RobotConfig config = proprio::parseRobotConfig(file.path(), &urdf);
    proprio::fuzz::check(!config.legs.empty(), "a parsed robot config has legs");
    const proprio::RobotModel model = proprio::RobotModel::build(hyq, config, "hyq.urdf");
    proprio::fuzz::check(model.numLegs() == static_cast<int>(config.legs.size()), "one model leg per config leg");
  });
  return 0;
}
