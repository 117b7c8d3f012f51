#include "proprio/core/leg_kinematics.hpp"

#include <Eigen/QR>
#include <cassert>

namespace proprio {

namespace {

// Orientation of link i in its parent frame for joint angle q: R_prev_joint * Rot(axis, q).
Mat3 jointRotation(const LegLink& link, double q) {
  return link.T_prev_joint.linear() * Eigen::AngleAxisd(q, link.axis).toRotationMatrix();
}

}  // namespace

Vec3 legForwardKinematics(const Leg& leg, const LegVectorRef& q_leg, LegWorkspace& ws, LegJacobian* J_b_foot) {
  assert(q_leg.size() == leg.dof);
  Mat3 R = Mat3::Identity();
  Vec3 p = Vec3::Zero();
  for (int i = 0; i < leg.dof; ++i) {
    const LegLink& link = leg.links[static_cast<std::size_t>(i)];
    const auto k = static_cast<std::size_t>(i);
    p = p + R * link.T_prev_joint.translation();
    ws.R_prev_i[k] = jointRotation(link, q_leg[i]);
    R = R * ws.R_prev_i[k];
    ws.R_b_i[k] = R;
    ws.p_b_i[k] = p;
    ws.axis_b_i[k] = R * link.axis;
  }
  const Vec3 p_b_foot = p + R * leg.T_last_foot.translation();
  if (J_b_foot != nullptr) {
    J_b_foot->resize(3, leg.dof);
    for (int i = 0; i < leg.dof; ++i) {
      const auto k = static_cast<std::size_t>(i);
      J_b_foot->col(i) = ws.axis_b_i[k].cross(p_b_foot - ws.p_b_i[k]);
    }
  }
  return p_b_foot;
}

Vec3 footPosition(const Leg& leg, const LegVectorRef& q_leg) {
  LegWorkspace ws;
  return legForwardKinematics(leg, q_leg, ws);
}

LegJacobian footJacobian(const Leg& leg, const LegVectorRef& q_leg) {
  LegWorkspace ws;
  LegJacobian J;
  legForwardKinematics(leg, q_leg, ws, &J);
  return J;
}

Vec3 footVelocity(const Leg& leg, const LegVectorRef& q_leg, const LegVectorRef& qd_leg) {
  return footJacobian(leg, q_leg) * qd_leg;
}

namespace {

// The recursive Newton-Euler passes of legInverseDynamics for given joint rotations R_prev[i]
// (link i in link i-1) and last-link orientation R_b_last (link n-1 in the base). qdd == nullptr
// means qdd = 0. omega .. moment receive the per-link quantities of LegWorkspace.
void rneaPasses(const Leg& leg, const Mat3* R_prev, const Mat3& R_b_last, const LegVectorRef& qd_leg,
                const LegVectorRef* qdd_leg, const BaseMotion& base, Vec3* omega, Vec3* domega, Vec3* acc,
                Vec3* force, Vec3* moment, Eigen::Ref<Eigen::VectorXd> tau_out, const Vec3* F_b_foot,
                Wrench* on_base) {
  const int n = leg.dof;

  // Forward pass: velocities and accelerations of each link, in its own frame.
  Vec3 omega_p = base.omega_b;
  Vec3 domega_p = base.domega_b;
  Vec3 acc_p = base.f_b;
  for (int i = 0; i < n; ++i) {
    const auto k = static_cast<std::size_t>(i);
    const LegLink& link = leg.links[k];
    const Mat3& R = R_prev[k];                        // R_{i-1, i}
    const Vec3& p = link.T_prev_joint.translation();  // origin of i in i-1
    const Vec3 omega_rel = link.axis * qd_leg[i];
    const Vec3 omega_p_in_i = R.transpose() * omega_p;
    omega[k] = omega_p_in_i + omega_rel;
    const Vec3 axis_qdd = qdd_leg != nullptr ? Vec3(link.axis * (*qdd_leg)[i]) : Vec3::Zero();
    domega[k] = R.transpose() * domega_p + axis_qdd + omega_p_in_i.cross(omega_rel);
    acc[k] = R.transpose() * (acc_p + domega_p.cross(p) + omega_p.cross(omega_p.cross(p)));
    const BodyInertia& I = link.inertia;
    const Vec3& w = omega[k];
    const Vec3& dw = domega[k];
    const Vec3 acc_com = acc[k] + dw.cross(I.com) + w.cross(w.cross(I.com));
    force[k] = I.mass * acc_com;
    moment[k] = I.inertia_com * dw + w.cross(I.inertia_com * w);
    omega_p = omega[k];
    domega_p = domega[k];
    acc_p = acc[k];
  }

  // Backward pass: f, m = force and moment (about the link origin) that link i-1 exerts on link i.
  Vec3 f_child = Vec3::Zero();  // force that link i exerts on its child (or on the ground), in i
  Vec3 m_child = Vec3::Zero();  // moment about the child's origin (the foot centre for the tip)
  Vec3 p_child = leg.T_last_foot.translation();
  Mat3 R_child = Mat3::Identity();
  if (F_b_foot != nullptr) {
    // The foot pushes on the ground with -F; expressed in the last link frame.
    f_child = -(R_b_last.transpose() * (*F_b_foot));
  }
  for (int i = n - 1; i >= 0; --i) {
    const auto k = static_cast<std::size_t>(i);
    const LegLink& link = leg.links[k];
    const Vec3 f_c = R_child * f_child;
    const Vec3 f = force[k] + f_c;
    const Vec3 m = moment[k] + R_child * m_child + link.inertia.com.cross(force[k]) + p_child.cross(f_c);
    tau_out[i] = link.axis.dot(m);
    f_child = f;
    m_child = m;
    p_child = link.T_prev_joint.translation();
    R_child = R_prev[k];
  }
  if (on_base != nullptr) {
    // Base exerts (R f, p x R f + R m) on the first link; the leg exerts the opposite.
    const Vec3 f_b = R_child * f_child;
    on_base->force = -f_b;
    on_base->moment = -(R_child * m_child + p_child.cross(f_b));
  }
}

}  // namespace

void legInverseDynamics(const Leg& leg, const LegVectorRef& q_leg, const LegVectorRef& qd_leg,
                        const LegVectorRef& qdd_leg, const BaseMotion& base, LegWorkspace& ws,
                        Eigen::Ref<Eigen::VectorXd> tau_out, const Vec3* F_b_foot, Wrench* on_base) {
  assert(q_leg.size() == leg.dof && qd_leg.size() == leg.dof && qdd_leg.size() == leg.dof);
  assert(tau_out.size() == leg.dof);
  assert(leg.dof >= 1);
  Mat3 R_b = Mat3::Identity();
  for (int i = 0; i < leg.dof; ++i) {
    const auto k = static_cast<std::size_t>(i);
    ws.R_prev_i[k] = jointRotation(leg.links[k], q_leg[i]);
    R_b = R_b * ws.R_prev_i[k];
    ws.R_b_i[k] = R_b;
  }
  rneaPasses(leg, ws.R_prev_i.data(), ws.R_b_i[static_cast<std::size_t>(leg.dof - 1)], qd_leg, &qdd_leg, base,
             ws.omega_i.data(), ws.domega_i.data(), ws.acc_i.data(), ws.force_i.data(), ws.moment_i.data(), tau_out,
             F_b_foot, on_base);
}

void legBiasTorques(const Leg& leg, const LegVectorRef& q_leg, const LegVectorRef& qd_leg,
                    const Vec3& omega_b, const Vec3& g_b, LegWorkspace& ws, Eigen::Ref<Eigen::VectorXd> h_out) {
  BaseMotion base;
  base.omega_b = omega_b;
  base.domega_b.setZero();
  base.f_b = -g_b;
  const LegVector zero = LegVector::Zero(leg.dof);
  legInverseDynamics(leg, q_leg, qd_leg, zero, base, ws, h_out);
}

void legBiasTorquesFromKinematics(const Leg& leg, const LegWorkspace& fk, const LegVectorRef& qd_leg,
                                  const Vec3& omega_b, const Vec3& g_b, Eigen::Ref<Eigen::VectorXd> h_out) {
  assert(qd_leg.size() == leg.dof && h_out.size() == leg.dof);
  BaseMotion base;
  base.omega_b = omega_b;
  base.domega_b.setZero();
  base.f_b = -g_b;
  std::array<Vec3, kMaxLegDof> omega, domega, acc, force, moment;
  rneaPasses(leg, fk.R_prev_i.data(), fk.R_b_i[static_cast<std::size_t>(leg.dof - 1)], qd_leg, nullptr, base,
             omega.data(), domega.data(), acc.data(), force.data(), moment.data(), h_out, nullptr, nullptr);
}

Vec3 grfFromTorques(const LegJacobian& J_b_foot, const LegVectorRef& tau_leg, const LegVectorRef& h_leg) {
  if (J_b_foot.cols() == 3) {
    const Vec3 rhs = -(tau_leg - h_leg);
    const Vec3 c0 = J_b_foot.col(0);
    const Vec3 c1 = J_b_foot.col(1);
    const Vec3 c2 = J_b_foot.col(2);
    // Well-conditioned square J: F = J^-T rhs in closed form. The columns of J^-T are
    // (c1 x c2, c2 x c0, c0 x c1) / det J (so that c_i . F = rhs_i). "Well conditioned" is the
    // Hadamard ratio |det J| / (|c0| |c1| |c2|) >= kGrfMinHadamardRatio, which bounds the
    // condition number of J with its columns normalised by 3 sqrt(3) / ratio.
    const Vec3 c12 = c1.cross(c2);
    const double det = c0.dot(c12);
    const double norms2 = c0.squaredNorm() * c1.squaredNorm() * c2.squaredNorm();
    if (det * det >= kGrfMinHadamardRatio * kGrfMinHadamardRatio * norms2 && norms2 > 0.0) {
      return (rhs[0] * c12 + rhs[1] * c2.cross(c0) + rhs[2] * c0.cross(c1)) / det;
    }
    // A rank-revealing solve, not LU: at a singular pose (e.g. HyQ's straight leg at q = 0, where
    // J has an exact zero row) LU divided by a zero pivot and returned inf/NaN; the complete
    // orthogonal decomposition returns the minimum-norm force there and the exact inverse
    // otherwise.
    return grfFromTorquesCod(J_b_foot, tau_leg, h_leg);
  }
  return grfFromTorquesCod(J_b_foot, tau_leg, h_leg);
}

Vec3 grfFromTorquesCod(const LegJacobian& J_b_foot, const LegVectorRef& tau_leg, const LegVectorRef& h_leg) {
  const LegVector rhs = -(tau_leg - h_leg);
  if (J_b_foot.cols() == 3) {
    const Mat3 Jt = J_b_foot.transpose();
    return Eigen::CompleteOrthogonalDecomposition<Mat3>(Jt).solve(Vec3(rhs));
  }
  using JtType = Eigen::Matrix<double, Eigen::Dynamic, 3, 0, kMaxLegDof, 3>;
  const JtType Jt = J_b_foot.transpose();
  Eigen::CompleteOrthogonalDecomposition<JtType> cod(Jt);
  return cod.solve(rhs);
}

}  // namespace proprio
