#include "proprio/legged/leg_odometry.hpp"

namespace proprio::legged {

Vec3 legBaseVelocity(const Leg& leg, const LegVectorRef& q_leg, const LegVectorRef& qd_leg, const Vec3& omega_b,
                     LegWorkspace& ws, LegVelocityJacobians* jacobians, Vec3* p_b_foot_out) {
  LegJacobian J;
  const Vec3 p_b_foot = legForwardKinematics(leg, q_leg, ws, &J);
  const Vec3 v_b = legBaseVelocity(J, p_b_foot, qd_leg, omega_b);
  if (p_b_foot_out != nullptr) *p_b_foot_out = p_b_foot;
  if (jacobians != nullptr) {
    const int n = leg.dof;
    jacobians->d_qd = -J;
    jacobians->d_omega = skew(p_b_foot);
    jacobians->d_q.resize(3, n);
    // Rotating joint j turns everything distal to it about a_j through p_j: the derivative of
    // column i of J is a_i x J_j for i <= j and a_j x J_i for i > j (Jacobi identity), and
    // d p_b_foot / d q_j = J_j.
    for (int j = 0; j < n; ++j) {
      const Vec3& a_j = ws.axis_b_i[static_cast<std::size_t>(j)];
      Vec3 d = omega_b.cross(J.col(j));
      for (int i = 0; i < n; ++i) {
        const Vec3& a_i = ws.axis_b_i[static_cast<std::size_t>(i)];
        d += qd_leg[i] * (i <= j ? a_i.cross(J.col(j)) : a_j.cross(J.col(i)));
      }
      jacobians->d_q.col(j) = -d;
    }
  }
  return v_b;
}

LegOdometry::LegOdometry(const RobotModel& model) : model_(&model), own_kin_(model) {
  v_leg_.assign(static_cast<std::size_t>(model.numLegs()), Vec3::Zero());
  p_foot_.assign(static_cast<std::size_t>(model.numLegs()), Vec3::Zero());
}

bool LegOdometry::update(const LegVectorRef& q, const LegVectorRef& qd, const Vec3& omega_b, const bool* stance,
                         LegKinematicsCache* kin) {
  if (kin == nullptr) {
    own_kin_.update(q);
    kin = &own_kin_;
  }
  kin->updateBaseVelocities(qd, omega_b);
  Vec3 sum = Vec3::Zero();
  int n = 0;
  for (int i = 0; i < model_->numLegs(); ++i) {
    const auto k = static_cast<std::size_t>(i);
    p_foot_[k] = kin->footPosition(i);
    v_leg_[k] = kin->baseVelocity(i);
    if (stance[k]) {
      sum += v_leg_[k];
      ++n;
    }
  }
  n_stance_ = n;
  v_b_ = n > 0 ? Vec3(sum * (1.0 / static_cast<double>(n))) : Vec3::Zero();
  return n > 0;
}

}  // namespace proprio::legged
