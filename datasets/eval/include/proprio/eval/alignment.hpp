// Aligning an estimated trajectory to ground truth (docs/evaluation.md, "Alignment").
//
// Every alignment here is a similarity transform S = (s, R, t) that maps the estimator's world
// frame w_est into the ground-truth world frame w:
//     p_w = s R p_w_est + t,   R_w_b = R R_w_est_b,   v_w = s R v_w_est.
// It is the least-squares fit over the positions given (equal weights):
//     argmin_{s,R,t} sum_k | p_gt_k - (s R p_est_k + t) |^2
// restricted to the group named by each function.
#pragma once

#include <vector>

#include "proprio/core/so3.hpp"

namespace proprio::eval {

struct Similarity {
  Mat3 R = Mat3::Identity();  ///< rotation w <- w_est
  Vec3 t = Vec3::Zero();      ///< [m]
  double s = 1.0;             ///< scale (1 for SE(3) and yaw + translation)

  Vec3 apply(const Vec3& p_w_est) const { return s * (R * p_w_est) + t; }
  /// Rotation of a world-frame attitude R_w_est_b into R_w_b.
  Mat3 applyToRotation(const Mat3& R_w_est_b) const { return R * R_w_est_b; }
  /// A world-frame vector (velocity, displacement): s R v.
  Vec3 applyToVector(const Vec3& v_w_est) const { return s * (R * v_w_est); }
  /// Yaw of R [rad] (meaningful for the yaw + translation alignments, where R = Rz(yaw)).
  double yaw() const { return yawFromRotation(R); }
};

/// Umeyama (1991): closed-form SE(3) (with_scale = false) or Sim(3) (with_scale = true) fit.
///   mu_e, mu_g = means; Sigma = 1/n sum (g - mu_g)(e - mu_e)^T = U D V^T (SVD);
///   S = diag(1, 1, det(U) det(V)); R = U S V^T; s = tr(D S) / (1/n sum |e - mu_e|^2);
///   t = mu_g - s R mu_e.
/// Needs n >= 3 positions that are not collinear for a unique rotation (otherwise one of the
/// minimisers is returned). Throws std::invalid_argument on size mismatch or n == 0.
Similarity alignUmeyama(const std::vector<Vec3>& p_est, const std::vector<Vec3>& p_gt, bool with_scale);

/// Yaw + translation (4 DoF): the directions a proprioceptive estimator cannot observe.
///   R = Rz(psi), psi = atan2(B, A) with, over centred positions e, g,
///   A = sum (g_x e_x + g_y e_y),  B = sum (g_y e_x - g_x e_y);   t = mu_g - Rz(psi) mu_e.
/// psi is ill-conditioned when the horizontal positions barely spread (trotting in place):
/// see alignYawTranslationFromAttitude.
Similarity alignYawTranslation(const std::vector<Vec3>& p_est, const std::vector<Vec3>& p_gt);

/// Yaw + translation from the attitudes: psi = circular mean of yaw(R_gt_k R_est_k^T) (the yaw of
/// the world-frame rotation taking the estimate to the truth), then t = mean(p_gt - Rz(psi) p_est).
/// Well-conditioned whatever the motion; used for the start alignment and when the robot does
/// not travel.
Similarity alignYawTranslationFromAttitude(const std::vector<Vec3>& p_est, const std::vector<Quat>& q_est,
                                           const std::vector<Vec3>& p_gt, const std::vector<Quat>& q_gt);

/// RMS of | p_gt_k - S(p_est_k) | [m].
double alignedRmse(const Similarity& S, const std::vector<Vec3>& p_est, const std::vector<Vec3>& p_gt);

}  // namespace proprio::eval
