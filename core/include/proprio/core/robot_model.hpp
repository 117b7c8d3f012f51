// Immutable robot model: a floating base (the trunk) with any number of legs, each a serial chain
// of revolute joints ending at a foot frame.
//
// The model is built from a RobotDescription (what a URDF says: links with inertia, joints with
// origin and axis) plus a RobotConfig (which frames are feet, which frames carry IMUs). URDF files
// are read only in robot_loader.cpp; tests build descriptions in code.
//
// Fixed joints are folded away when the model is built: the transform of a fixed joint is merged
// into the next moving joint (or into the foot/IMU frame), and the inertia of a link attached by
// fixed joints is lumped into the moving link (or the base) it hangs from.
//
// Frames: b = base (trunk) link frame; i = link frame of the i-th joint of a leg, which moves with
// the joint (URDF convention: the child link frame coincides with the joint frame).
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

  /// Combine with another body whose frame is T_this_other relative to this one.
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
/// One moving link of a leg chain.
struct LegLink {
  std::string joint_name;
  Isometry3 T_prev_joint;  ///< joint frame in the previous link frame (the base for the first), q = 0
  Vec3 axis;               ///< unit joint axis in the joint frame
  BodyInertia inertia;     ///< in the joint (link) frame, fixed children lumped in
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
  const std::string& baseLink() const { return base_link_; }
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

  /// The base with every body rigidly attached to it (IMU links, ...), in the base frame.
  const BodyInertia& baseInertia() const { return base_inertia_; }
  /// Sum of all link masses [kg].
  double totalMass() const { return total_mass_; }

  const std::vector<ImuMount>& imus() const { return imus_; }
  /// The IMU mount named `name`, or nullptr.
  const ImuMount* imu(const std::string& name) const;

  /// Pose in the base frame of any link rigidly attached to the base (fixed joints only), or
  /// nullopt.
  std::optional<Isometry3> fixedFrameInBase(const std::string& link) const;

 private:
  std::string name_;
  std::string base_link_;
  std::vector<Leg> legs_;
  std::vector<std::string> joint_names_;
  BodyInertia base_inertia_;
  double total_mass_ = 0.0;
  std::vector<ImuMount> imus_;
  std::vector<std::pair<std::string, Isometry3>> fixed_frames_;
};

}  // namespace proprio
