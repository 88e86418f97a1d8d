#pragma once
// Posture of the UR5's joints 1-3 from the merged clouds of calibrated RGB-D cameras, by the two
// methods of Shi et al. 2019 (DESIGN.md section 3). Only core types here; PCL stays in the
// sources and in estimator/internal/pcl_stages.h.
//
// Pipeline: merge the views into the base frame B -> crop to the workspace -> split by colour
// into clusters of paper links 2 (blue), 3 (red), 5 (green) -> [proposed: statistical outlier
// removal] -> normals -> RANSAC cylinder per cluster -> orient the axes -> [proposed: principal
// axis compensation of link 2] -> joint angles.
//
// Joint angles from the axes (signs and zeroes those of the UR controller and of the URDF's FK):
//   z1 = link 2's axis (the joint-2 axis), horizontal, pointing away from the base's z axis;
//   q1 = atan2(z1.x, -z1.y);
//   e_out = z1 x z_B (the arm's zero direction in the arm plane, -x_B at q1 = 0);
//   q2 = atan2((e_out x d3) . z1, e_out . d3), d3 = link 3's axis, shoulder -> elbow;
//   q3 = atan2((d3 x d5) . z1, d3 . d5),        d5 = link 5's axis, elbow -> wrist 1.

#include <memory>
#include <optional>
#include <string>

#include <Eigen/Core>

#include "core/joint_estimate.h"
#include "core/observation.h"

namespace cylpose::robots {
class KinematicModel;
}

namespace cylpose::estimator {

class ModelFit;

// model_fit (estimator/model_fit.h) fits the robot model and needs it: it runs through
// MethodEstimator (below) or ModelFit, not Estimate().
enum class Method { kOriginal, kProposed, kModelFit };

// How the stages run (DESIGN.md section 5's <impl>):
//   kFast          image-space neighbourhoods on each organized view, own RANSAC and
//                  Gauss-Newton cylinder refinement (estimator/fast.cpp);
//   kPclReference  PCL's stock classes on the merged cloud, as the paper did: kd-tree normals,
//                  StatisticalOutlierRemoval, SACSegmentationFromNormals
//                  (estimator/internal/pcl_stages.h; PCL's libraries are linked only to the
//                  module libcylpose_pcl_stages.so, opened on first use, installed in
//                  <libdir>/cylpose/).
// Both compute the same method; the reference is the baseline every speed figure is compared
// against and the fast one is checked against it for accuracy.
enum class Implementation { kFast, kPclReference };
// "fast" or "pcl_reference"; InputError(source, field, ...) otherwise.
Implementation ParseImplementation(const std::string& name, const std::string& source,
                                   const std::string& field);
const char* ToString(Implementation implementation);
// "original", "proposed" or "model_fit"; InputError(source, field, ...) otherwise.
Method ParseMethod(const std::string& name, const std::string& source, const std::string& field);
const char* ToString(Method method);
// A method as a run lists it: "<method>", or "<method>/<implementation>" for the method with
// that implementation whatever the run's ("proposed/pcl_reference": PCL's stock stages timed in
// the same run as the fast ones, for a relative speed gate). InputError(source, field, ...)
// otherwise.
struct MethodSpec {
  Method method{Method::kProposed};
  std::optional<Implementation> implementation;  // none: the run's
};
MethodSpec ParseMethodSpec(const std::string& name, const std::string& source,
                           const std::string& field);
// How many joints a method estimates (JointEstimate::num_joints): the paper's three for original
// and proposed, six for model_fit.
int NumJoints(Method method);

struct ColourThresholds {
  // HSV windows; hue in degrees [0, 360), saturation and value in [0, 1]. Chosen to take the
  // paint under the simulator's shading (ambient 0.35 to full light) and camera noise, and to
  // leave grey, black, the floor, the pedestal and skin out (their saturation is below 0.4).
  double min_saturation{0.5};
  double min_value{0.12};
  double blue_hue_deg[2]{195, 255};
  double red_hue_deg[2]{-25, 25};  // wraps through 0
  double green_hue_deg[2]{90, 165};
  bool operator==(const ColourThresholds&) const = default;
};

struct EstimatorOptions {
  Method method{Method::kProposed};
  Implementation implementation{Implementation::kFast};
  // Workspace crop in B (pass-through filter), metres. These defaults and the two robot
  // dimensions below are the shipped UR5's; ForRobot() takes them from the robot's description.
  Eigen::Vector3d crop_min_m{-1.2, -1.2, -0.65};
  Eigen::Vector3d crop_max_m{1.2, 1.2, 1.3};
  // Height of the joint-2 axis above the base (the UR's d1): where the arm leaves the base.
  double shoulder_height_m{0.089159};
  ColourThresholds colour;
  // "Gaussian noise filtering": drop points whose mean distance to their k neighbours exceeds
  // the cluster's mean by more than alpha standard deviations (PCL's StatisticalOutlierRemoval).
  bool outlier_removal{true};
  int outlier_k{30};
  double outlier_alpha{1.0};
  // Normals: fixed neighbourhood of normal_k points, or adapted per cluster so that the
  // neighbourhood covers a patch of radius patch_fraction * the link's radius.
  bool adaptive_normals{true};
  int normal_k{50};
  double patch_fraction{0.5};
  int adaptive_k_min{12};
  int adaptive_k_max{80};
  // RANSAC cylinder (PCL's SACSegmentationFromNormals, SACMODEL_CYLINDER); PCL tutorial values.
  double normal_distance_weight{0.1};
  double distance_threshold_m{0.05};
  double radius_min_m{0.0};
  double radius_max_m{0.1};
  int max_iterations{10000};
  // After RANSAC, the axis refitted to the cluster's wall alone: its points trimmed to a few
  // robust sigmas of the surface, the radius free to taper (estimator/internal/wall_fit.h).
  // proposed's addition for real links (collars, tapers, caps); original keeps the tutorial's
  // fit over every inlier.
  bool wall_fit{true};
  // Radii of paper links 2, 3, 5, for the adaptive neighbourhood.
  double expected_radius_m[3]{0.060, 0.055, 0.040};
  // Orient each axis with the clusters' centre points (proximal -> distal) instead of a fixed
  // sign convention.
  bool orient_by_centres{true};
  // Principal axis compensation: below this many points link 2's axis is derived from links 3
  // and 5 instead of fitted.
  bool compensation{true};
  int compensation_min_points{500};
  // Where the arm's joints can put the painted links, from the robot's description (ForRobot;
  // `known` false otherwise, and for an arm whose joint-2 axis misses joint 1's or whose links 3
  // and 5 move with other joints than 1-3). S, the shoulder: the joint-2 axis's point on the
  // joint-1 axis, fixed whatever q. Rotations about axes through S keep each point of links 2 and
  // 3 at its distance from S, and link 3's axis line at its distance `link3_offset_m` from S;
  // link 5 keeps its distances from the elbow E (joint 3's origin), which moves with link 3.
  struct ArmGeometry {
    bool known{false};
    Eigen::Vector3d shoulder_m{Eigen::Vector3d::Zero()};
    double reach_m[3]{0, 0, 0};  // links 2, 3, 5: the farthest any of their points is from S
    // Link 3's axis passes link3_offset_m from S; its painted part spans link3_range_m along it
    // (shoulder -> elbow) from the foot of S.
    double link3_offset_m{0}, link3_range_m[2]{0, 0};
    // E from that foot, along (d3, z1, d3 x z1) (d3 shoulder -> elbow; z1 the joint-2 axis
    // towards link 3's offset side).
    Eigen::Vector3d elbow_in_arm_m{Eigen::Vector3d::Zero()};
    // Link 5's axis passes link5_offset_m from E and spans link5_range_m (elbow -> wrist) from
    // the foot of E.
    double link5_offset_m{0}, link5_range_m[2]{0, 0};
  } arm;
  // proposed's additions against things painted like the links (colour confusers), with `arm`:
  // colour points farther from S than a link reaches (plus reach_margin_m: noise, calibration)
  // are not that link's; a fitted cylinder whose axis is not where the arm's kinematics allow
  // (by kinematic_tolerance_m: a link's radius, within which a partly seen link's fit stays; its
  // ends by that plus distance_threshold_m, the RANSAC's inlier band) is no link, its joints
  // unmeasurable rather than a guess.
  bool reach_gate{true};
  double reach_margin_m{0.05};
  // The tolerance grows by what the rig's stated calibration uncertainty (one sigma per camera;
  // MethodEstimator takes it from CameraRefinement) moves a point of the arm: the shift plus the
  // rotation over the farthest camera's distance to S. Under a miscalibrated rig the views of a
  // link disagree by about that much, and the merged fit sits between them.
  bool kinematic_check{true};
  double kinematic_tolerance_m{0.04};
  double calibration_rotation_deg{0.0};
  double calibration_translation_m{0.0};
  // A cluster with fewer points than this is not fitted at all.
  int min_cluster_points{20};
  // A cluster with more is thinned to about this many by keeping every n-th point (in cloud
  // order), which bounds the time and memory the later stages take on a hostile cloud. A Kinect
  // v2 frame's clusters hold a few thousand points.
  int max_cluster_points{100000};

