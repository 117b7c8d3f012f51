#include "proprio/factors/robust.hpp"

#include "proprio/core/error.hpp"

namespace proprio::factors {

RobustLoss parseRobustLoss(const std::string& name) {
  if (name == "none") return RobustLoss::kNone;
  if (name == "huber") return RobustLoss::kHuber;
  if (name == "cauchy") return RobustLoss::kCauchy;
  throw InputError(ErrorKind::kBadOption, "<options>", 0, 0,
                   "robust loss must be one of none, huber, cauchy; got '" + name + "'");
}

std::string robustLossName(RobustLoss loss) {
  switch (loss) {
    case RobustLoss::kNone: return "none";
    case RobustLoss::kHuber: return "huber";
    case RobustLoss::kCauchy: return "cauchy";
  }
  return "none";
}

std::unique_ptr<ceres::LossFunction> makeLoss(RobustLoss kind, double scale) {
  switch (kind) {
    case RobustLoss::kNone: return nullptr;
    case RobustLoss::kHuber: return std::make_unique<ceres::HuberLoss>(scale);
    case RobustLoss::kCauchy: return std::make_unique<ceres::CauchyLoss>(scale);
  }
  return nullptr;
}

}  // namespace proprio::factors
