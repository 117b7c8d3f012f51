#include "proprio/sim/simulator.hpp"
#include "proprio/core/error.hpp"
namespace proprio::sim {
void MujocoOptions::validate() const {}
namespace detail {
SimResult simulateMujoco(const SimOptions&, const std::function<void(double)>&, std::shared_ptr<const RobotModel>) {
  throw InputError(ErrorKind::kBadOption, "<sim options>", 0, 0, "not yet");
}
}
}