  // The paper's two methods as presets (see estimator.cpp for what each reconstructs).
  static EstimatorOptions ForMethod(Method method,
                                    Implementation implementation = Implementation::kFast);
  // The preset with the robot's dimensions: the crop box around its reach (from the joint
  // origins beyond joint 2, to the next 0.1 m, and down to 5 cm above its lowest static visual,
  // the pedestal's foot), the joint-2 axis's height, and the painted links' radii (a cylinder's;
  // a painted mesh part's median distance of its vertices from their principal axis).
  static EstimatorOptions ForRobot(Method method, Implementation implementation,
                                   const robots::KinematicModel& model);
  void Validate(const std::string& source) const;
};

// Never throws for a bad cloud: joints it cannot determine come back kUnmeasurable, with a
// note. Throws InputError only for invalid options.
JointEstimate Estimate(const Observation& observation, const EstimatorOptions& options);

// The one entry point of every method: the paper's methods need only their options; model_fit
// needs the robot model (`model` may be null for the others and must outlive the estimator).
// Estimate is const and safe to call from several threads at once.
// model_fit's camera refinement (ModelFitOptions::refine_cameras, estimator/model_fit.h): on or
// off, and the rig's stated calibration uncertainty (one sigma per camera of rotation about its
// centre and of its centre's position per axis), the refinement's prior.
struct CameraRefinement {
  bool refine{true};
  double rotation_deg{1.0};
  double translation_mm{10.0};
};

class MethodEstimator {
 public:
  // InputError naming `source` when model_fit has no model or `cameras` is invalid;
  // std::runtime_error when kPclReference's module of PCL's stages cannot be opened (its
  // message names the paths tried and CYLPOSE_PCL_MODULE, which names the file).
  MethodEstimator(Method method, Implementation implementation, const robots::KinematicModel* model,
                  const std::string& source = "--method", const CameraRefinement& cameras = {});
  JointEstimate Estimate(const Observation& observation) const;

 private:
  EstimatorOptions options_;
  std::shared_ptr<const ModelFit> fit_;
};

}  // namespace cylpose::estimator
