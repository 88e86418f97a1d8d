#pragma once
// The kinematic tree of a robot, built once from a RobotDescription, and forward kinematics.
//
// Frames: B is the root link's frame (for the UR5, the UR controller's base frame), L a link's
// frame, G a visual's geometry frame. Movable joints (revolute, continuous) are numbered in
// depth-first order from the root, children in name order; for a serial chain such as the UR5 that
// is the chain order, q(0) = shoulder_pan ... q(5) = wrist_3.

#include <string>
#include <vector>

#include <Eigen/Geometry>

#include "robots/robot_description.h"

namespace cylpose::robots {

// A visual of the model and the link it belongs to.
struct ModelVisual {
  Visual visual;
  int link{0};  // index into the model's links
};

// A visual posed in B by forward kinematics.
struct PosedVisual {
  const ModelVisual* model_visual{nullptr};  // owned by the KinematicModel
  Eigen::Isometry3d X_BG{Eigen::Isometry3d::Identity()};

  const Visual& visual() const { return model_visual->visual; }
};

class KinematicModel {
 public:
  // Checks the tree (one root, every joint's links exist, no link with two parents) and throws
  // InputError naming the description's source and the joint or link otherwise.
  explicit KinematicModel(const RobotDescription& description);

  const std::string& name() const { return name_; }
  const std::string& source() const { return source_; }

  int num_links() const { return static_cast<int>(links_.size()); }
  int num_joints() const { return static_cast<int>(joint_names_.size()); }
  const std::string& link_name(int link) const { return links_.at(link).name; }
  // The link's parent link; -1 for the root. Parents come before their children.
  int parent_link(int link) const { return links_.at(link).parent; }
  // Index of the named link; throws std::out_of_range naming it when there is none.
  int LinkIndex(const std::string& name) const;
  const std::vector<std::string>& joint_names() const { return joint_names_; }
  // Limits of the movable joints in joint order; continuous joints have -inf / +inf.
  const Eigen::VectorXd& lower_limits_rad() const { return lower_rad_; }
  const Eigen::VectorXd& upper_limits_rad() const { return upper_rad_; }
  bool WithinLimits(const Eigen::VectorXd& q_rad) const;

  const std::vector<ModelVisual>& visuals() const { return visuals_; }

  // Whether movable joint `joint` (joint order) moves link `link`: the link is the joint's child
  // or below it.
  bool MovedBy(int link, int joint) const;
  // The axis of every movable joint in B, unit, and a point on it, from link poses computed by
  // LinkPoses(): the derivative of a point p fixed to a link that joint j moves is
  // axis_B[j] x (p - origin_B[j]) per radian.
  void JointAxes(const std::vector<Eigen::Isometry3d>& X_BL, std::vector<Eigen::Vector3d>* axis_B,
                 std::vector<Eigen::Vector3d>* origin_B) const;

  // Throws InputError (source: the model's name) when q has the wrong size or a non-finite entry.
  void CheckJointVector(const Eigen::VectorXd& q_rad) const;

  // X_BL of every link, indexed like the links, for joint angles q (radians, joint order).
  std::vector<Eigen::Isometry3d> LinkPoses(const Eigen::VectorXd& q_rad) const;
  // LinkPoses(q_rad) into *X_BL, which holds LinkPoses of a q that differs from q_rad in movable
  // joint `joint` alone: only the links that joint moves are posed again, by the same products,
  // so the poses are LinkPoses(q_rad)'s bit for bit (a search over one joint's values).
  void UpdateLinkPoses(const Eigen::VectorXd& q_rad, int joint,
                       std::vector<Eigen::Isometry3d>* X_BL) const;
  // Every visual posed in B, in the order of visuals().
  std::vector<PosedVisual> PosedVisuals(const Eigen::VectorXd& q_rad) const;
  // The same from link poses already computed by LinkPoses().
  std::vector<PosedVisual> PosedVisuals(const std::vector<Eigen::Isometry3d>& X_BL) const;

 private:
  // Link i's pose from its parent's in *X_BL (LinkPoses' step).
  void PoseLink(const Eigen::VectorXd& q_rad, size_t i, std::vector<Eigen::Isometry3d>* X_BL) const;
  struct ModelLink {
    std::string name;
    int parent{-1};  // -1 for the root; parents come before their children
    Eigen::Isometry3d X_PJ{Eigen::Isometry3d::Identity()};
    Eigen::Vector3d axis{Eigen::Vector3d::UnitZ()};
    int q_index{-1};  // -1 for a fixed joint and for the root
  };

  std::string name_;
  std::string source_;
  std::vector<ModelLink> links_;
  std::vector<std::string> joint_names_;
  Eigen::VectorXd lower_rad_;
  Eigen::VectorXd upper_rad_;
  std::vector<ModelVisual> visuals_;
};

}  // namespace cylpose::robots
