// The terrain-aware variant of the filter's position/velocity Kalman filter (the paper's eq. 9
// extended with footholds and the ground's compliance; docs/terrain.md). An EKF on
//   x = [p_w_b (3)  v_w_b (3) | per leg l: f_l (3)  d_l (1)  theta_l = (log k_l, log c_l) (2)],
// n = 6 + 6 L, with f_l the unloaded surface point under foot l during its current stance
// (world) [m], d_l the foot's sinkage below it [m] and theta_l the compliance parameters of the
// ground under the foot (legged/compliance.hpp), which persist from stance to stance.
//   Time update (every sample, dt): p, v as eq. (9) with u = R_w_b f_b + g_w (density s_a);
//     theta_l a random walk (density s_theta); f_l of a stance foot a slow random walk (slip, s_f).
//   Law update (each closed force bin of a stance foot, legged/compliance.hpp):
//     d_l <- g(d_l, F_l; theta_l), linearised with its one-step partials, plus model noise s_d.
//   Touchdown of foot l: f_l = c + d0 e_z, d_l = d0 = static sinkage under the touchdown force,
//     c = p + R_w_b p_b_foot the kinematic foot centre; covariance by the same linear map of
//     (p, theta_l) plus the kinematic noise; theta_l's variance inflated by the stance-to-stance
//     walk. Then the terrain height prior on f_l,z (terrain_map.hpp): the spot's first foothold
//     (same spot), else the nearest earlier one, as a measurement z = f_z with its variance; a
//     robust gate rejects a different-spot prior whose innovation exceeds loss_scale sigma (a
//     real step).
//   Contact sample of foot l (at each closed bin while the flag is on):
//     0 = p + R_w_b p_b_foot + o_l - (f_l - d_l e_z)  (o_l the foot's rolling since touchdown),
//     H = [I 0 | -I e_z 0 on leg l], noise sigma_m^2 I.
//   Lift-off: the foothold goes to the terrain map (its estimate and height variance); f_l and d_l
//     leave the state (their rows and columns zeroed).
// Every step is written on the covariance's structure (no dense n x n products); no heap
// allocation after construction.
#pragma once

#include <Eigen/Core>
#include <vector>

#include "proprio/core/so3.hpp"
#include "proprio/legged/compliance.hpp"
#include "proprio/legged/terrain_map.hpp"

namespace proprio::filter {

/// The filter's height continuity relates a foothold to any foot's earlier ones: in the filter
/// a walk's only height references are the footholds the other feet left (on a 90 s walk, same
/// foot only drifted -12.5 m against -0.78 m with every foot; docs/terrain.md).
inline legged::TerrainHeightOptions filterHeightDefaults() {
  legged::TerrainHeightOptions h;
  h.cross_foot_max_travel_m = 1e6;
  return h;
}

struct TerrainKfOptions {
  legged::ComplianceOptions compliance;
  legged::TerrainHeightOptions height = filterHeightDefaults();
  double foothold_sigma_m = 0.02;       ///< per contact sample, each axis [m], > 0
  double touchdown_sigma_m = 0.01;      ///< kinematic noise of a new foothold [m], > 0
  double slip_density = 0.005;          ///< random walk of a stance foothold [m/sqrt(s)], >= 0
  double sinkage_density = 0.02;        ///< model noise of the sinkage [m/sqrt(s)], >= 0
  double theta_density = 0.05;          ///< random walk of log k, log c [1/sqrt(s)], >= 0
  double theta_walk_per_stance = 0.2;   ///< added sigma of log k, log c at each touchdown [-], >= 0
  double prior_stiffness = 1e5;         ///< initial k [N/m^n], > 0
  double prior_damping = 1e4;           ///< initial c [N s/m^(n+1)], > 0
  double prior_sigma_log = 4.0;         ///< initial sigma of log k and log c [-], > 0
  /// Throws InputError(kBadOption) naming the field.
  void validate() const;
};

class TerrainKalmanFilter {
 public:
  TerrainKalmanFilter(int num_legs, const TerrainKfOptions& options, double initial_position_sigma,
                      double initial_velocity_sigma, double acc_noise_density);

  void reset(const Vec3& p_w_b, const Vec3& v_w_b);
  /// Time update with the base acceleration u [m/s^2] (world) over dt [s].
  void predict(const Vec3& u_w, double dt);
  /// Across a hole in the IMU stream (legged/gap.hpp): the time update with u = 0 and the
  /// velocity random walk velocity_walk [m/s/sqrt(s)] in place of the acceleration noise.
  void hold(double dt, double velocity_walk);
  /// Touchdown of `leg` at time t: c_w = p + R p_b_foot the kinematic foot centre [m] (from the
  /// current estimate), force_z the vertical GRF [N]. Applies the height prior from `map`.
  void touchdown(int leg, double t, const Vec3& c_w, double force_z, const legged::TerrainMap& map, long long id);
  /// The law's step for a stance leg over a closed force bin (mean force [N], duration [s]).
  void sinkageStep(int leg, double force_z, double dt);
  /// A contact sample: m_w = R_w_b p_b_foot + rolling (world) [m], relative to p.
  void updateContact(int leg, const Vec3& m_w);
  /// Lift-off: the foothold into `map` (time of its touchdown, its id; `reference`: whether it may
  /// be a spot's reference height); the leg leaves the state.
  void liftoff(int leg, legged::TerrainMap& map, bool reference);

  bool inStance(int leg) const { return active_[static_cast<std::size_t>(leg)]; }
  Vec3 position() const { return x_.head<3>(); }
  Vec3 velocity() const { return x_.segment<3>(3); }
  Vec3 varPosition() const { return P_.diagonal().head<3>(); }
  Vec3 varVelocity() const { return P_.diagonal().segment<3>(3); }
  Vec3 foothold(int leg) const { return x_.segment<3>(legIndex(leg)); }
  double varFootholdZ(int leg) const { const int i = legIndex(leg) + 2; return P_(i, i); }
  double sinkage(int leg) const { return x_(legIndex(leg) + 3); }
  legged::ComplianceParams compliance(int leg) const;
  double touchdownTime(int leg) const { return t_td_[static_cast<std::size_t>(leg)]; }
  const Eigen::MatrixXd& covariance() const { return P_; }
  long long heightPriors() const { return height_priors_; }
  long long heightRejected() const { return height_rejected_; }

 private:
  int legIndex(int leg) const { return 6 + 6 * leg; }
  /// x <- x + K nu, P <- P - K H P for a measurement with H given as its rows' sparse product
  /// HP = H P (m x n) and S = H P H^T + R (m x m), m <= 3, applied in place.
  void applyUpdate(int m, const double* nu);
  void zeroLeg(int leg);
  void symmetrize();

  TerrainKfOptions o_;
  int legs_;
  int n_;
  double init_p_var_, init_v_var_, q_acc_;

  void propagate(const Vec3& u_w, double dt, double q_acc);
  Eigen::VectorXd x_;
  Eigen::MatrixXd P_;
  // Scratch for updates (sized at construction).
  Eigen::MatrixXd HP_;   ///< 3 x n
  Eigen::MatrixXd K_;    ///< n x 3
  Eigen::Matrix3d S_;
  Eigen::VectorXd col_;  ///< n
  std::vector<bool> active_;
  std::vector<double> t_td_;
  std::vector<Vec3> p_base_td_;  ///< the base position at each leg's touchdown (the map's eligibility)
  std::vector<long long> id_;
  long long height_priors_ = 0, height_rejected_ = 0;
};

}  // namespace proprio::filter
