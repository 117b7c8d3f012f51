// HyQ trotting simulator. The model is written down in datasets/SIMULATION.md; section numbers
// in the comments below (§n) refer to that file.
#include "proprio/sim/simulator.hpp"

#include <Eigen/Cholesky>
#include <Eigen/LU>
#include <algorithm>
#include <array>
#include <charconv>
#include <cmath>
#include <memory>
#include <random>
#include <sstream>

#include "proprio/core/error.hpp"
#include "proprio/core/imu.hpp"
#include "proprio/core/leg_kinematics.hpp"
#include "proprio/core/robot_loader.hpp"

namespace proprio::sim {

namespace {

constexpr double kPi = 3.14159265358979323846;
constexpr double kSampleDt = 1e-3;   // every 1 kHz stream [s]
constexpr int kMocapDecimation = 4;  // 250 Hz
constexpr int kMaxLegs = 8;

using Vec2 = Eigen::Vector2d;
using Mat6 = Eigen::Matrix<double, 6, 6>;
using Vec6 = Eigen::Matrix<double, 6, 1>;

[[noreturn]] void badOption(const std::string& msg) { throw InputError(ErrorKind::kBadOption, "<sim options>", 0, 0, msg); }

// One Gaussian noise source with its own generator (deterministic given seed and index).
class NoiseSource {
 public:
  NoiseSource(std::uint64_t seed, std::uint32_t index) {
    std::seed_seq seq{static_cast<std::uint32_t>(seed & 0xffffffffu), static_cast<std::uint32_t>(seed >> 32), index,
                      0x5eed51u};
    gen_.seed(seq);
  }
  double operator()() { return normal_(gen_); }
  Vec3 vec3() {
    const double a = normal_(gen_);
    const double b = normal_(gen_);
    const double c = normal_(gen_);
    return {a, b, c};
  }

 private:
  std::mt19937_64 gen_;
  std::normal_distribution<double> normal_{0.0, 1.0};
};

// Quintic with boundary values (position, velocity, acceleration) at 0 and T, evaluated at tau.
struct Quintic {
  std::array<double, 6> c{};
  static Quintic make(double p0, double v0, double a0, double p1, double v1, double a1, double T) {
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
  void eval(double t, double& p, double& v, double& a) const {
    p = c[0] + t * (c[1] + t * (c[2] + t * (c[3] + t * (c[4] + t * c[5]))));
    v = c[1] + t * (2 * c[2] + t * (3 * c[3] + t * (4 * c[4] + t * 5 * c[5])));
    a = 2 * c[2] + t * (6 * c[3] + t * (12 * c[4] + t * 20 * c[5]));
  }
};

double smoothstep(double x) {
  x = std::clamp(x, 0.0, 1.0);
  return x * x * x * (10 + x * (-15 + 6 * x));
}

// ---------------------------------------------------------------------------------------------
// §2 Reference motion: base position (x, y) and yaw in the world, as smooth functions of time.
// ---------------------------------------------------------------------------------------------
struct Reference {
  Vec3 p = Vec3::Zero();  // x, y, yaw
  Vec3 v = Vec3::Zero();
};

class MotionPlan {
 public:
  MotionPlan(const SimOptions& o, double foam_x) : o_(o), foam_x_(foam_x) {}

  Reference at(double t) const {
    Reference r;
    const double e = 1e-4;
    r.p = position(t);
    r.v = (position(t + e) - position(t - e)) / (2 * e);
    return r;
  }

  // The crossing of `mixed` terrain, an 80 s cycle: rigid floor, walk onto the block, foam, back.
  static constexpr double kCycle = 80.0;

 private:
  Vec3 position(double t) const {
    Vec3 out = Vec3::Zero();
    const double tm = t - o_.settle_s;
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
    if (o_.motion == Motion::kMixed) {
      // Segments of one period each: in place, forward/backward, side to side, yaw, repeated;
      // each with a sin^2 envelope so that position and velocity are continuous.
      const int seg = static_cast<int>(std::floor(tm / P));
      const double tau = tm - seg * P;
      const double env = std::pow(std::sin(kPi * tau / P), 2);
      static constexpr Motion kOrder[4] = {Motion::kTrotInPlace, Motion::kForwardBackward, Motion::kSideToSide,
                                           Motion::kYaw};
      oscillation(kOrder[seg % 4], 1.5, env);
    } else {
      oscillation(o_.motion, 1.0, smoothstep(tm / 4.0));
    }
    if (o_.terrain == Terrain::kMixed) out.x() += crossing(tm);
    return out;
  }

  // 8 s on the floor, 24 s walking onto the block, 16 s on it, 24 s back, 8 s on the floor.
  double crossing(double tm) const {
    const double c = std::fmod(tm, kCycle);
    if (c < 8.0) return 0.0;
    if (c < 32.0) return foam_x_ * (1 - std::cos(kPi * (c - 8.0) / 24.0)) / 2;
    if (c < 48.0) return foam_x_;
    if (c < 72.0) return foam_x_ * (1 + std::cos(kPi * (c - 48.0) / 24.0)) / 2;
    return 0.0;
  }

  const SimOptions& o_;
  double foam_x_;
};

// ---------------------------------------------------------------------------------------------
// §4-5 Terrain: rigid floor at z = 0 and (optionally) a foam block on it.
// ---------------------------------------------------------------------------------------------
struct FootGround {
  bool floor_stuck = false;   // tangential anchor valid on the floor
  Vec2 floor_anchor = Vec2::Zero();
  bool foam_stuck = false;
  Vec2 foam_anchor = Vec2::Zero();
  double y = 0.0;             // Maxwell state u of the foam under this foot (the dent) [m]
  double free_d = 0.0;        // last free-surface compression (Newton warm start) [m]
  Vec2 dent_xy = Vec2::Zero();
  bool foam_contact = false;
};

class TerrainModel {
 public:
  TerrainModel(const SimOptions& o, bool has_foam, Vec2 centre) : o_(o), has_foam_(has_foam), centre_(centre) {}

  bool overFoam(const Vec3& x) const {
    return has_foam_ && std::abs(x.x() - centre_.x()) < 0.5 * o_.foam_size_x_m &&
           std::abs(x.y() - centre_.y()) < 0.5 * o_.foam_size_y_m;
  }
  /// Height of the unloaded surface under (x, y) [m].
  double surfaceHeight(const Vec3& x) const { return overFoam(x) ? o_.foam_height_m : 0.0; }

  /// Elastic foam force f(d) = k0 d (1 + a xi^3 / (1 - xi)), xi = d / H; linear continuation
  /// beyond xi = 0.95 (the floor takes over at xi = 1).
  double foamElastic(double d) const {
    if (d <= 0.0) return 0.0;
    const double H = o_.foam_height_m;
    const double a = o_.foam_densification;
    const double xi_max = 0.95;
    const double xi = d / H;
    auto f = [&](double x) { return o_.foam_stiffness_npm * x * H * (1 + a * x * x * x / (1 - x)); };
    if (xi <= xi_max) return f(xi);
    const double e = 1e-6;
    const double slope = (f(xi_max) - f(xi_max - e)) / (e * H);
    return f(xi_max) + slope * (d - xi_max * H);
  }

