#include "estimator/internal/cylinder_ransac.h"

#include <algorithm>
#include <cmath>
#include <limits>

#include <Eigen/Geometry>

#include "core/avx2_clones.h"
#include "estimator/internal/radial_lanes.h"
#include "estimator/internal/wall_fit.h"

namespace cylpose::estimator::fast {
namespace {

using Model = Cone;  // a cylinder: slope 0

// PCL's cylinder from two points and their normals: the axis is the common perpendicular of the
// two normal lines, the radius the first point's distance from it.
bool ModelFromSamples(const Eigen::Vector3d& p1, const Eigen::Vector3d& n1,
                      const Eigen::Vector3d& p2, const Eigen::Vector3d& n2, Model* m) {
  const double a = n1.dot(n1), b = n1.dot(n2), c = n2.dot(n2);
  const Eigen::Vector3d w = p1 - p2;
  const double d = n1.dot(w), e = n2.dot(w);
  const double denominator = a * c - b * b;
  if (denominator < 1e-8) return false;  // parallel normals: no unique axis
  const double sc = (b * e - c * d) / denominator, tc = (a * e - b * d) / denominator;
  m->point = 0.5 * (p1 + sc * n1 + p2 + tc * n2);
  m->axis = n1.cross(n2).normalized();
  const Eigen::Vector3d q = p1 - m->point;
  m->radius = (q - q.dot(m->axis) * m->axis).norm();
  return std::isfinite(m->radius);
}

}  // namespace

bool IsInlier(const Model& m, const Eigen::Vector3f& p, const Eigen::Vector3f& n, double w,
              double threshold) {
  const Eigen::Vector3d q = p.cast<double>() - m.point;
  const Eigen::Vector3d radial = q - q.dot(m.axis) * m.axis;
  const double distance = radial.norm();
  const double euclid = (1 - w) * std::abs(distance - m.radius);
  if (euclid >= threshold) return false;
  if (distance <= 0) return false;
  const double cosine = std::min(1.0, std::abs(n.cast<double>().dot(radial)) / distance);
  // acos(c) to within 6.8e-5 rad (Abramowitz and Stegun 4.4.45 for c in [0, 1]; 6.75e-5 the
  // largest error on a grid of 2e7 points) decides all but the points that close to the
  // threshold, for which the library's acos decides as it did alone: the same answers without a
  // libm call for most points. The margin of 1e-4 covers the bound and the rounding.
  const double approx =
      std::sqrt(1 - cosine) *
      (1.5707288 + cosine * (-0.2121144 + cosine * (0.0742610 + cosine * -0.0187293)));
  const double margin = w * 1e-4;
  if (w * approx + euclid < threshold - margin) return true;
  if (w * approx + euclid >= threshold + margin) return false;
  return w * std::acos(cosine) + euclid < threshold;
}

namespace ransac_kernels {

using lanes::Lanes;
using Mask = long long __attribute__((vector_size(32)));

// IsInlier of points[indices[k]] for every k, four at a time: its operations lane by lane in
// its order (Eigen's dot products and norms, the approximation, the margins), so the same
// answers; the lanes the approximation leaves undecided (within the margin of the threshold)
// take IsInlier itself, and so its library acos. Each inlier's index is appended to `inliers`
// when given; returns how many there are.
CYLPOSE_AVX2_CLONES int Inliers(const Model& m, const Eigen::Vector3f* points,
                                const Eigen::Vector3f* normals, const int* indices, int n, double w,
                                double threshold, std::vector<int>* inliers) {
  const double px = m.point.x(), py = m.point.y(), pz = m.point.z();
  const double margin = w * 1e-4;
  int count = 0;
  int k = 0;
  for (; k + 4 <= n; k += 4) {
    const Eigen::Vector3f *p[4], *v[4];
    for (int l = 0; l < 4; ++l) p[l] = &points[indices[k + l]], v[l] = &normals[indices[k + l]];
    const Lanes qx = Lanes{p[0]->x(), p[1]->x(), p[2]->x(), p[3]->x()} - px;
    const Lanes qy = Lanes{p[0]->y(), p[1]->y(), p[2]->y(), p[3]->y()} - py;
    const Lanes qz = Lanes{p[0]->z(), p[1]->z(), p[2]->z(), p[3]->z()} - pz;
    lanes::Radial radial;
    lanes::RadialOf(qx, qy, qz, m.axis, radial);
    const Lanes& distance = radial.distance;
    const Lanes off = distance - m.radius;
    const Lanes euclid = (1 - w) * (off < 0 ? -off : off);
    const Mask near = (euclid < threshold) & (distance > 0);  // else not an inlier
    const Lanes nx = {v[0]->x(), v[1]->x(), v[2]->x(), v[3]->x()};
    const Lanes ny = {v[0]->y(), v[1]->y(), v[2]->y(), v[3]->y()};
    const Lanes nz = {v[0]->z(), v[1]->z(), v[2]->z(), v[3]->z()};
    const Lanes dot = nx * radial.x + ny * radial.y + nz * radial.z;
    const Lanes ratio = (dot < 0 ? -dot : dot) / (near ? distance : Lanes{1, 1, 1, 1});
    const Lanes cosine = ratio < 1.0 ? ratio : Lanes{1, 1, 1, 1};
    const Lanes root = 1 - cosine;
    const Lanes approx =
        Lanes{std::sqrt(root[0]), std::sqrt(root[1]), std::sqrt(root[2]), std::sqrt(root[3])} *
        (1.5707288 + cosine * (-0.2121144 + cosine * (0.0742610 + cosine * -0.0187293)));
    const Lanes score = w * approx + euclid;
    const Mask in = near & (score < threshold - margin);
    const Mask undecided = near & ~in & ~(score >= threshold + margin);
    for (int l = 0; l < 4; ++l) {
      const bool inlier = in[l] || (undecided[l] && IsInlier(m, *p[l], *v[l], w, threshold));
      count += inlier;
      if (inlier && inliers) inliers->push_back(indices[k + l]);
    }
  }
  for (; k < n; ++k) {
    const bool inlier = IsInlier(m, points[indices[k]], normals[indices[k]], w, threshold);
    count += inlier;
    if (inlier && inliers) inliers->push_back(indices[k]);
  }
  return count;
}

}  // namespace ransac_kernels

namespace {

std::uint64_t SplitMix64(std::uint64_t& state) {
  std::uint64_t z = (state += 0x9e3779b97f4a7c15ULL);
  z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ULL;
  z = (z ^ (z >> 27)) * 0x94d049bb133111ebULL;
  return z ^ (z >> 31);
}

}  // namespace

int Inliers(const Cone& m, const std::vector<Eigen::Vector3f>& points,
            const std::vector<Eigen::Vector3f>& normals, const std::vector<int>& indices, double w,
            double threshold, std::vector<int>* inliers) {
  return ransac_kernels::Inliers(m, points.data(), normals.data(), indices.data(),
                                 static_cast<int>(indices.size()), w, threshold, inliers);
}

CylinderFit FitCylinder(const std::vector<Eigen::Vector3f>& points,
                        const std::vector<Eigen::Vector3f>& normals, const EstimatorOptions& o,
                        std::uint64_t seed) {
  CylinderFit fit;
  if (points.size() < 3 || normals.size() != points.size()) return fit;
  Eigen::AlignedBox3f box;
  for (const Eigen::Vector3f& p : points) box.extend(p);
  if (box.diagonal().norm() < 0.005f) return fit;  // a few millimetres hold no cylinder
  std::vector<int> usable;
  for (int i = 0; i < static_cast<int>(points.size()); ++i) {
    if (normals[i].allFinite()) usable.push_back(i);
  }
  if (usable.size() < 2) return fit;
  // Hypotheses are scored on an evenly spread subsample; the winner on every point.
  const size_t kScored = 256;
  std::vector<int> scored;
  const size_t stride = std::max<size_t>(1, usable.size() / kScored);
  for (size_t k = 0; k < usable.size(); k += stride) scored.push_back(usable[k]);
  const double w = o.normal_distance_weight, threshold = o.distance_threshold_m;
  std::uint64_t state = seed;
  Model best;
  int best_score = 0;
  double needed = o.max_iterations;
  int iterations = 0, skipped = 0;
  const int U = static_cast<int>(usable.size());
  while (iterations < needed && iterations < o.max_iterations && skipped < 10 * o.max_iterations) {
    const int i = usable[SplitMix64(state) % U], j = usable[SplitMix64(state) % U];
    Model m;
    if (i == j ||
        !ModelFromSamples(points[i].cast<double>(), normals[i].cast<double>(),
                          points[j].cast<double>(), normals[j].cast<double>(), &m) ||
        m.radius < o.radius_min_m || m.radius > o.radius_max_m) {
      ++skipped;
      continue;
    }
    ++iterations;
    const int score = Inliers(m, points, normals, scored, w, threshold, nullptr);
    if (score > best_score) {
      best = m;
      best_score = score;
      // RANSAC's adaptive termination (PCL's, with its probability 0.99) for 2-point samples.
      const double ratio = static_cast<double>(score) / scored.size();
      const double p_bad = std::clamp(1 - ratio * ratio, 1e-12, 1 - 1e-12);
      needed = std::log(1 - 0.99) / std::log(p_bad);
    }
  }
  if (best_score == 0) return fit;
  const auto select = [&](const Model& m) {
    std::vector<int> inliers;
    Inliers(m, points, normals, usable, w, threshold, &inliers);
    return inliers;
  };
  std::vector<int> inliers = select(best);
  if (inliers.size() >= 5) {
    const Model refined = Refine(best, points, inliers, /*cone=*/false);
    if (refined.point.allFinite() && refined.axis.allFinite() && std::isfinite(refined.radius)) {
      best = refined;
      inliers = select(best);  // PCL re-selects the inliers of the refined model too
    }
  }
  if (inliers.empty()) return fit;
  double t_min = std::numeric_limits<double>::infinity(), t_max = -t_min;
  for (int k : inliers) {
    const double t = (points[k].cast<double>() - best.point).dot(best.axis);
    t_min = std::min(t_min, t);
    t_max = std::max(t_max, t);
  }
  fit.valid = true;
  fit.axis_B = best.axis;
  fit.point_B = best.point + t_min * best.axis;
  fit.length_m = t_max - t_min;
  fit.radius_m = best.radius;
  fit.inliers = static_cast<int>(inliers.size());
  return fit;
}

}  // namespace cylpose::estimator::fast
