#include "estimator/fast.h"

#include <algorithm>
#include <cmath>
#include <limits>

#include <Eigen/Cholesky>
#include <Eigen/Eigenvalues>
#include <Eigen/Geometry>

#include "estimator/stages.h"

namespace cylpose::estimator::fast {
namespace {

constexpr float kNaN = std::numeric_limits<float>::quiet_NaN();

// Pixel offsets within a radius of 6 pixels, nearest first (ties in raster order): the order in
// which a point's image neighbours are taken.
struct Offset {
  int du, dv;
};
const std::vector<Offset>& Spiral() {
  static const std::vector<Offset> offsets = [] {
    std::vector<Offset> o;
    for (int dv = -6; dv <= 6; ++dv) {
      for (int du = -6; du <= 6; ++du) {
        if (du * du + dv * dv <= 36) o.push_back({du, dv});
      }
    }
    std::stable_sort(o.begin(), o.end(), [](const Offset& a, const Offset& b) {
      return a.du * a.du + a.dv * a.dv < b.du * b.du + b.dv * b.dv;
    });
    return o;
  }();
  return offsets;
}

// One cluster's points in B, and where each came from.
struct Cluster {
  std::vector<Eigen::Vector3f> p;
  std::vector<int> view, pixel;
  std::vector<Eigen::Vector3f> normal;
  void Clear() {
    p.clear();
    view.clear();
    pixel.clear();
    normal.clear();
  }
};

// Per view, which cluster each pixel's point is in (-1: none) and its index there.
struct Grid {
  int width{0}, height{0};
  std::vector<std::int8_t> label;
  std::vector<std::int32_t> slot;
};

// Reused across frames (per thread): no allocation once warm.
struct Scratch {
  std::array<Cluster, 3> clusters;
  std::vector<Grid> grids;
  std::vector<float> distance;
};

// ClassifyColour, with a cheap integer test first that rejects exactly the unsaturated and
// dark pixels it would reject (a margin of 1e-6 keeps the two on the same side of a threshold).
Paint QuickColour(std::uint8_t r, std::uint8_t g, std::uint8_t b, const ColourThresholds& t) {
  const int max = std::max({r, g, b}), min = std::min({r, g, b});
  if (max < t.min_value * 255 - 1e-6) return Paint::kNone;
  if (max - min < t.min_saturation * max - 1e-6) return Paint::kNone;
  return ClassifyColour(r, g, b, t);
}

// Calls f(j) for the first `count` points of `c`'s cluster nearest to point i in its image
// (i itself excluded), in spiral order; returns how many it found.
template <typename F>
int ForImageNeighbours(const Cluster& cluster, const std::vector<Grid>& grids, int c, int i,
                       int count, F f) {
  const Grid& grid = grids[cluster.view[i]];
  const int W = grid.width, pixel = cluster.pixel[i];
  const int u = pixel % W, v = pixel / W;
  const std::vector<Offset>& spiral = Spiral();
  const std::int8_t* label = grid.label.data();
  const std::int32_t* slot = grid.slot.data();
  int found = 0;
  if (u >= 6 && v >= 6 && u + 6 < W && v + 6 < grid.height) {  // the whole spiral is inside
    for (size_t k = 1; k < spiral.size() && found < count; ++k) {
      const int n = pixel + spiral[k].dv * W + spiral[k].du;
      if (label[n] != c) continue;
      f(slot[n]);
      ++found;
    }
    return found;
  }
  for (size_t k = 1; k < spiral.size() && found < count; ++k) {
    const int uu = u + spiral[k].du, vv = v + spiral[k].dv;
    if (uu < 0 || vv < 0 || uu >= W || vv >= grid.height) continue;
    const int n = vv * W + uu;
    if (label[n] != c) continue;
    f(slot[n]);
    ++found;
  }
  return found;
}

// Merge, crop and colour segmentation in one pass over every view's pixels.
void Segment(const Observation& observation, const EstimatorOptions& o, Scratch& s) {
  for (Cluster& c : s.clusters) c.Clear();
  s.grids.resize(observation.views.size());
  const Eigen::Vector3f lo = o.crop_min_m.cast<float>(), hi = o.crop_max_m.cast<float>();
  for (size_t v = 0; v < observation.views.size(); ++v) {
    const View& view = observation.views[v];
    Grid& grid = s.grids[v];
    grid.width = view.cloud ? static_cast<int>(view.cloud->width) : 0;
    grid.height = view.cloud ? static_cast<int>(view.cloud->height) : 0;
    const size_t n = static_cast<size_t>(grid.width) * grid.height;
    grid.label.assign(n, -1);
    grid.slot.resize(n);
    if (n == 0) continue;
    const Eigen::Matrix3f R = view.X_BC.linear().cast<float>();
    const Eigen::Vector3f t = view.X_BC.translation().cast<float>();
    const CloudXYZRGB& cloud = *view.cloud;
    for (size_t i = 0; i < n; ++i) {
      const pcl::PointXYZRGB& p = cloud[i];
      const Paint paint = QuickColour(p.r, p.g, p.b, o.colour);
      if (paint == Paint::kNone) continue;
      if (!IsReturn(p)) continue;
      const Eigen::Vector3f q = R * p.getVector3fMap() + t;
      if (!InBox(q, lo, hi)) continue;
      const int c = static_cast<int>(paint);
      Cluster& cluster = s.clusters[c];
      grid.label[i] = static_cast<std::int8_t>(c);
      grid.slot[i] = static_cast<std::int32_t>(cluster.p.size());
      cluster.p.push_back(q);
      cluster.view.push_back(static_cast<int>(v));
      cluster.pixel.push_back(static_cast<int>(i));
    }
  }
}

// StatisticalOutlierRemoval's rule (mean distance to k neighbours beyond the cluster's mean +
// alpha sample standard deviations) with the k neighbours taken in the image. A point with no
// neighbour at all is an outlier.
void RemoveOutliers(int c, const EstimatorOptions& o, Scratch& s) {
  Cluster& cluster = s.clusters[c];
  const int n = static_cast<int>(cluster.p.size());
  if (n <= o.outlier_k) return;  // too few points to estimate the distribution: keep them
  s.distance.resize(n);
  double sum = 0, sum_sq = 0;
  int finite = 0;
  for (int i = 0; i < n; ++i) {
    float total = 0;
    const int found = ForImageNeighbours(cluster, s.grids, c, i, o.outlier_k, [&](int j) {
      total += (cluster.p[j] - cluster.p[i]).norm();
    });
    s.distance[i] = found > 0 ? total / found : std::numeric_limits<float>::infinity();
    if (found > 0) {
      sum += s.distance[i];
      sum_sq += static_cast<double>(s.distance[i]) * s.distance[i];
      ++finite;
    }
  }
  double threshold = std::numeric_limits<double>::infinity();
  if (finite > 1) {
    const double mean = sum / finite;
    const double variance = std::max(0.0, (sum_sq - sum * sum / finite) / (finite - 1));
    threshold = mean + o.outlier_alpha * std::sqrt(variance);
  }
  int kept = 0;
  for (int i = 0; i < n; ++i) {
    Grid& grid = s.grids[cluster.view[i]];
    if (!(s.distance[i] <= threshold)) {
      grid.label[cluster.pixel[i]] = -1;
      continue;
    }
    grid.slot[cluster.pixel[i]] = kept;
    cluster.p[kept] = cluster.p[i];
    cluster.view[kept] = cluster.view[i];
    cluster.pixel[kept] = cluster.pixel[i];
    ++kept;
  }
  cluster.p.resize(kept);
  cluster.view.resize(kept);
  cluster.pixel.resize(kept);
}

// Normals from the point and its k - 1 image neighbours (PCA, smallest eigenvector); NaN where
// fewer than 3 points are at hand.
void EstimateNormals(int c, int k, Scratch& s) {
  Cluster& cluster = s.clusters[c];
  const int n = static_cast<int>(cluster.p.size());
  cluster.normal.assign(n, Eigen::Vector3f(kNaN, kNaN, kNaN));
  for (int i = 0; i < n; ++i) {
    // Sums of the offsets from point i and of their products: centimetres, so float holds them
    // to 1e-7 of their size over at most 113 neighbours.
    float sx = 0, sy = 0, sz = 0, xx = 0, xy = 0, xz = 0, yy = 0, yz = 0, zz = 0;
    const Eigen::Vector3f origin = cluster.p[i];
    const Eigen::Vector3f* p = cluster.p.data();
    const int found = ForImageNeighbours(cluster, s.grids, c, i, k - 1, [&](int j) {
      const float x = p[j].x() - origin.x(), y = p[j].y() - origin.y(), z = p[j].z() - origin.z();
      sx += x;
      sy += y;
      sz += z;
      xx += x * x;
      xy += x * y;
      xz += x * z;
      yy += y * y;
      yz += y * z;
      zz += z * z;
    });
    const int m = found + 1;  // with the point itself at d = 0
    if (m < 3) continue;
    const Eigen::Vector3f mean = Eigen::Vector3f(sx, sy, sz) / m;
    Eigen::Matrix3f covariance;
    covariance << xx, xy, xz, xy, yy, yz, xz, yz, zz;
    covariance = covariance / m - mean * mean.transpose();
    // Float, closed form, as PCL's own eigen33 for normals.
    Eigen::SelfAdjointEigenSolver<Eigen::Matrix3f> eig;
    eig.computeDirect(covariance);
    cluster.normal[i] = eig.eigenvectors().col(0);
  }
}

struct Model {
  Eigen::Vector3d point, axis;  // axis unit
  double radius{0};
};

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

// PCL's weighted inlier test: w * (angle between normal and radial direction, folded to
// [0, pi/2]) + (1 - w) * |distance to the axis - radius| below the threshold.
bool IsInlier(const Model& m, const Eigen::Vector3f& p, const Eigen::Vector3f& n, double w,
              double threshold) {
  const Eigen::Vector3d q = p.cast<double>() - m.point;
  const Eigen::Vector3d radial = q - q.dot(m.axis) * m.axis;
  const double distance = radial.norm();
  const double euclid = (1 - w) * std::abs(distance - m.radius);
  if (euclid >= threshold) return false;
  if (distance <= 0) return false;
  const double cosine = std::min(1.0, std::abs(n.cast<double>().dot(radial)) / distance);
  return w * std::acos(cosine) + euclid < threshold;
}

// Levenberg-Marquardt on sum (|radial_i| - r)^2 over the inliers, with the axis moved in its
// normal plane and turned about two perpendicular directions (5 parameters, analytic Jacobian).
Model Refine(const Model& start, const std::vector<Eigen::Vector3f>& points,
             const std::vector<int>& inliers) {
  Model m = start;
  const auto cost = [&](const Model& model) {
    double total = 0;
    for (int i : inliers) {
      const Eigen::Vector3d q = points[i].cast<double>() - model.point;
      const double r = (q - q.dot(model.axis) * model.axis).norm() - model.radius;
      total += r * r;
    }
    return total;
  };
  double current = cost(m), lambda = 1e-3;
  for (int iteration = 0; iteration < 30; ++iteration) {
    const Eigen::Vector3d u = m.axis.unitOrthogonal(), v = m.axis.cross(u);
    Eigen::Matrix<double, 5, 5> H = Eigen::Matrix<double, 5, 5>::Zero();
    Eigen::Matrix<double, 5, 1> g = Eigen::Matrix<double, 5, 1>::Zero();
    for (int i : inliers) {
      const Eigen::Vector3d q = points[i].cast<double>() - m.point;
      const double along = q.dot(m.axis);
      const Eigen::Vector3d radial = q - along * m.axis;
      const double distance = radial.norm();
      if (distance <= 1e-12) continue;
      const Eigen::Vector3d e = radial / distance;
      Eigen::Matrix<double, 5, 1> J;
      J << -e.dot(u), -e.dot(v), -along * e.dot(u), -along * e.dot(v), -1.0;
      H += J * J.transpose();
      g += J * (distance - m.radius);
    }
    bool improved = false;
    for (int attempt = 0; attempt < 10 && !improved; ++attempt) {
      Eigen::Matrix<double, 5, 5> A = H;
      A.diagonal() *= 1 + lambda;
      const Eigen::Matrix<double, 5, 1> step = A.ldlt().solve(-g);
      if (!step.allFinite()) return m;
      Model next;
      next.point = m.point + step[0] * u + step[1] * v;
      next.axis = (m.axis + step[2] * u + step[3] * v).normalized();
      next.radius = m.radius + step[4];
      const double c = cost(next);
      if (c < current) {
        const bool converged = current - c < 1e-12 * (1 + current) || step.norm() < 1e-12;
        m = next;
        current = c;
        lambda = std::max(1e-9, lambda / 10);
        improved = true;
        if (converged) return m;
      } else {
        lambda *= 10;
      }
    }
    if (!improved) break;
  }
  return m;
}

std::uint64_t SplitMix64(std::uint64_t& state) {
  std::uint64_t z = (state += 0x9e3779b97f4a7c15ULL);
  z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ULL;
  z = (z ^ (z >> 27)) * 0x94d049bb133111ebULL;
  return z ^ (z >> 31);
}

}  // namespace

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
    int score = 0;
    for (int k : scored) score += IsInlier(m, points[k], normals[k], w, threshold);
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
    for (int k : usable) {
      if (IsInlier(m, points[k], normals[k], w, threshold)) inliers.push_back(k);
    }
    return inliers;
  };
  std::vector<int> inliers = select(best);
  if (inliers.size() >= 5) {
    const Model refined = Refine(best, points, inliers);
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

std::array<Eigen::Vector3d, 3> Measure(const Observation& observation, const EstimatorOptions& o,
                                       JointEstimate& out) {
  thread_local Scratch s;
  auto t = Clock::now();
  Segment(observation, o, s);  // merge, crop and segmentation in one pass: all in segment_ms
  out.times.segment_ms = MsSince(t);

  t = Clock::now();
  for (int c = 0; c < 3; ++c) {
    out.cluster_points[c] = static_cast<int>(s.clusters[c].p.size());
    if (o.outlier_removal) RemoveOutliers(c, o, s);
    out.filtered_points[c] = static_cast<int>(s.clusters[c].p.size());
  }
  out.times.filter_ms = MsSince(t);

  t = Clock::now();
  for (int c = 0; c < 3; ++c) {
    if (!ShouldFit(out, c, o)) continue;
    const std::vector<Eigen::Vector3f>& p = s.clusters[c].p;
    const int k = o.adaptive_normals
                      ? AdaptiveNeighbourCount(p, o.expected_radius_m[c], o.patch_fraction,
                                               o.adaptive_k_min, o.adaptive_k_max)
                      : o.normal_k;
    EstimateNormals(c, std::min<int>(k, static_cast<int>(p.size()) - 1), s);
  }
  out.times.normals_ms = MsSince(t);

  t = Clock::now();
  for (int c = 0; c < 3; ++c) {
    if (ShouldFit(out, c, o)) {
      out.cylinders[c] = FitCylinder(s.clusters[c].p, s.clusters[c].normal, o, 1 + c);
    }
  }
  out.times.fit_ms = MsSince(t);
  std::array<Eigen::Vector3d, 3> centre;
  for (int c = 0; c < 3; ++c) centre[c] = Centroid(s.clusters[c].p);
  return centre;
}

bool Organized(const Observation& observation) {
  for (const View& view : observation.views) {
    if (view.cloud && view.cloud->height <= 1) return false;
  }
  return true;
}

}  // namespace cylpose::estimator::fast
