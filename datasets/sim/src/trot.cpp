// The trot shared by both engines (trot.hpp; SIMULATION.md §2-3).
#include "trot.hpp"

#include <Eigen/Cholesky>
#include <Eigen/LU>
#include <algorithm>
#include <cmath>

#include "proprio/core/leg_kinematics.hpp"

namespace proprio::sim::detail {

Quintic Quintic::make(double p0, double v0, double a0, double p1, double v1, double a1, double T) {
  Quintic q;
  const double T2 = T * T, T3 = T2 * T, T4 = T3 * T, T5 = T4 * T;
  q.c[0] = p0;
  q.c[1] = v0;
  q.c[2] = 0.5 * a0;
  const double h = p1 - p0;
  q.c[3] = (20 * h - (8 * v1 + 12 * v0) * T - (3 * a0 - a1) * T2) / (2 * T3);
  q.c[4] = (-30 * h + (14 * v1 + 16 * v0) * T + (3 * a0 - 2 * a1) * T2) / (2 * T4);
  q.c[5] = (12 * h - 6 * (v1 + v0) * T + (a1 - a0) * T2) / (2 * T5);
  return q;
}

double smoothstep(double x) {
  x = std::clamp(x, 0.0, 1.0);
  return x * x * x * (10 + x * (-15 + 6 * x));
}

namespace {
// Integral of smoothstep(tau / T) over [0, tm]: T (2.5 u^4 - 3 u^5 + u^6), u = tm / T, then linear.
double rampIntegral(double tm, double T) {
  if (tm >= T) return 0.5 * T + (tm - T);
  const double u = tm / T;
  const double u4 = u * u * u * u;
  return T * u4 * (2.5 + u * (-3.0 + u));
}
}  // namespace

// ---------------------------------------------------------------------------------------------
// §2 Reference motion
// ---------------------------------------------------------------------------------------------
Reference MotionPlan::at(double t) const {
  Reference r;
  const double e = 1e-4;
  r.p = position(t);
  r.v = (position(t + e) - position(t - e)) / (2 * e);
  return r;
}

Vec3 MotionPlan::position(double t) const {
  Vec3 out = Vec3::Zero();
  const double tm = t - settle_;
  if (tm <= 0.0) return out;
  constexpr double P = 16.0;  // oscillation period [s]
  const double w = 2 * kPi / P;
  auto oscillation = [&](Motion m, double amp_scale, double env) {
    const double s = amp_scale * env * std::sin(w * tm);
    switch (m) {
      case Motion::kForwardBackward: out.x() += 0.25 * s; break;
      case Motion::kSideToSide: out.y() += 0.15 * s; break;
      case Motion::kYaw: out.z() += 0.40 * s; break;
      default: break;
    }
  };
  if (spec_.oscillation == Motion::kMixed) {
    // Segments of one period each: in place, forward/backward, side to side, yaw, repeated;
    // each with a sin^2 envelope so that position and velocity are continuous.
    const int seg = static_cast<int>(std::floor(tm / P));
    const double tau = tm - seg * P;
    const double env = std::pow(std::sin(kPi * tau / P), 2);
    static constexpr Motion kOrder[4] = {Motion::kTrotInPlace, Motion::kForwardBackward, Motion::kSideToSide,
                                         Motion::kYaw};
    oscillation(kOrder[seg % 4], 1.5, env);
  } else {
    oscillation(spec_.oscillation, 1.0, smoothstep(tm / 4.0));
  }
  if (spec_.crossing) out.x() += crossing(tm);
  if (spec_.speed_mps != 0.0) out.x() += spec_.speed_mps * rampIntegral(tm, spec_.ramp_s);
  if (spec_.yaw_rate_radps != 0.0) out.z() += spec_.yaw_rate_radps * rampIntegral(tm, spec_.ramp_s);
  return out;
}

// 8 s on the floor, 24 s walking onto the block, 16 s on it, 24 s back, 8 s on the floor.
double MotionPlan::crossing(double tm) const {
  const double foam_x = spec_.crossing_x_m;
  const double c = std::fmod(tm, kCycle);
  if (c < 8.0) return 0.0;
  if (c < 32.0) return foam_x * (1 - std::cos(kPi * (c - 8.0) / 24.0)) / 2;
  if (c < 48.0) return foam_x;
  if (c < 72.0) return foam_x * (1 + std::cos(kPi * (c - 48.0) / 24.0)) / 2;
  return 0.0;
}

// ---------------------------------------------------------------------------------------------
// §3 Gait
// ---------------------------------------------------------------------------------------------
TrotGait::TrotGait(const SimOptions& o, const TerrainFollowing& following, const MotionPlan& plan, const RobotModel& model,
                   std::vector<Vec3> p_b_nom, std::function<double(const Vec3&)> touchdown_z)
    : o_(o), following_(following), plan_(plan), p_b_nom_(std::move(p_b_nom)), touchdown_z_(std::move(touchdown_z)) {
  T_ = 1.0 / o.step_frequency_hz;
  T_st_ = o.duty_factor * T_;
  T_sw_ = T_ - T_st_;
  // Legs in diagonal pairs. Pair A = {LF, RH} (or every leg whose name matches the diagonal
  // pattern; by default legs 0 and 3), pair B = the others, half a period later.
  const int L = model.numLegs();
  phase_offset_.assign(static_cast<std::size_t>(L), 0.0);
  for (int l = 0; l < L; ++l) {
    const std::string& n = model.leg(l).name;
    const bool pairA = (n == "LF" || n == "RH") || (n != "RF" && n != "LH" && (l % 4 == 0 || l % 4 == 3));
    // At the end of settling, pair A starts its swing and pair B is in mid-stance.
    phase_offset_[static_cast<std::size_t>(l)] = pairA ? o.duty_factor : o.duty_factor - 0.5;
  }
}

void TrotGait::schedule(double t, int l, bool& stance, double& share, double& phase_time, bool& loading) const {
  loading = false;
  if (t < o_.settle_s) {
    stance = true;
    share = 1.0;
    phase_time = t;
    return;
  }
  double ph = (t - o_.settle_s) / T_ + phase_offset_[static_cast<std::size_t>(l)];
  ph -= std::floor(ph);
  if (ph < o_.duty_factor) {
    stance = true;
    phase_time = ph * T_;  // time since touchdown
    loading = phase_time < 0.5 * T_st_;
    share = smoothstep((T_st_ - phase_time) / o_.unload_ramp_s);
  } else {
    stance = false;
    share = 0.0;
    phase_time = (ph - o_.duty_factor) * T_;  // time since lift-off
  }
}

void TrotGait::updateSchedule(double t, std::vector<LegGait*>& legs, const BaseState& base) const {
  const int L = static_cast<int>(legs.size());
  for (int l = 0; l < L; ++l) {
    LegGait& s = *legs[static_cast<std::size_t>(l)];
    bool stance;
    double share, pt;
    bool loading;
    schedule(t, l, stance, share, pt, loading);
    s.loading = loading;
    if (!s.stance && stance) {
      s.latched = false;
      s.handover = false;
      s.t_stance = t;
    }
    if (s.stance && !stance) planSwing(t, l, s, base);
    s.stance = stance;
    s.share = share;  // the schedule's bound; the hand-over below
  }
}

void TrotGait::updateShares(double t, std::vector<LegGait*>& legs, double M) const {
  // §3 Load hand-over, driven by contact detection: a new stance leg's share ramps in over
  // load_ramp_s from its detected contact; a leg starts to unload (over unload_ramp_s) once
  // every leg that began its stance after it is in contact and carries at least
  // handover_load_fraction of an even split of the weight over the stance legs.
  for (LegGait* sp : legs) {
    LegGait& s = *sp;
    if (!s.stance) {
      s.share = 0.0;
      continue;
    }
    if (t < o_.settle_s) continue;
    if (!s.handover) {
      int n_stance = 0;
      for (const LegGait* m : legs) n_stance += m->stance ? 1 : 0;
      const double f_min = o_.handover_load_fraction * M * o_.gravity_mps2 / n_stance;
      bool newer = false, all_in_contact = true;
      for (const LegGait* m : legs)
        if (m->stance && m->t_stance > s.t_stance) {
          newer = true;
          all_in_contact = all_in_contact && m->latched && m->F_ground.z() >= f_min;
        }
      if (newer && all_in_contact) {
        s.handover = true;
        s.t_handover = t;
      }
    }
    const double in = s.t_stance < o_.settle_s ? 1.0 : (s.latched ? smoothstep((t - s.t_contact) / o_.load_ramp_s) : 0.0);
    const double out = s.handover ? 1.0 - smoothstep((t - s.t_handover) / o_.unload_ramp_s) : 1.0;
    s.share = std::max(1e-3, std::min({s.share, in, out}));
  }
}

void TrotGait::planSwing(double t, int l, LegGait& s, const BaseState& base) const {
  s.t_lo = t;
  s.T_sw = T_sw_;
  s.x_lo = s.x;
  // Foot placement: the hip where the plan puts the base at mid-stance of the coming stance,
  // plus feedback on the velocity error, whose desired velocity includes a pull towards the
  // planned position (Raibert-style; §3).
  const double t_mid = t + T_sw_ + 0.5 * T_st_;
  const Reference ref_now = plan_.at(t);
  const Reference ref_mid = plan_.at(t_mid);
  const Mat3& R_w_b = base.R_w_b;
  const Vec3& p_w_b = base.p_w_b;
  const Vec3& v_w_b = base.v_w_b;
  // Heading: the actual yaw, advanced by half of the planned and of the current yaw change
  // until mid-stance.
  const double yaw_mid =
      yawFromRotation(R_w_b) + 0.5 * (ref_mid.p.z() - ref_now.p.z() + (t_mid - t) * (R_w_b * base.omega_b).z());
  const Mat3 R_yaw = rotationFromRollPitchYaw(0, 0, yaw_mid);
  const Vec3 v_err(v_w_b.x() - ref_now.v.x() - o_.placement_position_gain * (ref_now.p.x() - p_w_b.x()),
                   v_w_b.y() - ref_now.v.y() - o_.placement_position_gain * (ref_now.p.y() - p_w_b.y()), 0.0);
  Vec3 target = Vec3(ref_mid.p.x(), ref_mid.p.y(), 0.0) + R_yaw * p_b_nom_[static_cast<std::size_t>(l)] +
                o_.placement_gain_s * v_err;
  target.z() = touchdown_z_(target);
  s.x_td = target;
  // Apex: a step height above the higher end, but not higher than a step height above the
  // nominal foot level under the trunk (the trunk sits low on foam), and always 3 cm above
  // both ends.
  const double z_nominal = p_w_b.z() + p_b_nom_[static_cast<std::size_t>(l)].z();
  s.z_apex = std::max(s.x_lo.z(), target.z()) + o_.step_height_m;
  s.z_apex = std::min(s.z_apex, z_nominal + o_.step_height_m);
  s.z_apex = std::max(s.z_apex, std::max(s.x_lo.z(), target.z()) + 0.03);
  s.zup = Quintic::make(s.x_lo.z(), 0.0, 0.0, s.z_apex, 0.0, 0.0, 0.5 * T_sw_);
  s.zdown = Quintic::make(s.z_apex, 0.0, 0.0, target.z(), -o_.touchdown_speed_mps, 0.0, 0.5 * T_sw_);
}

void TrotGait::swingReference(const LegGait& s, double t, Vec3& x, Vec3& v, Vec3& a) {
  const double tau = std::clamp(t - s.t_lo, 0.0, s.T_sw);
  const double u = tau / s.T_sw;
  const double b = u * u * u * (10 + u * (-15 + 6 * u));
  const double bd = 30 * u * u * (1 - u) * (1 - u) / s.T_sw;
  const double bdd = 60 * u * (1 - u) * (1 - 2 * u) / (s.T_sw * s.T_sw);
  const Vec3 dx = s.x_td - s.x_lo;
  x = s.x_lo + b * dx;
  v = bd * dx;
  a = bdd * dx;
  double pz, vz, az;
  if (tau < 0.5 * s.T_sw)
    s.zup.eval(tau, pz, vz, az);
  else
    s.zdown.eval(tau - 0.5 * s.T_sw, pz, vz, az);
  x.z() = pz;
  v.z() = vz;
  a.z() = az;
}

Vec3 TrotGait::stanceDampingTarget(double t, const Vec3& x, const BaseState& base) const {
  const Vec3 v_att = base.v_w_b + base.R_w_b * base.omega_b.cross(base.R_w_b.transpose() * (x - base.p_w_b));
  if (!following_.damp_relative_to_plan) return v_att;
  const Reference ref = plan_.at(t);
  const Vec3 v_plan = Vec3(ref.v.x(), ref.v.y(), 0.0) + Vec3(0.0, 0.0, ref.v.z()).cross(x - base.p_w_b);
  return v_att - v_plan;
}

void TrotGait::distribute(double t, const Vec6& wrench, const Vec3& p_w_b, std::vector<LegGait*>& legs) const {
  // Weighted minimum-norm distribution: min sum |F_i|^2 / s_i subject to sum A_i F_i = w,
  // A_i = [I; S(r_i)], regularised for the rank-5 two-foot case.
  Mat6 G = 1e-6 * Mat6::Identity();
  for (LegGait* sp : legs) {
    LegGait& s = *sp;
    if (!bearing(s)) continue;
    Eigen::Matrix<double, 6, 3> A;
    A << Mat3::Identity(), skew(s.x - p_w_b);
    G += s.share * A * A.transpose();
  }
  const Vec6 y = G.ldlt().solve(wrench);
  for (LegGait* sp : legs) {
    LegGait& s = *sp;
    if (!bearing(s)) {
      s.F_cmd.setZero();
      continue;
    }
    Eigen::Matrix<double, 6, 3> A;
    A << Mat3::Identity(), skew(s.x - p_w_b);
    Vec3 F = s.share * A.transpose() * y;
    // The touchdown floor holds while the new foot takes up its load (touchdown_force_hold_s
    // from its detected contact); afterwards the distribution alone decides.
    const bool pressing = s.loading && (!s.latched || t - s.t_contact < o_.touchdown_force_hold_s);
    F.z() = std::max(F.z(), pressing ? o_.touchdown_normal_force_n : o_.min_normal_force_n);
    const double ft = F.head<2>().norm();
    const double lim = o_.friction_coeff * F.z();
    if (ft > lim) F.head<2>() *= lim / ft;
    s.F_cmd = F;
  }
}

// ---------------------------------------------------------------------------------------------
// §3 Trunk controller
// ---------------------------------------------------------------------------------------------
TrunkController::TrunkController(const SimOptions& o, const TerrainFollowing& following, double M_ctrl,
                                 const Vec3& c_b, const Mat3& I_o, double height_ref, double z_ground0)
    : o_(o), following_(following), M_(M_ctrl), c_b_(c_b), I_o_(I_o), height_ref_(height_ref), z_ground_est_(z_ground0) {}

Vec6 TrunkController::wrench(const Reference& ref, const BaseState& base, const std::vector<LegGait*>& legs,
                             double gravity_mass) {
  const Vec3 g_w(0, 0, -o_.gravity_mps2);
  const double M = M_;
  const Vec3& p_w_b = base.p_w_b;
  const Vec3& v_w_b = base.v_w_b;
  const Mat3& R_w_b = base.R_w_b;
  const Vec3& omega_b = base.omega_b;
  // height reference from the loaded stance feet
  double zs = 0.0, ws_sum = 0.0;
  for (const LegGait* s : legs)
    if (s->stance && s->share > 0.99) {
      zs += s->x.z();
      ws_sum += 1.0;
    }
  if (ws_sum > 0.0) z_ground_est_ += (zs / ws_sum - z_ground_est_) * (kSampleDt / following_.height_filter_s);
  double pitch_ref = 0.0;
  if (following_.follow_slope) {
    // Slope along the heading from the loaded stance feet: least-squares z = a + b s, s the
    // horizontal coordinate along the heading; low-passed like the height.
    const double yaw = yawFromRotation(R_w_b);
    const Vec3 h(std::cos(yaw), std::sin(yaw), 0.0);
    double n = 0, ss = 0, sz = 0, sss = 0, ssz = 0;
    for (const LegGait* s : legs)
      if (s->stance && s->share > 0.99) {
        const double si = h.dot(s->x - p_w_b);
        n += 1;
        ss += si;
        sz += s->x.z();
        sss += si * si;
        ssz += si * s->x.z();
      }
    const double den = n * sss - ss * ss;
    if (n >= 2 && den > 1e-4) slope_est_ += ((n * ssz - ss * sz) / den - slope_est_) * (kSampleDt / following_.height_filter_s);
    pitch_ref = -std::atan(slope_est_);
  }
  const Vec3 p_des(ref.p.x(), ref.p.y(), z_ground_est_ + height_ref_);
  const Vec3 v_des(ref.v.x(), ref.v.y(), 0.0);
  const Vec3 e_p = p_des - p_w_b;
  const Vec3 e_v = v_des - v_w_b;
  Vec3 F_w(M * (o_.kp_xy * e_p.x() + o_.kd_xy * e_v.x()), M * (o_.kp_xy * e_p.y() + o_.kd_xy * e_v.y()),
           M * (o_.kp_height * e_p.z() + o_.kd_height * e_v.z()));
  F_w -= gravity_mass * g_w;
  const Mat3 R_des = rotationFromRollPitchYaw(0, pitch_ref, ref.p.z());
  const Vec3 e_R = logSO3(R_w_b.transpose() * R_des);
  const Vec3 omega_des_b = R_w_b.transpose() * Vec3(0, 0, ref.v.z());
  const Vec3 tau_b = I_o_ * (o_.kp_att * e_R + o_.kd_att * (omega_des_b - omega_b)) + omega_b.cross(I_o_ * omega_b);
  const Vec3 tau_w = R_w_b * tau_b + (R_w_b * c_b_).cross(F_w);  // about the base origin
  Vec6 wrench;
  wrench << F_w, tau_w;
  return wrench;
}

double solveLegIk(const Leg& leg, const Vec3& p_b_foot, LegVector& q, LegWorkspace& ws, LegJacobian& J) {
  Vec3 p_fk = legForwardKinematics(leg, q, ws, &J);
  for (int it = 0; it < 30 && (p_b_foot - p_fk).norm() > 1e-13; ++it) {
    const Mat3 Jm = J;
    q += Jm.partialPivLu().solve(p_b_foot - p_fk);
    p_fk = legForwardKinematics(leg, q, ws, &J);
  }
  return (p_b_foot - p_fk).norm();
}

}  // namespace proprio::sim::detail
