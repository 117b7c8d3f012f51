#include "proprio/core/leg_kinematics.hpp"

#include <Eigen/QR>
#include <cassert>
#include <cmath>
#include <stdexcept>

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

void legInverseDynamicsFromKinematics(const Leg& leg, const LegWorkspace& fk, const LegVectorRef& qd_leg,
                                      const LegVectorRef& qdd_leg, const BaseMotion& base,
                                      Eigen::Ref<Eigen::VectorXd> h_out) {
  assert(qd_leg.size() == leg.dof && qdd_leg.size() == leg.dof && h_out.size() == leg.dof);
  std::array<Vec3, kMaxLegDof> omega, domega, acc, force, moment;
  rneaPasses(leg, fk.R_prev_i.data(), fk.R_b_i[static_cast<std::size_t>(leg.dof - 1)], qd_leg, &qdd_leg, base,
             omega.data(), domega.data(), acc.data(), force.data(), moment.data(), h_out, nullptr, nullptr);
}

namespace {

using V = Lane2Vec3;
using M = Lane2Mat3;

// The lane operations of the three-joint pair path (below), always inlined (the recursions are a
// few hundred of them on registers).

[[gnu::always_inline]] inline V operator+(const V& a, const V& b) {
  V r;
  for (int i = 0; i < 3; ++i) r[i] = a[i] + b[i];
  return r;
}
[[gnu::always_inline]] inline V operator-(const V& a, const V& b) {
  V r;
  for (int i = 0; i < 3; ++i) r[i] = a[i] - b[i];
  return r;
}
[[gnu::always_inline]] inline V operator*(const Lane2& s, const V& a) {
  V r;
  for (int i = 0; i < 3; ++i) r[i] = s * a[i];
  return r;
}
[[gnu::always_inline]] inline V operator-(const V& a) {
  V r;
  for (int i = 0; i < 3; ++i) r[i] = -a[i];
  return r;
}
[[gnu::always_inline]] inline V operator/(const V& a, const Lane2& s) {
  V r;
  for (int i = 0; i < 3; ++i) r[i] = a[i] / s;
  return r;
}
[[gnu::always_inline]] inline V cross(const V& a, const V& b) {
  V r;
  r[0] = a[1] * b[2] - a[2] * b[1];
  r[1] = a[2] * b[0] - a[0] * b[2];
  r[2] = a[0] * b[1] - a[1] * b[0];
  return r;
}
[[gnu::always_inline]] inline Lane2 dot(const V& a, const V& b) { return a[0] * b[0] + a[1] * b[1] + a[2] * b[2]; }
// A v
[[gnu::always_inline]] inline V mul(const M& A, const V& v) {
  V r;
  for (int i = 0; i < 3; ++i) r[i] = A(i, 0) * v[0] + A(i, 1) * v[1] + A(i, 2) * v[2];
  return r;
}
// A^T v
[[gnu::always_inline]] inline V mulT(const M& A, const V& v) {
  V r;
  for (int i = 0; i < 3; ++i) r[i] = A(0, i) * v[0] + A(1, i) * v[1] + A(2, i) * v[2];
  return r;
}
// A B
[[gnu::always_inline]] inline M mul(const M& A, const M& B) {
  M r;
  for (int c = 0; c < 3; ++c)
    for (int i = 0; i < 3; ++i) r(i, c) = A(i, 0) * B(0, c) + A(i, 1) * B(1, c) + A(i, 2) * B(2, c);
  return r;
}
[[gnu::always_inline]] inline V broadcast(const Vec3& a) { return V(a, a); }

const Leg& checkThreeJoints(const Leg& leg) {
  if (leg.dof != 3 || leg.links.size() != 3)
    throw std::invalid_argument("Leg3PairConstants: leg " + leg.name + " does not have three joints");
  return leg;
}

}  // namespace

