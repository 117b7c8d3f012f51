// The home-made engine: a lumped trunk with point-mass feet (SIMULATION.md §1-9). Section
// numbers in the comments (§n) refer to that file. The simulator is a class whose steps have
// names: every sub-step runs gaitStep -> control (1 kHz) -> contactDynamics -> (recordSample,
// 1 kHz) -> accumulateImu -> integrate. The gait, the trunk controller, the sensors and the log
// are shared with the MuJoCo engine (trot.hpp, sensors.hpp, log.hpp).
#include "proprio/sim/simulator.hpp"

#include <Eigen/Cholesky>
#include <Eigen/LU>
#include <algorithm>
#include <array>
#include <cmath>
#include <memory>
#include <sstream>

#include "home_ground.hpp"
#include "log.hpp"
#include "proprio/core/error.hpp"
#include "proprio/core/imu.hpp"
#include "proprio/core/leg_kinematics.hpp"
#include "proprio/core/robot_loader.hpp"
#include "proprio/legged/compliance.hpp"
#include "proprio/legged/leg_odometry.hpp"
#include "trot.hpp"

namespace proprio::sim {

namespace detail {
SimResult simulateMujoco(const SimOptions& o, const std::function<void(double)>& progress,
                         std::shared_ptr<const RobotModel> robot);
}

namespace {

using namespace detail;

constexpr int kMaxLegs = 8;

[[noreturn]] void badOption(const std::string& msg) { throw InputError(ErrorKind::kBadOption, "<sim options>", 0, 0, msg); }

// Per-leg state of the home engine: the shared gait state plus the point-mass foot.
struct LegState : LegGait {
  Vec3 a = Vec3::Zero();      // last acceleration [m/s^2]
  Vec3 F_leg = Vec3::Zero();  // force the leg applies on the foot mass
  FootGround ground;
  // Rolling of the spherical foot (§4): the foot's world angular velocity from the last sample's
  // IK [rad/s] and how far the centre has rolled since the foot touched the ground [m].
  Vec3 omega_foot_w = Vec3::Zero();
  Vec3 rolled = Vec3::Zero();
  Vec3 v_roll = Vec3::Zero();  // the centre's rolling rate at this sub-step [m/s]
  // A slip event (§13): how far the ground under the foot has slid since the foot touched it [m]
  // and its velocity at this sub-step [m/s].
  Vec3 slid = Vec3::Zero();
  Vec3 v_ground = Vec3::Zero();
  LegVector q;  // last IK solution (warm start)
};

// ---------------------------------------------------------------------------------------------
// The home-made simulator
// ---------------------------------------------------------------------------------------------
class HomeSimulator {
 public:
  explicit HomeSimulator(const SimOptions& o);
  SimResult run(const std::function<void(double)>& progress);

 private:
  // Set-up (§1, §3, §7).
  void buildTrunk();
  void initialState();
  // Named steps of one sub-step at time t.
  void gaitStep(double t);          // §3 schedule, swing planning at lift-off, load hand-over
  void control(double t);           // §3 trunk wrench and its distribution (1 kHz)
  void contactDynamics(double t);   // §1, §3-5 leg forces, ground forces, accelerations
  void recordSample(std::size_t k, double t_k);  // §6-7 IMU, joints (IK, ID), truth, mocap (1 kHz)
  void accumulateImu();             // §7 the IMU mean over the sample period
  void integrate();                 // §1 semi-implicit Euler
  void writeLegacyMeta();           // meta.yaml of the legacy terrain/motion runs
  ImuReading imuInstant() const;
  std::vector<LegGait*> gaitLegs();

