#include "proprio/legged/gap.hpp"

#include <cmath>
#include <string>

#include "proprio/core/error.hpp"

namespace proprio::legged {

void GapOptions::validate() const {
  const auto require = [](bool ok, const std::string& what) {
    if (!ok) throw InputError(ErrorKind::kBadOption, "gap", 0, 0, what);
  };
  require(std::isfinite(max_dt_s) && max_dt_s > 0.0, "max_dt_s must be > 0 [s]");
  require(std::isfinite(velocity_walk) && velocity_walk > 0.0, "velocity_walk must be > 0 [m/s/sqrt(s)]");
  require(std::isfinite(attitude_walk) && attitude_walk > 0.0, "attitude_walk must be > 0 [rad/sqrt(s)]");
}

}  // namespace proprio::legged
