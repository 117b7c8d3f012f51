// The MuJoCo engine (SIMULATION.md §11): proprio's robot model as an MJCF with a free-floating
// base, the scenario's world as geoms (and tiles on slide joints for the slow foam), the shared
// trot (trot.hpp) turned into joint torques, the shared sensor models and log (sensors.hpp,
// log.hpp). MuJoCo 2.2.2's C API (Debian libmujoco-dev).
//
// One physics step at time t: step1 (MuJoCo's mj_step1 in its parts, with contactLaws between
// collision and constraint assembly: each foot contact gets the law of the ground it touches) ->
// stateFromMujoco -> gaitStep (schedule, hand-over, contact latch) -> control (trunk wrench and
// distribution, 1 kHz) -> legTorques -> tileForces -> mj_step2 (forces, accelerations,
// acceleration sensors, Euler) -> footForces -> (recordSample, 1 kHz) -> IMU mean.
#include <mujoco/mujoco.h>

#include <Eigen/Cholesky>
#include <Eigen/LU>
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <memory>
#include <mutex>
#include <sstream>
#include <stdexcept>

#include "log.hpp"
#include "proprio/core/error.hpp"
#include "proprio/core/imu.hpp"
#include "proprio/core/leg_kinematics.hpp"
#include "proprio/core/robot_loader.hpp"
#include "proprio/sim/simulator.hpp"
#include "trot.hpp"