  /// Compression at which the foam carries `force` statically.
  double foamCompressionFor(double force) const {
    double lo = 0.0, hi = o_.foam_height_m;
    for (int i = 0; i < 200; ++i) {
      const double mid = 0.5 * (lo + hi);
      (foamElastic(mid) < force ? lo : hi) = mid;
    }
    return 0.5 * (lo + hi);
  }

  /// Force of the ground on a foot sphere (centre x, velocity v, radius r), world frame.
  /// Updates the contact state over one step h. Counts slips.
  Vec3 force(const Vec3& x, const Vec3& v, double r, double h, FootGround& g, std::size_t& slips,
             double& max_pen, double& max_comp) const {
    Vec3 F = Vec3::Zero();
    // Rigid floor (also under the foam).
    const double pen = r - x.z();
    if (pen > 0.0) {
      max_pen = std::max(max_pen, pen);
      const double Fn = std::max(0.0, o_.ground_stiffness_npm * pen - o_.ground_damping_nspm * v.z());
      const Vec2 xy = x.head<2>();
      if (!g.floor_stuck) {
        g.floor_anchor = xy;
        g.floor_stuck = true;
      }
      Vec2 Ft = -o_.ground_shear_stiffness_npm * (xy - g.floor_anchor) - o_.ground_shear_damping_nspm * v.head<2>();
      const double lim = o_.ground_friction * Fn;
      if (Ft.norm() > lim) {
        Ft *= lim / Ft.norm();
        g.floor_anchor = xy + (Ft + o_.ground_shear_damping_nspm * v.head<2>()) / o_.ground_shear_stiffness_npm;
        ++slips;
      }
      F += Vec3(Ft.x(), Ft.y(), Fn);
    } else {
      g.floor_stuck = false;
    }

    // Foam (§5): standard linear solid, F = f(d) + k1 (d - u) + c_c d', with the Maxwell branch
    // state u (k1 (d - u) = c1 u'). A free surface sits where F = 0 and recovers slowly.
    if (!overFoam(x)) {
      g.foam_contact = false;
      g.foam_stuck = false;
      relaxFree(g, h);
      return F;
    }
    const double d = o_.foam_height_m - (x.z() - r);  // compression at the foot's bottom
    const Vec2 xy = x.head<2>();
    if (!g.foam_contact && (xy - g.dent_xy).norm() > 2 * r + 0.01) {
      g.y = 0.0;  // a fresh spot: the old dent is elsewhere
      g.dent_xy = xy;
    }
    // A foot that is not yet in foam contact and is already deeper than the dent under it (by
    // more than 2 cm) came in from the side below the top: the side faces are not modelled, so
    // it feels no foam (rather than the top's law at a large compression).
    if (!g.foam_contact && d > g.y + 0.02) {
      g.foam_stuck = false;
      relaxFree(g, h);
      return F;
    }
    const double k1 = o_.foam_relaxing_stiffness_npm;
    const double ddot = -v.z();
    const double F_el = d > 0.0 ? foamElastic(d) + k1 * (d - g.y) : 0.0;
    if (d > 0.0 && F_el > 0.0) {
      const double Fn = std::max(0.0, F_el + o_.foam_compression_damping_nspm * ddot);
      g.y += h * k1 * (d - g.y) / o_.foam_relaxing_damping_nspm;
      g.dent_xy = xy;
      g.foam_contact = Fn > 0.0;
      max_comp = std::max(max_comp, d);
      if (!g.foam_stuck) {
        g.foam_anchor = xy;
        g.foam_stuck = true;
      }
      Vec2 Ft = -o_.foam_shear_stiffness_npm * (xy - g.foam_anchor) - o_.foam_shear_damping_nspm * v.head<2>();
      const double lim = o_.foam_friction * Fn;
      if (Ft.norm() > lim) {
        Ft *= (lim > 0.0 ? lim / Ft.norm() : 0.0);
        g.foam_anchor = xy + (Ft + o_.foam_shear_damping_nspm * v.head<2>()) / o_.foam_shear_stiffness_npm;
        if (lim > 0.0) ++slips;
      }
      F += Vec3(Ft.x(), Ft.y(), Fn);
    } else {
      g.foam_contact = false;
      g.foam_stuck = false;
      relaxFree(g, h);
    }
    return F;
  }

  /// Compression of the free surface for Maxwell state u: the d in [0, u] with
  /// f(d) + k1 (d - u) = 0 (monotone in d). Newton from `guess`, bisection as the fallback.
  double freeSurface(double u, double guess) const {
    const double k1 = o_.foam_relaxing_stiffness_npm;
    auto g = [&](double d) { return foamElastic(d) + k1 * (d - u); };
    double d = std::clamp(guess, 0.0, u);
    for (int i = 0; i < 4; ++i) {
      const double e = 1e-7;
      const double slope = (g(d + e) - g(d)) / e;
      d = std::clamp(d - g(d) / slope, 0.0, u);
    }
    if (std::abs(g(d)) < 1e-9 * (1.0 + k1 * u)) return d;
    double lo = 0.0, hi = u;
    for (int i = 0; i < 60; ++i) {
      const double mid = 0.5 * (lo + hi);
      (g(mid) < 0.0 ? lo : hi) = mid;
    }
    return 0.5 * (lo + hi);
  }

 private:
  void relaxFree(FootGround& g, double h) const {
    if (g.y <= 1e-9) {
      g.y = 0.0;
      return;
    }
    const double ds = freeSurface(g.y, g.free_d);
    g.free_d = ds;
    g.y += h * o_.foam_relaxing_stiffness_npm * (ds - g.y) / o_.foam_relaxing_damping_nspm;
  }

