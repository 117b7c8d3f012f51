#include "proprio/legged/leg_kinematics_cache.hpp"

#include "proprio/legged/leg_odometry.hpp"

namespace proprio::legged {

LegKinematicsCache::LegKinematicsCache(const RobotModel& model)
    : model_(&model),
      slots_(static_cast<std::size_t>(model.numLegs())),
      J_(static_cast<std::size_t>(model.numLegs())),
      ws_(static_cast<std::size_t>(model.numLegs())) {
  // Three-joint legs in pairs, in model order; an odd one out is paired with itself.
  std::vector<int> three;
  for (int i = 0; i < model.numLegs(); ++i) {
    const Leg& leg = model.leg(i);
    Slot& s = slots_[static_cast<std::size_t>(i)];
    s.first_joint = leg.first_joint;
    s.dof = leg.dof;
    s.fast = leg.dof == 3;
    s.h = LegVector::Zero(leg.dof);
    if (s.fast) three.push_back(i);
  }
  for (std::size_t k = 0; k < three.size(); k += 2) {
    const int a = three[k];
    const int b = k + 1 < three.size() ? three[k + 1] : a;
    pairs_.push_back(Pair{a, b, Leg3PairConstants(model.leg(a), model.leg(b)), Leg3PairKinematics{}});
  }
}

void LegKinematicsCache::update(const LegVectorRef& q) {
  for (Pair& pr : pairs_) {
    Slot& a = slots_[static_cast<std::size_t>(pr.leg_a)];
    Slot& b = slots_[static_cast<std::size_t>(pr.leg_b)];
    leg3PairForwardKinematics(pr.constants, q.segment<3>(a.first_joint), q.segment<3>(b.first_joint), pr.fk);
    a.p = pr.fk.footPosition(0);
    b.p = pr.fk.footPosition(1);
  }
  for (std::size_t k = 0; k < slots_.size(); ++k) {
    Slot& s = slots_[k];
    if (s.fast) continue;
    s.p = legForwardKinematics(model_->legs()[k], q.segment(s.first_joint, s.dof), ws_[k], &J_[k]);
  }
}

Mat3 LegKinematicsCache::footRotation(int leg) const {
  const auto k = static_cast<std::size_t>(leg);
  const Leg& l = model_->leg(leg);
  const Slot& s = slots_[k];
  if (!s.fast) return ws_[k].R_b_i[static_cast<std::size_t>(s.dof - 1)] * l.T_last_foot.linear();
  for (const Pair& pr : pairs_) {
    if (pr.leg_a != leg && pr.leg_b != leg) continue;
    const int lane = pr.leg_a == leg ? 0 : 1;
    return pr.fk.R_prev[0].lane(lane) * pr.fk.R_prev[1].lane(lane) * pr.fk.R_prev[2].lane(lane) * l.T_last_foot.linear();
  }
  return Mat3::Identity();
}

template <class PairH, class LegH>
void LegKinematicsCache::updateForces(const LegVectorRef& tau, PairH&& pair_h, LegH&& leg_h) {
  for (const Pair& pr : pairs_) {
    Slot& a = slots_[static_cast<std::size_t>(pr.leg_a)];
    Slot& b = slots_[static_cast<std::size_t>(pr.leg_b)];
    Vec3 h_a, h_b;
    pair_h(pr, a, b, h_a, h_b);
    leg3PairGroundReactionForces(pr.fk, tau.segment<3>(a.first_joint), tau.segment<3>(b.first_joint), h_a, h_b, a.F,
                                 b.F);
    a.h = h_a;
    b.h = h_b;
  }
  for (std::size_t k = 0; k < slots_.size(); ++k) {
    Slot& s = slots_[k];
    if (s.fast) continue;
    leg_h(k, s);
    s.F = grfFromTorques(J_[k], tau.segment(s.first_joint, s.dof), s.h);
  }
}

void LegKinematicsCache::updateDynamics(const LegVectorRef& qd, const LegVectorRef& tau, const Vec3& omega_b,
                                        const Vec3& g_b) {
  updateForces(
      tau,
      [&](const Pair& pr, const Slot& a, const Slot& b, Vec3& h_a, Vec3& h_b) {
        leg3PairBiasTorques(pr.constants, pr.fk, qd.segment<3>(a.first_joint), qd.segment<3>(b.first_joint), omega_b,
                            g_b, h_a, h_b);
      },
      [&](std::size_t k, Slot& s) {
        legBiasTorquesFromKinematics(model_->legs()[k], ws_[k], qd.segment(s.first_joint, s.dof), omega_b, g_b, s.h);
      });
}

void LegKinematicsCache::updateDynamics(const LegVectorRef& qd, const LegVectorRef& qdd, const LegVectorRef& tau,
                                        const BaseMotion& base) {
  updateForces(
      tau,
      [&](const Pair& pr, const Slot& a, const Slot& b, Vec3& h_a, Vec3& h_b) {
        leg3PairInverseDynamics(pr.constants, pr.fk, qd.segment<3>(a.first_joint), qd.segment<3>(b.first_joint),
                                qdd.segment<3>(a.first_joint), qdd.segment<3>(b.first_joint), base, h_a, h_b);
      },
      [&](std::size_t k, Slot& s) {
        legInverseDynamicsFromKinematics(model_->legs()[k], ws_[k], qd.segment(s.first_joint, s.dof),
                                         qdd.segment(s.first_joint, s.dof), base, s.h);
      });
}

void LegKinematicsCache::updateBaseVelocities(const LegVectorRef& qd, const Vec3& omega_b) {
  for (const Pair& pr : pairs_) {
    Slot& a = slots_[static_cast<std::size_t>(pr.leg_a)];
    Slot& b = slots_[static_cast<std::size_t>(pr.leg_b)];
    Vec3 v_foot_a, v_foot_b;
    leg3PairFootVelocities(pr.fk, qd.segment<3>(a.first_joint), qd.segment<3>(b.first_joint), v_foot_a, v_foot_b);
    a.v = legBaseVelocityFromFoot(v_foot_a, a.p, omega_b);
    b.v = legBaseVelocityFromFoot(v_foot_b, b.p, omega_b);
  }
  for (std::size_t k = 0; k < slots_.size(); ++k) {
    Slot& s = slots_[k];
    if (s.fast) continue;
    s.v = legBaseVelocity(J_[k], s.p, qd.segment(s.first_joint, s.dof), omega_b);
  }
}

void LegKinematicsCache::updateBaseVelocities(const LegVectorRef& qd, const Vec3& omega_b, const Vec3& up_b) {
  updateBaseVelocities(qd, omega_b);
  for (const Pair& pr : pairs_) {
    for (int lane = 0; lane < (pr.leg_a == pr.leg_b ? 1 : 2); ++lane) {
      const int l = lane == 0 ? pr.leg_a : pr.leg_b;
      const double r = model_->leg(l).foot_radius;
      if (!(r > 0.0)) continue;
      Slot& s = slots_[static_cast<std::size_t>(l)];
      Vec3 omega_foot_b = omega_b;
      for (int i = 0; i < 3; ++i) omega_foot_b += qd[s.first_joint + i] * pr.fk.axis_b[static_cast<std::size_t>(i)].lane(lane);
      s.v += legRollingVelocity(omega_foot_b, up_b, r);
    }
  }
  for (std::size_t k = 0; k < slots_.size(); ++k) {
    Slot& s = slots_[k];
    const double r = model_->legs()[k].foot_radius;
    if (s.fast || !(r > 0.0)) continue;
    Vec3 omega_foot_b = omega_b;
    for (int i = 0; i < s.dof; ++i) omega_foot_b += qd[s.first_joint + i] * ws_[k].axis_b_i[static_cast<std::size_t>(i)];
    s.v += legRollingVelocity(omega_foot_b, up_b, r);
  }
}

}  // namespace proprio::legged
