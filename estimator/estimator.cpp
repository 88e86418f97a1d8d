#include "estimator/estimator.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <limits>
#include <stdexcept>
#include <vector>

#include <Eigen/Eigenvalues>

#include "core/error.h"
#include "core/paper_link.h"
#include "core/units.h"
#include "estimator/internal/angles.h"
#include "estimator/internal/arm_geometry.h"
#include "estimator/internal/fast_stages.h"
#include "estimator/internal/pcl_module.h"
#include "estimator/internal/pcl_stages.h"
#include "estimator/internal/wall_fit.h"
#include "estimator/model_fit.h"
#include "robots/kinematic_model.h"
#include "robots/robot_description.h"

namespace cylpose::estimator {
namespace {

Eigen::Vector3d Horizontal(const Eigen::Vector3d& v) { return {v.x(), v.y(), 0.0}; }

}  // namespace

double Q1FromAxes(const Eigen::Vector3d& z1) { return std::atan2(z1.x(), -z1.y()); }

double Q2FromAxes(const Eigen::Vector3d& z1, const Eigen::Vector3d& d3) {
  const Eigen::Vector3d n = Horizontal(z1).normalized();
  const Eigen::Vector3d e_out = n.cross(Eigen::Vector3d::UnitZ());
  return std::atan2(e_out.cross(d3).dot(n), e_out.dot(d3));
}

double Q3FromAxes(const Eigen::Vector3d& z1, const Eigen::Vector3d& d3, const Eigen::Vector3d& d5) {
  const Eigen::Vector3d n = Horizontal(z1).normalized();
  return std::atan2(d3.cross(d5).dot(n), d3.dot(d5));
}

Method ParseMethod(const std::string& name, const std::string& source, const std::string& field) {
  if (name == "original") return Method::kOriginal;
  if (name == "proposed") return Method::kProposed;
  if (name == "model_fit") return Method::kModelFit;
  throw InputError(source, field,
                   "unknown method '" + name + "' (original, proposed or model_fit)");
}

MethodSpec ParseMethodSpec(const std::string& name, const std::string& source,
                           const std::string& field) {
  const size_t slash = name.find('/');
  MethodSpec spec;
  spec.method = ParseMethod(name.substr(0, slash), source, field);
  if (slash != std::string::npos) {
    spec.implementation = ParseImplementation(name.substr(slash + 1), source, field);
  }
  return spec;
}

const char* ToString(Method method) {
  switch (method) {
    case Method::kOriginal:
      return "original";
    case Method::kProposed:
      return "proposed";
    case Method::kModelFit:
      return "model_fit";
  }
  return "?";
}

int NumJoints(Method method) { return method == Method::kModelFit ? kMaxJoints : kPaperJoints; }

Implementation ParseImplementation(const std::string& name, const std::string& source,
                                   const std::string& field) {
  if (name == "fast") return Implementation::kFast;
  if (name == "pcl_reference") return Implementation::kPclReference;
  throw InputError(source, field, "unknown implementation '" + name + "' (fast or pcl_reference)");
}

const char* ToString(Implementation implementation) {
  return implementation == Implementation::kFast ? "fast" : "pcl_reference";
}

// original: the paper's "cylindrical model segmentation". Normals from a fixed neighbourhood
//   of K = 50 (PCL's tutorial value, which the paper's method inherits), no noise filtering,
//   every axis fitted, and each axis's sign by a fixed convention, since the method has no
//   notion of which end is which: link 2 with y <= 0, link 3 pointing up, link 5 along link 3.
//   Those conventions are right inside the paper's ranges but flip at their ends (q1 near
//   +-90, the upper arm horizontal, q3 near +-90), where a noisy fit can cross them.
// proposed: the same plus (a) statistical outlier removal per cluster, (b) a neighbourhood
//   adapted to each cluster (the paper's eq. 20 is lost: reconstructed as a patch of half the
//   link's radius at the cluster's density), (c) axes oriented by the clusters' centre points,
//   (d) principal axis compensation of link 2 below 500 points, and (e, ours, for real links)
//   each axis refitted to its cluster's wall (estimator/internal/wall_fit.h).
EstimatorOptions EstimatorOptions::ForMethod(Method method, Implementation implementation) {
  EstimatorOptions o;
  o.method = method;
  o.implementation = implementation;
  if (method == Method::kOriginal) {
    o.outlier_removal = false;
    o.adaptive_normals = false;
    o.normal_k = 50;
    o.orient_by_centres = false;
    o.compensation = false;
    o.wall_fit = false;
    o.reach_gate = false;
    o.kinematic_check = false;
  }
  return o;
}

EstimatorOptions EstimatorOptions::ForRobot(Method method, Implementation implementation,
                                            const robots::KinematicModel& model) {
  EstimatorOptions o = ForMethod(method, implementation);
  if (model.num_joints() < 2) return o;
  const std::vector<Eigen::Isometry3d> X_BL =
      model.LinkPoses(Eigen::VectorXd::Zero(model.num_joints()));
  std::vector<Eigen::Vector3d> axis, origin;
  model.JointAxes(X_BL, &axis, &origin);
  // The arm's length beyond joint 2: the distances between consecutive link frames from there.
  double reach = 0;
  for (int l = 0; l < model.num_links(); ++l) {
    if (!model.MovedBy(l, 1)) continue;
    const int parent = model.parent_link(l);
    if (parent >= 0 && model.MovedBy(parent, 1)) {
      reach += (X_BL[l].translation() - X_BL[parent].translation()).norm();
    }
  }
  const Eigen::Vector3d& shoulder = origin[1];
  auto up = [](double x) { return std::ceil(x / 0.1 - 1e-9) * 0.1; };
  const double half = up(shoulder.head<2>().norm() + reach + 0.05);
  o.crop_min_m = Eigen::Vector3d(-half, -half, -up(reach + 0.05 - shoulder.z()));
  o.crop_max_m = Eigen::Vector3d(half, half, up(shoulder.z() + reach + 0.05));
  double lowest = std::numeric_limits<double>::infinity();
  std::array<std::vector<std::array<Eigen::Vector3d, 3>>, 3> painted;  // mesh triangles
  std::array<double, 3> cylinder_radius{};
  for (const robots::ModelVisual& mv : model.visuals()) {
    const Eigen::Isometry3d X_BG = X_BL[mv.link] * mv.visual.X_LG;
    bool moved = false;
    for (int j = 0; j < model.num_joints(); ++j) moved = moved || model.MovedBy(mv.link, j);
    if (!moved) {
      for (const Eigen::Vector3d& c : robots::BoundsCorners(mv.visual)) {
        lowest = std::min(lowest, (X_BG * c).z());
      }
    }
    for (const robots::VisualPart& part : robots::PartsOf(mv.visual)) {
      const int c = PaintIndex(part.paper_link);
      if (c < 0) continue;
      if (mv.visual.type == robots::ShapeType::kCylinder) {
        cylinder_radius[c] = std::max(cylinder_radius[c], mv.visual.radius_m);
      } else if (mv.visual.type == robots::ShapeType::kMesh && mv.visual.mesh) {
        const robots::TriangleMesh& mesh = *mv.visual.mesh;
        for (int t : part.triangles) {
          const Eigen::Vector3d a = mesh.vertices_G_m[mesh.triangles[t][0]].cast<double>();
          const Eigen::Vector3d b = mesh.vertices_G_m[mesh.triangles[t][1]].cast<double>();
          const Eigen::Vector3d c3 = mesh.vertices_G_m[mesh.triangles[t][2]].cast<double>();
          painted[c].push_back({a, b, c3});
        }
      }
    }
  }
  if (lowest < shoulder.z()) o.crop_min_m.z() = lowest + 0.05;
  o.shoulder_height_m = shoulder.z();
  for (int c = 0; c < 3; ++c) {
    const double r = cylinder_radius[c] > 0 ? cylinder_radius[c]
                                            : internal::RadiusAboutPrincipalAxis(painted[c]);
    if (r > 0) o.expected_radius_m[c] = r;
  }
  o.arm = internal::ArmGeometryOf(model, X_BL, axis, origin);
  return o;
}

void EstimatorOptions::Validate(const std::string& source) const {
  for (int i = 0; i < 3; ++i) {
    if (!(std::isfinite(crop_min_m[i]) && std::isfinite(crop_max_m[i]) &&
          crop_min_m[i] < crop_max_m[i])) {
      throw InputError(source, "crop", "need finite min < max on every axis");
    }
    if (!(expected_radius_m[i] > 0 && std::isfinite(expected_radius_m[i]))) {
      throw InputError(source, "expected_radius_m", "must be > 0");
    }
  }
  if (outlier_k < 1) throw InputError(source, "outlier_k", "must be >= 1");
  if (!(outlier_alpha > 0 && std::isfinite(outlier_alpha))) {
    throw InputError(source, "outlier_alpha", "must be > 0");
  }
  if (normal_k < 3) throw InputError(source, "normal_k", "must be >= 3");
  if (!(patch_fraction > 0 && patch_fraction <= 2)) {
    throw InputError(source, "patch_fraction", "must be in (0, 2]");
  }
  if (adaptive_k_min < 3 || adaptive_k_max < adaptive_k_min) {
    throw InputError(source, "adaptive_k", "need 3 <= adaptive_k_min <= adaptive_k_max");
  }
  if (!(distance_threshold_m > 0)) throw InputError(source, "distance_threshold_m", "must be > 0");
  if (!(normal_distance_weight >= 0 && normal_distance_weight <= 1)) {
    throw InputError(source, "normal_distance_weight", "must be in [0, 1]");
  }
  if (!(radius_min_m >= 0 && radius_max_m > radius_min_m)) {
    throw InputError(source, "radius_limits", "need 0 <= radius_min_m < radius_max_m");
  }
  if (max_iterations < 1) throw InputError(source, "max_iterations", "must be >= 1");
  if (compensation_min_points < 0) {
    throw InputError(source, "compensation_min_points", "must be >= 0");
  }
  if (min_cluster_points < 3) throw InputError(source, "min_cluster_points", "must be >= 3");
  if (max_cluster_points < min_cluster_points) {
    throw InputError(source, "max_cluster_points", "must be >= min_cluster_points");
  }
  if (!(reach_margin_m >= 0 && std::isfinite(reach_margin_m))) {
    throw InputError(source, "reach_margin_m", "must be >= 0");
  }
  if (!(kinematic_tolerance_m > 0 && std::isfinite(kinematic_tolerance_m))) {
    throw InputError(source, "kinematic_tolerance_m", "must be > 0");
  }
  if (!(calibration_rotation_deg >= 0 && calibration_rotation_deg <= 90 &&
        calibration_translation_m >= 0 && std::isfinite(calibration_translation_m))) {
    throw InputError(source, "calibration_uncertainty", "must be >= 0 (rotation at most 90 deg)");
  }
}

namespace {

// The clusters, their filtering, normals and cylinders by PCL's stock classes on the merged
// cloud; fills `out` up to the fits and returns the filtered clusters' centres.
std::array<Eigen::Vector3d, 3> MeasureWithPcl(const Observation& observation,
                                              const EstimatorOptions& o, JointEstimate& out) {
  auto t = Clock::now();
  const Cloud::Ptr merged = MergeViews(observation);
  out.times.merge_ms = MsSince(t);

  t = Clock::now();
  const Cloud::Ptr cropped = CropToBox(*merged, o.crop_min_m, o.crop_max_m);
  out.times.crop_ms = MsSince(t);

  t = Clock::now();
  std::array<Cloud::Ptr, 3> clusters = SegmentByColour(*cropped, o.colour);
  const ReachGate gate(o);
  for (int c = 0; c < 3; ++c) {
    Cloud::Ptr& cluster = clusters[c];
    auto kept = std::make_shared<Cloud>();
    for (const pcl::PointXYZRGB& p : *cluster) {
      if (gate.Within(c, p.getVector3fMap())) kept->push_back(p);
    }
    cluster = kept;
  }
  for (Cloud::Ptr& cluster : clusters) {
    const size_t stride = ThinningStride(cluster->size(), o.max_cluster_points);
    if (stride == 1) continue;
    auto thinned = std::make_shared<Cloud>();
    for (size_t i = 0; i < cluster->size(); i += stride) thinned->push_back((*cluster)[i]);
    cluster = thinned;
  }
  out.times.segment_ms = MsSince(t);

  t = Clock::now();
  for (int c = 0; c < 3; ++c) {
    out.cluster_points[kPaintedLinks[c]] = static_cast<int>(clusters[c]->size());
    if (o.outlier_removal) {
      clusters[c] = RemoveStatisticalOutliers(*clusters[c], o.outlier_k, o.outlier_alpha);
    }
    out.filtered_points[kPaintedLinks[c]] = static_cast<int>(clusters[c]->size());
  }
  out.times.filter_ms = MsSince(t);

  std::array<Normals::Ptr, 3> normals;
  t = Clock::now();
  for (int c = 0; c < 3; ++c) {
    if (!ShouldFit(out, kPaintedLinks[c], o)) continue;
    const int k = o.adaptive_normals
                      ? AdaptiveNeighbourCount(*clusters[c], o.expected_radius_m[c],
                                               o.patch_fraction, o.adaptive_k_min, o.adaptive_k_max)
                      : o.normal_k;
    normals[c] = EstimateNormals(*clusters[c], k);
  }
  out.times.normals_ms = MsSince(t);

  t = Clock::now();
  for (int c = 0; c < 3; ++c) {
    if (ShouldFit(out, kPaintedLinks[c], o)) {
      out.cylinders[kPaintedLinks[c]] = FitCylinder(*clusters[c], *normals[c], o);
      if (o.wall_fit) {
        std::vector<Eigen::Vector3f> points;
        points.reserve(clusters[c]->size());
        for (const pcl::PointXYZRGB& p : *clusters[c]) points.push_back(p.getVector3fMap());
        out.cylinders[kPaintedLinks[c]] = FitToWall(points, out.cylinders[kPaintedLinks[c]]);
      }
    }
  }
  out.times.fit_ms = MsSince(t);
  std::array<Eigen::Vector3d, 3> centre;
  for (int c = 0; c < 3; ++c) centre[c] = Centroid(*clusters[c]);
  return centre;
}

}  // namespace

JointEstimate Estimate(const Observation& observation, const EstimatorOptions& o) {
  return EstimateFromCrop(observation, o, nullptr);
}

JointEstimate EstimateFromCrop(const Observation& observation, const EstimatorOptions& o,
                               const fast::Crop* crop) {
  o.Validate("estimator options");
  if (o.method == Method::kModelFit) {
    throw std::invalid_argument("Estimate: model_fit needs the robot model (ModelFit)");
  }
  JointEstimate out;
  const auto start = Clock::now();
  const std::array<Eigen::Vector3d, 3> centre =
      o.implementation == Implementation::kFast && fast::Organized(observation)
          ? fast::Measure(observation, o, out, crop)
          : MeasureWithPcl(observation, o, out);
  // Every cluster with enough points got a cylinder; under compensation link 2's is only the
  // fallback for when links 3 and 5 leave its axis undetermined.
  std::array<bool, 3> fit_it{};
  for (int c = 0; c < 3; ++c) fit_it[c] = ShouldFit(out, kPaintedLinks[c], o);
  const bool compensate_link2 =
      o.compensation && out.filtered_points[PaperLink::kShoulder] < o.compensation_min_points;

  auto t = Clock::now();
  CylinderFit& l2 = out.cylinders[PaperLink::kShoulder];
  CylinderFit& l3 = out.cylinders[PaperLink::kUpperArm];
  CylinderFit& l5 = out.cylinders[PaperLink::kForearm];
  auto flip_unless = [](CylinderFit* fit, bool keep) {
    if (keep) return;
    fit->point_B += fit->length_m * fit->axis_B;  // the same segment, from its other end
    fit->axis_B = -fit->axis_B;
  };
  if (o.orient_by_centres) {
    if (l2.valid) flip_unless(&l2, Horizontal(l2.axis_B).dot(Horizontal(centre[0])) > 0);
    if (l3.valid) {
      // Proximal -> distal: from link 2's centre if it was seen, else back from link 5's.
      const bool have2 = out.filtered_points[PaperLink::kShoulder] >= o.min_cluster_points;
      const Eigen::Vector3d toward =
          have2 ? centre[1] - centre[0]
                : (l5.valid ? centre[2] - centre[1]
                            : centre[1] - Eigen::Vector3d(0, 0, o.shoulder_height_m));
      flip_unless(&l3, l3.axis_B.dot(toward) > 0);
    }
    if (l5.valid) flip_unless(&l5, l5.axis_B.dot(centre[2] - centre[1]) > 0);
  } else {
    if (l2.valid) flip_unless(&l2, l2.axis_B.y() <= 0);
    if (l3.valid) flip_unless(&l3, l3.axis_B.z() >= 0);
    if (l5.valid && l3.valid) flip_unless(&l5, l5.axis_B.dot(l3.axis_B) >= 0);
  }

  // The kinematic check (EstimatorOptions::kinematic_check): whether a fit's axis passes `offset`
  // from p and its fitted part lies within `range` along it from the foot of p.
  const bool check = o.kinematic_check && o.arm.known;
  // Widened by how far the rig's stated calibration uncertainty moves the arm's points: a
  // camera's shift plus its rotation over its distance to the shoulder.
  double lever_m = 0;
  for (const View& view : observation.views) {
    lever_m = std::max(lever_m, (view.X_BC.translation() - o.arm.shoulder_m).norm());
  }
  const double tol = o.kinematic_tolerance_m + o.calibration_translation_m +
                     DegToRad(o.calibration_rotation_deg) * lever_m;
  std::array<bool, 3> refused{};
  // The fitted part's ends are its inliers', any of which may lie the RANSAC's distance
  // threshold off the surface: past the painted part's end by that much.
  const double slack = tol + o.distance_threshold_m;
  auto fits_the_arm = [&](const CylinderFit& f, const Eigen::Vector3d& p, double offset,
                          const double range[2]) {
    return internal::FitsTheArm(f, p, offset, range, tol, slack);
  };
  auto refuse = [&](int c) {
    out.cylinders[kPaintedLinks[c]].valid = false;
    refused[c] = true;
  };
  if (check) {
    // Link 2's axis is the joint-2 axis, through S; link 3's passes its offset from S.
    const Eigen::Vector3d& S = o.arm.shoulder_m;
    if (l2.valid && (S - l2.point_B).cross(l2.axis_B).norm() > tol) refuse(0);
    if (l3.valid && !fits_the_arm(l3, S, o.arm.link3_offset_m, o.arm.link3_range_m)) refuse(1);
  }

  // Link 2's axis: fitted, or compensated from links 3 and 5: perpendicular to link 1's axis
  // (z_B) and to the arm plane that links 3 and 5 span.
  Eigen::Vector3d z1 = Eigen::Vector3d::Zero();
  JointStatus q1_status = JointStatus::kUnmeasurable;
  auto solve_z1 = [&] {
    z1 = Eigen::Vector3d::Zero();
    q1_status = JointStatus::kUnmeasurable;
    // A fitted link-2 axis counts only within 60 degrees of horizontal: the joint-2 axis is.
    const bool fitted2 = l2.valid && Horizontal(l2.axis_B).norm() > 0.5;
    if (compensate_link2 && l3.valid) {
      const double kMinSine = std::sin(DegToRad(5));
      Eigen::Vector3d n = Eigen::Vector3d::Zero();
      // An upright upper arm (q2 near -90) gives the arm's plane by the tube's position: its axis
      // crosses the joint-2 axis at the shoulder's height, out along it by the shoulder offset
      // (0.136 m on the UR5), so where the fitted axis passes that height points along the joint-2
      // axis. An axis error of 0.1 deg moves that point by 0.3 mm over the 0.2 m from the tube's
      // middle: 0.15 deg of q1. The cross product of links 3 and 5 turns the same error into
      // 0.1 / sin(angle between them) deg, worse below 30 deg; so upright, this comes first then.
      const double sine35 = l5.valid ? l3.axis_B.cross(l5.axis_B).norm() : 0.0;
      if (std::abs(l3.axis_B.z()) > 0.9 && sine35 < 0.5) {
        const Eigen::Vector3d middle = l3.point_B + 0.5 * l3.length_m * l3.axis_B;
        const Eigen::Vector3d at_shoulder =
            middle + ((o.shoulder_height_m - middle.z()) / l3.axis_B.z()) * l3.axis_B;
        const Eigen::Vector3d offset = Horizontal(at_shoulder);
        if (offset.norm() > 0.02) n = offset.normalized();
      }
      if (n.norm() < kMinSine && sine35 > kMinSine) n = Horizontal(l3.axis_B.cross(l5.axis_B));
      if (n.norm() < kMinSine && Eigen::Vector3d::UnitZ().cross(l3.axis_B).norm() > kMinSine) {
        n = Eigen::Vector3d::UnitZ().cross(l3.axis_B);
      }
      if (n.norm() >= kMinSine) {
        // The upper-arm tube sits 0.136 m out along the joint-2 axis from the arm's plane through
        // the base: that fixes the sign.
        z1 = n.normalized();
        if (z1.dot(Horizontal(centre[1])) < 0) z1 = -z1;
        q1_status = JointStatus::kCompensated;
      }
    }
    if (q1_status == JointStatus::kUnmeasurable && fitted2) {
      z1 = Horizontal(l2.axis_B).normalized();
      q1_status = JointStatus::kMeasured;
    }
  };
  solve_z1();
  // Link 5's axis passes its offset from the elbow, which link 3's axis and z1 place.
  if (check && l5.valid && l3.valid && q1_status != JointStatus::kUnmeasurable) {
    const Eigen::Vector3d elbow = internal::PlaceElbow(o.arm, l3, z1);
    if (!fits_the_arm(l5, elbow, o.arm.link5_offset_m, o.arm.link5_range_m)) {
      refuse(2);
      solve_z1();  // a compensated z1 may have leant on link 5
    }
  }
  if (q1_status != JointStatus::kUnmeasurable) {
    out.q_deg[0] = RadToDeg(Q1FromAxes(z1));
    out.status[0] = q1_status;
    if (l3.valid) {
      out.q_deg[1] = RadToDeg(Q2FromAxes(z1, l3.axis_B));
      out.status[1] = JointStatus::kMeasured;
      if (l5.valid) {
        out.q_deg[2] = RadToDeg(Q3FromAxes(z1, l3.axis_B, l5.axis_B));
        out.status[2] = JointStatus::kMeasured;
      }
    }
  }
  out.times.angles_ms = MsSince(t);
  out.times.total_ms = MsSince(start);

  for (int c = 0; c < 3; ++c) {
    const PaperLink link = kPaintedLinks[c];
    if (out.cylinders[link].valid ||
        (link == PaperLink::kShoulder && q1_status == JointStatus::kCompensated)) {
      continue;
    }
    if (!out.note.empty()) out.note += "; ";
    out.note += "link " + std::to_string(Number(link)) +
                (refused[c]  ? ": its cylinder is not where the arm's joints can put it"
                 : fit_it[c] ? ": no cylinder found"
                             : ": " + std::to_string(out.filtered_points[link]) +
                                   " points, too few to fit");
  }
  return out;
}

MethodEstimator::MethodEstimator(Method method, Implementation implementation,
                                 const robots::KinematicModel* model, const std::string& source,
                                 const CameraRefinement& cameras)
    : options_(model ? EstimatorOptions::ForRobot(method, implementation, *model)
                     : EstimatorOptions::ForMethod(method, implementation)) {
  // PCL's stages opened now, before a run writes anything (internal/pcl_module.h).
  if (implementation == Implementation::kPclReference) pcl_module::Loaded();
  options_.calibration_rotation_deg = cameras.rotation_deg;
  options_.calibration_translation_m = cameras.translation_mm / 1000;
  if (method != Method::kModelFit) return;
  if (!model) throw InputError(source, "", "model_fit needs the robot model");
  ModelFitOptions o;
  o.start = EstimatorOptions::ForRobot(Method::kProposed, implementation, *model);
  o.start.wall_fit = ModelFitOptions{}.start.wall_fit;
  o.start.calibration_rotation_deg = options_.calibration_rotation_deg;
  o.start.calibration_translation_m = options_.calibration_translation_m;
  o.refine_cameras = cameras.refine;
  o.camera_sigma_deg = cameras.rotation_deg;
  o.camera_sigma_mm = cameras.translation_mm;
  o.Validate(source);
  fit_ = std::make_shared<const ModelFit>(*model, o);
}

JointEstimate MethodEstimator::Estimate(const Observation& observation) const {
  return fit_ ? fit_->Estimate(observation) : estimator::Estimate(observation, options_);
}

}  // namespace cylpose::estimator