namespace {

Vec3 cross(const Vec3& a, const Vec3& b) { return a.cross(b); }
double dot(const Vec3& a, const Vec3& b) { return a.dot(b); }

// The closed form of grfFromTorques for a 3 x 3 J with columns c0, c1, c2 and rhs = -(tau - h),
// for one leg (Vec3, double) or for the two legs of a pair in lanes (Lane2Vec3, Lane2; defined
// with the pair path below): F = J^-T rhs. The columns of J^-T are (c1 x c2, c2 x c0, c0 x c1) /
// det J (so that c_i . F = rhs_i). `ok` (per lane) tells whether J is well conditioned: Hadamard
// ratio |det J| / (|c0| |c1| |c2|) >= kGrfMinHadamardRatio, which bounds the condition number of
// J with its columns normalised by 3 sqrt(3) / ratio; F is meaningless where it is not.
template <class V, class Ok>
V grfClosedForm(const V& c0, const V& c1, const V& c2, const V& rhs, Ok& ok) {
  // double, or Lane2: not `auto`, which for Lane2 (an Eigen array) keeps the product below as an
  // expression of temporaries that are gone when it is read (ASan: stack-use-after-scope).
  using S = decltype(dot(c0, c0));
  const V c12 = cross(c1, c2);
  const S det = dot(c0, c12);
  const S norms2 = dot(c0, c0) * dot(c1, c1) * dot(c2, c2);
  ok = det * det >= kGrfMinHadamardRatio * kGrfMinHadamardRatio * norms2 && norms2 > 0.0;
  return (rhs[0] * c12 + rhs[1] * cross(c2, c0) + rhs[2] * cross(c0, c1)) / det;
}

}  // namespace

Vec3 grfFromTorques3(const Mat3& J_b_foot, const Vec3& tau_leg, const Vec3& h_leg) {
  const Vec3 rhs = -(tau_leg - h_leg);
  bool ok = false;
  const Vec3 F = grfClosedForm<Vec3>(J_b_foot.col(0), J_b_foot.col(1), J_b_foot.col(2), rhs, ok);
  if (ok) return F;
  // A rank-revealing solve, not LU: at a singular pose (e.g. HyQ's straight leg at q = 0, where
  // J has an exact zero row) LU divided by a zero pivot and returned inf/NaN; the complete
  // orthogonal decomposition returns the minimum-norm force there and the exact inverse
  // otherwise.
  const Mat3 Jt = J_b_foot.transpose();
  return Eigen::CompleteOrthogonalDecomposition<Mat3>(Jt).solve(rhs);
}

