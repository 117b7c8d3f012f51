// importBag: a ROS1 bag into a proprio dataset by an ImportMap (import.hpp).
#include "proprio/bag/import.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <functional>
#include <map>
#include <memory>
#include <nlohmann/json.hpp>
#include <numeric>
#include <set>

#include "proprio/bag/message_schema.hpp"
#include "proprio/bag/message_value.hpp"
#include "proprio/core/error.hpp"
#include "proprio/core/robot_loader.hpp"
#include "proprio/datasets/csv.hpp"
#include "proprio/datasets/io.hpp"

namespace proprio::bag {

namespace fs = std::filesystem;

namespace {

constexpr int64_t kNsPerSec = 1000000000;

const char* timeName(TimeSource t) { return t == TimeSource::kHeader ? "header" : "receive"; }

std::string join(const std::vector<std::string>& v) {
  std::string out;
  for (const auto& s : v) out += (out.empty() ? "" : ", ") + s;
  return out;
}

std::string replaceIndex(const std::string& tmpl, int i) {
  std::string out = tmpl;
  const std::string idx = std::to_string(i);
  for (std::size_t p = out.find("{i}"); p != std::string::npos; p = out.find("{i}", p + idx.size())) out.replace(p, 3, idx);
  return out;
}

std::string fmtTime(Time t) {
  char buf[48];
  std::snprintf(buf, sizeof buf, "%u.%09u", t.sec, t.nsec);
  return buf;
}

/// One mapped stream while the bag is read: the raw samples in receive order.
struct Collector {
  std::string section;  ///< "imu", "joints", "groundtruth", "feet"
  std::string file;     ///< "imu.csv", ...
  const StreamMap* map = nullptr;
  TimeSource time = TimeSource::kHeader;
  MapPos time_pos;
  std::size_t width = 0;
  std::vector<int64_t> ns;
  std::vector<double> values;  ///< width per sample
  std::size_t messages = 0;
  std::size_t out_of_order = 0;
  std::vector<std::string> types;
};

/// The context of one message, for errors.
struct MessageCtx {
  const ImportMap* map = nullptr;
  const BagReader* bag = nullptr;
  const Collector* stream = nullptr;
  const Connection* connection = nullptr;
  std::size_t number = 0;  ///< 1-based, among the topic's messages in receive order
  Time receive;

  std::string where() const {
    return connection->topic + " (" + connection->type + ") message " + std::to_string(number) + " (receive time " +
           fmtTime(receive) + ")";
  }
  /// A field path the message lacks, reported at the map's position of the path.
  [[noreturn]] void fieldError(const MapPos& pos, const std::string& what, const std::string& path, const InputError& e,
                               const std::string& hint = {}) const {
    throw InputError(ErrorKind::kBadFieldPath, map->fileName(), pos.line, pos.column,
                     what + ": field '" + path + "' of " + where() + ": " + e.message() + hint);
  }
  /// Bad data in the bag.
  [[noreturn]] void dataError(ErrorKind kind, const std::string& msg) const {
    throw InputError(kind, bag->path(), 0, 0, stream->section + ": " + where() + ": " + msg);
  }
};

/// A numeric leaf read by path, with errors at the map.
struct Leaf {
  std::string path;
  MapPos pos;
  std::string what;  ///< the map key, e.g. "imu.gyro"
  std::string hint;  ///< appended to a path error
  double read(const Value& msg, const MessageCtx& ctx) const {
    double v = 0.0;
    try {
      v = msg.number(path);
    } catch (const InputError& e) {
      if (e.kind() != ErrorKind::kBadFieldPath) throw;
      ctx.fieldError(pos, what, path, e, hint);
    }
    if (!std::isfinite(v)) ctx.dataError(ErrorKind::kNonFinite, "field '" + path + "' is " + std::to_string(v) + " (expected a finite number)");
    return v;
  }
};

/// The component paths of a VectorField on `msg`: one path to a message (fields x, y, z and for
/// n = 4 w, taken in the order w x y z) or to an array of n numbers, or n paths.
std::vector<Leaf> vectorLeaves(const VectorField& v, std::size_t n, const std::string& what, const Value& msg,
                               const MessageCtx& ctx) {
  std::vector<Leaf> out;
  if (v.paths.size() == n) {
    for (const auto& p : v.paths) out.push_back({p, v.pos, what, {}});
    return out;
  }
  const std::string& p = v.paths.at(0);
  Value sub;
  try {
    sub = msg.get(p);
  } catch (const InputError& e) {
    if (e.kind() != ErrorKind::kBadFieldPath) throw;
    ctx.fieldError(v.pos, what, p, e);
  }
  static const char* xyz[] = {"x", "y", "z"};
  static const char* wxyz[] = {"w", "x", "y", "z"};
  if (sub.kind() == Value::Kind::kMessage) {
    for (std::size_t i = 0; i < n; ++i) {
      const char* c = n == 4 ? wxyz[i] : xyz[i];
      if (sub.field(c) == nullptr) {
        std::string have;
        for (const auto& f : sub.spec()->fields) have += (have.empty() ? "" : ", ") + f.name;
        throw InputError(ErrorKind::kBadFieldPath, ctx.map->fileName(), v.pos.line, v.pos.column,
                         what + ": '" + p + "' of " + ctx.where() + " is a " + sub.spec()->name + " without field '" + c +
                             "' (fields: " + have + "); give the " + std::to_string(n) + " component paths as a list");
      }
      out.push_back({p + "." + c, v.pos, what, {}});
    }
  } else if (sub.kind() == Value::Kind::kArray) {
    for (std::size_t i = 0; i < n; ++i) out.push_back({p + "[" + std::to_string(i) + "]", v.pos, what, {}});
  } else {
    throw InputError(ErrorKind::kBadFieldPath, ctx.map->fileName(), v.pos.line, v.pos.column,
                     what + ": '" + p + "' of " + ctx.where() + " is a single value: expected a message with fields " +
                         (n == 4 ? "w, x, y, z" : "x, y, z") + ", an array of " + std::to_string(n) + " numbers or a list of " +
                         std::to_string(n) + " paths");
  }
  return out;
}

/// Extracts one stream's values from one message; bound to one connection on its first message.
class Binding {
 public:
  virtual ~Binding() = default;
  virtual void read(const Value& msg, const MessageCtx& ctx, double* out) = 0;
};

class LeafBinding : public Binding {
 public:
  explicit LeafBinding(std::vector<Leaf> leaves, std::vector<double> scales) : leaves_(std::move(leaves)), scales_(std::move(scales)) {}
  void read(const Value& msg, const MessageCtx& ctx, double* out) override {
    for (std::size_t i = 0; i < leaves_.size(); ++i) out[i] = scales_[i] * leaves_[i].read(msg, ctx);
  }

