#include "robots/kinematic_model.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <map>
#include <stdexcept>

#include "core/error.h"
#include "robots/urdf.h"

namespace cylpose::robots {

KinematicModel::KinematicModel(const RobotDescription& description)
    : name_(description.name), source_(description.source) {
  const std::string& source = description.source;
  std::map<std::string, const Link*> links_by_name;
  for (const Link& link : description.links) {
    if (!links_by_name.emplace(link.name, &link).second) {
      throw InputError(source, "link '" + link.name + "'", "defined twice");
    }
  }
  // Children of each link, by joint name; and each link's parent joint.
  std::map<std::string, std::vector<const Joint*>> child_joints;
  std::map<std::string, const Joint*> parent_joint;
  for (const Joint& joint : description.joints) {
    const std::string element = "joint '" + joint.name + "'";
    if (!links_by_name.count(joint.parent_link)) {
      throw InputError(source, element, "parent link '" + joint.parent_link + "' does not exist");
    }
    if (!links_by_name.count(joint.child_link)) {
      throw InputError(source, element, "child link '" + joint.child_link + "' does not exist");
    }
    if (!parent_joint.emplace(joint.child_link, &joint).second) {
      throw InputError(source, element,
                       "link '" + joint.child_link + "' already has parent joint '" +
                           parent_joint[joint.child_link]->name + "'");
    }
    child_joints[joint.parent_link].push_back(&joint);
  }
  std::vector<std::string> roots;
  for (const Link& link : description.links) {
    if (!parent_joint.count(link.name)) roots.push_back(link.name);
  }
  if (roots.size() != 1) {
    std::string names;
    for (const std::string& root : roots) names += (names.empty() ? "'" : ", '") + root + "'";
    throw InputError(source, "robot",
                     roots.empty() ? "no root link (the joints form a cycle)"
                                   : "more than one root link: " + names);
  }

  // Depth-first from the root, children in joint-name order: parents precede children.
  struct Pending {
    std::string link;
    int parent;
    const Joint* joint;
  };
  std::vector<Pending> stack{{roots.front(), -1, nullptr}};
  while (!stack.empty()) {
    const Pending pending = stack.back();
    stack.pop_back();
    ModelLink link;
    link.name = pending.link;
    link.parent = pending.parent;
    if (pending.joint != nullptr) {
      link.X_PJ = pending.joint->X_PJ;
      link.axis = pending.joint->axis;
      if (pending.joint->type != JointType::kFixed) {
        link.q_index = num_joints();
        joint_names_.push_back(pending.joint->name);
      }
    }
    const int index = num_links();
    links_.push_back(link);
    for (const Visual& visual : links_by_name.at(link.name)->visuals) {
      visuals_.push_back({visual, index});
    }
    std::vector<const Joint*> children = child_joints[link.name];
    std::sort(children.begin(), children.end(),
              [](const Joint* a, const Joint* b) { return a->name > b->name; });  // stack: reversed
    for (const Joint* child : children) stack.push_back({child->child_link, index, child});
  }
  if (links_.size() != description.links.size()) {
    throw InputError(source, "robot",
                     "some links are not connected to root '" + roots.front() + "'");
  }

  lower_rad_.resize(num_joints());
  upper_rad_.resize(num_joints());
  for (const Joint& joint : description.joints) {
    const auto it = std::find(joint_names_.begin(), joint_names_.end(), joint.name);
    if (it == joint_names_.end()) continue;
    const auto i = it - joint_names_.begin();
    const bool limited = joint.type == JointType::kRevolute;
    lower_rad_[i] = limited ? joint.lower_rad : -std::numeric_limits<double>::infinity();
    upper_rad_[i] = limited ? joint.upper_rad : std::numeric_limits<double>::infinity();
  }
}

int KinematicModel::LinkIndex(const std::string& name) const {
  for (int i = 0; i < num_links(); ++i) {
    if (links_[i].name == name) return i;
  }
  throw std::out_of_range("model '" + name_ + "' has no link '" + name + "'");
}

bool KinematicModel::WithinLimits(const Eigen::VectorXd& q_rad) const {
  CheckJointVector(q_rad);
  return (q_rad.array() >= lower_rad_.array()).all() && (q_rad.array() <= upper_rad_.array()).all();
}

void KinematicModel::CheckJointVector(const Eigen::VectorXd& q_rad) const {
  if (q_rad.size() != num_joints()) {
    throw InputError(name_, "joint vector",
                     "has " + std::to_string(q_rad.size()) + " entries, the model has " +
                         std::to_string(num_joints()) + " movable joints");
  }
  for (int i = 0; i < num_joints(); ++i) {
    if (!std::isfinite(q_rad[i])) {
      throw InputError(name_, "joint vector",
                       "entry " + std::to_string(i) + " (" + joint_names_[i] + ") is not finite");
    }
  }
}

std::vector<Eigen::Isometry3d> KinematicModel::LinkPoses(const Eigen::VectorXd& q_rad) const {
  CheckJointVector(q_rad);
  std::vector<Eigen::Isometry3d> X_BL(links_.size(), Eigen::Isometry3d::Identity());
  for (size_t i = 1; i < links_.size(); ++i) PoseLink(q_rad, i, &X_BL);  // link 0 is B itself
  return X_BL;
}

void KinematicModel::UpdateLinkPoses(const Eigen::VectorXd& q_rad, int joint,
                                     std::vector<Eigen::Isometry3d>* X_BL) const {
  CheckJointVector(q_rad);
  if (X_BL->size() != links_.size()) {
    throw std::invalid_argument("UpdateLinkPoses: need one pose per link");
  }
  for (size_t i = 1; i < links_.size(); ++i) {
    if (MovedBy(static_cast<int>(i), joint)) PoseLink(q_rad, i, X_BL);
  }
}

void KinematicModel::PoseLink(const Eigen::VectorXd& q_rad, size_t i,
                              std::vector<Eigen::Isometry3d>* X_BL) const {
  const ModelLink& link = links_[i];
  (*X_BL)[i] = (*X_BL)[link.parent] * link.X_PJ;
  if (link.q_index >= 0) (*X_BL)[i].rotate(Eigen::AngleAxisd(q_rad[link.q_index], link.axis));
}

bool KinematicModel::MovedBy(int link, int joint) const {
  for (int l = link; l > 0; l = links_.at(l).parent) {
    if (links_[l].q_index == joint) return true;
  }
  return false;
}

void KinematicModel::JointAxes(const std::vector<Eigen::Isometry3d>& X_BL,
                               std::vector<Eigen::Vector3d>* axis_B,
                               std::vector<Eigen::Vector3d>* origin_B) const {
  if (X_BL.size() != links_.size())
    throw std::invalid_argument("JointAxes: need one pose per link");
  axis_B->assign(num_joints(), Eigen::Vector3d::Zero());
  origin_B->assign(num_joints(), Eigen::Vector3d::Zero());
  for (size_t i = 1; i < links_.size(); ++i) {
    const int j = links_[i].q_index;
    if (j < 0) continue;
    // The child frame is the joint frame rotated about the axis, which that rotation keeps.
    (*axis_B)[j] = X_BL[i].linear() * links_[i].axis;
    (*origin_B)[j] = X_BL[i].translation();
  }
}

std::vector<PosedVisual> KinematicModel::PosedVisuals(const Eigen::VectorXd& q_rad) const {
  return PosedVisuals(LinkPoses(q_rad));
}

std::vector<PosedVisual> KinematicModel::PosedVisuals(
    const std::vector<Eigen::Isometry3d>& X_BL) const {
  if (X_BL.size() != links_.size()) {
    throw std::invalid_argument("PosedVisuals: need one pose per link");
  }
  std::vector<PosedVisual> posed;
  posed.reserve(visuals_.size());
  for (const ModelVisual& visual : visuals_) {
    posed.push_back({&visual, X_BL[visual.link] * visual.visual.X_LG});
  }
  return posed;
}

}  // namespace cylpose::robots
