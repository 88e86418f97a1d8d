#include "estimator/internal/pcl_stages.h"

#include <algorithm>
#include <cmath>
#include <limits>

#include <pcl/features/normal_3d.h>
#include <pcl/filters/statistical_outlier_removal.h>
#include <pcl/search/kdtree.h>
#include <pcl/segmentation/sac_segmentation.h>

namespace cylpose::estimator {

Cloud::Ptr MergeViews(const Observation& observation) {
  auto merged = std::make_shared<Cloud>();
  for (const View& view : observation.views) {
    if (!view.cloud) continue;
    const Eigen::Isometry3f X_BC = view.X_BC.cast<float>();
    merged->reserve(merged->size() + view.cloud->size() / 2);
    for (const pcl::PointXYZRGB& p : *view.cloud) {
      if (!IsReturn(p)) continue;
      pcl::PointXYZRGB q = p;
      q.getVector3fMap() = X_BC * p.getVector3fMap();
      merged->push_back(q);
    }
  }
  return merged;
}

Cloud::Ptr CropToBox(const Cloud& cloud, const Eigen::Vector3d& min_m,
                     const Eigen::Vector3d& max_m) {
  auto out = std::make_shared<Cloud>();
  const Eigen::Vector3f lo = min_m.cast<float>(), hi = max_m.cast<float>();
  for (const pcl::PointXYZRGB& p : cloud) {
    if (InBox(p.getVector3fMap(), lo, hi)) out->push_back(p);
  }
  return out;
}

Paint ClassifyColour(std::uint8_t r8, std::uint8_t g8, std::uint8_t b8, const ColourThresholds& t) {
  const double r = r8 / 255.0, g = g8 / 255.0, b = b8 / 255.0;
  const double max = std::max({r, g, b}), min = std::min({r, g, b});
  if (max < t.min_value || max <= 0) return Paint::kNone;
  const double saturation = (max - min) / max;
  if (saturation < t.min_saturation) return Paint::kNone;
  double hue;
  const double delta = max - min;
  if (max == r) {
    // The HSV formula's fmod((g - b) / delta, 6) is the quotient itself: g and b lie in [min,
    // max], so |g - b| <= delta and the quotient is within [-1, 1] (or NaN where delta is 0),
    // where fmod by 6 returns its argument. Without the library call.
    hue = 60.0 * ((g - b) / delta);
  } else if (max == g) {
    hue = 60.0 * ((b - r) / delta + 2.0);
  } else {
    hue = 60.0 * ((r - g) / delta + 4.0);
  }
  // hue in (-60, 360): red straddles 0.
  auto in = [&](const double(&window)[2]) {
    for (double h : {hue, hue - 360.0, hue + 360.0}) {
      if (h >= window[0] && h <= window[1]) return true;
    }
    return false;
  };
  if (in(t.blue_hue_deg)) return Paint::kBlue;
  if (in(t.red_hue_deg)) return Paint::kRed;
  if (in(t.green_hue_deg)) return Paint::kGreen;
  return Paint::kNone;
}

std::array<Cloud::Ptr, 3> SegmentByColour(const Cloud& cloud, const ColourThresholds& thresholds) {
  std::array<Cloud::Ptr, 3> clusters;
  for (auto& c : clusters) c = std::make_shared<Cloud>();
  for (const pcl::PointXYZRGB& p : cloud) {
    const Paint paint = ClassifyColour(p.r, p.g, p.b, thresholds);
    if (paint != Paint::kNone) clusters[static_cast<int>(paint)]->push_back(p);
  }
  return clusters;
}

Cloud::Ptr RemoveStatisticalOutliers(const Cloud& cloud, int k, double alpha) {
  auto out = std::make_shared<Cloud>();
  if (static_cast<int>(cloud.size()) <= k) {
    *out = cloud;  // too few points to estimate the distribution: keep them
    return out;
  }
  pcl::StatisticalOutlierRemoval<pcl::PointXYZRGB> sor;
  sor.setInputCloud(cloud.makeShared());
  sor.setMeanK(k);
  sor.setStddevMulThresh(alpha);
  sor.filter(*out);
  return out;
}

Normals::Ptr EstimateNormals(const Cloud& cloud, int k) {
  auto normals = std::make_shared<Normals>();
  pcl::NormalEstimation<pcl::PointXYZRGB, pcl::Normal> ne;
  ne.setInputCloud(cloud.makeShared());
  ne.setSearchMethod(std::make_shared<pcl::search::KdTree<pcl::PointXYZRGB>>());
  ne.setKSearch(std::min<int>(k, static_cast<int>(cloud.size()) - 1));
  ne.compute(*normals);
  return normals;
}

CylinderFit FitCylinder(const Cloud& cloud, const Normals& normals, const EstimatorOptions& o) {
  CylinderFit fit;
  if (cloud.size() < 3 || normals.size() != cloud.size()) return fit;
  // Points all within a few millimetres of each other hold no cylinder (and make PCL complain
  // about identical samples on every iteration).
  Eigen::AlignedBox3f box;
  for (const pcl::PointXYZRGB& p : cloud) box.extend(p.getVector3fMap());
  if (box.diagonal().norm() < 0.005f) return fit;
  pcl::SACSegmentationFromNormals<pcl::PointXYZRGB, pcl::Normal> seg;
  seg.setOptimizeCoefficients(true);
  seg.setModelType(pcl::SACMODEL_CYLINDER);
  seg.setMethodType(pcl::SAC_RANSAC);
  seg.setNormalDistanceWeight(o.normal_distance_weight);
  seg.setMaxIterations(o.max_iterations);
  seg.setDistanceThreshold(o.distance_threshold_m);
  seg.setRadiusLimits(o.radius_min_m, o.radius_max_m);
  seg.setInputCloud(cloud.makeShared());
  seg.setInputNormals(normals.makeShared());
  pcl::PointIndices inliers;
  pcl::ModelCoefficients coefficients;
  seg.segment(inliers, coefficients);
  if (inliers.indices.empty() || coefficients.values.size() != 7) return fit;
  const auto& v = coefficients.values;
  const Eigen::Vector3d axis(v[3], v[4], v[5]);
  if (!axis.allFinite() || axis.norm() < 1e-9 || !std::isfinite(v[6])) return fit;
  fit.valid = true;
  fit.axis_B = axis.normalized();
  const Eigen::Vector3d on_axis(v[0], v[1], v[2]);
  double t_min = std::numeric_limits<double>::infinity(), t_max = -t_min;
  for (int i : inliers.indices) {
    const double t = (cloud[i].getVector3fMap().cast<double>() - on_axis).dot(fit.axis_B);
    t_min = std::min(t_min, t);
    t_max = std::max(t_max, t);
  }
  fit.point_B = on_axis + t_min * fit.axis_B;
  fit.length_m = t_max - t_min;
  fit.radius_m = v[6];
  fit.inliers = static_cast<int>(inliers.indices.size());
  return fit;
}

}  // namespace cylpose::estimator
