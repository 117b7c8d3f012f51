// Immutable robot model: a floating base (the trunk) with any number of legs, each a serial chain
// of revolute joints ending at a foot frame.
//
// The model is built from a RobotDescription (what a URDF says: links with inertia, joints with
// origin and axis) plus a RobotConfig (which frames are feet, which frames carry IMUs). URDF files
// are read only in robot_loader.cpp; tests build descriptions in code.
//
// Fixed joints are merged when the model is built: links joined by fixed joints are one rigid body.
// The transform of a fixed joint is folded into the next moving joint (or into the foot/IMU frame),
// and the inertia of a link attached by fixed joints is combined (BodyInertia::combinedWith) into
// the moving link (or the base) it hangs from; RobotModel::baseMerged() and LegLink::merged list
// what was merged. A link's frame stays available: a foot frame through Leg::T_last_foot, a frame
// of the base's body through RobotModel::fixedFrameInBase.
//
// The base (RobotConfig::base_link) need not be the URDF root: published descriptions often hang
// the trunk below a massless root link (`base` -> fixed joint -> `trunk`). Every link above the
// base up to the root must then be joined to it by fixed joints; those links belong to the base's
// body too, and legs may hang from any of them. Either link may be named as the base: the model
// is expressed in that link's frame, e.g. for base `base`, p_base_foot = T_base_trunk p_trunk_foot
// with T_base_trunk the fixed joint's origin. A moving joint between the root and the base is an
// error (the model has one floating base and legs below it).
//
// Frames: b = base link frame (the link named base_link); i = link frame of the i-th joint of a
// leg, which moves with the joint (URDF convention: the child link frame coincides with the joint
// frame).
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <optional>
#include <string>
#include <vector>

#include "proprio/core/so3.hpp"

namespace proprio {

/// Largest number of joints per leg. Leg-sized vectors and matrices use this as a fixed maximum
/// size, so that no kinematics or dynamics call allocates on the heap.
inline constexpr int kMaxLegDof = 8;

using LegVector = Eigen::Matrix<double, Eigen::Dynamic, 1, 0, kMaxLegDof, 1>;
using LegJacobian = Eigen::Matrix<double, 3, Eigen::Dynamic, 0, 3, kMaxLegDof>;
using Isometry3 = Eigen::Isometry3d;

/// Mass properties of a rigid body, in its own frame: mass [kg], centre of mass [m], rotational
/// inertia about the centre of mass [kg m^2].
struct BodyInertia {
  double mass = 0.0;
  Vec3 com = Vec3::Zero();
  Mat3 inertia_com = Mat3::Zero();