  const SimOptions& o_;
  Scenario scenario_;
  std::shared_ptr<const RobotModel> model_;
  int L_ = 0;
  std::string imu_name_;
  const ImuMount* mount_ = nullptr;
  ImuExtrinsics ext_;
  Vec3 g_w_;
  double h_ = 0.0;
  std::size_t n_samples_ = 0;
  // §1 lumped trunk
  std::vector<Vec3> p_b_nom_;
  double M_ = 0.0;
  Vec3 c_b_ = Vec3::Zero();
  Mat3 I_o_ = Mat3::Zero();
  Mat6 spatial_inv_ = Mat6::Zero();
  double height_ref_ = 0.0;
  double r_foot_ = 0.0;
  double wn_s_ = 0.0;
  // terrain, plan, gait, controller
  std::unique_ptr<HomeGround> ground_;
  std::unique_ptr<MotionPlan> plan_;
  std::unique_ptr<TrotGait> gait_;
  std::unique_ptr<TrunkController> trunk_;
  std::unique_ptr<EventSchedule> events_;  // §13
  // state
  BaseState base_;
  std::vector<LegState> legs_;
  double eta_ = 0.0, eta_d_ = 0.0;  // structural mode
  Vec3 a_w_b_ = Vec3::Zero(), domega_b_ = Vec3::Zero();
  double eta_acc_ = 0.0;
  GroundCounters counters_;
  // IMU mean
  Vec3 gyro_sum_ = Vec3::Zero(), acc_sum_ = Vec3::Zero();
  int sum_count_ = 0;
  // outputs
  SimResult res_;
  std::unique_ptr<SensorModel> sensors_;
  LegWorkspace ws_;
};

HomeSimulator::HomeSimulator(const SimOptions& o) : o_(o) {
  o.validate();
  scenario_ = resolveScenario(o);
  model_ = std::make_shared<const RobotModel>(loadShippedRobot("hyq"));
  L_ = model_->numLegs();
  if (L_ > kMaxLegs) badOption("the simulator supports at most 8 legs");
  for (const Leg& leg : model_->legs())
    if (leg.dof != 3) badOption("the simulator needs 3-dof legs (leg " + leg.name + ")");
  imu_name_ = std::string(toString(o.imu));
  mount_ = model_->imu(imu_name_);
  if (mount_ == nullptr) badOption("the robot has no IMU named " + imu_name_);
  ext_ = ImuExtrinsics{mount_->R_b_imu, mount_->p_b_imu};
  g_w_ = Vec3(0, 0, -o.gravity_mps2);
  h_ = kSampleDt / o.substeps;
  {
    std::vector<std::string> leg_names;
    for (const Leg& leg : model_->legs()) leg_names.push_back(leg.name);
    events_ = std::make_unique<EventSchedule>(o.events, leg_names);
  }
  n_samples_ = static_cast<std::size_t>(std::llround(o.duration_s / kSampleDt)) + 1;
  buildTrunk();
  ground_ = std::make_unique<HomeGround>(o, scenario_);
  plan_ = std::make_unique<MotionPlan>(scenario_.motion, o.settle_s);
  r_foot_ = model_->leg(0).foot_radius;
  gait_ = std::make_unique<TrotGait>(o, scenario_.following, *plan_, *model_, p_b_nom_,
                                     [this](const Vec3& target) { return ground_->touchdownZ(target, r_foot_); });
  initialState();
  allocateLog(res_, model_, n_samples_);
  res_.scenario = scenario_;
  sensors_ = std::make_unique<SensorModel>(sensorSpec(o), model_->numJoints(), o.seed);
}

// §1 Lumped trunk: base + every leg link at the nominal stance, minus the foot masses.
void HomeSimulator::buildTrunk() {
  p_b_nom_.assign(static_cast<std::size_t>(L_), Vec3::Zero());
  BodyInertia trunk = model_->baseInertia();
  for (int l = 0; l < L_; ++l) {
    const Leg& leg = model_->leg(l);
    LegWorkspace ws;
    p_b_nom_[static_cast<std::size_t>(l)] = legForwardKinematics(leg, leg.q_nominal, ws);
    for (int i = 0; i < leg.dof; ++i) {
      const auto k = static_cast<std::size_t>(i);
      Isometry3 T_b_i = Isometry3::Identity();
      T_b_i.linear() = ws.R_b_i[k];
      T_b_i.translation() = ws.p_b_i[k];
      trunk = trunk.combinedWith(leg.links[k].inertia, T_b_i);
    }
    BodyInertia foot;
    foot.mass = -o_.foot_mass_kg;
    foot.com = p_b_nom_[static_cast<std::size_t>(l)];
    trunk = trunk.combinedWith(foot, Isometry3::Identity());
  }
  M_ = trunk.mass;
  if (!(M_ > 0.0)) badOption("foot_mass_kg leaves no trunk mass");
  c_b_ = trunk.com;
  I_o_ = trunk.inertia_com + M_ * (c_b_.squaredNorm() * Mat3::Identity() - c_b_ * c_b_.transpose());
  Mat6 spatial;
  spatial << M_ * Mat3::Identity(), -M_ * skew(c_b_), M_ * skew(c_b_), I_o_;
  spatial_inv_ = spatial.inverse();
  double nominal_height = 0.0;
  for (const Vec3& p : p_b_nom_) nominal_height -= p.z() / L_;
  height_ref_ = o_.height_m > 0.0 ? o_.height_m : nominal_height;
}

// The robot at rest on its feet at the nominal stance, the foam under it relaxed.
void HomeSimulator::initialState() {
  const double static_leg_load = (M_ * o_.gravity_mps2) / L_;
  const double load = static_leg_load + o_.foot_mass_kg * o_.gravity_mps2;
  FootGround g0;
  const double z_foot0 = ground_->restingFootZ(Vec3::Zero(), r_foot_, load, g0);
  base_.p_w_b = Vec3(0, 0, z_foot0 + height_ref_);
  legs_.assign(static_cast<std::size_t>(L_), LegState{});
  for (int l = 0; l < L_; ++l) {
    LegState& s = legs_[static_cast<std::size_t>(l)];
    s.x = base_.p_w_b + p_b_nom_[static_cast<std::size_t>(l)];
    s.x.z() = z_foot0;
    s.q = model_->leg(l).q_nominal;
    s.ground.dent_xy = s.x.head<2>();
    s.ground.y = g0.y;
    s.ground.foam_contact = g0.foam_contact;
    s.F_cmd = Vec3(0, 0, static_leg_load);
  }
  trunk_ = std::make_unique<TrunkController>(o_, scenario_.following, M_, c_b_, I_o_, height_ref_, z_foot0);
  wn_s_ = 2 * kPi * o_.structure_freq_hz;
  eta_ = ((M_ + L_ * o_.foot_mass_kg) * o_.gravity_mps2) / (o_.structure_mass_kg * wn_s_ * wn_s_);  // static sag
  eta_d_ = 0.0;
}

std::vector<LegGait*> HomeSimulator::gaitLegs() {
  std::vector<LegGait*> out;
  for (LegState& s : legs_) out.push_back(&s);
  return out;
}

void HomeSimulator::gaitStep(double t) {
  std::vector<LegGait*> legs = gaitLegs();
  gait_->updateSchedule(t, legs, base_);
  gait_->updateShares(t, legs, M_);
}

void HomeSimulator::control(double t) {
  std::vector<LegGait*> legs = gaitLegs();
  int n_swing = 0;
  for (const LegState& s : legs_) n_swing += gait_->bearing(s) ? 0 : 1;
  const Vec6 wrench = trunk_->wrench(plan_->at(t), base_, legs, M_ + n_swing * o_.foot_mass_kg);
  gait_->distribute(t, wrench, base_.p_w_b, legs);
}

// Forces and accelerations of the whole system at time t (state as it is now).
void HomeSimulator::contactDynamics(double t) {
  const Vec3& p_w_b = base_.p_w_b;
  const Mat3& R_w_b = base_.R_w_b;
  const Vec3& omega_b = base_.omega_b;
  Vec3 F_tr = M_ * g_w_;
  Vec3 tau_o = Vec3::Zero();  // about the base origin, world
  double u_struct = 0.0;
  for (int l = 0; l < L_; ++l) {
    LegState& s = legs_[static_cast<std::size_t>(l)];
    if (!gait_->bearing(s) && s.stance) {
      // Late contact: the foot keeps descending at the touchdown speed from the end of its
      // swing trajectory, under the swing impedance, until it touches the ground.
      Vec3 xd, vd, ad;
      TrotGait::swingReference(s, t, xd, vd, ad);
      xd.z() -= o_.touchdown_speed_mps * (t - s.t_lo - s.T_sw);
      vd = Vec3(0, 0, -o_.touchdown_speed_mps);
      ad.setZero();
      s.F_leg = o_.swing_stiffness_npm * (xd - s.x) + o_.swing_damping_nspm * (vd - s.v) + o_.foot_mass_kg * (ad - g_w_);
    } else if (s.stance) {
      // Force control plus damping of the foot's velocity relative to the trunk point at it.
      const Vec3 v_att = gait_->stanceDampingTarget(t, s.x, base_);
      s.F_leg = -s.F_cmd + o_.stance_damping_nspm * (v_att - s.v);
      // Stance impedance about the point where the foot made contact (it stays there on
      // rigid ground; on foam it resists the sinking foot).
      if (!s.latched && s.F_ground.z() > 0.0) {
        s.latched = true;
        s.t_contact = t;
        s.x_contact = s.x;
      }
      if (s.latched) s.F_leg += o_.stance_stiffness_npm * (s.x_contact - s.x);
    } else {
      Vec3 xd, vd, ad;
      TrotGait::swingReference(s, t, xd, vd, ad);
      s.F_leg = o_.swing_stiffness_npm * (xd - s.x) + o_.swing_damping_nspm * (vd - s.v) + o_.foot_mass_kg * (ad - g_w_);
    }
    // The ground acts on the contact point of the rolling sphere: the centre minus how far it has
    // rolled, moving at the centre's velocity minus the rolling rate r omega_foot x e_z
    // (legged/leg_odometry.hpp legRollingVelocity, the estimators' model of the same feet).
    // A foot sunk by d rolls with the radius of its contact cap's centre (legged::rollingRadius).
    const double sinkage = ground_->surfaceHeight(s.x) - (s.x.z() - r_foot_);
    s.v_roll = legged::legRollingVelocity(s.omega_foot_w, Vec3::UnitZ(), legged::rollingRadius(r_foot_, sinkage));
    // A slip event (§13): the contact law sees the foot relative to the sliding ground.
    s.v_ground = events_->groundVelocity_w(l, t, s.F_ground.z() > 0.0);
    s.F_ground = ground_->force(s.x - s.rolled - s.slid, s.v - s.v_roll - s.v_ground, r_foot_, h_, s.ground, counters_);
    s.a = (s.F_leg + s.F_ground) / o_.foot_mass_kg + g_w_;
    const Vec3 on_trunk = -s.F_leg;
    F_tr += on_trunk;
    tau_o += (s.x - p_w_b).cross(on_trunk);
    // The structural mode is driven by the ground forces, which reach the trunk through the
    // (stiff) leg structure (§1).
    u_struct += (R_w_b.transpose() * s.F_ground).z();
  }
  // A push (§13): the whole robot's mass times dv over the push, at the trunk's centre of mass.
  const Vec3 F_push = events_->baseForce_w(t, M_ + L_ * o_.foot_mass_kg, -g_w_.z(), base_.p_w_b.z(), base_.v_w_b.z());
  F_tr += F_push;
  tau_o += (R_w_b * c_b_).cross(F_push);
  const Vec3 F_b = R_w_b.transpose() * F_tr;
  const Vec3 tau_b = R_w_b.transpose() * tau_o;
  Vec6 rhs;
  rhs << F_b - M_ * omega_b.cross(omega_b.cross(c_b_)), tau_b - omega_b.cross(I_o_ * omega_b);
  const Vec6 sol = spatial_inv_ * rhs;
  a_w_b_ = R_w_b * sol.head<3>();
  domega_b_ = sol.tail<3>();
  eta_acc_ = u_struct / o_.structure_mass_kg - 2 * o_.structure_damping * wn_s_ * eta_d_ - wn_s_ * wn_s_ * eta_;
}

void HomeSimulator::integrate() {
  base_.v_w_b += h_ * a_w_b_;
  base_.p_w_b += h_ * base_.v_w_b;
  base_.omega_b += h_ * domega_b_;
  base_.R_w_b = base_.R_w_b * expSO3(h_ * base_.omega_b);
  eta_d_ += h_ * eta_acc_;
  eta_ += h_ * eta_d_;
  for (LegState& s : legs_) {
    s.v += h_ * s.a;
    s.x += h_ * s.v;
    if (s.F_ground.z() > 0.0) {
      s.rolled += h_ * s.v_roll;
      s.slid += h_ * s.v_ground;
    } else {
      s.rolled.setZero();
      s.slid.setZero();
    }
  }
}

ImuReading HomeSimulator::imuInstant() const {
  ImuReading r = idealImuReading(ext_, base_.R_w_b, base_.omega_b, domega_b_, a_w_b_, g_w_);
  r.acc += ext_.R_b_imu.transpose() * Vec3(0, 0, eta_acc_);
  return r;
}

// IMU mean over the sample period: the reading at the start of each sub-step, with the angular
// rate the rotation update uses (§7). The acceleration part is taken before integrate(), the
// rate after it.
void HomeSimulator::accumulateImu() {
  ImuReading r = idealImuReading(ext_, base_.R_w_b, base_.omega_b, domega_b_, a_w_b_, g_w_);
  r.acc += ext_.R_b_imu.transpose() * Vec3(0, 0, eta_acc_);
  acc_sum_ += r.acc;
}

void HomeSimulator::recordSample(std::size_t k, double t_k) {
  SimTruth& tr = res_.truth;
  data::Dataset& ds = res_.dataset;
  data::ContactStream& cs = *ds.contacts;
  const Vec3& p_w_b = base_.p_w_b;
  const Mat3& R_w_b = base_.R_w_b;
  const Vec3& omega_b = base_.omega_b;
  const ImuReading inst = imuInstant();
  Vec3 gyro = k == 0 ? inst.gyro : Vec3(gyro_sum_ / sum_count_);
  Vec3 acc = k == 0 ? inst.acc : Vec3(acc_sum_ / sum_count_);
  gyro_sum_.setZero();
  acc_sum_.setZero();
  sum_count_ = 0;
  sensors_->imu(gyro, acc);
  ds.imu.t[k] = t_k;
  ds.imu.gyro[k] = gyro;
  ds.imu.acc[k] = acc;

  tr.t[k] = t_k;
  tr.p_w_b[k] = p_w_b;
  tr.R_w_b[k] = R_w_b;
  tr.v_w_b[k] = base_.v_w_b;
  tr.omega_b[k] = omega_b;
  tr.domega_b[k] = domega_b_;
  tr.a_w_b[k] = a_w_b_;
  tr.mount_deflection_m[k] = eta_;
  tr.mount_deflection_rate_mps[k] = eta_d_;
  const auto kk = static_cast<Eigen::Index>(k);
  cs.t[k] = t_k;
  ds.joints.t[k] = t_k;
  BaseMotion base;
  base.omega_b = omega_b;
  base.domega_b = domega_b_;
  base.f_b = R_w_b.transpose() * (a_w_b_ - g_w_);
  Eigen::VectorXd tau_leg(3), qd_leg(3), qdd_leg(3);
  for (int l = 0; l < L_; ++l) {
    const auto ul = static_cast<std::size_t>(l);
    LegState& s = legs_[ul];
    const Leg& leg = model_->leg(l);
    const Vec3 p_b_foot = R_w_b.transpose() * (s.x - p_w_b);
    // IK by Newton's method from the last solution (§6).
    LegJacobian J;
    if (solveLegIk(leg, p_b_foot, s.q, ws_, J) > 1e-10) ++res_.stats.ik_failures;
    const Mat3 Jm = J;
    const auto lu = Jm.partialPivLu();
    const Vec3 v_rel = R_w_b.transpose() * (s.v - base_.v_w_b) - omega_b.cross(p_b_foot);
    const Vec3 qd = lu.solve(v_rel);
    legForwardKinematics(leg, s.q, ws_);
    Vec3 omega_foot_b = omega_b;
    for (int i = 0; i < 3; ++i) omega_foot_b += qd[i] * ws_.axis_b_i[static_cast<std::size_t>(i)];
    s.omega_foot_w = R_w_b * omega_foot_b;
    // Jdot qd by a central difference of J along qd.
    const double e = 1e-6;
    const LegVector qp = s.q + e * qd, qm = s.q - e * qd;
    const Vec3 Jdqd = (Mat3(footJacobian(leg, qp)) - Mat3(footJacobian(leg, qm))) * qd / (2 * e);
    const Vec3 a_rel = R_w_b.transpose() * (s.a - a_w_b_) - 2 * omega_b.cross(v_rel) - domega_b_.cross(p_b_foot) -
                       omega_b.cross(omega_b.cross(p_b_foot));
    const Vec3 qdd = lu.solve(a_rel - Jdqd);
    const Vec3 F_b = R_w_b.transpose() * s.F_ground;
    qd_leg = qd;
    qdd_leg = qdd;
    legInverseDynamics(leg, s.q, qd_leg, qdd_leg, base, ws_, tau_leg, &F_b);
    for (int i = 0; i < 3; ++i) {
      const int jn = leg.first_joint + i;
      const double q = s.q[i];
      if (q < leg.links[static_cast<std::size_t>(i)].lower || q > leg.links[static_cast<std::size_t>(i)].upper)
        ++res_.stats.joint_limit_violations;
      tr.q(jn, kk) = q;
      tr.qd(jn, kk) = qd[i];
      tr.qdd(jn, kk) = qdd[i];
      sensors_->joint(k, jn, q, qd[i], tau_leg[i], ds.joints.q(jn, kk), ds.joints.qd(jn, kk), ds.joints.tau(jn, kk));
    }
    tr.p_w_foot[ul][k] = s.x;
    tr.v_w_foot[ul][k] = s.v;
    tr.F_w_foot[ul][k] = s.F_ground;
    const bool in_contact = s.F_ground.z() > 0.0;
    tr.contact[ul][k] = in_contact ? 1 : 0;
    tr.on_foam[ul][k] = ground_->overFoam(s.x) ? 1 : 0;
    tr.scheduled_stance[ul][k] = s.stance ? 1 : 0;
    tr.terrain[ul][k] = static_cast<std::uint8_t>(scenario_.world.kindAt(s.x.x(), s.x.y()));
    tr.sinkage_m[ul][k] = ground_->surfaceHeight(s.x) - (s.x.z() - r_foot_);
    tr.surface_z_m[ul][k] = ground_->deformedSurface(s.x, r_foot_, s.ground, in_contact);
    cs.contact(l, kk) = in_contact ? 1 : 0;
    cs.force_w.block<3, 1>(3 * l, kk) = s.F_ground;
  }
  if (k % kMocapDecimation == 0) {
    data::GroundTruthStream& gt = *ds.groundtruth;
    gt.t.push_back(t_k);
    Vec3 p = p_w_b;
    Mat3 R = R_w_b;
    sensors_->mocap(p, R);
    gt.p_w_b.push_back(p);
    gt.q_w_b.push_back(quaternionFromRotation(R));
    gt.v_w_b.push_back(base_.v_w_b);
  }
}

SimResult HomeSimulator::run(const std::function<void(double)>& progress) {
  std::size_t progress_next = 0;
  const std::size_t progress_step = std::max<std::size_t>(1, n_samples_ / 100);
  for (std::size_t k = 0; k < n_samples_; ++k) {
    const double t_k = static_cast<double>(k) * kSampleDt;
    for (int j = 0; j < o_.substeps; ++j) {
      const double t = t_k + j * h_;
      gaitStep(t);
      if (j == 0) control(t);
      contactDynamics(t);
      if (j == 0) {
        recordSample(k, t_k);
        if (k + 1 == n_samples_) break;
      }
      accumulateImu();
      integrate();
      gyro_sum_ += ext_.R_b_imu.transpose() * base_.omega_b;
      ++sum_count_;
    }
    if (progress && k >= progress_next) {
      progress(static_cast<double>(k) / static_cast<double>(n_samples_));
      progress_next += progress_step;
    }
  }
  res_.stats.samples = n_samples_;
  res_.stats.friction_slips = counters_.friction_slips;
  res_.stats.max_ground_penetration_m = counters_.max_ground_penetration_m;
  res_.stats.max_foam_compression_m = counters_.max_foam_compression_m;
  if (progress) progress(1.0);

  auto sls = [this](double F) { return ground_->foamCompressionFor(F, o_.foam_height_m); };
  groundStats(res_, Engine::kHome, sls);
  if (scenario_.legacy) {
    writeLegacyMeta();
  } else {
    data::DatasetMeta meta;
    meta.robot = "hyq";
    meta.imu_name = imu_name_;
    meta.R_b_imu = mount_->R_b_imu;
    meta.p_b_imu = mount_->p_b_imu;
    res_.dataset.meta = meta;
    scenarioMeta(res_, o_, imu_name_, meta);
  }
  return std::move(res_);
}

void HomeSimulator::writeLegacyMeta() {
  const SimTruth& tr = res_.truth;
  data::DatasetMeta& meta = res_.dataset.meta;
  meta.robot = "hyq";
  meta.imu_name = imu_name_;
  meta.R_b_imu = mount_->R_b_imu;
  meta.p_b_imu = mount_->p_b_imu;
  meta.terrain = std::string(toString(o_.terrain));
  if (o_.terrain == Terrain::kMixed) {
    // Segments: soft while the base origin is over the block.
    std::string cur;
    for (std::size_t k = 0; k < n_samples_; ++k) {
      const std::string lab = ground_->overFoam(tr.p_w_b[k]) ? "soft" : "rigid";
      if (lab != cur) {
        if (!meta.segments.empty()) meta.segments.back().t_end = tr.t[k];
        meta.segments.push_back({tr.t[k], tr.t[k], lab});
        cur = lab;
      }
    }
    meta.segments.back().t_end = tr.t.back() + kSampleDt;
  }
  std::ostringstream desc;
  desc << "proprio simulate: HyQ " << toString(o_.motion) << " on " << toString(o_.terrain) << " terrain, "
       << o_.step_frequency_hz << " Hz trot, duty " << o_.duty_factor << ", " << o_.duration_s << " s, seed " << o_.seed;
  meta.description = desc.str();
  const bool has_foam = o_.terrain != Terrain::kRigid;
  const double foam_x = o_.terrain == Terrain::kMixed ? 1.9 : 0.0;
  const auto num = shortest;
  meta.source = {{"generator", "proprio simulate"},
                 {"terrain", std::string(toString(o_.terrain))},
                 {"motion", std::string(toString(o_.motion))},
                 {"duration_s", num(o_.duration_s)},
                 {"seed", std::to_string(o_.seed)},
                 {"imu", imu_name_},
                 {"sensor_noise", o_.sensor_noise ? "true" : "false"},
                 {"step_frequency_hz", num(o_.step_frequency_hz)},
                 {"duty_factor", num(o_.duty_factor)},
                 {"step_height_m", num(o_.step_height_m)},
                 {"ground_stiffness_npm", num(o_.ground_stiffness_npm)},
                 {"foam_stiffness_npm", num(o_.foam_stiffness_npm)},
                 {"foam_block_m", num(o_.foam_size_x_m) + " x " + num(o_.foam_size_y_m) + " x " + num(o_.foam_height_m)},
                 {"foam_centre_w_m", has_foam ? num(foam_x) + " 0" : "none"},
                 {"joint_limit_violations", std::to_string(res_.stats.joint_limit_violations)}};
}

}  // namespace

// ---------------------------------------------------------------------------------------------
// Enum helpers and options
// ---------------------------------------------------------------------------------------------
ImuGrade parseImuGrade(std::string_view s) {
  if (s == "kvh1775") return ImuGrade::kKvh1775;
  if (s == "gx5") return ImuGrade::kGx5;
  badOption("imu '" + std::string(s) + "': expected kvh1775 or gx5");
}
Engine parseEngine(std::string_view s) {
  if (s == "home") return Engine::kHome;
  if (s == "mujoco") return Engine::kMujoco;
  badOption("engine '" + std::string(s) + "': expected home or mujoco");
}
std::string_view toString(ImuGrade g) {
  switch (g) {
    case ImuGrade::kKvh1775: return "kvh1775";
    case ImuGrade::kGx5: return "gx5";
  }
  return "?";
}
std::string_view toString(Engine e) {
  switch (e) {
    case Engine::kHome: return "home";
    case Engine::kMujoco: return "mujoco";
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

SensorSpec sensorSpec(const SimOptions& o) {
  SensorSpec s;
  s.noisy = o.sensor_noise;
  s.imu = imuNoiseFor(o.imu);
  s.encoder_abs_counts = o.encoder_abs_counts;
  s.encoder_abs_noise_rad = o.encoder_abs_noise_rad;
  s.encoder_inc_counts = o.encoder_inc_counts;
  s.qd_filter_hz = o.qd_filter_hz;
  s.torque_noise_nm = o.torque_noise_nm;
  s.mocap_position_noise_m = o.mocap_position_noise_m;
  s.mocap_attitude_noise_rad = o.mocap_attitude_noise_rad;
  s.foot_force_offset = o.foot_force_offset;
  s.foot_force_scale = o.foot_force_scale;
  s.foot_force_noise_n = o.foot_force_noise_n;
  s.foot_force_saturation_n = o.foot_force_saturation_n;
  return s;
}

Scenario resolveScenario(const SimOptions& o) {
  if (!o.scenario.empty()) return makeScenario(o.scenario, o.duration_s);
  Scenario s;
  s.name = std::string(toString(o.terrain)) + "/" + std::string(toString(o.motion));
  s.legacy = true;
  s.legacy_terrain = o.terrain;
  GroundKind rigid;
  rigid.name = "rigid";
  rigid.label = "rigid";
  rigid.law = GroundLaw::kRigid;
  rigid.stiffness_npm = o.ground_stiffness_npm;
  rigid.damping_nspm = o.ground_damping_nspm;
  rigid.friction = o.ground_friction;
  GroundKind foam;
  foam.name = "foam";
  foam.label = "soft";
  foam.law = GroundLaw::kFoam;
  foam.stiffness_npm = 4000.0;  // MuJoCo's linear stand-in (scenario.cpp, SIMULATION.md §10.1)
  foam.damping_nspm = 200.0;
  foam.friction = o.foam_friction;
  s.world.kinds = {rigid, foam};
  if (o.terrain != Terrain::kRigid) {
    const double cx = o.terrain == Terrain::kMixed ? 1.9 : 0.0;
    FoamBlock f;
    f.x0 = cx - 0.5 * o.foam_size_x_m;
    f.x1 = cx + 0.5 * o.foam_size_x_m;
    f.y0 = -0.5 * o.foam_size_y_m;
    f.y1 = 0.5 * o.foam_size_y_m;
    f.z_top = o.foam_height_m;
    f.thickness = o.foam_height_m;
    f.kind = 1;
    s.world.foams.push_back(f);
  }
  s.motion.oscillation = o.motion;
  s.motion.crossing = o.terrain == Terrain::kMixed;
  s.motion.crossing_x_m = 1.9;
  s.description = "HyQ " + std::string(toString(o.motion)) + " on " + std::string(toString(o.terrain)) + " terrain";
  return s;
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
  for (const SimEvent& e : events) {
    if (const std::string p = eventProblem(e); !p.empty()) badOption(std::string(eventKindName(e.kind)) + " event: " + p);
    if (e.t_s >= duration_s) badOption(std::string(eventKindName(e.kind)) + " event at t = " + std::to_string(e.t_s) + " s starts after the log's end");
    if (e.kind == EventKind::kSlip && e.friction == 0.0 && engine == Engine::kMujoco)
      badOption("slip events with 'distance' (a sliding ground) are simulated by the home engine only (MuJoCo's ground is one "
                "static geometry); on MuJoCo use 'friction' (a slippery patch)");
    if (e.kind == EventKind::kSlip && e.friction != 0.0 && engine == Engine::kHome)
      badOption("slip events with 'friction' (a slippery patch) are simulated by MuJoCo only; on the home engine use 'distance'");
  }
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
  if (!std::isfinite(foot_force_offset)) badOption("foot_force_offset must be finite");
  positive(foot_force_scale, "foot_force_scale");
  nonneg(foot_force_noise_n, "foot_force_noise_n");
  positive(foot_force_saturation_n, "foot_force_saturation_n");
  // Explicit stiff contact with semi-implicit Euler: omega h must stay well below 2.
  const double h = kSampleDt / substeps;
  if (std::sqrt(ground_stiffness_npm / foot_mass_kg) * h > 0.5)
    badOption("ground_stiffness_npm too stiff for the sub-step: need sqrt(k / m_foot) * h <= 0.5");
  if (!scenario.empty()) {
    const Scenario s = makeScenario(scenario, duration_s);  // throws for an unknown name
    if (engine == Engine::kHome)
      for (const GroundKind& g : s.world.kinds)
        if (g.law == GroundLaw::kRigid && std::sqrt(g.stiffness_npm / foot_mass_kg) * h > 0.5)
          badOption("scenario ground '" + g.name + "' too stiff for the sub-step: need sqrt(k / m_foot) * h <= 0.5");
  }
  mujoco.validate();
}

// ---------------------------------------------------------------------------------------------
// The simulation
// ---------------------------------------------------------------------------------------------
SimResult simulate(const SimOptions& o, const std::function<void(double)>& progress,
                   std::shared_ptr<const RobotModel> robot) {
  o.validate();
  SimResult res = [&] {
    if (o.engine == Engine::kMujoco) return detail::simulateMujoco(o, progress, std::move(robot));
    if (robot) badOption("the home-made engine simulates the shipped HyQ only (robot must be null)");
    HomeSimulator sim(o);
    return sim.run(progress);
  }();
  if (o.write_feet) detail::footSensorLog(res, o);
  return res;
}

}  // namespace proprio::sim