namespace proprio::sim {

namespace {
[[noreturn]] void badOption(const std::string& msg) { throw InputError(ErrorKind::kBadOption, "<sim options>", 0, 0, msg); }
}  // namespace

void MujocoOptions::validate() const {
  if (!(std::isfinite(timestep_s) && timestep_s > 0.0)) badOption("mujoco.timestep_s must be > 0");
  const double n = kSampleDt / timestep_s;
  if (std::abs(n - std::round(n)) > 1e-9 || std::round(n) < 1 || std::round(n) > 20)
    badOption("mujoco.timestep_s must divide 1 ms into 1..20 steps");
  if (!(contact_impedance > 0.0 && contact_impedance < 1.0)) badOption("mujoco.contact_impedance must be in (0, 1)");
  if (!(std::isfinite(impratio) && impratio >= 1.0)) badOption("mujoco.impratio must be >= 1");
  if (solver_iterations < 1) badOption("mujoco.solver_iterations must be >= 1");
  if (!(std::isfinite(solver_tolerance) && solver_tolerance >= 0.0)) badOption("mujoco.solver_tolerance must be >= 0");
  for (double v : {joint_damping_nmsprad, joint_friction_nm, joint_armature_kgm2})
    if (!(std::isfinite(v) && v >= 0.0)) badOption("mujoco joint damping, friction and armature must be >= 0");
  if (!(std::isfinite(swing_bandwidth_hz) && swing_bandwidth_hz > 0.0)) badOption("mujoco.swing_bandwidth_hz must be > 0");
  if (!(std::isfinite(swing_damping_ratio) && swing_damping_ratio >= 0.0)) badOption("mujoco.swing_damping_ratio must be >= 0");
  if (!(std::isfinite(swing_blend_s) && swing_blend_s > 0.0)) badOption("mujoco.swing_blend_s must be > 0");
  if (!(std::isfinite(tile_size_m) && tile_size_m >= 0.04)) badOption("mujoco.tile_size_m must be >= 0.04 m");
  if (tile_patch < 1 || tile_patch > 5) badOption("mujoco.tile_patch must be in 1..5");
  if (!(std::isfinite(rest_force_n) && rest_force_n >= 0.0)) badOption("mujoco.rest_force_n must be >= 0");
  if (!(std::isfinite(tile_mass_kg) && tile_mass_kg > 0.0)) badOption("mujoco.tile_mass_kg must be > 0");
  if (!(std::isfinite(tile_contact_stiffness_npm) && tile_contact_stiffness_npm > 0.0 && std::isfinite(tile_contact_damping_nspm) &&
        tile_contact_damping_nspm >= 0.0))
    badOption("mujoco.tile_contact_stiffness_npm must be > 0 and tile_contact_damping_nspm >= 0");
}

namespace detail {

namespace {

// ---------------------------------------------------------------------------------------------
// MuJoCo plumbing
// ---------------------------------------------------------------------------------------------
struct ModelDeleter {
  void operator()(mjModel* m) const { mj_deleteModel(m); }
};
struct DataDeleter {
  void operator()(mjData* d) const { mj_deleteData(d); }
};
using ModelPtr = std::unique_ptr<mjModel, ModelDeleter>;
using DataPtr = std::unique_ptr<mjData, DataDeleter>;

// MuJoCo's default error handler calls exit(); proprio's library throws instead.
[[noreturn]] void mujocoError(const char* msg) { throw std::runtime_error(std::string("MuJoCo: ") + msg); }
void mujocoWarning(const char*) {}  // warnings are read from mjData::warning after each step

std::mutex& mujocoMutex() {
  static std::mutex m;  // mj_loadXML keeps global parser state
  return m;
}

ModelPtr loadModel(const std::string& xml) {
  std::lock_guard<std::mutex> lock(mujocoMutex());
  mju_user_error = mujocoError;
  mju_user_warning = mujocoWarning;
  auto vfs = std::make_unique<mjVFS>();
  mj_defaultVFS(vfs.get());
  const char* name = "proprio_model.xml";
  if (mj_makeEmptyFileVFS(vfs.get(), name, static_cast<int>(xml.size())) != 0)
    throw std::runtime_error("MuJoCo: cannot create the in-memory model file");
  const int i = mj_findFileVFS(vfs.get(), name);
  std::memcpy(vfs->filedata[i], xml.data(), xml.size());
  char err[1024] = {0};
  mjModel* m = mj_loadXML(name, vfs.get(), err, sizeof err);
  mj_deleteVFS(vfs.get());
  if (m == nullptr) throw std::runtime_error(std::string("MuJoCo could not compile proprio's model: ") + err);
  return ModelPtr(m);
}

std::string fmt(double v) {
  char buf[40];
  std::snprintf(buf, sizeof buf, "%.17g", v);
  return buf;
}
std::string fmt(const Vec3& v) { return fmt(v.x()) + " " + fmt(v.y()) + " " + fmt(v.z()); }
std::string fmtQuat(const Mat3& R) {
  const Quat q = quaternionFromRotation(R);
  return fmt(q.w()) + " " + fmt(q.x()) + " " + fmt(q.y()) + " " + fmt(q.z());
}
std::string inertial(const BodyInertia& b) {
  const Mat3& I = b.inertia_com;
  return "<inertial pos=\"" + fmt(b.com) + "\" mass=\"" + fmt(b.mass) + "\" fullinertia=\"" + fmt(I(0, 0)) + " " +
         fmt(I(1, 1)) + " " + fmt(I(2, 2)) + " " + fmt(I(0, 1)) + " " + fmt(I(0, 2)) + " " + fmt(I(1, 2)) + "\"/>";
}

// Tile layout of the slow foam (SIMULATION.md §11.2): around each start foothold that lies on a
// slow-foam block, a patch of n x n tiles of side `size`, the centre tile centred on the foothold
// (the feet of a trot in place land within a few cm of it). Only these tiles exist in MuJoCo.
struct Tile {
  Vec3 top = Vec3::Zero();  // centre of the top face at rest
  double half = 0.0;        // half side [m]
  int block = 0;
};
std::vector<Tile> tilesOf(const World& w, const std::vector<Vec3>& footholds, double size, int n) {
  std::vector<Tile> out;
  for (const Vec3& p : footholds) {
    const int b = w.foamAt(p.x(), p.y());
    if (b < 0) continue;
    const FoamBlock& f = w.foams[static_cast<std::size_t>(b)];
    if (w.kinds[static_cast<std::size_t>(f.kind)].law != GroundLaw::kFoamSlow) continue;
    for (int i = 0; i < n; ++i)
      for (int j = 0; j < n; ++j) {
        Tile t;
        t.top = Vec3(p.x() + (i - 0.5 * (n - 1)) * size, p.y() + (j - 0.5 * (n - 1)) * size, f.z_top);
        if (!f.contains(t.top.x(), t.top.y())) continue;
        t.half = 0.5 * size - 0.0005;  // 1 mm gaps
        t.block = b;
        out.push_back(t);
      }
  }
  return out;
}

std::string legName(const Leg& leg) { return leg.name; }

}  // namespace

// ---------------------------------------------------------------------------------------------
// MJCF (SIMULATION.md §11.1)
// ---------------------------------------------------------------------------------------------
std::string mujocoXml(const RobotModel& model, const World& world, const SimOptions& o, const ImuMount& mount,
                      const std::vector<Vec3>& footholds) {
  const MujocoOptions& mo = o.mujoco;
  const double d = mo.contact_impedance;
  std::ostringstream x;
  x << "<mujoco model=\"proprio_" << model.name() << "\">\n";
  x << "  <compiler angle=\"radian\" inertiafromgeom=\"false\" boundmass=\"1e-6\" boundinertia=\"1e-10\"/>\n";
  x << "  <option timestep=\"" << fmt(mo.timestep_s) << "\" gravity=\"0 0 " << fmt(-o.gravity_mps2)
    << "\" integrator=\"Euler\" cone=\"elliptic\" impratio=\"" << fmt(mo.impratio) << "\" iterations=\""
    << mo.solver_iterations << "\" tolerance=\"" << fmt(mo.solver_tolerance) << "\"/>\n";
  x << "  <size njmax=\"400\" nconmax=\"100\"/>\n";
  const std::string imp = fmt(d) + " " + fmt(d) + " 0.001 0.5 2";
  x << "  <default><geom solimp=\"" << imp << "\"/></default>\n";
  x << "  <worldbody>\n";
  // Terrain: contype 0, conaffinity 1; the feet (contype 1, conaffinity 0) collide only with it.
  // Each foot contact gets the law of its ground geom (solref, friction) after collision.
  const std::string terrain_attrs = " contype=\"0\" conaffinity=\"1\" condim=\"3\"";
  if (world.floor_plane)
    x << "    <geom name=\"floor\" type=\"plane\" size=\"0 0 1\" pos=\"0 0 " << fmt(world.floor_z) << "\"" << terrain_attrs
      << "/>\n";
  for (std::size_t i = 0; i < world.boxes.size(); ++i) {
    const RigidBox& b = world.boxes[i];
    x << "    <geom name=\"box" << i << "\" type=\"box\" pos=\"" << fmt(b.centre) << "\" size=\"" << fmt(b.half)
      << "\" quat=\"" << fmtQuat(b.R_w_box()) << "\"" << terrain_attrs << "/>\n";
  }
  for (std::size_t i = 0; i < world.foams.size(); ++i) {
    const FoamBlock& f = world.foams[i];
    if (world.kinds[static_cast<std::size_t>(f.kind)].law != GroundLaw::kFoam) continue;
    // Compliant contact: the foot sinks into the block's top, a plane at z_top (MuJoCo measures a
    // sphere's depth below a plane exactly at any depth, unlike a box's); contacts of feet outside
    // the footprint are dropped after collision (contactLaws). The rigid floor below the foam
    // catches the foot at full compression.
    x << "    <geom name=\"foam" << i << "\" type=\"plane\" size=\"0 0 1\" pos=\""
      << fmt(Vec3(0.5 * (f.x0 + f.x1), 0.5 * (f.y0 + f.y1), f.z_top)) << "\"" << terrain_attrs << "/>\n";
  }
  const std::vector<Tile> tiles = tilesOf(world, footholds, mo.tile_size_m, mo.tile_patch);
  for (std::size_t i = 0; i < tiles.size(); ++i) {
    const Tile& t = tiles[i];
    const FoamBlock& f = world.foams[static_cast<std::size_t>(t.block)];
    const SlowFoamLaw& law = world.kinds[static_cast<std::size_t>(f.kind)].slow;
    const std::string tin = "<inertial pos=\"0 0 0\" mass=\"" + fmt(mo.tile_mass_kg) + "\" diaginertia=\"1e-5 1e-5 1e-5\"/>";
    x << "    <body name=\"tile" << i << "_slow\" pos=\"" << fmt(t.top) << "\">\n";
    x << "      <joint name=\"tile" << i << "_slow\" type=\"slide\" axis=\"0 0 1\" stiffness=\"" << fmt(law.k_r)
      << "\" damping=\"" << fmt(law.c_r) << "\" springref=\"0\" limited=\"false\"/>\n      " << tin << "\n";
    x << "      <body name=\"tile" << i << "_top\" pos=\"0 0 0\">\n";
    x << "        <joint name=\"tile" << i << "_fast\" type=\"slide\" axis=\"0 0 1\" limited=\"false\"/>\n        " << tin << "\n";
    x << "        <geom name=\"tile" << i << "\" type=\"box\" pos=\"0 0 -0.01\" size=\"" << fmt(t.half) << " "
      << fmt(t.half) << " 0.01\"" << terrain_attrs << "/>\n";
    x << "      </body>\n    </body>\n";
  }
  // The robot.
  x << "    <body name=\"base\" pos=\"0 0 0\">\n";
  x << "      <freejoint name=\"root\"/>\n";
  x << "      " << inertial(model.baseInertia()) << "\n";
  x << "      <site name=\"imu\" pos=\"" << fmt(mount.p_b_imu) << "\" quat=\"" << fmtQuat(mount.R_b_imu) << "\"/>\n";
  for (const Leg& leg : model.legs()) {
    std::string indent = "      ";
    for (int i = 0; i < leg.dof; ++i) {
      const LegLink& link = leg.links[static_cast<std::size_t>(i)];
      x << indent << "<body name=\"" << legName(leg) << "_link" << i << "\" pos=\"" << fmt(Vec3(link.T_prev_joint.translation()))
        << "\" quat=\"" << fmtQuat(link.T_prev_joint.linear()) << "\">\n";
      indent += "  ";
      x << indent << "<joint name=\"" << link.joint_name << "\" type=\"hinge\" axis=\"" << fmt(link.axis) << "\"";
      if (link.lower > -1e8 && link.upper < 1e8)
        x << " range=\"" << fmt(link.lower) << " " << fmt(link.upper) << "\" limited=\"true\"";
      x << " damping=\"" << fmt(mo.joint_damping_nmsprad) << "\" frictionloss=\"" << fmt(mo.joint_friction_nm)
        << "\" armature=\"" << fmt(mo.joint_armature_kgm2) << "\"/>\n";
      x << indent << inertial(link.inertia) << "\n";
    }
    const Vec3 p_foot = leg.T_last_foot.translation();
    x << indent << "<geom name=\"" << legName(leg) << "_foot\" type=\"sphere\" size=\"" << fmt(leg.foot_radius) << "\" pos=\""
      << fmt(p_foot) << "\" contype=\"1\" conaffinity=\"0\" condim=\"3\"/>\n";
    x << indent << "<site name=\"" << legName(leg) << "_foot\" pos=\"" << fmt(p_foot) << "\"/>\n";
    for (int i = leg.dof - 1; i >= 0; --i) {
      indent.resize(indent.size() - 2);
      x << indent << "</body>\n";
    }
  }
  x << "    </body>\n  </worldbody>\n";
  x << "  <actuator>\n";
  for (const Leg& leg : model.legs())
    for (const LegLink& link : leg.links) {
      x << "    <motor name=\"" << link.joint_name << "\" joint=\"" << link.joint_name << "\" gear=\"1\"";
      if (mo.torque_limits && link.effort > 0.0) x << " ctrllimited=\"true\" ctrlrange=\"" << fmt(-link.effort) << " " << fmt(link.effort) << "\"";
      x << "/>\n";
    }
  x << "  </actuator>\n";
  x << "  <sensor>\n    <accelerometer name=\"imu_acc\" site=\"imu\"/>\n    <gyro name=\"imu_gyro\" site=\"imu\"/>\n";
  for (const Leg& leg : model.legs())
    x << "    <framelinvel name=\"" << legName(leg) << "_foot_vel\" objtype=\"site\" objname=\"" << legName(leg) << "_foot\"/>\n";
  x << "  </sensor>\n</mujoco>\n";
  return x.str();
}

namespace {

// ---------------------------------------------------------------------------------------------
// The engine
// ---------------------------------------------------------------------------------------------
struct MjLeg : LegGait {
  int site = -1, geom = -1, vel_sensor = -1;
  std::vector<int> qpos, dof, act;  // MuJoCo addresses of the leg's joints, in model order
  LegVector q, qd;                  // joint angles and rates of the state being stepped
  LegVector q_des;                  // swing IK warm start
  Vec3 p_b_foot = Vec3::Zero();
  LegJacobian J;
  Eigen::Vector3d Kp = Eigen::Vector3d::Zero(), Kd = Eigen::Vector3d::Zero();  // swing PD gains per joint
  int tile = -1;       // tile under the foot (slow foam), or -1
  bool foam_contact = false;  // in contact with a foam top at the last step
  Vec3 tau_stance = Vec3::Zero();  // last stance torque beyond the bias forces [N m]
};

struct MjTile {
  int slow_qpos = -1, slow_dof = -1, fast_qpos = -1, fast_dof = -1, geom = -1, body_top = -1;
  Vec3 top = Vec3::Zero();
  double half = 0.0;
  const SlowFoamLaw* law = nullptr;
};

class MujocoSimulator {
 public:
  MujocoSimulator(const SimOptions& o, std::shared_ptr<const RobotModel> robot);
  SimResult run(const std::function<void(double)>& progress);