Vec3 grfFromTorques(const LegJacobian& J_b_foot, const LegVectorRef& tau_leg, const LegVectorRef& h_leg) {
  if (J_b_foot.cols() == 3) return grfFromTorques3(Mat3(J_b_foot), Vec3(tau_leg), Vec3(h_leg));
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

// ----------------------------------------------------------------------------------------------
// Three-joint fast path, two legs per call.
// ----------------------------------------------------------------------------------------------


Lane2Mat3::Lane2Mat3(const Mat3& a, const Mat3& b) {
  for (int c = 0; c < 3; ++c)
    for (int r = 0; r < 3; ++r) (*this)(r, c) = Lane2(a(r, c), b(r, c));
}

Mat3 Lane2Mat3::lane(int k) const {
  Mat3 A;
  for (int c = 0; c < 3; ++c)
    for (int r = 0; r < 3; ++r) A(r, c) = (*this)(r, c)[k];
  return A;
}

Mat3 Leg3PairKinematics::jacobian(int lane) const {
  Mat3 J;
  for (int i = 0; i < 3; ++i) J.col(i) = J_b_foot[static_cast<std::size_t>(i)].lane(lane);
  return J;
}

Leg3PairConstants::Leg3PairConstants(const Leg& a, const Leg& b) {
  const Leg* legs[2] = {&checkThreeJoints(a), &checkThreeJoints(b)};
  for (std::size_t i = 0; i < 3; ++i) {
    Mat3 E2[2], C2[2], S2[2], IO2[2];
    Vec3 t2[2], a2[2], La2[2], mc2[2];
    double m2[2];
    for (int k = 0; k < 2; ++k) {
      const LegLink& link = legs[k]->links[i];
      const Mat3 L = link.T_prev_joint.linear();
      const Vec3& ax = link.axis;
      const Mat3 aaT = ax * ax.transpose();
      E2[k] = L * aaT;
      C2[k] = L * (Mat3::Identity() - aaT);
      S2[k] = L * skew(ax);
      t2[k] = link.T_prev_joint.translation();
      a2[k] = ax;
      La2[k] = L * ax;
      const BodyInertia& I = link.inertia;
      m2[k] = I.mass;
      mc2[k] = I.mass * I.com;
      IO2[k] = I.inertia_com + I.mass * (I.com.squaredNorm() * Mat3::Identity() - I.com * I.com.transpose());
    }
    E[i] = M(E2[0], E2[1]);
    C[i] = M(C2[0], C2[1]);
    S[i] = M(S2[0], S2[1]);
    t[i] = V(t2[0], t2[1]);
    axis[i] = V(a2[0], a2[1]);
    L_axis[i] = V(La2[0], La2[1]);
    mass[i] = Lane2(m2[0], m2[1]);
    mc[i] = V(mc2[0], mc2[1]);
    I_O[i] = M(IO2[0], IO2[1]);
  }
  t_foot = V(a.T_last_foot.translation(), b.T_last_foot.translation());
}

void leg3PairForwardKinematics(const Leg3PairConstants& legs, const Vec3& q_a, const Vec3& q_b,
                               Leg3PairKinematics& fk) {
  for (std::size_t i = 0; i < 3; ++i) {
    const auto j = static_cast<Eigen::Index>(i);
    const Lane2 c(std::cos(q_a[j]), std::cos(q_b[j]));
    const Lane2 s(std::sin(q_a[j]), std::sin(q_b[j]));
    for (std::size_t e = 0; e < 9; ++e) fk.R_prev[i].m[e] = legs.E[i].m[e] + c * legs.C[i].m[e] + s * legs.S[i].m[e];
  }
  const M& R_b_0 = fk.R_prev[0];
  const M R_b_1 = mul(R_b_0, fk.R_prev[1]);
  fk.p_b[0] = legs.t[0];
  fk.p_b[1] = fk.p_b[0] + mul(R_b_0, legs.t[1]);
  fk.p_b[2] = fk.p_b[1] + mul(R_b_1, legs.t[2]);
  // R_b_2 t_foot = R_b_1 (R_prev_2 t_foot): R_b_2 itself is not needed.
  fk.p_b_foot = fk.p_b[2] + mul(R_b_1, mul(fk.R_prev[2], legs.t_foot));
  // axis_b_i = R_b_i a_i = R_b_{i-1} (L_i a_i), as Rot(a_i, q) a_i = a_i.
  fk.axis_b[0] = legs.L_axis[0];
  fk.axis_b[1] = mul(R_b_0, legs.L_axis[1]);
  fk.axis_b[2] = mul(R_b_1, legs.L_axis[2]);
  for (std::size_t i = 0; i < 3; ++i) fk.J_b_foot[i] = cross(fk.axis_b[i], fk.p_b_foot - fk.p_b[i]);
}

namespace {

// The pair recursion of leg3PairBiasTorques (kFull = false: qdd = 0, base {omega_b, 0, -g_b}, in
// the operation order that the paper's filter has always used) and of leg3PairInverseDynamics
// (kFull = true: joint accelerations and the base's angular and proper acceleration).
template <bool kFull>
void leg3PairRnea(const Leg3PairConstants& legs, const Leg3PairKinematics& fk, const Vec3& qd_a, const Vec3& qd_b,
                  const Vec3* qdd_a, const Vec3* qdd_b, const Vec3& omega_b, const Vec3& domega_b,
                  const Vec3& f_b, Vec3& h_a, Vec3& h_b) {
  std::array<V, 3> f, n;
  V w, dw, acc;
  {
    const M& R = fk.R_prev[0];
    const V W = broadcast(omega_b);
    const V w_p = mulT(R, W);
    const V w_rel = Lane2(qd_a[0], qd_b[0]) * legs.axis[0];
    w = w_p + w_rel;
    if constexpr (kFull) {
      const V dW = broadcast(domega_b);
      dw = mulT(R, dW) + cross(w_p, w_rel) + Lane2((*qdd_a)[0], (*qdd_b)[0]) * legs.axis[0];
      acc = mulT(R, broadcast(f_b) + cross(dW, legs.t[0]) + cross(W, cross(W, legs.t[0])));
    } else {
      // The base has omega_b, no angular acceleration and proper acceleration f_b = -g_b.
      dw = cross(w_p, w_rel);
      acc = mulT(R, cross(W, cross(W, legs.t[0])) + broadcast(f_b));
    }
  }
  for (std::size_t i = 0;; ++i) {
    f[i] = legs.mass[i] * acc + cross(dw, legs.mc[i]) + cross(w, cross(w, legs.mc[i]));
    n[i] = mul(legs.I_O[i], dw) + cross(w, mul(legs.I_O[i], w)) + cross(legs.mc[i], acc);
    if (i == 2) break;
    const M& R = fk.R_prev[i + 1];
    const V& t = legs.t[i + 1];
    const auto j = static_cast<Eigen::Index>(i + 1);
    const V w_p = mulT(R, w);
    const V w_rel = Lane2(qd_a[j], qd_b[j]) * legs.axis[i + 1];
    acc = mulT(R, acc + cross(dw, t) + cross(w, cross(w, t)));
    if constexpr (kFull)
      dw = mulT(R, dw) + cross(w_p, w_rel) + Lane2((*qdd_a)[j], (*qdd_b)[j]) * legs.axis[i + 1];
    else
      dw = mulT(R, dw) + cross(w_p, w_rel);
    w = w_p + w_rel;
  }
  V F = f[2];
  V N = n[2];
  Lane2 h[3];
  h[2] = dot(legs.axis[2], N);
  for (int i = 1; i >= 0; --i) {
    const auto k = static_cast<std::size_t>(i);
    const M& R = fk.R_prev[k + 1];
    const V RF = mul(R, F);
    N = n[k] + mul(R, N) + cross(legs.t[k + 1], RF);
    F = f[k] + RF;
    h[k] = dot(legs.axis[k], N);
  }
  h_a = Vec3(h[0][0], h[1][0], h[2][0]);
  h_b = Vec3(h[0][1], h[1][1], h[2][1]);
}

}  // namespace

void leg3PairBiasTorques(const Leg3PairConstants& legs, const Leg3PairKinematics& fk, const Vec3& qd_a,
                         const Vec3& qd_b, const Vec3& omega_b, const Vec3& g_b, Vec3& h_a, Vec3& h_b) {
  leg3PairRnea<false>(legs, fk, qd_a, qd_b, nullptr, nullptr, omega_b, Vec3::Zero(), -g_b, h_a, h_b);
}

void leg3PairInverseDynamics(const Leg3PairConstants& legs, const Leg3PairKinematics& fk, const Vec3& qd_a,
                             const Vec3& qd_b, const Vec3& qdd_a, const Vec3& qdd_b, const BaseMotion& base,
                             Vec3& h_a, Vec3& h_b) {
  leg3PairRnea<true>(legs, fk, qd_a, qd_b, &qdd_a, &qdd_b, base.omega_b, base.domega_b, base.f_b, h_a, h_b);
}

void leg3PairFootVelocities(const Leg3PairKinematics& fk, const Vec3& qd_a, const Vec3& qd_b, Vec3& v_a, Vec3& v_b) {
  const V v = Lane2(qd_a[0], qd_b[0]) * fk.J_b_foot[0] + Lane2(qd_a[1], qd_b[1]) * fk.J_b_foot[1] +
              Lane2(qd_a[2], qd_b[2]) * fk.J_b_foot[2];
  v_a = v.lane(0);
  v_b = v.lane(1);
}

void leg3PairGroundReactionForces(const Leg3PairKinematics& fk, const Vec3& tau_a, const Vec3& tau_b, const Vec3& h_a,
                                  const Vec3& h_b, Vec3& F_a, Vec3& F_b) {
  const V rhs = -(V(tau_a, tau_b) - V(h_a, h_b));
  Eigen::Array<bool, 2, 1> ok;
  const V F = grfClosedForm<V>(fk.J_b_foot[0], fk.J_b_foot[1], fk.J_b_foot[2], rhs, ok);
  F_a = ok[0] ? F.lane(0) : grfFromTorques3(fk.jacobian(0), tau_a, h_a);
  F_b = ok[1] ? F.lane(1) : grfFromTorques3(fk.jacobian(1), tau_b, h_b);
}

}  // namespace proprio