  /// The rigid union with another body whose frame is T_this_other = (R, t) relative to this one,
  /// in this body's frame: with c_2 = R c_other + t,
  ///   m = m_1 + m_2,   c = (m_1 c_1 + m_2 c_2) / m,
  ///   I_c = I_1 + P(m_1, c_1 - c) + R I_other R^T + P(m_2, c_2 - c),
  /// P(m, d) = m (|d|^2 1 - d d^T) (parallel-axis theorem) [kg, m, kg m^2]. A total mass of zero
  /// gives a zero body.
  BodyInertia combinedWith(const BodyInertia& other, const Isometry3& T_this_other) const;
};

// ----------------------------------------------------------------------------------------------
// Description: the kinematic tree as a URDF states it.
// ----------------------------------------------------------------------------------------------
enum class JointType { kRevolute, kContinuous, kFixed };

struct LinkDescription {
  std::string name;
  BodyInertia inertia;  ///< zero mass for frames without inertia
};

struct JointDescription {
  std::string name;
  JointType type = JointType::kFixed;
  std::string parent_link;
  std::string child_link;
  Isometry3 T_parent_child = Isometry3::Identity();  ///< child frame in parent frame at q = 0
  Vec3 axis = Vec3::UnitZ();                         ///< unit axis in the child (joint) frame
  double lower = -1e9;                               ///< [rad]
  double upper = 1e9;                                ///< [rad]
  double effort = 0.0;                               ///< [N m], 0 = not given
  double velocity = 0.0;                             ///< [rad/s], 0 = not given
};

struct RobotDescription {
  std::string name;
  std::vector<LinkDescription> links;
  std::vector<JointDescription> joints;
};

// ----------------------------------------------------------------------------------------------
// Configuration: which frames are feet and IMUs.
// ----------------------------------------------------------------------------------------------
struct LegConfig {
  std::string name;        ///< e.g. "LF"
  std::string foot_frame;  ///< URDF link whose origin is the foot centre
  double foot_radius = 0.0;  ///< [m] sphere radius of the foot (contact point is below the centre)
  std::vector<double> nominal_q;  ///< [rad] nominal stance joint angles, base to foot; empty = zeros
};

struct ImuConfig {
  std::string name;   ///< e.g. "kvh1775"
  std::string frame;  ///< URDF link rigidly attached to the base
};

struct RobotConfig {
  std::string base_link;
  std::vector<LegConfig> legs;
  std::vector<ImuConfig> imus;
};

// ----------------------------------------------------------------------------------------------
// The model.
// ----------------------------------------------------------------------------------------------
/// A URDF link merged into a rigid body (the base or a moving leg link) because fixed joints join
/// it to that body.
struct MergedLink {
  std::string link;         ///< the merged URDF link
  std::string fixed_joint;  ///< the fixed joint joining it to the body: its parent joint, or for a
                            ///< link above the base the joint to its child on the way to the base
};

/// One moving link of a leg chain.
struct LegLink {
  std::string joint_name;
  std::string link_name;   ///< the joint's child link (the link frame i)
  Isometry3 T_prev_joint;  ///< joint frame in the previous link frame (the base for the first), q = 0
  Vec3 axis;               ///< unit joint axis in the joint frame
  BodyInertia inertia;     ///< in the joint (link) frame, the links in `merged` combined in
  std::vector<MergedLink> merged;  ///< links joined to this one by fixed joints, URDF link-name order
  double lower;            ///< [rad]
  double upper;            ///< [rad]
  double effort;           ///< [N m]
  double velocity;         ///< [rad/s]
};

struct Leg {
  std::string name;
  std::string foot_frame;
  double foot_radius = 0.0;
  int first_joint = 0;  ///< index of the leg's first joint in the robot's joint vector
  int dof = 0;
  std::vector<LegLink> links;
  LegVector q_nominal;  ///< [rad] nominal stance (zeros when the config gives none)
  Isometry3 T_last_foot = Isometry3::Identity();  ///< foot frame in the last link frame
};

struct ImuMount {
  std::string name;
  std::string frame;
  Mat3 R_b_imu = Mat3::Identity();
  Vec3 p_b_imu = Vec3::Zero();
};

class RobotModel {
 public:
  /// Builds the model; throws InputError(kBadRobot) naming `source` when the description and the
  /// config do not give one (missing base or foot frame, a moving joint on no leg, a prismatic
  /// joint, a leg with more than kMaxLegDof joints, two legs sharing a joint, ...).
  static RobotModel build(const RobotDescription& description, const RobotConfig& config,
                          const std::string& source = "<robot>");

  const std::string& name() const { return name_; }
  /// The link whose frame is b (RobotConfig::base_link).
  const std::string& baseLink() const { return base_link_; }
  /// The URDF's root link: the base itself, or the top of the fixed-joint chain above it.
  const std::string& rootLink() const { return root_link_; }
  /// Links merged into the base's body (fixed joints to the base or above it), URDF link-name order.
  const std::vector<MergedLink>& baseMerged() const { return base_merged_; }
  int numLegs() const { return static_cast<int>(legs_.size()); }
  int numJoints() const { return static_cast<int>(joint_names_.size()); }
  const std::vector<Leg>& legs() const { return legs_; }
  const Leg& leg(int i) const { return legs_.at(static_cast<std::size_t>(i)); }
  /// Index of the leg named `name`, or -1.
  int legIndex(const std::string& name) const;

  /// Names of all actuated joints, leg by leg, base to foot within a leg. This is the order of
  /// every joint vector in proprio (q, qd, tau).
  const std::vector<std::string>& jointNames() const { return joint_names_; }
  /// Index of a joint in jointNames(), or -1.
  int jointIndex(const std::string& name) const;

  /// The base with every link rigidly attached to it (IMU links, a root link above it, ...), in
  /// the base frame: m = sum m_k, c = sum m_k c_k / m, I_c = sum R_k I_k R_k^T + m_k (|d_k|^2 1 -
  /// d_k d_k^T), d_k = c_k - c, with c_k, R_k the link's CoM and orientation in the base frame.
  const BodyInertia& baseInertia() const { return base_inertia_; }
  /// Sum of all link masses [kg].
  double totalMass() const { return total_mass_; }

  const std::vector<ImuMount>& imus() const { return imus_; }
  /// The IMU mount named `name`, or nullptr.
  const ImuMount* imu(const std::string& name) const;

  /// T_b_link: pose in the base frame of any link rigidly attached to the base (fixed joints only,
  /// below or above the base, e.g. the URDF root), or nullopt.
  std::optional<Isometry3> fixedFrameInBase(const std::string& link) const;

 private:
  std::string name_;
  std::string base_link_;
  std::string root_link_;
  std::vector<MergedLink> base_merged_;
  std::vector<Leg> legs_;
  std::vector<std::string> joint_names_;
  BodyInertia base_inertia_;
  double total_mass_ = 0.0;
  std::vector<ImuMount> imus_;
  std::vector<std::pair<std::string, Isometry3>> fixed_frames_;
};

}  // namespace proprio