 private:
  void buildModel();
  void initialState();
  void stateFromMujoco();
  void gaitStep(double t);
  void control(double t);
  void legTorques(double t);
  void step1();
  void contactLaws();
  void tileForces();
  void footForces();
  void recordSample(std::size_t k, double t_k);
  void checkWarnings(double t) const;
  double restHeight(const Vec3& x) const { return scenario_.world.restHeight(x.x(), x.y()); }
  int tileAt(const Vec3& x) const;
  std::vector<Vec3> startFootholds() const {
    std::vector<Vec3> out;
    for (const Vec3& p : p_b_nom_) out.push_back(Vec3(p.x(), p.y(), 0.0));  // the base starts at the origin, level
    return out;
  }
  std::vector<LegGait*> gaitLegs();

  SimOptions o_;  // a copy: the force-valued gait options are scaled for robots other than HyQ
  Scenario scenario_;
  std::shared_ptr<const RobotModel> model_;
  int L_ = 0;
  std::string imu_name_;
  const ImuMount* mount_ = nullptr;
  ImuExtrinsics ext_;
  std::size_t n_samples_ = 0;
  int steps_per_sample_ = 1;
  double h_ = 0.0;
  ModelPtr m_;
  DataPtr d_;
  int imu_acc_adr_ = -1, imu_gyro_adr_ = -1;
  int root_qpos_ = 0, root_dof_ = 0;  // the free joint's addresses
  int base_body_ = 0;                 // the free joint's body (pushes act on it, §13)
  std::unique_ptr<EventSchedule> events_;
  std::vector<double> patch_mu_;  // per leg: a slip's patch friction now (NaN: none, §13)
  std::vector<MjLeg> legs_;
  std::vector<MjTile> tiles_;
  std::vector<mjtNum> qdd_ff_, tau_ff_;  // swing feed-forward: qdd_des per dof, M qdd_des
  // Contact law of every terrain geom: K [N/m], B [N s/m], friction, and the inverse weight of its
  // body (0 for the world, the tile top's for a tile). Indexed by geom id; K = 0 for non-terrain.
  struct GeomLaw {
    double K = 0.0, B = 0.0, friction = 1.0, invweight = 0.0;
    int foam = -1;  // index of the foam block whose top this plane is, or -1
  };
  std::vector<GeomLaw> geom_law_;
  std::vector<int> foot_of_geom_;  // leg index of a foot geom, -1 otherwise
  std::vector<Vec3> p_b_nom_;
  double M_ = 0.0;  // total mass [kg]
  Vec3 c_b_ = Vec3::Zero();
  Mat3 I_o_ = Mat3::Zero();
  double height_ref_ = 0.0;
  double r_foot_ = 0.0;
  std::unique_ptr<MotionPlan> plan_;
  std::unique_ptr<TrotGait> gait_;
  std::unique_ptr<TrunkController> trunk_;
  BaseState base_;
  Vec3 gyro_sum_ = Vec3::Zero(), acc_sum_ = Vec3::Zero();
  int sum_count_ = 0;
  SimResult res_;
  std::unique_ptr<SensorModel> sensors_;
  LegWorkspace ws_;
};

MujocoSimulator::MujocoSimulator(const SimOptions& o, std::shared_ptr<const RobotModel> robot) : o_(o) {
  scenario_ = resolveScenario(o);
  const bool robot_given = robot != nullptr;
  model_ = robot ? std::move(robot) : std::make_shared<const RobotModel>(loadShippedRobot("hyq"));
  L_ = model_->numLegs();
  if (L_ < 2) badOption("the MuJoCo engine needs at least two legs");
  for (const Leg& leg : model_->legs()) {
    if (leg.dof != 3) badOption("the MuJoCo engine needs 3-joint legs (leg " + leg.name + ")");
    if (!(leg.foot_radius > 0.0)) badOption("the MuJoCo engine needs a foot radius > 0 (leg " + leg.name + ")");
  }
  imu_name_ = std::string(toString(o.imu));
  mount_ = model_->imu(imu_name_);
  if (mount_ == nullptr) {
    if (model_->imus().empty()) badOption("the robot has no IMU mount");
    mount_ = &model_->imus().front();  // robots in code may name their IMU otherwise
    imu_name_ = mount_->name;
  }
  ext_ = ImuExtrinsics{mount_->R_b_imu, mount_->p_b_imu};
  steps_per_sample_ = static_cast<int>(std::lround(kSampleDt / o.mujoco.timestep_s));
  h_ = o.mujoco.timestep_s;
  n_samples_ = static_cast<std::size_t>(std::llround(o.duration_s / kSampleDt)) + 1;
  r_foot_ = model_->leg(0).foot_radius;

  // Whole-robot mass properties at the nominal stance (the trunk controller's body).
  p_b_nom_.assign(static_cast<std::size_t>(L_), Vec3::Zero());
  BodyInertia all = model_->baseInertia();
  for (int l = 0; l < L_; ++l) {
    const Leg& leg = model_->leg(l);
    LegWorkspace ws;
    p_b_nom_[static_cast<std::size_t>(l)] = legForwardKinematics(leg, leg.q_nominal, ws);
    for (int i = 0; i < leg.dof; ++i) {
      const auto k = static_cast<std::size_t>(i);
      Isometry3 T_b_i = Isometry3::Identity();
      T_b_i.linear() = ws.R_b_i[k];
      T_b_i.translation() = ws.p_b_i[k];
      all = all.combinedWith(leg.links[k].inertia, T_b_i);
    }
  }
  M_ = all.mass;
  c_b_ = all.com;
  I_o_ = all.inertia_com + M_ * (c_b_.squaredNorm() * Mat3::Identity() - c_b_ * c_b_.transpose());
  double nominal_height = 0.0;
  for (const Vec3& p : p_b_nom_) nominal_height -= p.z() / L_;
  height_ref_ = o.height_m > 0.0 ? o.height_m : nominal_height;
  if (robot_given) {
    // SimOptions' force-valued gait parameters are HyQ's: scale them by the mass ratio for
    // another robot (SIMULATION.md §11.4), so that e.g. a 6 kg hexapod does not press its feet
    // with HyQ's 120 N. The shipped HyQ is simulated with the options as given.
    const double scale = M_ / loadShippedRobot("hyq").totalMass();
    o_.touchdown_normal_force_n *= scale;
    o_.min_normal_force_n *= scale;
    o_.mujoco.rest_force_n *= scale;
    o_.stance_damping_nspm *= scale;
    o_.stance_stiffness_npm *= scale;
  }

  plan_ = std::make_unique<MotionPlan>(scenario_.motion, o_.settle_s);
  gait_ = std::make_unique<TrotGait>(o_, scenario_.following, *plan_, *model_, p_b_nom_, [this](const Vec3& target) {
    const double z = restHeight(target);
    return scenario_.world.foamAt(target.x(), target.y()) >= 0 ? z + r_foot_ - 0.01 : z + r_foot_ - 0.003;
  });
  buildModel();
  initialState();
  allocateLog(res_, model_, n_samples_);
  res_.scenario = scenario_;
  sensors_ = std::make_unique<SensorModel>(sensorSpec(o), model_->numJoints(), o.seed);
  std::vector<std::string> leg_names;
  for (const Leg& leg : model_->legs()) leg_names.push_back(leg.name);
  events_ = std::make_unique<EventSchedule>(o.events, leg_names);
  patch_mu_.assign(leg_names.size(), std::nan(""));
}

void MujocoSimulator::buildModel() {
  m_ = loadModel(mujocoXml(*model_, scenario_.world, o_, *mount_, startFootholds()));
  d_ = DataPtr(mj_makeData(m_.get()));
  const mjModel* m = m_.get();
  auto id = [&](int type, const std::string& name) {
    const int i = mj_name2id(m, type, name.c_str());
    if (i < 0) throw std::logic_error("MuJoCo model lacks " + name);
    return i;
  };
  imu_acc_adr_ = m->sensor_adr[id(mjOBJ_SENSOR, "imu_acc")];
  root_qpos_ = m->jnt_qposadr[id(mjOBJ_JOINT, "root")];
  root_dof_ = m->jnt_dofadr[id(mjOBJ_JOINT, "root")];
  base_body_ = m->jnt_bodyid[id(mjOBJ_JOINT, "root")];
  imu_gyro_adr_ = m->sensor_adr[id(mjOBJ_SENSOR, "imu_gyro")];
  legs_.assign(static_cast<std::size_t>(L_), MjLeg{});
  for (int l = 0; l < L_; ++l) {
    const Leg& leg = model_->leg(l);
    MjLeg& s = legs_[static_cast<std::size_t>(l)];
    s.site = id(mjOBJ_SITE, leg.name + "_foot");
    s.geom = id(mjOBJ_GEOM, leg.name + "_foot");
    s.vel_sensor = m->sensor_adr[id(mjOBJ_SENSOR, leg.name + "_foot_vel")];
    for (const LegLink& link : leg.links) {
      const int j = id(mjOBJ_JOINT, link.joint_name);
      s.qpos.push_back(m->jnt_qposadr[j]);
      s.dof.push_back(m->jnt_dofadr[j]);
      s.act.push_back(id(mjOBJ_ACTUATOR, link.joint_name));
    }
    s.q = leg.q_nominal;
    s.qd = LegVector::Zero(leg.dof);
    s.q_des = leg.q_nominal;
  }
  const std::vector<Tile> tiles = tilesOf(scenario_.world, startFootholds(), o_.mujoco.tile_size_m, o_.mujoco.tile_patch);
  for (std::size_t i = 0; i < tiles.size(); ++i) {
    MjTile t;
    const int js = id(mjOBJ_JOINT, "tile" + std::to_string(i) + "_slow");
    const int jf = id(mjOBJ_JOINT, "tile" + std::to_string(i) + "_fast");
    t.slow_qpos = m->jnt_qposadr[js];
    t.slow_dof = m->jnt_dofadr[js];
    t.fast_qpos = m->jnt_qposadr[jf];
    t.fast_dof = m->jnt_dofadr[jf];
    t.geom = id(mjOBJ_GEOM, "tile" + std::to_string(i));
    t.body_top = id(mjOBJ_BODY, "tile" + std::to_string(i) + "_top");
    t.top = tiles[i].top;
    t.half = tiles[i].half;
    const FoamBlock& f = scenario_.world.foams[static_cast<std::size_t>(tiles[i].block)];
    t.law = &scenario_.world.kinds[static_cast<std::size_t>(f.kind)].slow;
    tiles_.push_back(t);
  }
  qdd_ff_.assign(static_cast<std::size_t>(m->nv), 0.0);
  tau_ff_.assign(static_cast<std::size_t>(m->nv), 0.0);
  // The contact law of every terrain geom, and which geoms are feet.
  const World& w = scenario_.world;
  geom_law_.assign(static_cast<std::size_t>(m->ngeom), GeomLaw{});
  foot_of_geom_.assign(static_cast<std::size_t>(m->ngeom), -1);
  for (int l = 0; l < L_; ++l) foot_of_geom_[static_cast<std::size_t>(legs_[static_cast<std::size_t>(l)].geom)] = l;
  auto setLaw = [&](const std::string& name, const GroundKind& g) {
    GeomLaw& law = geom_law_[static_cast<std::size_t>(id(mjOBJ_GEOM, name))];
    law.K = g.stiffness_npm;
    law.B = g.damping_nspm;
    law.friction = g.friction;
  };
  if (w.floor_plane) setLaw("floor", w.kinds[static_cast<std::size_t>(w.floor_kind)]);
  for (std::size_t i = 0; i < w.boxes.size(); ++i) setLaw("box" + std::to_string(i), w.kinds[static_cast<std::size_t>(w.boxes[i].kind)]);
  for (std::size_t i = 0; i < w.foams.size(); ++i) {
    const GroundKind& g = w.kinds[static_cast<std::size_t>(w.foams[i].kind)];
    if (g.law != GroundLaw::kFoam) continue;
    setLaw("foam" + std::to_string(i), g);
    geom_law_[static_cast<std::size_t>(id(mjOBJ_GEOM, "foam" + std::to_string(i)))].foam = static_cast<int>(i);
  }
  for (const MjTile& t : tiles_) {
    GeomLaw& law = geom_law_[static_cast<std::size_t>(t.geom)];
    law.K = o_.mujoco.tile_contact_stiffness_npm;
    law.B = o_.mujoco.tile_contact_damping_nspm;
    law.friction = w.kinds[static_cast<std::size_t>(w.foams[static_cast<std::size_t>(tiles[static_cast<std::size_t>(&t - tiles_.data())].block)].kind)].friction;
    law.invweight = m->body_invweight0[2 * t.body_top];
  }
}

int MujocoSimulator::tileAt(const Vec3& x) const {
  for (std::size_t i = 0; i < tiles_.size(); ++i)
    if (std::abs(x.x() - tiles_[i].top.x()) <= tiles_[i].half + 0.0005 && std::abs(x.y() - tiles_[i].top.y()) <= tiles_[i].half + 0.0005)
      return static_cast<int>(i);
  return -1;
}

// The robot at rest at the nominal stance on the ground under it, each foot carrying M g / L
// with the ground's static sinkage (the slow foam's tiles pre-compressed to match).
void MujocoSimulator::initialState() {
  mjModel* m = m_.get();
  mjData* d = d_.get();
  const double load = M_ * o_.gravity_mps2 / L_;
  const World& w = scenario_.world;
  // The sinkage under the base's start point (the start area is flat in every scenario).
  const Vec3 x0(0, 0, 0);
  const int f = w.foamAt(0.0, 0.0);
  const int kind = w.kindAt(0.0, 0.0);
  const GroundKind& g = w.kinds[static_cast<std::size_t>(kind)];
  double sink = load / g.stiffness_npm;
  if (f >= 0 && g.law == GroundLaw::kFoamSlow)  // the foam's layers and the foot-tile contact in series
    sink = g.slow.staticCompression(load) + load / o_.mujoco.tile_contact_stiffness_npm;
  const double z_foot0 = restHeight(x0) + r_foot_ - sink;
  base_.p_w_b = Vec3(0, 0, z_foot0 + height_ref_);
  mjtNum* root = d->qpos + root_qpos_;
  root[0] = base_.p_w_b.x();
  root[1] = base_.p_w_b.y();
  root[2] = base_.p_w_b.z();
  root[3] = 1.0;
  root[4] = root[5] = root[6] = 0.0;
  for (int l = 0; l < L_; ++l) {
    MjLeg& s = legs_[static_cast<std::size_t>(l)];
    const Leg& leg = model_->leg(l);
    Vec3 p_b = p_b_nom_[static_cast<std::size_t>(l)];
    p_b.z() = z_foot0 - base_.p_w_b.z();
    LegJacobian J;
    s.q = leg.q_nominal;
    solveLegIk(leg, p_b, s.q, ws_, J);
    s.q_des = s.q;
    for (int i = 0; i < 3; ++i) d->qpos[s.qpos[static_cast<std::size_t>(i)]] = s.q[i];
    s.x = base_.p_w_b + p_b;
    s.F_cmd = Vec3(0, 0, load);
    s.foam_contact = f >= 0;  // starts sunk into the foam, in contact
  }
  for (MjTile& t : tiles_) {
    // Tiles under a foot start compressed by the static load, the others at rest.
    bool loaded = false;
    for (const MjLeg& s : legs_) loaded = loaded || tileAt(s.x) == static_cast<int>(&t - tiles_.data());
    if (!loaded) continue;
    d->qpos[t.slow_qpos] = -load / t.law->k_r;
    d->qpos[t.fast_qpos] = -std::pow(load / t.law->k, 1.0 / t.law->n);
  }
  mj_forward(m, d);
  // Swing PD gains from the joint-space inertia at the start (diagonal of M for the leg joints).
  std::vector<mjtNum> M(static_cast<std::size_t>(m->nv) * static_cast<std::size_t>(m->nv));
  mj_fullM(m, M.data(), d->qM);
  const double w_sw = 2 * kPi * o_.mujoco.swing_bandwidth_hz;
  for (MjLeg& s : legs_)
    for (int i = 0; i < 3; ++i) {
      const int dof = s.dof[static_cast<std::size_t>(i)];
      const double Mjj = M[static_cast<std::size_t>(dof) * static_cast<std::size_t>(m->nv) + static_cast<std::size_t>(dof)];
      s.Kp[i] = Mjj * w_sw * w_sw;
      s.Kd[i] = 2 * o_.mujoco.swing_damping_ratio * Mjj * w_sw;
    }
  trunk_ = std::make_unique<TrunkController>(o_, scenario_.following, M_, c_b_, I_o_, height_ref_, z_foot0);
  stateFromMujoco();
}

std::vector<LegGait*> MujocoSimulator::gaitLegs() {
  std::vector<LegGait*> out;
  for (MjLeg& s : legs_) out.push_back(&s);
  return out;
}

// Base and joint state of the step's state (after mj_step1), the feet by core's kinematics.
void MujocoSimulator::stateFromMujoco() {
  const mjData* d = d_.get();
  const mjtNum* qp = d->qpos + root_qpos_;
  const mjtNum* qv = d->qvel + root_dof_;
  base_.p_w_b = Vec3(qp[0], qp[1], qp[2]);
  Quat q(qp[3], qp[4], qp[5], qp[6]);
  base_.R_w_b = q.normalized().toRotationMatrix();
  base_.v_w_b = Vec3(qv[0], qv[1], qv[2]);      // free joint: world-frame linear velocity
  base_.omega_b = Vec3(qv[3], qv[4], qv[5]);    // and body-frame angular velocity
  for (int l = 0; l < L_; ++l) {
    MjLeg& s = legs_[static_cast<std::size_t>(l)];
    for (int i = 0; i < 3; ++i) {
      s.q[i] = d->qpos[s.qpos[static_cast<std::size_t>(i)]];
      s.qd[i] = d->qvel[s.dof[static_cast<std::size_t>(i)]];
    }
    s.p_b_foot = legForwardKinematics(model_->leg(l), s.q, ws_, &s.J);
    s.x = base_.p_w_b + base_.R_w_b * s.p_b_foot;
    s.v = base_.v_w_b + base_.R_w_b * (base_.omega_b.cross(s.p_b_foot) + Mat3(s.J) * Vec3(s.qd));
    s.tile = tiles_.empty() ? -1 : tileAt(s.x);
  }
}

void MujocoSimulator::gaitStep(double t) {
  std::vector<LegGait*> legs = gaitLegs();
  gait_->updateSchedule(t, legs, base_);
  gait_->updateShares(t, legs, M_);
  for (MjLeg& s : legs_)
    if (s.stance && !s.latched && s.F_ground.z() > 0.0) {
      s.latched = true;
      s.t_contact = t;
      s.x_contact = s.x;
    }
}

void MujocoSimulator::control(double t) {
  std::vector<LegGait*> legs = gaitLegs();
  const Vec6 wrench = trunk_->wrench(plan_->at(t), base_, legs, M_);
  gait_->distribute(t, wrench, base_.p_w_b, legs);
}

// Stance (bearing legs): the home engine's stance law of §3 as the force the leg applies on the
// foot, F_leg = -F_cmd + D_st (v_att - v_foot) + K_st (x_contact - x_foot) (the last two only
// while the ground pushes on the foot; F_leg = -F_cmd when it has come off), by Jacobian-transpose
// torques tau = b + J^T R^T F_leg (b = MuJoCo's bias forces qfrc_bias of the leg's joints:
// gravity, Coriolis, centrifugal). F_cmd.z is held at least at rest_force_n. Swing (and a stance
// foot still reaching for the ground): joint PD on the IK of the swing reference, plus b and the
// inertial feed-forward M_ll qdd_des, qdd_des = J^-1 (R^T a_des - Jdot qd_des).
void MujocoSimulator::legTorques(double t) {
  const mjModel* m = m_.get();
  mjData* d = d_.get();
  const Mat3& R = base_.R_w_b;
  std::fill(qdd_ff_.begin(), qdd_ff_.end(), 0.0);
  std::vector<Vec3> tau(static_cast<std::size_t>(L_));
  bool any_swing = false;
  for (int l = 0; l < L_; ++l) {
    MjLeg& s = legs_[static_cast<std::size_t>(l)];
    const Leg& leg = model_->leg(l);
    Vec3 bias;
    for (int i = 0; i < 3; ++i) bias[i] = d->qfrc_bias[s.dof[static_cast<std::size_t>(i)]];
    const Mat3 J = s.J;
    Vec3& tl = tau[static_cast<std::size_t>(l)];
    if (gait_->bearing(s)) {
      Vec3 F = s.F_cmd;
      F.z() = std::max(F.z(), o_.mujoco.rest_force_n);
      const Vec3 v_att = gait_->stanceDampingTarget(t, s.x, base_);
      Vec3 F_leg = -F;
      // The stance law's damping and stiffness act through the ground: on a bearing foot that has
      // come off it (the trunk's weight transfer unloads a front foot before its scheduled
      // lift-off), D_st on the light free leg would be unstable at the control rate (D dt / m_foot
      // > 2: the joints chatter between their torque limits). Unloaded, the foot only presses.
      if (s.F_ground.z() > 0.0) {
        F_leg += o_.stance_damping_nspm * (v_att - s.v);
        if (s.latched) F_leg += o_.stance_stiffness_npm * (s.x_contact - s.x);
      }
      tl = bias + J.transpose() * (R.transpose() * F_leg);
      s.q_des = s.q;  // the next swing's IK starts from the stance pose
      s.tau_stance = tl - bias;  // for the blend into the swing
      continue;
    }
    Vec3 xd, vd, ad;
    TrotGait::swingReference(s, t, xd, vd, ad);
    if (s.stance) {  // late contact: keep descending at the touchdown speed
      xd.z() -= o_.touchdown_speed_mps * (t - s.t_lo - s.T_sw);
      vd = Vec3(0, 0, -o_.touchdown_speed_mps);
      ad.setZero();
    }
    const Vec3 p_b_des = R.transpose() * (xd - base_.p_w_b);
    const LegVector q_prev = s.q_des;
    LegJacobian Jd;
    if (!(solveLegIk(leg, p_b_des, s.q_des, ws_, Jd) < 1e-6) || !s.q_des.allFinite()) {
      s.q_des = q_prev;  // out of reach (or singular): hold the last reachable target
      legForwardKinematics(leg, s.q_des, ws_, &Jd);
    }
    // Rates and accelerations by damped least squares (a near-straight leg stays finite).
    const Mat3 Jm = Jd;
    const Eigen::LDLT<Mat3> jtj(Jm.transpose() * Jm + 1e-8 * Mat3::Identity());
    auto solve = [&](const Vec3& v) -> Vec3 { return jtj.solve(Jm.transpose() * v); };
    const Vec3 v_rel = R.transpose() * (vd - base_.v_w_b) - base_.omega_b.cross(p_b_des);
    const Vec3 qd_des = solve(v_rel);
    const double e = 1e-6;
    const LegVector qp = s.q_des + e * qd_des, qm = s.q_des - e * qd_des;
    const Vec3 Jdqd = (Mat3(footJacobian(leg, qp)) - Mat3(footJacobian(leg, qm))) * qd_des / (2 * e);
    const Vec3 qdd_des = solve(R.transpose() * ad - Jdqd);
    for (int i = 0; i < 3; ++i) qdd_ff_[static_cast<std::size_t>(s.dof[static_cast<std::size_t>(i)])] = qdd_des[i];
    tl = s.Kp.cwiseProduct(Vec3(s.q_des) - Vec3(s.q)) + s.Kd.cwiseProduct(qd_des - Vec3(s.qd));
    // Lift-off: the swing's PD blends in from the last stance torque over swing_blend_s.
    if (!s.stance) {
      const double beta = smoothstep((t - s.t_lo) / o_.mujoco.swing_blend_s);
      tl = beta * tl + (1.0 - beta) * s.tau_stance;
    }
    tl += bias;
    any_swing = true;
  }
  if (any_swing) mj_mulM(m, d, tau_ff_.data(), qdd_ff_.data());  // M qdd: legs do not couple to each other in M
  for (int l = 0; l < L_; ++l) {
    MjLeg& s = legs_[static_cast<std::size_t>(l)];
    for (int i = 0; i < 3; ++i) {
      const auto dof = static_cast<std::size_t>(s.dof[static_cast<std::size_t>(i)]);
      const double ff = any_swing && !gait_->bearing(s) ? tau_ff_[dof] : 0.0;
      d->ctrl[s.act[static_cast<std::size_t>(i)]] = tau[static_cast<std::size_t>(l)][i] + ff;
    }
  }
}

// mj_step1 in its parts (MuJoCo 2.2.2's order), with contactLaws between collision and the
// assembly of the constraints.
void MujocoSimulator::step1() {
  const mjModel* m = m_.get();
  mjData* d = d_.get();
  mj_checkPos(m, d);
  mj_checkVel(m, d);
  mj_kinematics(m, d);
  mj_comPos(m, d);
  mj_camlight(m, d);
  mj_tendon(m, d);
  mj_crb(m, d);
  mj_factorM(m, d);
  mj_collision(m, d);
  contactLaws();
  mj_makeConstraint(m, d);
  mj_transmission(m, d);
  mj_projectConstraint(m, d);
  mj_sensorPos(m, d);
  mj_energyPos(m, d);
  mj_fwdVelocity(m, d);
  mj_sensorVel(m, d);
  mj_energyVel(m, d);
}

// The contact law of each foot contact (SIMULATION.md §11.3). MuJoCo's soft constraint solves
// (A + R) f = a_ref - a0 with R = (1 - d) / d * A_approx (A_approx = MuJoCo's diagonal
// approximation of the contact's inverse inertia, body_invweight0 of the two bodies) and
// a_ref = -(B_s / d) r' - (K_s / d) r for solref = (-K_s, -B_s), solimp d; at rest (a1 = 0)
// f = a_ref / R, i.e. f = K r + B r' with
//   K_s = K (1 - d) A_approx,  B_s = B (1 - d) A_approx,
// K, B the ground kind's N/m and N s/m: the static law is exact, whatever the robot.
void MujocoSimulator::contactLaws() {
  const mjModel* m = m_.get();
  mjData* d = d_.get();
  const double dimp = o_.mujoco.contact_impedance;
  const World& w = scenario_.world;
  int kept = 0;
  for (int i = 0; i < d->ncon; ++i) {
    mjContact& c = d->contact[i];
    const int foot = foot_of_geom_[static_cast<std::size_t>(c.geom1)] >= 0 ? c.geom1 : c.geom2;
    const int other = foot == c.geom1 ? c.geom2 : c.geom1;
    const GeomLaw& g = geom_law_[static_cast<std::size_t>(other)];
    if (g.foam >= 0) {
      // A foam top is a plane: keep the contact only over the block's footprint, and not for a
      // foot that arrives more than 2 cm below the top without being in foam contact (it came in
      // from the side, whose faces are not modelled: as in the home engine, §5.1).
      const FoamBlock& f = w.foams[static_cast<std::size_t>(g.foam)];
      const mjtNum* x = d->geom_xpos + 3 * foot;
      const MjLeg& leg = legs_[static_cast<std::size_t>(foot_of_geom_[static_cast<std::size_t>(foot)])];
      if (!f.contains(x[0], x[1]) || (!leg.foam_contact && -c.dist > 0.02)) continue;
    }
    if (g.K > 0.0) {
      const double A = m->body_invweight0[2 * m->geom_bodyid[foot]] + g.invweight;
      double Ks = g.K * (1.0 - dimp) * A, Bs = g.B * (1.0 - dimp) * A;
      // Stability at the time step: the penetration's natural frequency sqrt(K_s / d) times h
      // stays at most 0.5 and h B_s / d at most 1 (a light foot on a stiff ground is made softer;
      // counted in SimStats::contact_laws_limited).
      const double h = m->opt.timestep, Ks_max = dimp * 0.25 / (h * h), Bs_max = dimp / h;
      if (Ks > Ks_max || Bs > Bs_max) {
        ++res_.stats.contact_laws_limited;
        Ks = std::min(Ks, Ks_max);
        Bs = std::min(Bs, Bs_max);
      }
      c.solref[0] = -Ks;
      c.solref[1] = -Bs;
      c.friction[0] = c.friction[1] = g.friction;
    }
    // A slip on a slippery patch (§13): the foot's contacts get the patch's friction.
    if (const int leg = foot_of_geom_[static_cast<std::size_t>(foot)]; leg >= 0 && static_cast<std::size_t>(leg) < patch_mu_.size())
      if (const double mu = patch_mu_[static_cast<std::size_t>(leg)]; !std::isnan(mu)) c.friction[0] = c.friction[1] = mu;
    if (kept != i) d->contact[kept] = c;
    ++kept;
  }
  d->ncon = kept;
}

// The slow foam's fast layer (Hunt-Crossley) on each tile's fast joint, a stop that keeps the
// top from rising above the slow layer (a stiff spring-damper for delta < 0, instead of a joint
// limit: no constraint rows), and gravity compensation of the tiles (their rest is the block's
// top). The slow layer is MuJoCo's own joint spring and damper.
void MujocoSimulator::tileForces() {
  mjData* d = d_.get();
  const double g = o_.gravity_mps2, mt = o_.mujoco.tile_mass_kg;
  constexpr double kStop = 2e4, kStopDamping = 60.0;  // [N/m], [N s/m]
  for (const MjTile& t : tiles_) {
    const double delta = -d->qpos[t.fast_qpos];
    const double delta_rate = -d->qvel[t.fast_dof];
    const double F = delta > 0.0 ? t.law->force(delta, delta_rate) : kStop * delta + kStopDamping * delta_rate;
    d->qfrc_applied[t.fast_dof] = F + mt * g;
    d->qfrc_applied[t.slow_dof] = 2 * mt * g;
  }
}

// Force of the ground on each foot, world frame, from MuJoCo's contacts (mj_contactForce: the
// contact frame's normal points from geom1 to geom2; the force acts on geom2).
void MujocoSimulator::footForces() {
  const mjModel* m = m_.get();
  const mjData* d = d_.get();
  for (MjLeg& s : legs_) {
    s.F_ground.setZero();
    s.foam_contact = false;
  }
  for (int i = 0; i < d->ncon; ++i) {
    const mjContact& c = d->contact[i];
    if (c.efc_address < 0) continue;
    for (MjLeg& s : legs_) {
      if (c.geom1 != s.geom && c.geom2 != s.geom) continue;
      s.foam_contact = s.foam_contact || geom_law_[static_cast<std::size_t>(c.geom1 == s.geom ? c.geom2 : c.geom1)].foam >= 0;
      mjtNum f[6];
      mj_contactForce(m, d, i, f);
      const Eigen::Map<const Eigen::Matrix<mjtNum, 3, 3, Eigen::RowMajor>> frame(c.frame);
      Vec3 F = frame.transpose() * Vec3(f[0], f[1], f[2]);
      if (c.geom1 == s.geom) F = -F;
      s.F_ground += F;
    }
  }
}

void MujocoSimulator::checkWarnings(double t) const {
  const mjData* d = d_.get();
  for (int w : {mjWARN_BADQACC, mjWARN_BADQVEL, mjWARN_BADQPOS, mjWARN_CONTACTFULL, mjWARN_CNSTRFULL})
    if (d->warning[w].number > 0) {
      char buf[200];
      std::snprintf(buf, sizeof buf, "MuJoCo simulation failed at t = %.3f s (warning %d: %s)", t, w,
                    w == mjWARN_BADQACC ? "bad qacc" : w == mjWARN_CONTACTFULL ? "contact list full" : "bad state");
      throw std::runtime_error(buf);
    }
}

void MujocoSimulator::recordSample(std::size_t k, double t_k) {
  // Called after mj_step2 of the sample's first step: qpos/qvel hold the next state; the
  // sample's state is in base_ and legs_ (from mj_step1), its accelerations, contact forces,
  // actuator forces and acceleration sensors in mjData.
  const mjModel* m = m_.get();
  const mjData* d = d_.get();
  SimTruth& tr = res_.truth;
  data::Dataset& ds = res_.dataset;
  data::ContactStream& cs = *ds.contacts;
  const Vec3 acc_inst(d->sensordata[imu_acc_adr_], d->sensordata[imu_acc_adr_ + 1], d->sensordata[imu_acc_adr_ + 2]);
  const Vec3 gyro_inst(d->sensordata[imu_gyro_adr_], d->sensordata[imu_gyro_adr_ + 1], d->sensordata[imu_gyro_adr_ + 2]);
  Vec3 gyro = k == 0 ? gyro_inst : Vec3(gyro_sum_ / sum_count_);
  Vec3 acc = k == 0 ? acc_inst : Vec3(acc_sum_ / sum_count_);
  gyro_sum_.setZero();
  acc_sum_.setZero();
  sum_count_ = 0;
  sensors_->imu(gyro, acc);
  ds.imu.t[k] = t_k;
  ds.imu.gyro[k] = gyro;
  ds.imu.acc[k] = acc;

  tr.t[k] = t_k;
  tr.p_w_b[k] = base_.p_w_b;
  tr.R_w_b[k] = base_.R_w_b;
  tr.v_w_b[k] = base_.v_w_b;
  tr.omega_b[k] = base_.omega_b;
  const mjtNum* qa = d->qacc + root_dof_;
  tr.domega_b[k] = Vec3(qa[3], qa[4], qa[5]);
  tr.a_w_b[k] = Vec3(qa[0], qa[1], qa[2]);
  tr.mount_deflection_m[k] = 0.0;  // rigid trunk
  tr.mount_deflection_rate_mps[k] = 0.0;
  const auto kk = static_cast<Eigen::Index>(k);
  cs.t[k] = t_k;
  ds.joints.t[k] = t_k;
  for (int l = 0; l < L_; ++l) {
    const auto ul = static_cast<std::size_t>(l);
    const MjLeg& s = legs_[ul];
    const Leg& leg = model_->leg(l);
    for (int i = 0; i < 3; ++i) {
      const int jn = leg.first_joint + i;
      const double q = s.q[i];
      if (q < leg.links[static_cast<std::size_t>(i)].lower || q > leg.links[static_cast<std::size_t>(i)].upper)
        ++res_.stats.joint_limit_violations;
      tr.q(jn, kk) = q;
      tr.qd(jn, kk) = s.qd[i];
      tr.qdd(jn, kk) = d->qacc[s.dof[static_cast<std::size_t>(i)]];
      const double tau = d->actuator_force[s.act[static_cast<std::size_t>(i)]];
      sensors_->joint(k, jn, q, s.qd[i], tau, ds.joints.q(jn, kk), ds.joints.qd(jn, kk), ds.joints.tau(jn, kk));
    }
    // Feet from MuJoCo itself (not from proprio's kinematics): the foot site and its velocity
    // of the sample's state (mj_step2 leaves the positions and velocity sensors of mj_step1).
    const Vec3 x(d->site_xpos[3 * s.site], d->site_xpos[3 * s.site + 1], d->site_xpos[3 * s.site + 2]);
    const Vec3 v(d->sensordata[s.vel_sensor], d->sensordata[s.vel_sensor + 1], d->sensordata[s.vel_sensor + 2]);
    tr.p_w_foot[ul][k] = x;
    tr.v_w_foot[ul][k] = v;
    tr.F_w_foot[ul][k] = s.F_ground;
    const bool in_contact = s.F_ground.z() > 0.0;
    tr.contact[ul][k] = in_contact ? 1 : 0;
    tr.on_foam[ul][k] = scenario_.world.foamAt(x.x(), x.y()) >= 0 ? 1 : 0;
    tr.scheduled_stance[ul][k] = s.stance ? 1 : 0;
    tr.terrain[ul][k] = static_cast<std::uint8_t>(scenario_.world.kindAt(x.x(), x.y()));
    const double rest = restHeight(x);
    tr.sinkage_m[ul][k] = rest - (x.z() - r_foot_);
    double surface = rest;
    if (in_contact) {
      surface = x.z() - r_foot_;
    } else if (s.tile >= 0) {
      const MjTile& t = tiles_[static_cast<std::size_t>(s.tile)];
      surface = d->xpos[3 * t.body_top + 2];
    }
    tr.surface_z_m[ul][k] = surface;
    cs.contact(l, kk) = in_contact ? 1 : 0;
    cs.force_w.block<3, 1>(3 * l, kk) = s.F_ground;
  }
  (void)m;
  if (k % kMocapDecimation == 0) {
    data::GroundTruthStream& gt = *ds.groundtruth;
    gt.t.push_back(t_k);
    Vec3 p = base_.p_w_b;
    Mat3 R = base_.R_w_b;
    sensors_->mocap(p, R);
    gt.p_w_b.push_back(p);
    gt.q_w_b.push_back(quaternionFromRotation(R));
    gt.v_w_b.push_back(base_.v_w_b);
  }
}

SimResult MujocoSimulator::run(const std::function<void(double)>& progress) {
  mjModel* m = m_.get();
  mjData* d = d_.get();
  std::size_t progress_next = 0;
  const std::size_t progress_step = std::max<std::size_t>(1, n_samples_ / 100);
  for (std::size_t k = 0; k < n_samples_; ++k) {
    const double t_k = static_cast<double>(k) * kSampleDt;
    for (int j = 0; j < steps_per_sample_; ++j) {
      const double t = t_k + j * h_;
      if (events_->hasSlip())  // the contact of the previous step (a touchdown starts the patch)
        for (int l = 0; l < L_; ++l)
          patch_mu_[static_cast<std::size_t>(l)] = events_->patchFriction(l, t, legs_[static_cast<std::size_t>(l)].F_ground.z() > 0.0);
      step1();
      stateFromMujoco();
      gaitStep(t);
      if (j == 0) control(t);
      legTorques(t);
      tileForces();
      // A push (§13): the whole robot's mass times dv over the push, at the base body's centre of
      // mass (xfrc_applied: world frame, at the body's xipos).
      const Vec3 F_push = events_->baseForce_w(t, M_, -m->opt.gravity[2], base_.p_w_b.z(), base_.v_w_b.z());
      for (int i = 0; i < 3; ++i) d->xfrc_applied[6 * base_body_ + i] = F_push[i];
      mj_step2(m, d);
      checkWarnings(t);
      footForces();
      if (j == 0) {
        recordSample(k, t_k);
        if (k + 1 == n_samples_) break;
      }
      // IMU mean over the sample period (as the home engine): the specific force of each step's
      // state (what moved the velocity over the step), the angular rate of the rotation update
      // (semi-implicit Euler rotates by the new velocity).
      acc_sum_ += Vec3(d->sensordata[imu_acc_adr_], d->sensordata[imu_acc_adr_ + 1], d->sensordata[imu_acc_adr_ + 2]);
      const mjtNum* qv = d->qvel + root_dof_;
      gyro_sum_ += ext_.R_b_imu.transpose() * Vec3(qv[3], qv[4], qv[5]);
      ++sum_count_;
    }
    if (progress && k >= progress_next) {
      progress(static_cast<double>(k) / static_cast<double>(n_samples_));
      progress_next += progress_step;
    }
  }
  res_.stats.samples = n_samples_;
  if (progress) progress(1.0);
  groundStats(res_, Engine::kMujoco, {});
  data::DatasetMeta meta;
  meta.robot = model_->name();
  meta.imu_name = imu_name_;
  meta.R_b_imu = mount_->R_b_imu;
  meta.p_b_imu = mount_->p_b_imu;
  scenarioMeta(res_, o_, imu_name_, meta);
  return std::move(res_);
}

}  // namespace

SimResult simulateMujoco(const SimOptions& o, const std::function<void(double)>& progress,
                         std::shared_ptr<const RobotModel> robot) {
  MujocoSimulator sim(o, std::move(robot));
  return sim.run(progress);
}

}  // namespace detail

std::string mujocoModelXml(const RobotModel& model, const World& world, const SimOptions& o, const std::string& imu) {
  const ImuMount* mount = imu.empty() ? (model.imus().empty() ? nullptr : &model.imus().front()) : model.imu(imu);
  ImuMount none;
  if (mount == nullptr && !imu.empty()) badOption("the robot has no IMU named " + imu);
  std::vector<Vec3> footholds;
  for (const Leg& leg : model.legs()) footholds.push_back(footPosition(leg, leg.q_nominal));
  return detail::mujocoXml(model, world, o, mount != nullptr ? *mount : none, footholds);
}

}  // namespace proprio::sim