 private:
  std::vector<Leaf> leaves_;
  std::vector<double> scales_;
};

/// What a robot joint reads: resolved against the robot and the map.
struct JointPlan {
  int robot_index = 0;
  const JointSource* source = nullptr;  ///< null: by its own name, unit transform
  std::string name;                     ///< the name to look up (when by name)
  int index = -1;                       ///< the fixed index (when by index)
  MapPos pos;
};

class JointBinding : public Binding {
 public:
  JointBinding(const JointsMap& m, const std::vector<JointPlan>& plan, std::string q, std::string qd, std::string tau, MapPos q_pos,
               MapPos qd_pos, MapPos tau_pos, std::string names)
      : map_(m), plan_(plan), names_path_(std::move(names)) {
    tmpl_[0] = {std::move(q), q_pos, "joints.q", {}};
    tmpl_[1] = {std::move(qd), qd_pos, "joints.qd", {}};
    tmpl_[2] = {std::move(tau), tau_pos, "joints.tau",
                " (joints.csv requires a torque for every joint, datasets/FORMAT.md: the map's joints.tau must name a torque field "
                "that every message fills)"};
    by_name_ = std::any_of(plan_.begin(), plan_.end(), [](const JointPlan& p) { return p.index < 0; });
    leaves_.resize(plan_.size() * 3);
    index_.assign(plan_.size(), -2);
  }
  void read(const Value& msg, const MessageCtx& ctx, double* out) override {
    if (by_name_) updateNames(msg, ctx);
    const std::size_t nj = plan_.size();
    for (std::size_t k = 0; k < nj; ++k) {
      const JointPlan& p = plan_[k];
      const int idx = p.index >= 0 ? p.index : name_index_[k];
      if (idx != index_[k]) {
        for (int c = 0; c < 3; ++c) {
          leaves_[3 * k + static_cast<std::size_t>(c)] = tmpl_[c];
          leaves_[3 * k + static_cast<std::size_t>(c)].path = replaceIndex(tmpl_[c].path, idx);
          leaves_[3 * k + static_cast<std::size_t>(c)].what += " of joint '" + plan_[k].name + "'";
        }
        index_[k] = idx;
      }
      const double sign = p.source ? p.source->sign : 1.0, scale = p.source ? p.source->scale : 1.0;
      const double offset = p.source ? p.source->offset : 0.0, tau_scale = p.source ? p.source->tau_scale : 1.0;
      const auto r = static_cast<std::size_t>(p.robot_index);
      out[r] = sign * scale * leaves_[3 * k].read(msg, ctx) + offset;
      out[nj + r] = sign * scale * leaves_[3 * k + 1].read(msg, ctx);
      out[2 * nj + r] = sign * tau_scale * leaves_[3 * k + 2].read(msg, ctx);
    }
  }

