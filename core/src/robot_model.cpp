#include "proprio/core/robot_model.hpp"

#include <algorithm>
#include <map>
#include <set>

#include "proprio/core/error.hpp"

namespace proprio {

namespace {

Mat3 parallelAxis(double mass, const Vec3& d) {
  return mass * (d.squaredNorm() * Mat3::Identity() - d * d.transpose());
}

}  // namespace

BodyInertia BodyInertia::combinedWith(const BodyInertia& other, const Isometry3& T_this_other) const {
  BodyInertia out;
  out.mass = mass + other.mass;
  if (out.mass <= 0.0) return out;
  const Vec3 c2 = T_this_other * other.com;
  out.com = (mass * com + other.mass * c2) / out.mass;
  const Mat3 R = T_this_other.linear();
  out.inertia_com = inertia_com + parallelAxis(mass, com - out.com) +
                    R * other.inertia_com * R.transpose() + parallelAxis(other.mass, c2 - out.com);
  return out;
}

RobotModel RobotModel::build(const RobotDescription& description, const RobotConfig& config,
                             const std::string& source) {
  auto fail = [&](const std::string& msg) { return InputError(ErrorKind::kBadRobot, source, 0, 0, msg); };

  std::map<std::string, const LinkDescription*> links;
  for (const auto& l : description.links) {
    if (!links.emplace(l.name, &l).second) throw fail("link '" + l.name + "' is defined twice");
  }
  std::map<std::string, const JointDescription*> parent_joint_of;  // child link -> joint
  std::set<std::string> joint_names_seen;
  for (const auto& j : description.joints) {
    if (!joint_names_seen.insert(j.name).second) throw fail("joint '" + j.name + "' is defined twice");
    if (!links.count(j.parent_link)) throw fail("joint '" + j.name + "' has unknown parent link '" + j.parent_link + "'");
    if (!links.count(j.child_link)) throw fail("joint '" + j.name + "' has unknown child link '" + j.child_link + "'");
    if (!parent_joint_of.emplace(j.child_link, &j).second)
      throw fail("link '" + j.child_link + "' has more than one parent joint");
    if (j.type != JointType::kFixed && std::abs(j.axis.norm() - 1.0) > 1e-6)
      throw fail("joint '" + j.name + "' has an axis that is not a unit vector");
  }
  if (config.base_link.empty()) throw fail("robot config names no base_link");
  if (!links.count(config.base_link)) throw fail("base link '" + config.base_link + "' is not in the URDF");
  if (config.legs.empty()) throw fail("robot config defines no legs");

  // The base's rigid chain up to the URDF root: base = c_0, c_1 = parent of c_0, ..., c_k = root,
  // each joined to the next by a fixed joint. T_b_anchor[c] = T_b_c = prod_{n<m} T_{c_n c_{n+1}}^-1
  // over the fixed joints between the base and c (identity for the base itself). Every other link
  // hangs below exactly one of these "anchors".
  std::map<std::string, Isometry3> T_b_anchor;
  std::map<std::string, std::string> joint_below_anchor;  // ancestor c_m -> fixed joint (c_m, c_{m-1})
  std::string root = config.base_link;
  {
    T_b_anchor.emplace(config.base_link, Isometry3::Identity());
    Isometry3 T_b_cur = Isometry3::Identity();
    for (auto it = parent_joint_of.find(root); it != parent_joint_of.end(); it = parent_joint_of.find(root)) {
      const JointDescription* j = it->second;
      if (j->type != JointType::kFixed) {
        std::string top = j->parent_link;
        std::set<std::string> seen{root};
        for (auto up = parent_joint_of.find(top); up != parent_joint_of.end() && seen.insert(top).second;
             up = parent_joint_of.find(top))
          top = up->second->parent_link;
        throw fail("base link '" + config.base_link + "' hangs below the URDF root '" + top + "' through the moving joint '" +
                   j->name + "' (parent link '" + j->parent_link + "'); the base must be the root or joined to it by fixed "
                   "joints only: name as base_link a link above that joint");
      }
      if (T_b_anchor.count(j->parent_link)) throw fail("kinematic loop through link '" + j->parent_link + "'");
      T_b_cur = T_b_cur * j->T_parent_child.inverse();
      T_b_anchor.emplace(j->parent_link, T_b_cur);
      joint_below_anchor.emplace(j->parent_link, j->name);
      root = j->parent_link;
    }
  }

  // The anchor a link hangs from and the joints from that anchor down to the link.
  struct PathFromAnchor {
    std::string anchor;
    std::vector<const JointDescription*> joints;
  };
  auto pathFromAnchor = [&](const std::string& link) {
    PathFromAnchor path;
    std::string cur = link;
    std::set<std::string> visited;
    while (!T_b_anchor.count(cur)) {
      if (!visited.insert(cur).second) throw fail("kinematic loop through link '" + cur + "'");
      auto it = parent_joint_of.find(cur);
      if (it == parent_joint_of.end())
        throw fail("link '" + link + "' is not connected to the base link '" + config.base_link + "'");
      path.joints.push_back(it->second);
      cur = it->second->parent_link;
    }
    std::reverse(path.joints.begin(), path.joints.end());
    path.anchor = cur;
    return path;
  };

  RobotModel model;
  model.name_ = description.name;
  model.base_link_ = config.base_link;
  model.root_link_ = root;

  // Owner of each moving joint: (leg, link index).
  std::map<std::string, std::pair<int, int>> owner_of_joint;
  std::set<std::string> leg_names;
  for (const auto& lc : config.legs) {
    if (!leg_names.insert(lc.name).second) throw fail("leg '" + lc.name + "' is defined twice");
    if (!links.count(lc.foot_frame)) throw fail("foot frame '" + lc.foot_frame + "' of leg '" + lc.name + "' is not in the URDF");
    if (lc.foot_radius < 0.0) throw fail("leg '" + lc.name + "' has a negative foot radius");
    Leg leg;
    leg.name = lc.name;
    leg.foot_frame = lc.foot_frame;
    leg.foot_radius = lc.foot_radius;
    leg.first_joint = static_cast<int>(model.joint_names_.size());
    const PathFromAnchor path = pathFromAnchor(lc.foot_frame);
    // T_acc: the current frame in the previous moving link (in the base frame before the first).
    Isometry3 T_acc = T_b_anchor.at(path.anchor);
    for (const JointDescription* j : path.joints) {
      T_acc = T_acc * j->T_parent_child;
      if (j->type == JointType::kFixed) continue;
      if (owner_of_joint.count(j->name)) throw fail("joint '" + j->name + "' belongs to two legs");
      LegLink link;
      link.joint_name = j->name;
      link.link_name = j->child_link;
      link.T_prev_joint = T_acc;
      link.axis = j->axis.normalized();
      link.lower = j->type == JointType::kContinuous ? -1e9 : j->lower;
      link.upper = j->type == JointType::kContinuous ? 1e9 : j->upper;
      link.effort = j->effort;
      link.velocity = j->velocity;
      owner_of_joint[j->name] = {model.numLegs(), leg.dof};
      leg.links.push_back(link);
      model.joint_names_.push_back(j->name);
      ++leg.dof;
      T_acc = Isometry3::Identity();
    }
    if (leg.dof == 0) throw fail("leg '" + lc.name + "' has no moving joint between the base and its foot");
    if (leg.dof > kMaxLegDof)
      throw fail("leg '" + lc.name + "' has " + std::to_string(leg.dof) + " joints; at most " +
                 std::to_string(kMaxLegDof) + " are supported");
    leg.T_last_foot = T_acc;
    if (!lc.nominal_q.empty() && static_cast<int>(lc.nominal_q.size()) != leg.dof)
      throw fail("leg '" + lc.name + "' has " + std::to_string(leg.dof) + " joints but its nominal stance gives " +
                 std::to_string(lc.nominal_q.size()) + " angles");
    leg.q_nominal = LegVector::Zero(leg.dof);
    for (int i = 0; i < static_cast<int>(lc.nominal_q.size()); ++i) leg.q_nominal[i] = lc.nominal_q[static_cast<std::size_t>(i)];
    model.legs_.push_back(std::move(leg));
  }

  // Merge every link into the rigid body it belongs to: the moving leg link (or the base) it is
  // joined to by fixed joints only (BodyInertia::combinedWith, in the owner's frame).
  model.base_inertia_ = links.at(config.base_link)->inertia;
  for (const auto& l : description.links) {
    if (l.name == config.base_link) continue;
    const PathFromAnchor path = pathFromAnchor(l.name);
    const auto& joints = path.joints;
    // Last moving joint on the path owns the link.
    int last_moving = -1;
    for (int k = 0; k < static_cast<int>(joints.size()); ++k)
      if (joints[static_cast<std::size_t>(k)]->type != JointType::kFixed) last_moving = k;
    Isometry3 T_owner_link = last_moving < 0 ? T_b_anchor.at(path.anchor) : Isometry3::Identity();
    for (int k = last_moving + 1; k < static_cast<int>(joints.size()); ++k)
      T_owner_link = T_owner_link * joints[static_cast<std::size_t>(k)]->T_parent_child;
    if (last_moving < 0) {
      model.base_inertia_ = model.base_inertia_.combinedWith(l.inertia, T_owner_link);
      model.fixed_frames_.emplace_back(l.name, T_owner_link);
      model.base_merged_.push_back(
          {l.name, joints.empty() ? joint_below_anchor.at(path.anchor) : joints.back()->name});
      continue;
    }
    const std::string& jn = joints[static_cast<std::size_t>(last_moving)]->name;
    auto it = owner_of_joint.find(jn);
    if (it == owner_of_joint.end())
      throw fail("joint '" + jn + "' moves but lies on no leg (between the base and a foot frame)");
    LegLink& owner = model.legs_[static_cast<std::size_t>(it->second.first)].links[static_cast<std::size_t>(it->second.second)];
    owner.inertia = owner.inertia.combinedWith(l.inertia, T_owner_link);
    if (last_moving + 1 < static_cast<int>(joints.size())) owner.merged.push_back({l.name, joints.back()->name});
  }
  model.total_mass_ = 0.0;
  for (const auto& l : description.links) model.total_mass_ += l.inertia.mass;
  if (model.total_mass_ <= 0.0) throw fail("the robot has no mass");

  for (const auto& ic : config.imus) {
    auto T = model.fixedFrameInBase(ic.frame);
    if (!T) throw fail("IMU frame '" + ic.frame + "' is not rigidly attached to the base");
    ImuMount m;
    m.name = ic.name;
    m.frame = ic.frame;
    m.R_b_imu = T->linear();
    m.p_b_imu = T->translation();
    model.imus_.push_back(m);
  }
  return model;
}

int RobotModel::legIndex(const std::string& name) const {
  for (int i = 0; i < numLegs(); ++i)
    if (legs_[static_cast<std::size_t>(i)].name == name) return i;
  return -1;
}

int RobotModel::jointIndex(const std::string& name) const {
  auto it = std::find(joint_names_.begin(), joint_names_.end(), name);
  return it == joint_names_.end() ? -1 : static_cast<int>(it - joint_names_.begin());
}

const ImuMount* RobotModel::imu(const std::string& name) const {
  for (const auto& m : imus_)
    if (m.name == name) return &m;
  return nullptr;
}

std::optional<Isometry3> RobotModel::fixedFrameInBase(const std::string& link) const {
  if (link == base_link_) return Isometry3::Identity();
  for (const auto& [n, T] : fixed_frames_)
    if (n == link) return T;
  return std::nullopt;
}

}  // namespace proprio
