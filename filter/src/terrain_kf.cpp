#include "proprio/filter/terrain_kf.hpp"

#include <Eigen/LU>
#include <cmath>
#include <string>

#include "proprio/core/error.hpp"

namespace proprio::filter {

namespace {
void require(bool ok, const std::string& message) {
  if (!ok) throw InputError(ErrorKind::kBadOption, "filter.terrain", 0, 0, message);
}
}  // namespace

void TerrainKfOptions::validate() const {
  compliance.validate();
  height.validate();
  require(std::isfinite(foothold_sigma_m) && foothold_sigma_m > 0.0, "foothold_sigma_m must be > 0 [m]");
  require(std::isfinite(touchdown_sigma_m) && touchdown_sigma_m > 0.0, "touchdown_sigma_m must be > 0 [m]");
  require(std::isfinite(slip_density) && slip_density >= 0.0, "slip_density must be >= 0 [m/sqrt(s)]");
  require(std::isfinite(sinkage_density) && sinkage_density >= 0.0, "sinkage_density must be >= 0 [m/sqrt(s)]");
  require(std::isfinite(theta_density) && theta_density >= 0.0, "theta_density must be >= 0 [1/sqrt(s)]");
  require(std::isfinite(theta_walk_per_stance) && theta_walk_per_stance >= 0.0, "theta_walk_per_stance must be >= 0");
  require(std::isfinite(prior_stiffness) && prior_stiffness > 0.0, "prior_stiffness must be > 0");
  require(std::isfinite(prior_damping) && prior_damping > 0.0, "prior_damping must be > 0");
  require(std::isfinite(prior_sigma_log) && prior_sigma_log > 0.0, "prior_sigma_log must be > 0");
}

TerrainKalmanFilter::TerrainKalmanFilter(int num_legs, const TerrainKfOptions& options, double initial_position_sigma,
                                         double initial_velocity_sigma, double acc_noise_density)
    : o_((options.validate(), options)),
      legs_(num_legs),
      n_(6 + 6 * num_legs),
      init_p_var_(initial_position_sigma * initial_position_sigma),
      init_v_var_(initial_velocity_sigma * initial_velocity_sigma),
      q_acc_(acc_noise_density * acc_noise_density),
      x_(Eigen::VectorXd::Zero(n_)),
      P_(Eigen::MatrixXd::Zero(n_, n_)),
      HP_(Eigen::MatrixXd::Zero(3, n_)),
      K_(Eigen::MatrixXd::Zero(n_, 3)),
      col_(Eigen::VectorXd::Zero(n_)),
      active_(static_cast<std::size_t>(num_legs), false),
      t_td_(static_cast<std::size_t>(num_legs), 0.0),
      p_base_td_(static_cast<std::size_t>(num_legs), Vec3::Zero()),
      id_(static_cast<std::size_t>(num_legs), -1) {
  reset(Vec3::Zero(), Vec3::Zero());
}

void TerrainKalmanFilter::reset(const Vec3& p_w_b, const Vec3& v_w_b) {
  x_.setZero();
  P_.setZero();
  x_.head<3>() = p_w_b;
  x_.segment<3>(3) = v_w_b;
  for (int i = 0; i < 3; ++i) {
    P_(i, i) = init_p_var_;
    P_(3 + i, 3 + i) = init_v_var_;
  }
  const double s2 = o_.prior_sigma_log * o_.prior_sigma_log;
  for (int l = 0; l < legs_; ++l) {
    const int b = legIndex(l);
    x_(b + 4) = std::log(o_.prior_stiffness);
    x_(b + 5) = std::log(o_.prior_damping);
    P_(b + 4, b + 4) = s2;
    P_(b + 5, b + 5) = s2;
    active_[static_cast<std::size_t>(l)] = false;
  }
}

legged::ComplianceParams TerrainKalmanFilter::compliance(int leg) const {
  legged::ComplianceParams th;
  th.log_k = x_(legIndex(leg) + 4);
  th.log_c = x_(legIndex(leg) + 5);
  return th;
}

void TerrainKalmanFilter::predict(const Vec3& u_w, double dt) { propagate(u_w, dt, q_acc_); }

void TerrainKalmanFilter::hold(double dt, double velocity_walk) {
  propagate(Vec3::Zero(), dt, velocity_walk * velocity_walk);
}

void TerrainKalmanFilter::propagate(const Vec3& u_w, double dt, double q_acc) {
  x_.head<3>() += dt * x_.segment<3>(3) + (0.5 * dt * dt) * u_w;
  x_.segment<3>(3) += dt * u_w;
  // P <- F P F^T with F = I + dt (p <- v): rows, then columns.
  for (int r = 0; r < 3; ++r) P_.row(r) += dt * P_.row(3 + r);
  for (int c = 0; c < 3; ++c) P_.col(c) += dt * P_.col(3 + c);
  for (int i = 0; i < 3; ++i) {
    P_(i, i) += q_acc * dt * dt * dt / 3.0;
    P_(i, 3 + i) += q_acc * dt * dt / 2.0;
    P_(3 + i, i) += q_acc * dt * dt / 2.0;
    P_(3 + i, 3 + i) += q_acc * dt;
  }
  const double qt = o_.theta_density * o_.theta_density * dt;
  const double qf = o_.slip_density * o_.slip_density * dt;
  for (int l = 0; l < legs_; ++l) {
    const int b = legIndex(l);
    P_(b + 4, b + 4) += qt;
    P_(b + 5, b + 5) += qt;
    if (active_[static_cast<std::size_t>(l)])
      for (int i = 0; i < 3; ++i) P_(b + i, b + i) += qf;
  }
}

void TerrainKalmanFilter::zeroLeg(int leg) {
  const int b = legIndex(leg);
  for (int i = 0; i < 4; ++i) {
    P_.row(b + i).setZero();
    P_.col(b + i).setZero();
    x_(b + i) = 0.0;
  }
}

void TerrainKalmanFilter::symmetrize() {
  for (int c = 0; c < n_; ++c)
    for (int r = c + 1; r < n_; ++r) {
      const double v = 0.5 * (P_(r, c) + P_(c, r));
      P_(r, c) = v;
      P_(c, r) = v;
    }
}

void TerrainKalmanFilter::applyUpdate(int m, const double* nu) {
  // S = H P H^T + R is in S_ (m x m); HP_ holds H P. K = (H P)^T S^-1, x += K nu, P -= K H P.
  Eigen::Matrix3d Sinv = Eigen::Matrix3d::Zero();
  if (m == 3) {
    Sinv = S_.inverse();
  } else if (m == 1) {
    Sinv(0, 0) = 1.0 / S_(0, 0);
  } else {
    Sinv.topLeftCorner<2, 2>() = S_.topLeftCorner<2, 2>().inverse();
  }
  for (int j = 0; j < m; ++j) {
    col_.setZero();
    for (int i = 0; i < m; ++i) col_ += Sinv(i, j) * HP_.row(i).transpose();
    K_.col(j) = col_;
  }
  for (int j = 0; j < m; ++j) x_ += K_.col(j) * nu[j];
  for (int j = 0; j < m; ++j) P_.noalias() -= K_.col(j) * HP_.row(j);
  symmetrize();
}

void TerrainKalmanFilter::touchdown(int leg, double t, const Vec3& c_w, double force_z, const legged::TerrainMap& map,
                                    long long id) {
  const auto l = static_cast<std::size_t>(leg);
  const int b = legIndex(leg);
  zeroLeg(leg);
  // The compliance carries over from the last stance, with the stance-to-stance walk.
  const double w2 = o_.theta_walk_per_stance * o_.theta_walk_per_stance;
  P_(b + 4, b + 4) += w2;
  P_(b + 5, b + 5) += w2;
  const legged::SinkageState d0 = legged::staticSinkage(force_z, compliance(leg), o_.compliance);
  // y = [f; d] = [p + m + d0 e_z; d0], d0 = d0(theta): rows, then columns (J P J^T).
  const double g = d0.dd_dlogk;
  for (int i = 0; i < 3; ++i) P_.row(b + i) = P_.row(i);
  P_.row(b + 2) += g * P_.row(b + 4);
  P_.row(b + 3) = g * P_.row(b + 4);
  for (int i = 0; i < 3; ++i) P_.col(b + i) = P_.col(i);
  P_.col(b + 2) += g * P_.col(b + 4);
  P_.col(b + 3) = g * P_.col(b + 4);
  const double s2 = o_.touchdown_sigma_m * o_.touchdown_sigma_m;
  for (int i = 0; i < 3; ++i) P_(b + i, b + i) += s2;
  x_.segment<3>(b) = c_w + Vec3(0.0, 0.0, d0.d);
  x_(b + 3) = d0.d;
  active_[l] = true;
  t_td_[l] = t;
  id_[l] = id;
  // Terrain heights that stay put: the spot's first foothold (same spot, no gate), else the
  // nearest earlier one (gated: a real step wins).
  const auto& h = o_.height;
  if (!h.enabled) return;
  const Vec3 f = x_.segment<3>(b);
  p_base_td_[l] = x_.head<3>();
  const legged::FootholdEligibility eligible{leg, p_base_td_[l], h.cross_foot_max_travel_m};
  const legged::MapFoothold* ref = map.earliest(f, h.same_spot_m, t - h.max_age_s, t, id, eligible);
  const bool same_spot = ref != nullptr;
  if (!same_spot) ref = map.nearest(f, h.radius_m, t - h.max_age_s, t, id, eligible);
  if (ref == nullptr) return;
  const double dist = (ref->p_w.head<2>() - f.head<2>()).norm();
  const double var = h.variance(dist) + ref->var_z;
  const double nu = ref->p_w.z() - f.z();
  HP_.row(0) = P_.row(b + 2);
  S_(0, 0) = P_(b + 2, b + 2) + var;
  if (!same_spot && std::abs(nu) > h.loss_scale * std::sqrt(S_(0, 0))) {
    ++height_rejected_;
    return;
  }
  applyUpdate(1, &nu);
  ++height_priors_;
}

void TerrainKalmanFilter::sinkageStep(int leg, double force_z, double dt) {
  if (!active_[static_cast<std::size_t>(leg)]) return;
  const int b = legIndex(leg);
  const legged::SinkagePartials s = legged::sinkagePartials(x_(b + 3), force_z, dt, compliance(leg), o_.compliance);
  x_(b + 3) = s.d;
  // d' = a d + bk log k + bc log c: row, then column.
  P_.row(b + 3) = s.dd_ddprev * P_.row(b + 3) + s.dd_dlogk * P_.row(b + 4) + s.dd_dlogc * P_.row(b + 5);
  P_.col(b + 3) = s.dd_ddprev * P_.col(b + 3) + s.dd_dlogk * P_.col(b + 4) + s.dd_dlogc * P_.col(b + 5);
  P_(b + 3, b + 3) += o_.sinkage_density * o_.sinkage_density * dt;
}

void TerrainKalmanFilter::updateContact(int leg, const Vec3& m_w) {
  if (!active_[static_cast<std::size_t>(leg)]) return;
  const int b = legIndex(leg);
  // h = p + m - f + d e_z = 0:  H = [I (p), -I (f), e_z (d)].
  const Vec3 r = x_.head<3>() + m_w - x_.segment<3>(b) + Vec3(0.0, 0.0, x_(b + 3));
  for (int j = 0; j < 3; ++j) HP_.row(j) = P_.row(j) - P_.row(b + j);
  HP_.row(2) += P_.row(b + 3);
  // S = (H P) H^T: S(i, j) = HP(i, j) - HP(i, f_j) (+ HP(i, d) for j = z).
  for (int j = 0; j < 3; ++j)
    for (int i = 0; i < 3; ++i) S_(i, j) = HP_(i, j) - HP_(i, b + j) + (j == 2 ? HP_(i, b + 3) : 0.0);
  const double s2 = o_.foothold_sigma_m * o_.foothold_sigma_m;
  for (int i = 0; i < 3; ++i) S_(i, i) += s2;
  const Vec3 nu = -r;
  applyUpdate(3, nu.data());
}

void TerrainKalmanFilter::liftoff(int leg, legged::TerrainMap& map, bool reference) {
  const auto l = static_cast<std::size_t>(leg);
  if (!active_[l]) return;
  const int b = legIndex(leg);
  map.put({Vec3(x_.segment<3>(b)), P_(b + 2, b + 2), t_td_[l], leg, id_[l], reference, p_base_td_[l]});
  zeroLeg(leg);
  active_[l] = false;
}

}  // namespace proprio::filter