 private:
  void updateNames(const Value& msg, const MessageCtx& ctx) {
    Value names;
    try {
      names = msg.get(names_path_);
    } catch (const InputError& e) {
      if (e.kind() != ErrorKind::kBadFieldPath) throw;
      ctx.fieldError(map_.names_pos.line > 0 ? map_.names_pos : map_.pos, "joints.names", names_path_, e,
                     " (joints given by source_name are looked up in this list of names)");
    }
    if (names.kind() != Value::Kind::kArray || names.type() != Primitive::kString)
      throw InputError(ErrorKind::kBadFieldPath, ctx.map->fileName(), map_.names_pos.line, map_.names_pos.column,
                       "joints.names: '" + names_path_ + "' of " + ctx.where() + " is not an array of strings");
    std::vector<std::string> list;
    list.reserve(names.size());
    for (const Value& v : names.children()) list.push_back(v.str());
    if (have_names_ && list == names_) return;
    names_ = std::move(list);
    have_names_ = true;
    name_index_.assign(plan_.size(), -1);
    for (std::size_t k = 0; k < plan_.size(); ++k) {
      if (plan_[k].index >= 0) continue;
      const auto it = std::find(names_.begin(), names_.end(), plan_[k].name);
      if (it == names_.end())
        throw InputError(ErrorKind::kUnknownJoint, ctx.map->fileName(), plan_[k].pos.line, plan_[k].pos.column,
                         "joints: joint name '" + plan_[k].name + "' (for robot joint '" + robotName(k) + "') is not in '" + names_path_ +
                             "' of " + ctx.where() + "; its names: " + (names_.empty() ? std::string("(none)") : join(names_)));
      name_index_[k] = static_cast<int>(it - names_.begin());
    }
  }
  std::string robotName(std::size_t k) const { return plan_[k].source ? plan_[k].source->joint : plan_[k].name; }

