// libcylpose_pcl_stages.so (estimator/internal/pcl_module.h): pcl_reference's stages on PCL's
// compiled classes, the only code of cylpose that PCL's features, filters, segmentation, search
// and sample-consensus libraries are linked to.

#include <algorithm>
#include <cmath>
#include <limits>

#include <pcl/features/normal_3d.h>
#include <pcl/filters/statistical_outlier_removal.h>
#include <pcl/search/kdtree.h>
#include <pcl/segmentation/sac_segmentation.h>

#include "estimator/internal/pcl_module.h"

namespace cylpose::estimator::pcl_module {
namespace {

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

constexpr Stages kStages{kAbi, static_cast<int>(sizeof(Stages)), &RemoveStatisticalOutliers,
                         &EstimateNormals, &FitCylinder};

}  // namespace
}  // namespace cylpose::estimator::pcl_module

extern "C" __attribute__((visibility("default"))) const cylpose::estimator::pcl_module::Stages*
cylpose_pcl_stages() {
  return &cylpose::estimator::pcl_module::kStages;
}
