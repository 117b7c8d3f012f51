#include "proprio/filter/leg_kinematics_cache.hpp"

#include "proprio/filter/leg_odometry.hpp"

namespace proprio::filter {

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
    a.J3 = pr.fk.jacobian(0);
    b.p = pr.fk.footPosition(1);
    b.J3 = pr.fk.jacobian(1);
  }
  for (std::size_t k = 0; k < slots_.size(); ++k) {
    Slot& s = slots_[k];
    if (s.fast) continue;
    s.p = legForwardKinematics(model_->legs()[k], q.segment(s.first_joint, s.dof), ws_[k], &J_[k]);
  }
}

void LegKinematicsCache::updateBiasTorques(const LegVectorRef& qd, const Vec3& omega_b, const Vec3& g_b) {
  for (const Pair& pr : pairs_) {
    Slot& a = slots_[static_cast<std::size_t>(pr.leg_a)];
    Slot& b = slots_[static_cast<std::size_t>(pr.leg_b)];
    Vec3 h_a, h_b;
    leg3PairBiasTorques(pr.constants, pr.fk, qd.segment<3>(a.first_joint), qd.segment<3>(b.first_joint), omega_b,
                        g_b, h_a, h_b);
    a.h = h_a;
    b.h = h_b;
  }
  for (std::size_t k = 0; k < slots_.size(); ++k) {
    Slot& s = slots_[k];
    if (s.fast) continue;
    legBiasTorquesFromKinematics(model_->legs()[k], ws_[k], qd.segment(s.first_joint, s.dof), omega_b, g_b, s.h);
  }
}

Vec3 LegKinematicsCache::groundReactionForce(int leg, const LegVectorRef& tau) const {
  const auto k = static_cast<std::size_t>(leg);
  const Slot& s = slots_[k];
  if (s.fast) return grfFromTorques3(s.J3, Vec3(tau.segment<3>(s.first_joint)), Vec3(s.h));
  return grfFromTorques(J_[k], tau.segment(s.first_joint, s.dof), s.h);
}

Vec3 LegKinematicsCache::baseVelocity(int leg, const LegVectorRef& qd, const Vec3& omega_b) const {
  const auto k = static_cast<std::size_t>(leg);
  const Slot& s = slots_[k];
  if (s.fast) return legBaseVelocity(s.J3, s.p, Vec3(qd.segment<3>(s.first_joint)), omega_b);
  return legBaseVelocity(J_[k], s.p, qd.segment(s.first_joint, s.dof), omega_b);
}

}  // namespace proprio::filter