  const JointsMap& map_;
  const std::vector<JointPlan>& plan_;
  std::string names_path_;
  Leaf tmpl_[3];
  bool by_name_ = false;
  bool have_names_ = false;
  std::vector<std::string> names_;
  std::vector<int> name_index_;
  std::vector<int> index_;   ///< the index the cached leaves were made for
  std::vector<Leaf> leaves_;  ///< q, qd, tau per plan entry
};

bool isType(const Connection& c, const char* type) { return c.type == type; }

/// One mapped stream with its map, the rules to bind a connection, and the collected samples.
struct StreamJob {
  Collector data;
  std::function<std::unique_ptr<Binding>(const Connection&, const Value&, const MessageCtx&)> bind;
  std::map<uint32_t, std::unique_ptr<Binding>> bindings;  ///< per connection id
  int64_t last_ns = 0;
};

std::shared_ptr<const RobotModel> loadMapRobot(const ImportMap& map) {
  const std::string f = map.fileName();
  if (!map.robot.name.empty()) {
    const auto names = shippedRobotNames();
    if (std::find(names.begin(), names.end(), map.robot.name) == names.end())
      throw InputError(ErrorKind::kBadValue, f, map.robot.pos.line, map.robot.pos.column,
                       "unknown robot '" + map.robot.name + "' (shipped robots: " + join(names) + "; or give robot: {config: path/to/robot.yaml})");
    return std::make_shared<const RobotModel>(loadShippedRobot(map.robot.name));
  }
  if (!fs::exists(map.robot.config))
    throw InputError(ErrorKind::kIo, f, map.robot.pos.line, map.robot.pos.column,
                     "robot config " + map.robot.config.string() + " does not exist (a relative robot.config is read from the map's folder)");
  return std::make_shared<const RobotModel>(loadRobot(map.robot.config));
}

/// The joint plan: every robot joint once, in the map's order of entries (robot order when the
/// map gives no mapping).
std::vector<JointPlan> jointPlan(const ImportMap& map, const RobotModel& robot) {
  const std::string f = map.fileName();
  const JointsMap& jm = map.joints;
  std::vector<JointPlan> plan;
  if (jm.mapping.empty()) {
    for (int j = 0; j < robot.numJoints(); ++j) {
      JointPlan p;
      p.robot_index = j;
      p.name = robot.jointNames()[static_cast<std::size_t>(j)];
      p.pos = jm.pos;
      plan.push_back(p);
    }
    return plan;
  }
  std::vector<char> mapped(static_cast<std::size_t>(robot.numJoints()), 0);
  for (const JointSource& s : jm.mapping) {
    const int j = robot.jointIndex(s.joint);
    if (j < 0)
      throw InputError(ErrorKind::kUnknownJoint, f, s.pos.line, s.pos.column,
                       "joints.mapping: the robot has no joint '" + s.joint + "' (its joints: " + join(robot.jointNames()) + ")");
    mapped[static_cast<std::size_t>(j)] = 1;
    JointPlan p;
    p.robot_index = j;
    p.source = &s;
    p.index = s.source_index;
    p.name = s.source_index >= 0 ? s.joint : (s.source_name.empty() ? s.joint : s.source_name);
    p.pos = s.source_pos;
    plan.push_back(p);
  }
  std::vector<std::string> missing;
  for (int j = 0; j < robot.numJoints(); ++j)
    if (!mapped[static_cast<std::size_t>(j)]) missing.push_back(robot.jointNames()[static_cast<std::size_t>(j)]);
  if (!missing.empty())
    throw InputError(ErrorKind::kMissingJoint, f, jm.mapping_pos.line, jm.mapping_pos.column,
                     "joints.mapping: robot joints without a source: " + join(missing) + " (joints.csv needs every robot joint)");
  return plan;
}

/// Per-robot-leg foot sources, in model order.
std::vector<const FootSource*> feetPlan(const ImportMap& map, const RobotModel& robot) {
  const std::string f = map.fileName();
  std::vector<const FootSource*> plan(static_cast<std::size_t>(robot.numLegs()), nullptr);
  std::vector<std::string> legs;
  for (const auto& l : robot.legs()) legs.push_back(l.name);
  for (const FootSource& s : map.feet->legs) {
    const int l = robot.legIndex(s.leg);
    if (l < 0)
      throw InputError(ErrorKind::kBadValue, f, s.pos.line, s.pos.column, "feet.legs: the robot has no leg '" + s.leg + "' (its legs: " + join(legs) + ")");
    plan[static_cast<std::size_t>(l)] = &s;
  }
  std::vector<std::string> missing;
  for (std::size_t l = 0; l < plan.size(); ++l)
    if (plan[l] == nullptr) missing.push_back(legs[l]);
  if (!missing.empty())
    throw InputError(ErrorKind::kBadValue, f, map.feet->legs_pos.line, map.feet->legs_pos.column,
                     "feet.legs: robot legs without a force: " + join(missing) + " (feet.csv has every leg)");
  return plan;
}

/// meta.yaml's imu block from the map and the robot.
void imuMount(const ImportMap& map, const RobotModel& robot, data::DatasetMeta& meta) {
  const ImuMap& im = map.imu;
  if (im.position) {
    meta.imu_name = im.name;
    meta.p_b_imu = *im.position;
    meta.q_b_imu_as_read = *im.rotation_wxyz;
    meta.R_b_imu = rotationFromQuaternion(*im.rotation_wxyz);
    return;
  }
  std::vector<std::string> names;
  for (const auto& m : robot.imus()) names.push_back(m.name);
  const ImuMount* mount = nullptr;
  if (!im.mount.empty()) {
    mount = robot.imu(im.mount);
    if (mount == nullptr)
      throw InputError(ErrorKind::kBadValue, map.fileName(), im.mount_pos.line, im.mount_pos.column,
                       "imu.mount: the robot has no IMU '" + im.mount + "' (its IMUs: " + (names.empty() ? "none" : join(names)) + ")");
  } else if (robot.imus().size() == 1) {
    mount = &robot.imus()[0];
  } else {
    throw InputError(ErrorKind::kMissingKey, map.fileName(), im.pos.line, im.pos.column,
                     "imu: give 'mount' (an IMU of the robot config: " + (names.empty() ? "it has none" : join(names)) +
                         ") or 'position' and 'rotation_wxyz' (the IMU frame in the base frame)");
  }
  meta.imu_name = mount->name;
  meta.p_b_imu = mount->p_b_imu;
  meta.R_b_imu = mount->R_b_imu;
  meta.q_b_imu_as_read = quaternionFromRotation(mount->R_b_imu);
}

/// meta.robot / robot_config and dataset.dir so that writeDataset copies the config (and its
/// URDF) into the dataset when the URDF lies in or below the config's folder.
void robotMeta(const ImportMap& map, data::Dataset& ds, ImportReport& report) {
  if (!map.robot.name.empty()) {
    ds.meta.robot = map.robot.name;
    report.robot = map.robot.name;
    return;
  }
  const fs::path config = fs::weakly_canonical(map.robot.config);
  report.robot = config.string();
  fs::path urdf;
  parseRobotConfig(config, &urdf);
  const fs::path dir = config.parent_path();
  const fs::path rel_urdf = fs::weakly_canonical(urdf).lexically_relative(dir);
  const bool inside = !rel_urdf.empty() && *rel_urdf.begin() != "..";
  ds.meta.robot.clear();
  if (inside && !dir.filename().empty() && !dir.parent_path().empty()) {
    ds.dir = dir.parent_path();
    ds.meta.robot_config = (fs::path(dir.filename()) / config.filename()).generic_string();
  } else {
    ds.meta.robot_config = config.string();
    report.notes.push_back("the robot config is referenced by its absolute path, not copied (its URDF " + urdf.string() +
                           " is outside its folder): the dataset is not self-contained");
  }
}

int64_t stampNs(const Value& msg, const MessageCtx& ctx, const Collector& c) {
  const Value* header = msg.field("header");
  const Value* stamp = header != nullptr ? header->field("stamp") : nullptr;
  if (stamp == nullptr || stamp->kind() != Value::Kind::kTime) {
    const MapPos pos = c.time_pos.line > 0 ? c.time_pos : c.map->pos;
    throw InputError(ErrorKind::kBadFieldPath, ctx.map->fileName(), pos.line, pos.column,
                     c.section + ": time is header, but " + ctx.connection->type + " (" + ctx.connection->topic +
                         ") has no header.stamp: use time: receive");
  }
  const Stamp s = stamp->stampValue();
  if (s.sec == 0 && s.nsec == 0)
    ctx.dataError(ErrorKind::kBadValue, "header.stamp is 0 (the publisher did not stamp it): use time: receive for " + c.section);
  return s.sec * kNsPerSec + s.nsec;
}

/// Stamp order, duplicates, gaps, and the report of one stream. `keep` gets the sample indices to
/// write, in time order; `t` their dataset times.
StreamReport finish(const Collector& c, int64_t origin_ns, double gap_factor, std::vector<std::size_t>& keep, std::vector<double>& t) {
  StreamReport r;
  r.file = c.file;
  r.topic = c.map->topic;
  for (const auto& type : c.types) r.type += (r.type.empty() ? "" : "|") + type;
  r.time = c.time;
  r.messages = c.messages;
  r.out_of_order = c.out_of_order;
  std::vector<std::size_t> order(c.ns.size());
  std::iota(order.begin(), order.end(), std::size_t{0});
  std::stable_sort(order.begin(), order.end(), [&](std::size_t a, std::size_t b) { return c.ns[a] < c.ns[b]; });
  keep.clear();
  t.clear();
  for (const std::size_t k : order) {
    const double tk = static_cast<double>(c.ns[k] - origin_ns) / 1e9;
    if (!t.empty() && !(tk > t.back())) {
      ++r.duplicates;
      continue;
    }
    keep.push_back(k);
    t.push_back(tk);
  }
  r.rows = t.size();
  r.t_first = t.front();
  r.t_last = t.back();
  if (t.size() > 1) {
    std::vector<double> steps(t.size() - 1);
    for (std::size_t k = 0; k + 1 < t.size(); ++k) steps[k] = t[k + 1] - t[k];
    std::vector<double> sorted = steps;
    std::nth_element(sorted.begin(), sorted.begin() + static_cast<std::ptrdiff_t>(sorted.size() / 2), sorted.end());
    r.median_step_s = sorted[sorted.size() / 2];
    r.rate_hz = r.median_step_s > 0 ? 1.0 / r.median_step_s : 0.0;
    for (std::size_t k = 0; k < steps.size(); ++k)
      if (steps[k] > gap_factor * r.median_step_s) r.gaps.push_back({t[k], steps[k]});
  }
  return r;
}

}  // namespace

ImportResult importBag(const BagReader& bag, const ImportMap& map) {
  map.validate();
  const std::string f = map.fileName();
  ImportResult result;
  data::Dataset& ds = result.dataset;
  ImportReport& report = result.report;
  report.bag = bag.path();
  report.map = f;

  // The robot and what the map says about it, before reading any message.
  const auto robot = loadMapRobot(map);
  ds.robot = robot;
  const std::vector<JointPlan> joint_plan = jointPlan(map, *robot);
  const std::vector<const FootSource*> feet_plan = map.feet ? feetPlan(map, *robot) : std::vector<const FootSource*>{};
  imuMount(map, *robot, ds.meta);
  robotMeta(map, ds, report);
  ds.meta.terrain = map.terrain;
  const std::string bag_name = fs::path(bag.path()).filename().string();
  ds.meta.description = map.description.empty() ? "imported from " + bag_name : map.description;

  // The topics must be in the bag.
  auto requireTopic = [&](const StreamMap& s, const char* section) {
    if (!bag.connectionsOnTopic(s.topic).empty()) return;
    std::map<std::string, std::string> topics;
    for (const auto& c : bag.connections()) {
      std::string& t = topics[c.topic];
      if (t.find(c.type) == std::string::npos) t += (t.empty() ? "" : "|") + c.type;
    }
    std::string list;
    for (const auto& [name, type] : topics) list += (list.empty() ? "" : ", ") + name + " (" + type + ")";
    throw InputError(ErrorKind::kBadValue, f, s.topic_pos.line, s.topic_pos.column,
                     std::string(section) + ".topic: '" + s.topic + "' is not in " + bag_name + "; its topics: " + (list.empty() ? "none" : list));
  };
  requireTopic(map.imu, "imu");
  requireTopic(map.joints, "joints");
  if (map.groundtruth) requireTopic(*map.groundtruth, "groundtruth");
  FeetMap feet_map;
  if (map.feet) {
    feet_map = *map.feet;
    if (feet_map.topic.empty()) {
      feet_map.topic = map.joints.topic;
      feet_map.topic_pos = map.joints.topic_pos;
    }
    requireTopic(feet_map, "feet");
  }

  const int nj = robot->numJoints();
  std::vector<std::unique_ptr<StreamJob>> jobs;
  auto addJob = [&](const char* section, const char* file, const StreamMap& s, std::size_t width) -> StreamJob& {
    auto job = std::make_unique<StreamJob>();
    job->data.section = section;
    job->data.file = file;
    job->data.map = &s;
    job->data.time = s.time.value_or(map.time);
    job->data.time_pos = s.time ? s.time_pos : map.time_pos;
    job->data.width = width;
    jobs.push_back(std::move(job));
    return *jobs.back();
  };

  // imu.csv
  StreamJob& imu_job = addJob("imu", "imu.csv", map.imu, 6);
  imu_job.bind = [&map](const Connection& c, const Value& msg, const MessageCtx& ctx) -> std::unique_ptr<Binding> {
    VectorField gyro = map.imu.gyro, acc = map.imu.acc;
    const bool imu_type = isType(c, "sensor_msgs/Imu");
    if (gyro.paths.empty() && imu_type) gyro = {{"angular_velocity"}, map.imu.pos};
    if (acc.paths.empty() && imu_type) acc = {{"linear_acceleration"}, map.imu.pos};
    for (const auto* v : {&gyro, &acc})
      if (v->paths.empty())
        throw InputError(ErrorKind::kMissingKey, map.fileName(), map.imu.pos.line, map.imu.pos.column,
                         std::string("imu.") + (v == &gyro ? "gyro" : "acc") + ": " + c.topic + " is a " + c.type +
                             ", not a sensor_msgs/Imu: give the field path (e.g. 'imu.gyroscope')");
    std::vector<Leaf> leaves = vectorLeaves(gyro, 3, "imu.gyro", msg, ctx);
    for (Leaf& l : vectorLeaves(acc, 3, "imu.acc", msg, ctx)) leaves.push_back(std::move(l));
    const double gs = map.imu.gyro_scale, as = map.imu.acc_scale;
    return std::make_unique<LeafBinding>(std::move(leaves), std::vector<double>{gs, gs, gs, as, as, as});
  };

  // joints.csv
  StreamJob& joint_job = addJob("joints", "joints.csv", map.joints, static_cast<std::size_t>(3 * nj));
  joint_job.bind = [&map, &joint_plan](const Connection& c, const Value&, const MessageCtx&) -> std::unique_ptr<Binding> {
    const JointsMap& jm = map.joints;
    const bool js = isType(c, "sensor_msgs/JointState");
    std::string q = jm.q, qd = jm.qd, tau = jm.tau;
    MapPos q_pos = jm.q_pos, qd_pos = jm.qd_pos, tau_pos = jm.tau_pos;
    if (js) {
      if (q.empty()) q = "position[{i}]", q_pos = jm.pos;
      if (qd.empty()) qd = "velocity[{i}]", qd_pos = jm.pos;
      if (tau.empty()) tau = "effort[{i}]", tau_pos = jm.pos;
    }
    const char* needs = q.empty() ? "q" : qd.empty() ? "qd" : tau.empty() ? "tau" : nullptr;
    if (needs != nullptr) {
      const std::string key = needs;
      const std::string example = key == "q" ? "motorState[{i}].q" : key == "qd" ? "motorState[{i}].dq" : "motorState[{i}].tauEst";
      throw InputError(ErrorKind::kMissingKey, map.fileName(), jm.pos.line, jm.pos.column,
                       "joints." + key + ": " + c.topic + " is a " + c.type + ", not a sensor_msgs/JointState, so there is no default " +
                           (key == "tau" ? "torque field; joints.csv requires tau for every joint (datasets/FORMAT.md): the map needs a "
                                           "torque field, "
                                         : "field: ") +
                           "e.g. joints." + key + ": '" + example + "' ({i}: the joint's source_index)");
    }
    return std::make_unique<JointBinding>(jm, joint_plan, q, qd, tau, q_pos, qd_pos, tau_pos, jm.names);
  };

  // groundtruth.csv
  StreamJob* gt_job = nullptr;
  if (map.groundtruth) {
    gt_job = &addJob("groundtruth", "groundtruth.csv", *map.groundtruth, 7);
    gt_job->bind = [&map](const Connection& c, const Value& msg, const MessageCtx& ctx) -> std::unique_ptr<Binding> {
      const GroundTruthMap& gm = *map.groundtruth;
      VectorField p = gm.position, q = gm.orientation;
      std::string dp, dq;
      if (isType(c, "geometry_msgs/PoseStamped")) dp = "pose.position", dq = "pose.orientation";
      else if (isType(c, "geometry_msgs/TransformStamped")) dp = "transform.translation", dq = "transform.rotation";
      else if (isType(c, "nav_msgs/Odometry") || isType(c, "geometry_msgs/PoseWithCovarianceStamped"))
        dp = "pose.pose.position", dq = "pose.pose.orientation";
      if (p.paths.empty() && !dp.empty()) p = {{dp}, gm.pos};
      if (q.paths.empty() && !dq.empty()) q = {{dq}, gm.pos};
      if (p.paths.empty() || q.paths.empty())
        throw InputError(ErrorKind::kMissingKey, map.fileName(), gm.pos.line, gm.pos.column,
                         std::string("groundtruth.") + (p.paths.empty() ? "position" : "orientation") + ": " + c.topic + " is a " + c.type +
                             " (defaults exist for geometry_msgs/PoseStamped, geometry_msgs/TransformStamped, nav_msgs/Odometry, "
                             "geometry_msgs/PoseWithCovarianceStamped): give the field path");
      std::vector<Leaf> leaves = vectorLeaves(p, 3, "groundtruth.position", msg, ctx);
      for (Leaf& l : vectorLeaves(q, 4, "groundtruth.orientation", msg, ctx)) leaves.push_back(std::move(l));
      return std::make_unique<LeafBinding>(std::move(leaves), std::vector<double>(7, 1.0));
    };
  }

  // feet.csv
  StreamJob* feet_job = nullptr;
  if (map.feet) {
    feet_job = &addJob("feet", "feet.csv", feet_map, feet_plan.size());
    feet_job->bind = [&map, &feet_plan](const Connection&, const Value&, const MessageCtx&) -> std::unique_ptr<Binding> {
      std::vector<Leaf> leaves;
      std::vector<double> scales;
      for (const FootSource* s : feet_plan) {
        const std::string path = s->force.empty() ? replaceIndex(map.feet->force, s->source_index) : s->force;
        leaves.push_back({path, s->force.empty() ? map.feet->force_pos : s->pos, "feet.legs '" + s->leg + "'", {}});
        scales.push_back(s->scale);
      }
      return std::make_unique<LeafBinding>(std::move(leaves), std::move(scales));
    };
  }

  // One pass over the bag: every message decoded once, handed to each stream of its topic.
  std::set<std::string> topic_set;
  for (const auto& j : jobs) topic_set.insert(j->data.map->topic);
  const std::vector<std::string> topics(topic_set.begin(), topic_set.end());
  std::map<uint32_t, std::unique_ptr<MessageSchema>> schemas;
  std::map<std::string, std::size_t> counts;
  std::vector<double> row;
  bag.forEachMessage(topics, [&](const MessageRef& m) {
    const Connection& c = *m.connection;
    auto& schema = schemas[c.id];
    if (!schema) schema = std::make_unique<MessageSchema>(MessageSchema::parse(c.type, c.message_definition, bag.path() + ": connection " +
                                                                                                                std::to_string(c.id) + " (" + c.topic + ")"));
    const std::size_t number = ++counts[c.topic];
    const Value msg = decodeMessage(*schema, m.data, bag.path() + ": " + c.topic + " message " + std::to_string(number));
    for (const auto& job : jobs) {
      Collector& d = job->data;
      if (d.map->topic != c.topic) continue;
      MessageCtx ctx{&map, &bag, &d, &c, number, m.time};
      auto& binding = job->bindings[c.id];
      if (!binding) {
        binding = job->bind(c, msg, ctx);
        if (std::find(d.types.begin(), d.types.end(), c.type) == d.types.end()) d.types.push_back(c.type);
      }
      const int64_t ns = d.time == TimeSource::kHeader ? stampNs(msg, ctx, d) : static_cast<int64_t>(m.time.toNs());
      row.assign(d.width, 0.0);
      binding->read(msg, ctx, row.data());
      if (gt_job != nullptr && &d == &gt_job->data) {
        const double norm = std::sqrt(row[3] * row[3] + row[4] * row[4] + row[5] * row[5] + row[6] * row[6]);
        if (std::abs(norm - 1.0) > 1e-3) {
          char buf[128];
          std::snprintf(buf, sizeof buf, "the orientation has norm %.9g: expected a unit quaternion (|q| within 1e-3 of 1)", norm);
          ctx.dataError(ErrorKind::kBadValue, buf);
        }
      }
      if (d.messages > 0 && ns < job->last_ns) ++d.out_of_order;
      job->last_ns = ns;
      ++d.messages;
      d.ns.push_back(ns);
      d.values.insert(d.values.end(), row.begin(), row.end());
    }
  });
  for (const auto& job : jobs)
    if (job->data.messages == 0)
      throw InputError(ErrorKind::kEmptyFile, f, job->data.map->topic_pos.line, job->data.map->topic_pos.column,
                       job->data.section + ".topic: " + bag_name + " has no messages on '" + job->data.map->topic + "'");

  // A common time origin: the given one, or the earliest stamp's whole second.
  int64_t origin = 0;
  if (map.t_origin) {
    origin = static_cast<int64_t>(std::llround(*map.t_origin * 1e9));
  } else {
    int64_t first = jobs[0]->data.ns[0];
    for (const auto& job : jobs)
      for (const int64_t ns : job->data.ns) first = std::min(first, ns);
    origin = (first >= 0 ? first / kNsPerSec : (first - kNsPerSec + 1) / kNsPerSec) * kNsPerSec;
  }
  report.t_origin_ns = origin;
  ds.meta.source = {{"generator", "proprio import bag"}, {"bag", bag_name}, {"map", fs::path(f).filename().string()}};
  {
    char buf[48];
    std::snprintf(buf, sizeof buf, "%lld.%09lld", static_cast<long long>(origin / kNsPerSec), static_cast<long long>(origin % kNsPerSec));
    ds.meta.source.emplace_back("t_origin_s", buf);
  }

  std::vector<std::size_t> keep;
  std::vector<double> t;
  auto value = [](const Collector& d, std::size_t k, std::size_t c) { return d.values[k * d.width + c]; };
  for (const auto& job : jobs) {
    const Collector& d = job->data;
    report.streams.push_back(finish(d, origin, map.gap_factor, keep, t));
    const auto n = static_cast<Eigen::Index>(keep.size());
    if (&d == &imu_job.data) {
      ds.imu.t = t;
      for (const std::size_t k : keep) {
        ds.imu.gyro.emplace_back(value(d, k, 0), value(d, k, 1), value(d, k, 2));
        ds.imu.acc.emplace_back(value(d, k, 3), value(d, k, 4), value(d, k, 5));
      }
    } else if (&d == &joint_job.data) {
      ds.joints.t = t;
      ds.joints.q.resize(nj, n);
      ds.joints.qd.resize(nj, n);
      ds.joints.tau.resize(nj, n);
      for (Eigen::Index i = 0; i < n; ++i)
        for (int j = 0; j < nj; ++j) {
          const std::size_t k = keep[static_cast<std::size_t>(i)], jj = static_cast<std::size_t>(j), w = static_cast<std::size_t>(nj);
          ds.joints.q(j, i) = value(d, k, jj);
          ds.joints.qd(j, i) = value(d, k, w + jj);
          ds.joints.tau(j, i) = value(d, k, 2 * w + jj);
        }
    } else if (gt_job != nullptr && &d == &gt_job->data) {
      data::GroundTruthStream gt;
      gt.t = t;
      for (const std::size_t k : keep) {
        gt.p_w_b.emplace_back(value(d, k, 0), value(d, k, 1), value(d, k, 2));
        gt.q_w_b.emplace_back(value(d, k, 3), value(d, k, 4), value(d, k, 5), value(d, k, 6));
      }
      ds.groundtruth = std::move(gt);
    } else if (feet_job != nullptr && &d == &feet_job->data) {
      FootForceStream fs_out;
      for (const auto& leg : robot->legs()) fs_out.legs.push_back(leg.name);
      fs_out.t = t;
      fs_out.force.resize(static_cast<Eigen::Index>(d.width), n);
      for (Eigen::Index i = 0; i < n; ++i)
        for (std::size_t l = 0; l < d.width; ++l) fs_out.force(static_cast<Eigen::Index>(l), i) = value(d, keep[static_cast<std::size_t>(i)], l);
      result.feet = std::move(fs_out);
    }
  }
  return result;
}

std::string importReportJson(const ImportReport& r) {
  using nlohmann::json;
  json streams = json::array();
  for (const auto& s : r.streams) {
    json gaps = json::array();
    for (const auto& g : s.gaps) gaps.push_back({{"t", g.t}, {"length_s", g.length_s}});
    streams.push_back({{"file", s.file},
                       {"topic", s.topic},
                       {"type", s.type},
                       {"time", timeName(s.time)},
                       {"messages", s.messages},
                       {"rows", s.rows},
                       {"duplicates", s.duplicates},
                       {"out_of_order", s.out_of_order},
                       {"t_first", s.t_first},
                       {"t_last", s.t_last},
                       {"span_s", s.t_last - s.t_first},
                       {"median_step_s", s.median_step_s},
                       {"rate_hz", s.rate_hz},
                       {"gaps", gaps}});
  }
  json j = {{"bag", r.bag},
            {"map", r.map},
            {"robot", r.robot},
            {"t_origin_ns", r.t_origin_ns},
            {"t_origin_s", static_cast<double>(r.t_origin_ns) / 1e9},
            {"streams", streams},
            {"notes", r.notes}};
  return j.dump(2) + "\n";
}

void writeImport(const ImportResult& result, const fs::path& out) {
  if (fs::exists(out) && !fs::is_directory(out))
    throw InputError(ErrorKind::kIo, out.string(), 0, 0, "exists and is not a folder: the output of proprio import bag is a dataset folder");
  std::vector<data::ExtraFile> extra;
  if (result.feet) {
    const FootForceStream& feet = *result.feet;
    const std::string name = (out / "feet.csv").string();
    data::CsvWriter w(name);
    std::vector<std::string> cols{"t"};
    for (const auto& leg : feet.legs) cols.push_back(leg + ".force");
    w.header(cols);
    for (std::size_t k = 0; k < feet.size(); ++k) {
      w.field(feet.t[k]);
      for (Eigen::Index l = 0; l < feet.force.rows(); ++l) w.field(feet.force(l, static_cast<Eigen::Index>(k)));
      w.endRow();
    }
    extra.push_back({"feet.csv", w.take()});
  }
  extra.push_back({"import.json", importReportJson(result.report)});
  data::writeDataset(result.dataset, out, extra);
}

}  // namespace proprio::bag
