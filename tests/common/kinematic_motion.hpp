// Kinematically generated motions for the estimator tests (legged, filter): a base moving on an analytic trajectory
// with chosen feet fixed in the world, joint angles from Newton inverse kinematics, joint rates by
// central differences of the IK solution (independent of the leg-odometry formula), and ideal IMU
// readings from core's idealImuReading.
#pragma once

#include <cmath>
#include <functional>
#include <stdexcept>

#include "proprio/core/imu.hpp"
#include "proprio/core/leg_kinematics.hpp"
#include "proprio/core/robot_loader.hpp"

namespace proprio::test {

/// Base pose and its derivatives at time t: R_w_b, p_w_b, v_w_b, a_w_b, omega_b, domega_b.
struct BasePose {
  Mat3 R = Mat3::Identity();
  Vec3 p = Vec3::Zero();
  Vec3 v = Vec3::Zero();
  Vec3 a = Vec3::Zero();
  Vec3 omega_b = Vec3::Zero();
  Vec3 domega_b = Vec3::Zero();
};

using Motion = std::function<BasePose(double)>;

/// Joint angles of a leg that put the foot at p_b_target (Newton on the 3 x dof Jacobian,
/// least squares for dof != 3), starting from q0.
inline LegVector legInverseKinematics(const Leg& leg, const Vec3& p_b_target, const LegVector& q0) {
  LegVector q = q0;
  LegWorkspace ws;
  for (int it = 0; it < 50; ++it) {
    LegJacobian J;
    const Vec3 e = p_b_target - legForwardKinematics(leg, q, ws, &J);
    if (e.norm() < 1e-14) return q;
    const Eigen::MatrixXd Jd = J;
    q += Jd.completeOrthogonalDecomposition().solve(Eigen::VectorXd(e));
  }
  const Vec3 e = p_b_target - legForwardKinematics(leg, q, ws);
  if (e.norm() > 1e-11) throw std::runtime_error("legInverseKinematics did not converge");
  return q;
}

/// Joint angles of the whole robot with every foot at its fixed world position p_w_feet[l] for
/// the base pose (R, p).
inline Eigen::VectorXd wholeBodyIk(const RobotModel& m, const std::vector<Vec3>& p_w_feet, const Mat3& R,
                                   const Vec3& p, const Eigen::VectorXd& q_guess) {
  Eigen::VectorXd q = q_guess;
  for (int l = 0; l < m.numLegs(); ++l) {
    const Leg& leg = m.leg(l);
    const Vec3 target = R.transpose() * (p_w_feet[static_cast<std::size_t>(l)] - p);
    q.segment(leg.first_joint, leg.dof) = legInverseKinematics(leg, target, q_guess.segment(leg.first_joint, leg.dof));
  }
  return q;
}

inline Eigen::VectorXd nominalStance(const RobotModel& m) {
  Eigen::VectorXd q(m.numJoints());
  for (const auto& leg : m.legs()) q.segment(leg.first_joint, leg.dof) = leg.q_nominal;
  return q;
}

/// q(t) and qd(t) (central difference, step h) for a motion with all feet fixed in the world.
struct JointSample {
  Eigen::VectorXd q, qd;
};
inline JointSample jointsAt(const RobotModel& m, const std::vector<Vec3>& p_w_feet, const Motion& motion, double t,
                            const Eigen::VectorXd& q_guess, double h = 1e-5) {
  const BasePose b0 = motion(t), bm = motion(t - h), bp = motion(t + h);
  JointSample s;
  s.q = wholeBodyIk(m, p_w_feet, b0.R, b0.p, q_guess);
  const Eigen::VectorXd qp = wholeBodyIk(m, p_w_feet, bp.R, bp.p, s.q);
  const Eigen::VectorXd qm = wholeBodyIk(m, p_w_feet, bm.R, bm.p, s.q);
  s.qd = (qp - qm) / (2.0 * h);
  return s;
}

/// A base motion from a body rate omega_b(t) integrated exactly enough (substeps), no translation.
/// Used by the attitude tests.
struct RotationHistory {
  std::vector<double> t;
  std::vector<Mat3> R;
  std::vector<Vec3> omega_b;
};
inline RotationHistory integrateRotation(const std::function<Vec3(double)>& omega_b, const Mat3& R0, double rate_hz,
                                         double duration, int substeps = 10) {
  RotationHistory h;
  const double dt = 1.0 / rate_hz;
  const auto n = static_cast<std::size_t>(std::llround(duration * rate_hz)) + 1;
  h.t.reserve(n);
  h.R.reserve(n);
  h.omega_b.reserve(n);
  Mat3 R = R0;
  for (std::size_t k = 0; k < n; ++k) {
    const double t = static_cast<double>(k) * dt;
    h.t.push_back(t);
    h.R.push_back(R);
    h.omega_b.push_back(omega_b(t));
    const double ds = dt / substeps;
    for (int s = 0; s < substeps; ++s) {
      // Midpoint rate over each substep: 2nd order, error ~ 1e-12 rad per step at 10 substeps.
      R = R * expSO3(omega_b(t + (s + 0.5) * ds) * ds);
    }
  }
  return h;
}

/// Roll and pitch error between two rotations: the angle between their "up" directions seen in
/// the base frame, |angle(R_a^T e_z, R_b^T e_z)| [rad] (independent of yaw).
inline double tiltError(const Mat3& R_a, const Mat3& R_b) {
  const Vec3 ua = R_a.transpose().col(2);
  const Vec3 ub = R_b.transpose().col(2);
  return std::atan2(ua.cross(ub).norm(), ua.dot(ub));
}

}  // namespace proprio::test