  const SimOptions& o_;
  bool has_foam_;
  Vec2 centre_;
};

// ---------------------------------------------------------------------------------------------
// Per-leg gait and swing state.
// ---------------------------------------------------------------------------------------------
struct LegState {
  Vec3 x = Vec3::Zero();  // foot centre, world [m]
  Vec3 v = Vec3::Zero();  // [m/s]
  Vec3 a = Vec3::Zero();  // last acceleration [m/s^2]
  Vec3 F_ground = Vec3::Zero();
  Vec3 F_leg = Vec3::Zero();  // force the leg applies on the foot mass
  Vec3 F_cmd = Vec3::Zero();  // commanded ground force (held over the 1 ms control period)
  FootGround ground;
  bool stance = true;
  bool latched = false;       // stance contact point recorded
  Vec3 x_contact = Vec3::Zero();
  double share = 1.0;  // load share weight s in (0, 1]
  bool loading = false;  // first half of the stance
  // §3 hand-over: times of the scheduled touchdown, of the detected contact and of the start of
  // this leg's unloading (once every newer stance leg is in contact).
  double t_stance = -1e300, t_contact = 0.0, t_handover = 0.0;
  bool handover = false;
  // swing
  double t_lo = 0.0, T_sw = 0.0;
  Vec3 x_lo = Vec3::Zero();
  Vec3 x_td = Vec3::Zero();
  Quintic zup, zdown;
  double z_apex = 0.0;
  LegVector q;  // last IK solution (warm start)
};

}  // namespace

// ---------------------------------------------------------------------------------------------
// Enum helpers and options
// ---------------------------------------------------------------------------------------------
Terrain parseTerrain(std::string_view s) {
  if (s == "rigid") return Terrain::kRigid;
  if (s == "soft") return Terrain::kSoft;
  if (s == "mixed") return Terrain::kMixed;
  badOption("terrain '" + std::string(s) + "': expected rigid, soft or mixed");
}
Motion parseMotion(std::string_view s) {
  if (s == "trot_in_place") return Motion::kTrotInPlace;
  if (s == "forward_backward") return Motion::kForwardBackward;
  if (s == "side_to_side") return Motion::kSideToSide;
  if (s == "yaw") return Motion::kYaw;
  if (s == "mixed") return Motion::kMixed;
  badOption("motion '" + std::string(s) + "': expected trot_in_place, forward_backward, side_to_side, yaw or mixed");
}
ImuGrade parseImuGrade(std::string_view s) {
  if (s == "kvh1775") return ImuGrade::kKvh1775;
  if (s == "gx5") return ImuGrade::kGx5;
  badOption("imu '" + std::string(s) + "': expected kvh1775 or gx5");
}
std::string_view toString(Terrain t) {
  switch (t) {
    case Terrain::kRigid: return "rigid";
    case Terrain::kSoft: return "soft";
    case Terrain::kMixed: return "mixed";
  }
  return "?";
}
std::string_view toString(Motion m) {
  switch (m) {
    case Motion::kTrotInPlace: return "trot_in_place";
    case Motion::kForwardBackward: return "forward_backward";
    case Motion::kSideToSide: return "side_to_side";
    case Motion::kYaw: return "yaw";
    case Motion::kMixed: return "mixed";
  }
  return "?";
}
std::string_view toString(ImuGrade g) {
  switch (g) {
    case ImuGrade::kKvh1775: return "kvh1775";
    case ImuGrade::kGx5: return "gx5";
  }
  return "?";
}

ImuNoise imuNoiseFor(ImuGrade grade) {
  constexpr double kDeg = kPi / 180.0;
  constexpr double kMg = 9.80665e-3;
  // Bias instability B is turned into a random-walk density B / sqrt(T_c), T_c = 100 s, and a
  // turn-on bias of 10 B (a choice: the datasheets give no turn-on figure). §7.
  const double tc = std::sqrt(100.0);
  ImuNoise n;
  if (grade == ImuGrade::kKvh1775) {
    n.gyro_noise_density = 3.5e-6;
    const double bg = 0.05 * kDeg / 3600.0;
    n.gyro_bias_walk = bg / tc;
    n.gyro_turn_on_bias = 10 * bg;
    n.acc_noise_density = 1.2e-3;
    const double ba = 0.05 * kMg;
    n.acc_bias_walk = ba / tc;
    n.acc_turn_on_bias = 10 * ba;
  } else {
    n.gyro_noise_density = 0.005 * kDeg;
    const double bg = 8.0 * kDeg / 3600.0;
    n.gyro_bias_walk = bg / tc;
    n.gyro_turn_on_bias = 10 * bg;
    n.acc_noise_density = 25e-6 * 9.80665;
    const double ba = 0.04 * kMg;
    n.acc_bias_walk = ba / tc;
    n.acc_turn_on_bias = 10 * ba;
  }
  return n;
}

void SimOptions::validate() const {
  auto positive = [](double v, const char* name) {
    if (!(std::isfinite(v) && v > 0.0)) badOption(std::string(name) + " must be finite and > 0");
  };
  auto nonneg = [](double v, const char* name) {
    if (!(std::isfinite(v) && v >= 0.0)) badOption(std::string(name) + " must be finite and >= 0");
  };
  positive(duration_s, "duration_s");
  if (duration_s > 24 * 3600.0) badOption("duration_s must be at most one day");
  positive(step_frequency_hz, "step_frequency_hz");
  if (step_frequency_hz > 4.0) badOption("step_frequency_hz must be at most 4 Hz");
  if (!(duty_factor > 0.5 && duty_factor < 0.9)) badOption("duty_factor must be in (0.5, 0.9) for a trot");
  if (!(step_height_m > 0.0 && step_height_m <= 0.3)) badOption("step_height_m must be in (0, 0.3]");
  nonneg(settle_s, "settle_s");
  positive(load_ramp_s, "load_ramp_s");
  positive(unload_ramp_s, "unload_ramp_s");
  if (unload_ramp_s > duty_factor / step_frequency_hz - 0.5 / step_frequency_hz + 1e-12)
    badOption("unload_ramp_s must not exceed the four-leg support time");
  if (load_ramp_s > 0.4 * duty_factor / step_frequency_hz) badOption("load_ramp_s must be at most 40% of the stance time");
  nonneg(touchdown_speed_mps, "touchdown_speed_mps");
  if (!(handover_load_fraction >= 0.0 && handover_load_fraction <= 0.9)) badOption("handover_load_fraction must be in [0, 0.9]");
  positive(gravity_mps2, "gravity_mps2");
  positive(foot_mass_kg, "foot_mass_kg");
  positive(structure_freq_hz, "structure_freq_hz");
  nonneg(structure_damping, "structure_damping");
  positive(structure_mass_kg, "structure_mass_kg");
  positive(swing_stiffness_npm, "swing_stiffness_npm");
  nonneg(swing_damping_nspm, "swing_damping_nspm");
  nonneg(stance_damping_nspm, "stance_damping_nspm");
  nonneg(stance_stiffness_npm, "stance_stiffness_npm");
  nonneg(placement_gain_s, "placement_gain_s");
  nonneg(placement_position_gain, "placement_position_gain");
  nonneg(height_m, "height_m");
  for (double g : {kp_height, kd_height, kp_xy, kd_xy, kp_att, kd_att}) nonneg(g, "controller gains");
  positive(friction_coeff, "friction_coeff");
  nonneg(min_normal_force_n, "min_normal_force_n");
  nonneg(touchdown_normal_force_n, "touchdown_normal_force_n");
  nonneg(touchdown_force_hold_s, "touchdown_force_hold_s");
  if (!(std::isfinite(ground_stiffness_npm) && ground_stiffness_npm >= 1e5)) badOption("ground_stiffness_npm must be >= 1e5 N/m");
  nonneg(ground_damping_nspm, "ground_damping_nspm");
  positive(ground_shear_stiffness_npm, "ground_shear_stiffness_npm");
  nonneg(ground_shear_damping_nspm, "ground_shear_damping_nspm");
  positive(ground_friction, "ground_friction");
  positive(foam_size_x_m, "foam_size_x_m");
  positive(foam_size_y_m, "foam_size_y_m");
  positive(foam_height_m, "foam_height_m");
  positive(foam_stiffness_npm, "foam_stiffness_npm");
  nonneg(foam_densification, "foam_densification");
  nonneg(foam_compression_damping_nspm, "foam_compression_damping_nspm");
  positive(foam_relaxing_stiffness_npm, "foam_relaxing_stiffness_npm");
  positive(foam_relaxing_damping_nspm, "foam_relaxing_damping_nspm");
  positive(foam_shear_stiffness_npm, "foam_shear_stiffness_npm");
  nonneg(foam_shear_damping_nspm, "foam_shear_damping_nspm");
  positive(foam_friction, "foam_friction");
  if (substeps < 1 || substeps > 50) badOption("substeps must be in [1, 50]");
  positive(encoder_abs_counts, "encoder_abs_counts");
  nonneg(encoder_abs_noise_rad, "encoder_abs_noise_rad");
  positive(encoder_inc_counts, "encoder_inc_counts");
  positive(qd_filter_hz, "qd_filter_hz");
  nonneg(torque_noise_nm, "torque_noise_nm");
  nonneg(mocap_position_noise_m, "mocap_position_noise_m");
  nonneg(mocap_attitude_noise_rad, "mocap_attitude_noise_rad");
  // Explicit stiff contact with semi-implicit Euler: omega h must stay well below 2.
  const double h = kSampleDt / substeps;
  if (std::sqrt(ground_stiffness_npm / foot_mass_kg) * h > 0.5)
    badOption("ground_stiffness_npm too stiff for the sub-step: need sqrt(k / m_foot) * h <= 0.5");
}

// ---------------------------------------------------------------------------------------------
// The simulation
// ---------------------------------------------------------------------------------------------
SimResult simulate(const SimOptions& o, const std::function<void(double)>& progress) {
  o.validate();
  auto model = std::make_shared<const RobotModel>(loadShippedRobot("hyq"));
  const int L = model->numLegs();
  if (L > kMaxLegs) badOption("the simulator supports at most 8 legs");
  for (const Leg& leg : model->legs())
    if (leg.dof != 3) badOption("the simulator needs 3-dof legs (leg " + leg.name + ")");
  const std::string imu_name(toString(o.imu));
  const ImuMount* mount = model->imu(imu_name);
  if (mount == nullptr) badOption("the robot has no IMU named " + imu_name);
  const ImuExtrinsics ext{mount->R_b_imu, mount->p_b_imu};
  const ImuNoise imu_noise = imuNoiseFor(o.imu);

  const Vec3 g_w(0, 0, -o.gravity_mps2);
  const double h = kSampleDt / o.substeps;
  const auto n_samples = static_cast<std::size_t>(std::llround(o.duration_s / kSampleDt)) + 1;
  const double T = 1.0 / o.step_frequency_hz;
  const double T_st = o.duty_factor * T;
  const double T_sw = T - T_st;

  // §1 Lumped trunk: base + every leg link at the nominal stance, minus the foot masses.
  std::vector<Vec3> p_b_nom(static_cast<std::size_t>(L));
  BodyInertia trunk = model->baseInertia();
  for (int l = 0; l < L; ++l) {
    const Leg& leg = model->leg(l);
    LegWorkspace ws;
    p_b_nom[static_cast<std::size_t>(l)] = legForwardKinematics(leg, leg.q_nominal, ws);
    for (int i = 0; i < leg.dof; ++i) {
      const auto k = static_cast<std::size_t>(i);
      Isometry3 T_b_i = Isometry3::Identity();
      T_b_i.linear() = ws.R_b_i[k];
      T_b_i.translation() = ws.p_b_i[k];
      trunk = trunk.combinedWith(leg.links[k].inertia, T_b_i);
    }
    BodyInertia foot;
    foot.mass = -o.foot_mass_kg;
    foot.com = p_b_nom[static_cast<std::size_t>(l)];
    trunk = trunk.combinedWith(foot, Isometry3::Identity());
  }
  const double M = trunk.mass;
  if (!(M > 0.0)) badOption("foot_mass_kg leaves no trunk mass");
  const Vec3 c_b = trunk.com;
  const Mat3 I_o = trunk.inertia_com + M * (c_b.squaredNorm() * Mat3::Identity() - c_b * c_b.transpose());
  Mat6 spatial;
  spatial << M * Mat3::Identity(), -M * skew(c_b), M * skew(c_b), I_o;
  const Mat6 spatial_inv = spatial.inverse();
  double nominal_height = 0.0;
  for (const Vec3& p : p_b_nom) nominal_height -= p.z() / L;
  const double height_ref = o.height_m > 0.0 ? o.height_m : nominal_height;

  // Terrain layout.
  const bool has_foam = o.terrain != Terrain::kRigid;
  const double foam_x = o.terrain == Terrain::kMixed ? 1.9 : 0.0;
  const TerrainModel terrain(o, has_foam, Vec2(foam_x, 0.0));
  const MotionPlan plan(o, foam_x);

  // Gait: legs in diagonal pairs. Pair A = {LF, RH} (or every leg whose name matches the
  // diagonal pattern; by default legs 0 and 3), pair B = the others, half a period later.
  std::vector<double> phase_offset(static_cast<std::size_t>(L), 0.0);
  for (int l = 0; l < L; ++l) {
    const std::string& n = model->leg(l).name;
    const bool pairA = (n == "LF" || n == "RH") || (n != "RF" && n != "LH" && (l % 4 == 0 || l % 4 == 3));
    // At the end of settling, pair A starts its swing and pair B is in mid-stance.
    phase_offset[static_cast<std::size_t>(l)] = pairA ? o.duty_factor : o.duty_factor - 0.5;
  }

  // ---- state -----------------------------------------------------------------------------
  const double r_foot = model->leg(0).foot_radius;
  const double static_leg_load = (M * o.gravity_mps2) / L;
  double z_foot0;
  if (o.terrain == Terrain::kSoft) {
    const double d0 = terrain.foamCompressionFor(static_leg_load + o.foot_mass_kg * o.gravity_mps2);
    z_foot0 = o.foam_height_m - d0 + r_foot;
  } else {
    z_foot0 = r_foot - (static_leg_load + o.foot_mass_kg * o.gravity_mps2) / o.ground_stiffness_npm;
  }
  Vec3 p_w_b(0, 0, z_foot0 + height_ref);
  Vec3 v_w_b = Vec3::Zero();
  Mat3 R_w_b = Mat3::Identity();
  Vec3 omega_b = Vec3::Zero();
  std::vector<LegState> legs(static_cast<std::size_t>(L));
  for (int l = 0; l < L; ++l) {
    LegState& s = legs[static_cast<std::size_t>(l)];
    s.x = p_w_b + p_b_nom[static_cast<std::size_t>(l)];
    s.x.z() = z_foot0;
    s.q = model->leg(l).q_nominal;
    s.ground.dent_xy = s.x.head<2>();
    if (o.terrain == Terrain::kSoft) s.ground.y = o.foam_height_m - (z_foot0 - r_foot);  // relaxed: u = d
    s.F_cmd = Vec3(0, 0, static_leg_load);
  }
  double z_ground_est = z_foot0;  // low-passed stance-foot height, the height reference
  const double wn_s = 2 * kPi * o.structure_freq_hz;
  double eta = ((M + L * o.foot_mass_kg) * o.gravity_mps2) / (o.structure_mass_kg * wn_s * wn_s);  // static sag
  double eta_d = 0.0;

  // ---- outputs ---------------------------------------------------------------------------
  SimResult res;
  SimTruth& tr = res.truth;
  data::Dataset& ds = res.dataset;
  const int nj = model->numJoints();
  const auto NL = static_cast<std::size_t>(L);
  tr.t.resize(n_samples);
  tr.p_w_b.resize(n_samples);
  tr.R_w_b.resize(n_samples);
  tr.v_w_b.resize(n_samples);
  tr.omega_b.resize(n_samples);
  tr.domega_b.resize(n_samples);
  tr.a_w_b.resize(n_samples);
  tr.mount_deflection_m.resize(n_samples);
  tr.mount_deflection_rate_mps.resize(n_samples);
  tr.q.resize(nj, static_cast<Eigen::Index>(n_samples));
  tr.qd.resize(nj, static_cast<Eigen::Index>(n_samples));
  tr.qdd.resize(nj, static_cast<Eigen::Index>(n_samples));
  for (auto* v : {&tr.p_w_foot, &tr.v_w_foot, &tr.F_w_foot}) v->assign(NL, std::vector<Vec3>(n_samples));
  for (auto* v : {&tr.contact, &tr.on_foam, &tr.scheduled_stance}) v->assign(NL, std::vector<std::uint8_t>(n_samples));
  ds.robot = model;
  ds.imu.t.resize(n_samples);
  ds.imu.gyro.resize(n_samples);
  ds.imu.acc.resize(n_samples);
  ds.joints.t.resize(n_samples);
  ds.joints.q.resize(nj, static_cast<Eigen::Index>(n_samples));
  ds.joints.qd.resize(nj, static_cast<Eigen::Index>(n_samples));
  ds.joints.tau.resize(nj, static_cast<Eigen::Index>(n_samples));
  data::GroundTruthStream gt;
  data::ContactStream cs;
  for (const Leg& leg : model->legs()) cs.feet.push_back(leg.name);
  cs.t.resize(n_samples);
  cs.contact.resize(L, static_cast<Eigen::Index>(n_samples));
  cs.force_w.resize(3 * L, static_cast<Eigen::Index>(n_samples));

  // ---- noise sources (§7) ------------------------------------------------------------------
  NoiseSource n_gyro(o.seed, 1), n_acc(o.seed, 2), n_gyro_bias(o.seed, 3), n_acc_bias(o.seed, 4);
  NoiseSource n_turn_on(o.seed, 5), n_enc(o.seed, 6), n_tau(o.seed, 7), n_mocap(o.seed, 8);
  const bool noisy = o.sensor_noise;
  const double fs = 1.0 / kSampleDt;
  Vec3 b_gyro = noisy ? Vec3(imu_noise.gyro_turn_on_bias * n_turn_on.vec3()) : Vec3::Zero();
  Vec3 b_acc = noisy ? Vec3(imu_noise.acc_turn_on_bias * n_turn_on.vec3()) : Vec3::Zero();
  const double res_abs = 2 * kPi / o.encoder_abs_counts;
  const double res_inc = 2 * kPi / o.encoder_inc_counts;
  Eigen::VectorXd q_abs0(nj), q_true0(nj), q_meas_prev(nj), qd_filt = Eigen::VectorXd::Zero(nj);
  const double alpha_qd = 1.0 - std::exp(-2 * kPi * o.qd_filter_hz * kSampleDt);

  // ---- helpers ---------------------------------------------------------------------------
  LegWorkspace ws;
  std::array<Vec3, kMaxLegs> leg_on_trunk{};  // force each leg applies on the trunk, world
  Vec3 a_w_b = Vec3::Zero(), domega_b = Vec3::Zero();
  double eta_acc = 0.0;
  Vec3 gyro_sum = Vec3::Zero(), acc_sum = Vec3::Zero();
  int sum_count = 0;

  // Scheduled stance or swing of leg l at time t; `share` is the schedule's bound on the load
  // share, which is zero at lift-off (§3).
  auto schedule = [&](double t, int l, bool& stance, double& share, double& phase_time, bool& loading) {
    loading = false;
    if (t < o.settle_s) {
      stance = true;
      share = 1.0;
      phase_time = t;
      return;
    }
    double ph = (t - o.settle_s) / T + phase_offset[static_cast<std::size_t>(l)];
    ph -= std::floor(ph);
    if (ph < o.duty_factor) {
      stance = true;
      phase_time = ph * T;  // time since touchdown
      loading = phase_time < 0.5 * T_st;
      share = smoothstep((T_st - phase_time) / o.unload_ramp_s);
    } else {
      stance = false;
      share = 0.0;
      phase_time = (ph - o.duty_factor) * T;  // time since lift-off
    }
  };

  // Plan a swing at lift-off time t for leg l.
  auto planSwing = [&](double t, int l) {
    LegState& s = legs[static_cast<std::size_t>(l)];
    s.t_lo = t;
    s.T_sw = T_sw;
    s.x_lo = s.x;
    // Foot placement: the hip where the plan puts the base at mid-stance of the coming stance,
    // plus feedback on the velocity error, whose desired velocity includes a pull towards the
    // planned position (Raibert-style; §3).
    const double t_mid = t + T_sw + 0.5 * T_st;
    const Reference ref_now = plan.at(t);
    const Reference ref_mid = plan.at(t_mid);
    // Heading: the actual yaw, advanced by half of the planned and of the current yaw change
    // until mid-stance.
    const double yaw_mid = yawFromRotation(R_w_b) + 0.5 * (ref_mid.p.z() - ref_now.p.z() + (t_mid - t) * (R_w_b * omega_b).z());
    const Mat3 R_yaw = rotationFromRollPitchYaw(0, 0, yaw_mid);
    const Vec3 v_err(v_w_b.x() - ref_now.v.x() - o.placement_position_gain * (ref_now.p.x() - p_w_b.x()),
                     v_w_b.y() - ref_now.v.y() - o.placement_position_gain * (ref_now.p.y() - p_w_b.y()), 0.0);
    Vec3 target = Vec3(ref_mid.p.x(), ref_mid.p.y(), 0.0) + R_yaw * p_b_nom[static_cast<std::size_t>(l)] +
                  o.placement_gain_s * v_err;
    const bool foam_target = terrain.overFoam(target);
    if (foam_target) {
      target.z() = o.foam_height_m + r_foot - 0.01;
    } else {
      target.z() = r_foot - 0.003;
    }
    s.x_td = target;
    // Apex: a step height above the higher end, but not higher than a step height above the
    // nominal foot level under the trunk (the trunk sits low on foam), and always 3 cm above
    // both ends.
    const double z_nominal = p_w_b.z() + p_b_nom[static_cast<std::size_t>(l)].z();
    s.z_apex = std::max(s.x_lo.z(), target.z()) + o.step_height_m;
    s.z_apex = std::min(s.z_apex, z_nominal + o.step_height_m);
    s.z_apex = std::max(s.z_apex, std::max(s.x_lo.z(), target.z()) + 0.03);
    s.zup = Quintic::make(s.x_lo.z(), 0.0, 0.0, s.z_apex, 0.0, 0.0, 0.5 * T_sw);
    s.zdown = Quintic::make(s.z_apex, 0.0, 0.0, target.z(), -o.touchdown_speed_mps, 0.0, 0.5 * T_sw);
  };

  auto swingReference = [&](const LegState& s, double t, Vec3& x, Vec3& v, Vec3& a) {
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
  };

  // A stance leg carries load once its contact is detected (during settling: always). Until
  // then it keeps reaching down (§3).
  auto bearing = [&](const LegState& s) {
    return s.stance && (s.latched || s.F_ground.z() > 0.0 || s.t_stance < o.settle_s);
  };

  // §3 Trunk controller: desired wrench, distributed over loaded feet (1 kHz).
  auto control = [&](double t) {
    const Reference ref = plan.at(t);
    // height reference from the loaded stance feet
    double zs = 0.0, ws_sum = 0.0;
    for (const LegState& s : legs)
      if (s.stance && s.share > 0.99) {
        zs += s.x.z();
        ws_sum += 1.0;
      }
    if (ws_sum > 0.0) z_ground_est += (zs / ws_sum - z_ground_est) * (kSampleDt / 2.0);
    const Vec3 p_des(ref.p.x(), ref.p.y(), z_ground_est + height_ref);
    const Vec3 v_des(ref.v.x(), ref.v.y(), 0.0);
    const Vec3 e_p = p_des - p_w_b;
    const Vec3 e_v = v_des - v_w_b;
    int n_swing = 0;
    for (const LegState& s : legs) n_swing += bearing(s) ? 0 : 1;
    Vec3 F_w(M * (o.kp_xy * e_p.x() + o.kd_xy * e_v.x()), M * (o.kp_xy * e_p.y() + o.kd_xy * e_v.y()),
             M * (o.kp_height * e_p.z() + o.kd_height * e_v.z()));
    F_w -= (M + n_swing * o.foot_mass_kg) * g_w;
    const Mat3 R_des = rotationFromRollPitchYaw(0, 0, ref.p.z());
    const Vec3 e_R = logSO3(R_w_b.transpose() * R_des);
    const Vec3 omega_des_b = R_w_b.transpose() * Vec3(0, 0, ref.v.z());
    const Vec3 tau_b = I_o * (o.kp_att * e_R + o.kd_att * (omega_des_b - omega_b)) + omega_b.cross(I_o * omega_b);
    const Vec3 tau_w = R_w_b * tau_b + (R_w_b * c_b).cross(F_w);  // about the base origin
    Vec6 wrench;
    wrench << F_w, tau_w;
    // Weighted minimum-norm distribution: min sum |F_i|^2 / s_i subject to sum A_i F_i = w,
    // A_i = [I; S(r_i)], regularised for the rank-5 two-foot case.
    Mat6 G = 1e-6 * Mat6::Identity();
    for (LegState& s : legs) {
      if (!bearing(s)) continue;
      Eigen::Matrix<double, 6, 3> A;
      A << Mat3::Identity(), skew(s.x - p_w_b);
      G += s.share * A * A.transpose();
    }
    const Vec6 y = G.ldlt().solve(wrench);
    for (LegState& s : legs) {
      if (!bearing(s)) {
        s.F_cmd.setZero();
        continue;
      }
      Eigen::Matrix<double, 6, 3> A;
      A << Mat3::Identity(), skew(s.x - p_w_b);
      Vec3 F = s.share * A.transpose() * y;
      // The touchdown floor holds while the new foot takes up its load (touchdown_force_hold_s
      // from its detected contact); afterwards the distribution alone decides.
      const bool pressing = s.loading && (!s.latched || t - s.t_contact < o.touchdown_force_hold_s);
      F.z() = std::max(F.z(), pressing ? o.touchdown_normal_force_n : o.min_normal_force_n);
      const double ft = F.head<2>().norm();
      const double lim = o.friction_coeff * F.z();
      if (ft > lim) F.head<2>() *= lim / ft;
      s.F_cmd = F;
    }
  };

  // Forces and accelerations of the whole system at time t (state as it is now).
  auto dynamics = [&](double t) {
    Vec3 F_tr = M * g_w;
    Vec3 tau_o = Vec3::Zero();  // about the base origin, world
    double u_struct = 0.0;
    for (int l = 0; l < L; ++l) {
      LegState& s = legs[static_cast<std::size_t>(l)];
      if (!bearing(s) && s.stance) {
        // Late contact: the foot keeps descending at the touchdown speed from the end of its
        // swing trajectory, under the swing impedance, until it touches the ground.
        Vec3 xd, vd, ad;
        swingReference(s, t, xd, vd, ad);
        xd.z() -= o.touchdown_speed_mps * (t - s.t_lo - s.T_sw);
        vd = Vec3(0, 0, -o.touchdown_speed_mps);
        ad.setZero();
        s.F_leg = o.swing_stiffness_npm * (xd - s.x) + o.swing_damping_nspm * (vd - s.v) + o.foot_mass_kg * (ad - g_w);
      } else if (s.stance) {
        // Force control plus damping of the foot's velocity relative to the trunk point at it.
        const Vec3 v_att = v_w_b + R_w_b * omega_b.cross(R_w_b.transpose() * (s.x - p_w_b));
        s.F_leg = -s.F_cmd + o.stance_damping_nspm * (v_att - s.v);
        // Stance impedance about the point where the foot made contact (it stays there on
        // rigid ground; on foam it resists the sinking foot).
        if (!s.latched && s.F_ground.z() > 0.0) {
          s.latched = true;
          s.t_contact = t;
          s.x_contact = s.x;
        }
        if (s.latched) s.F_leg += o.stance_stiffness_npm * (s.x_contact - s.x);
      } else {
        Vec3 xd, vd, ad;
        swingReference(s, t, xd, vd, ad);
        s.F_leg = o.swing_stiffness_npm * (xd - s.x) + o.swing_damping_nspm * (vd - s.v) + o.foot_mass_kg * (ad - g_w);
      }
      s.F_ground = terrain.force(s.x, s.v, r_foot, h, s.ground, res.stats.friction_slips, res.stats.max_ground_penetration_m,
                                 res.stats.max_foam_compression_m);
      s.a = (s.F_leg + s.F_ground) / o.foot_mass_kg + g_w;
      const Vec3 on_trunk = -s.F_leg;
      leg_on_trunk[static_cast<std::size_t>(l)] = on_trunk;
      F_tr += on_trunk;
      tau_o += (s.x - p_w_b).cross(on_trunk);
      // The structural mode is driven by the ground forces, which reach the trunk through the
      // (stiff) leg structure (§1).
      u_struct += (R_w_b.transpose() * s.F_ground).z();
    }
    const Vec3 F_b = R_w_b.transpose() * F_tr;
    const Vec3 tau_b = R_w_b.transpose() * tau_o;
    Vec6 rhs;
    rhs << F_b - M * omega_b.cross(omega_b.cross(c_b)), tau_b - omega_b.cross(I_o * omega_b);
    const Vec6 sol = spatial_inv * rhs;
    a_w_b = R_w_b * sol.head<3>();
    domega_b = sol.tail<3>();
    eta_acc = u_struct / o.structure_mass_kg - 2 * o.structure_damping * wn_s * eta_d - wn_s * wn_s * eta;
  };

  auto integrate = [&]() {
    v_w_b += h * a_w_b;
    p_w_b += h * v_w_b;
    omega_b += h * domega_b;
    R_w_b = R_w_b * expSO3(h * omega_b);
    eta_d += h * eta_acc;
    eta += h * eta_d;
    for (LegState& s : legs) {
      s.v += h * s.a;
      s.x += h * s.v;
    }
  };

  auto imuInstant = [&]() {
    ImuReading r = idealImuReading(ext, R_w_b, omega_b, domega_b, a_w_b, g_w);
    r.acc += ext.R_b_imu.transpose() * Vec3(0, 0, eta_acc);
    return r;
  };

  // ---- main loop -------------------------------------------------------------------------
  std::size_t progress_next = 0;
  const std::size_t progress_step = std::max<std::size_t>(1, n_samples / 100);
  Eigen::VectorXd tau_leg(3), qd_leg(3), qdd_leg(3);
  for (std::size_t k = 0; k < n_samples; ++k) {
    const double t_k = static_cast<double>(k) * kSampleDt;
    for (int j = 0; j < o.substeps; ++j) {
      const double t = t_k + j * h;
      // gait schedule
      for (int l = 0; l < L; ++l) {
        LegState& s = legs[static_cast<std::size_t>(l)];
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
        if (s.stance && !stance) {
          planSwing(t, l);
        }
        s.stance = stance;
        s.share = share;  // the schedule's bound; the hand-over below
      }
      // §3 Load hand-over, driven by contact detection: a new stance leg's share ramps in over
      // load_ramp_s from its detected contact; a leg starts to unload (over unload_ramp_s) once
      // every leg that began its stance after it is in contact and carries at least
      // handover_load_fraction of an even split of the weight over the stance legs.
      for (LegState& s : legs) {
        if (!s.stance) {
          s.share = 0.0;
          continue;
        }
        if (t < o.settle_s) continue;
        if (!s.handover) {
          int n_stance = 0;
          for (const LegState& m : legs) n_stance += m.stance ? 1 : 0;
          const double f_min = o.handover_load_fraction * M * o.gravity_mps2 / n_stance;
          bool newer = false, all_in_contact = true;
          for (const LegState& m : legs)
            if (m.stance && m.t_stance > s.t_stance) {
              newer = true;
              all_in_contact = all_in_contact && m.latched && m.F_ground.z() >= f_min;
            }
          if (newer && all_in_contact) {
            s.handover = true;
            s.t_handover = t;
          }
        }
        const double in = s.t_stance < o.settle_s ? 1.0 : (s.latched ? smoothstep((t - s.t_contact) / o.load_ramp_s) : 0.0);
        const double out = s.handover ? 1.0 - smoothstep((t - s.t_handover) / o.unload_ramp_s) : 1.0;
        s.share = std::max(1e-3, std::min({s.share, in, out}));
      }
      if (j == 0) control(t);
      dynamics(t);
      if (j == 0) {
        // ---- record sample k ----
        const ImuReading inst = imuInstant();
        Vec3 gyro = k == 0 ? inst.gyro : Vec3(gyro_sum / sum_count);
        Vec3 acc = k == 0 ? inst.acc : Vec3(acc_sum / sum_count);
        gyro_sum.setZero();
        acc_sum.setZero();
        sum_count = 0;
        if (noisy) {
          gyro += b_gyro + imu_noise.gyro_noise_density * std::sqrt(fs) * n_gyro.vec3();
          acc += b_acc + imu_noise.acc_noise_density * std::sqrt(fs) * n_acc.vec3();
          b_gyro += imu_noise.gyro_bias_walk * std::sqrt(kSampleDt) * n_gyro_bias.vec3();
          b_acc += imu_noise.acc_bias_walk * std::sqrt(kSampleDt) * n_acc_bias.vec3();
        }
        ds.imu.t[k] = t_k;
        ds.imu.gyro[k] = gyro;
        ds.imu.acc[k] = acc;

        tr.t[k] = t_k;
        tr.p_w_b[k] = p_w_b;
        tr.R_w_b[k] = R_w_b;
        tr.v_w_b[k] = v_w_b;
        tr.omega_b[k] = omega_b;
        tr.domega_b[k] = domega_b;
        tr.a_w_b[k] = a_w_b;
        tr.mount_deflection_m[k] = eta;
        tr.mount_deflection_rate_mps[k] = eta_d;
        const auto kk = static_cast<Eigen::Index>(k);
        cs.t[k] = t_k;
        ds.joints.t[k] = t_k;
        BaseMotion base;
        base.omega_b = omega_b;
        base.domega_b = domega_b;
        base.f_b = R_w_b.transpose() * (a_w_b - g_w);
        for (int l = 0; l < L; ++l) {
          const auto ul = static_cast<std::size_t>(l);
          LegState& s = legs[ul];
          const Leg& leg = model->leg(l);
          const Vec3 p_b_foot = R_w_b.transpose() * (s.x - p_w_b);
          // IK by Newton's method from the last solution (§6).
          LegJacobian J;
          Vec3 p_fk = legForwardKinematics(leg, s.q, ws, &J);
          int it = 0;
          for (; it < 30 && (p_b_foot - p_fk).norm() > 1e-13; ++it) {
            const Mat3 Jm = J;
            s.q += Jm.partialPivLu().solve(p_b_foot - p_fk);
            p_fk = legForwardKinematics(leg, s.q, ws, &J);
          }
          if ((p_b_foot - p_fk).norm() > 1e-10) ++res.stats.ik_failures;
          const Mat3 Jm = J;
          const auto lu = Jm.partialPivLu();
          const Vec3 v_rel = R_w_b.transpose() * (s.v - v_w_b) - omega_b.cross(p_b_foot);
          const Vec3 qd = lu.solve(v_rel);
          // Jdot qd by a central difference of J along qd.
          const double e = 1e-6;
          const LegVector qp = s.q + e * qd, qm = s.q - e * qd;
          const Vec3 Jdqd = (Mat3(footJacobian(leg, qp)) - Mat3(footJacobian(leg, qm))) * qd / (2 * e);
          const Vec3 a_rel = R_w_b.transpose() * (s.a - a_w_b) - 2 * omega_b.cross(v_rel) - domega_b.cross(p_b_foot) -
                             omega_b.cross(omega_b.cross(p_b_foot));
          const Vec3 qdd = lu.solve(a_rel - Jdqd);
          const Vec3 F_b = R_w_b.transpose() * s.F_ground;
          qd_leg = qd;
          qdd_leg = qdd;
          legInverseDynamics(leg, s.q, qd_leg, qdd_leg, base, ws, tau_leg, &F_b);
          for (int i = 0; i < 3; ++i) {
            const int jn = leg.first_joint + i;
            const double q = s.q[i];
            if (q < leg.links[static_cast<std::size_t>(i)].lower || q > leg.links[static_cast<std::size_t>(i)].upper)
              ++res.stats.joint_limit_violations;
            tr.q(jn, kk) = q;
            tr.qd(jn, kk) = qd[i];
            tr.qdd(jn, kk) = qdd[i];
            if (!noisy) {
              ds.joints.q(jn, kk) = q;
              ds.joints.qd(jn, kk) = qd[i];
              ds.joints.tau(jn, kk) = tau_leg[i];
              continue;
            }
            if (k == 0) {
              q_true0[jn] = q;
              q_abs0[jn] = res_abs * std::round((q + o.encoder_abs_noise_rad * n_enc()) / res_abs);
            }
            const double q_meas = q_abs0[jn] + res_inc * std::floor((q - q_true0[jn]) / res_inc);
            if (k > 0) qd_filt[jn] += alpha_qd * ((q_meas - q_meas_prev[jn]) / kSampleDt - qd_filt[jn]);
            q_meas_prev[jn] = q_meas;
            ds.joints.q(jn, kk) = q_meas;
            ds.joints.qd(jn, kk) = qd_filt[jn];
            ds.joints.tau(jn, kk) = tau_leg[i] + o.torque_noise_nm * n_tau();
          }
          tr.p_w_foot[ul][k] = s.x;
          tr.v_w_foot[ul][k] = s.v;
          tr.F_w_foot[ul][k] = s.F_ground;
          const bool in_contact = s.F_ground.z() > 0.0;
          tr.contact[ul][k] = in_contact ? 1 : 0;
          tr.on_foam[ul][k] = terrain.overFoam(s.x) ? 1 : 0;
          tr.scheduled_stance[ul][k] = s.stance ? 1 : 0;
          cs.contact(l, kk) = in_contact ? 1 : 0;
          cs.force_w.block<3, 1>(3 * l, kk) = s.F_ground;
        }
        if (k % kMocapDecimation == 0) {
          gt.t.push_back(t_k);
          Vec3 p = p_w_b;
          Mat3 R = R_w_b;
          if (noisy) {
            p += o.mocap_position_noise_m * n_mocap.vec3();
            R = R * expSO3(o.mocap_attitude_noise_rad * n_mocap.vec3());
          }
          gt.p_w_b.push_back(p);
          gt.q_w_b.push_back(quaternionFromRotation(R));
          gt.v_w_b.push_back(v_w_b);
        }
        if (k + 1 == n_samples) break;
      }
      // IMU mean over the sample period: the reading at the start of each sub-step, with the
      // angular rate the rotation update uses (§7).
      ImuReading r = idealImuReading(ext, R_w_b, omega_b, domega_b, a_w_b, g_w);
      r.acc += ext.R_b_imu.transpose() * Vec3(0, 0, eta_acc);
      acc_sum += r.acc;
      integrate();
      gyro_sum += ext.R_b_imu.transpose() * omega_b;
      ++sum_count;
    }
    if (progress && k >= progress_next) {
      progress(static_cast<double>(k) / static_cast<double>(n_samples));
      progress_next += progress_step;
    }
  }
  res.stats.samples = n_samples;
  if (progress) progress(1.0);

  // ---- meta ------------------------------------------------------------------------------
  data::DatasetMeta& meta = ds.meta;
  meta.robot = "hyq";
  meta.imu_name = imu_name;
  meta.R_b_imu = mount->R_b_imu;
  meta.p_b_imu = mount->p_b_imu;
  meta.terrain = std::string(toString(o.terrain));
  if (o.terrain == Terrain::kMixed) {
    // Segments: soft while the base origin is over the block.
    std::string cur;
    for (std::size_t k = 0; k < n_samples; ++k) {
      const std::string lab = terrain.overFoam(tr.p_w_b[k]) ? "soft" : "rigid";
      if (lab != cur) {
        if (!meta.segments.empty()) meta.segments.back().t_end = tr.t[k];
        meta.segments.push_back({tr.t[k], tr.t[k], lab});
        cur = lab;
      }
    }
    meta.segments.back().t_end = tr.t.back() + kSampleDt;
  }
  std::ostringstream desc;
  desc << "proprio simulate: HyQ " << toString(o.motion) << " on " << toString(o.terrain) << " terrain, "
       << o.step_frequency_hz << " Hz trot, duty " << o.duty_factor << ", " << o.duration_s << " s, seed " << o.seed;
  meta.description = desc.str();
  auto num = [](double v) {
    char buf[64];
    const auto end = std::to_chars(buf, buf + sizeof buf, v).ptr;  // shortest round trip
    return std::string(buf, end);
  };
  meta.source = {{"generator", "proprio simulate"},
                 {"terrain", std::string(toString(o.terrain))},
                 {"motion", std::string(toString(o.motion))},
                 {"duration_s", num(o.duration_s)},
                 {"seed", std::to_string(o.seed)},
                 {"imu", imu_name},
                 {"sensor_noise", o.sensor_noise ? "true" : "false"},
                 {"step_frequency_hz", num(o.step_frequency_hz)},
                 {"duty_factor", num(o.duty_factor)},
                 {"step_height_m", num(o.step_height_m)},
                 {"ground_stiffness_npm", num(o.ground_stiffness_npm)},
                 {"foam_stiffness_npm", num(o.foam_stiffness_npm)},
                 {"foam_block_m", num(o.foam_size_x_m) + " x " + num(o.foam_size_y_m) + " x " + num(o.foam_height_m)},
                 {"foam_centre_w_m", has_foam ? num(foam_x) + " 0" : "none"},
                 {"joint_limit_violations", std::to_string(res.stats.joint_limit_violations)}};
  ds.groundtruth = std::move(gt);
  ds.contacts = std::move(cs);
  return res;
}

}  // namespace proprio::sim
