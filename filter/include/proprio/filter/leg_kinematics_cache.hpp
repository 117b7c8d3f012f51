// Foot positions p_b_foot(q) [m] and foot Jacobians J_b_foot(q) (3 x dof, base frame) of every leg
// at one sample, computed once with core's legForwardKinematics and shared by the GRF (eq. 3) and
// the leg odometry (eq. 8), which both need them. Each leg keeps its own LegWorkspace, so the
// joint rotations stay available to the bias torques h (legBiasTorquesFromKinematics, no second
// round of trigonometry). No heap allocation in update().
#pragma once

#include <vector>

#include "proprio/core/leg_kinematics.hpp"
#include "proprio/core/robot_model.hpp"

namespace proprio::filter {

class LegKinematicsCache {
 public:
  explicit LegKinematicsCache(const RobotModel& model)
      : model_(&model),
        p_(static_cast<std::size_t>(model.numLegs()), Vec3::Zero()),
        J_(static_cast<std::size_t>(model.numLegs())),
        ws_(static_cast<std::size_t>(model.numLegs())) {}

  /// q in the model's joint order.
  void update(const LegVectorRef& q) {
    for (int i = 0; i < model_->numLegs(); ++i) {
      const Leg& leg = model_->leg(i);
      const auto k = static_cast<std::size_t>(i);
      p_[k] = legForwardKinematics(leg, q.segment(leg.first_joint, leg.dof), ws_[k], &J_[k]);
    }
  }
  const Vec3& footPosition(int leg) const { return p_[static_cast<std::size_t>(leg)]; }
  const LegJacobian& jacobian(int leg) const { return J_[static_cast<std::size_t>(leg)]; }
  /// The leg's forward-kinematics workspace of the last update() (R_prev_i, R_b_i, p_b_i, axis_b_i).
  const LegWorkspace& workspace(int leg) const { return ws_[static_cast<std::size_t>(leg)]; }

 private:
  const RobotModel* model_;
  std::vector<Vec3> p_;
  std::vector<LegJacobian> J_;
  std::vector<LegWorkspace> ws_;
};

}  // namespace proprio::filter
