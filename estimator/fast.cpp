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

// Per view, which cluster each pixel's point is in (-1: none) and its index there.
struct Grid {
  int width{0}, height{0};
  std::vector<std::int8_t> label;
  std::vector<std::int32_t> slot;
};

// One cluster's points in B, and where each came from.
struct Cluster {
  std::vector<Eigen::Vector3f> p;
  std::vector<int> view, pixel;
  std::vector<Eigen::Vector3f> normal;
  // Keeps the points i for which keep(i), in order, and takes the others out of their view's
  // grid (label -1); the kept ones' grid slots follow them.
  template <typename Keep>
  void Compact(std::vector<Grid>& grids, Keep keep);
  void Clear() {
    p.clear();
    view.clear();
    pixel.clear();
    normal.clear();
  }
};

}  // namespace

Eigen::Vector3d SmallestEigenvector(const Eigen::Matrix3d& c) {
  // The characteristic polynomial p(x) = x^3 - a x^2 + b x - d has the eigenvalues as roots.
  // Below the smallest root it is negative, increasing and concave, so Newton's method from 0
  // (covariances are positive semi-definite) climbs to that root without overshooting.
  const double a = c.trace();
  const double b = c(0, 0) * c(1, 1) - c(0, 1) * c(0, 1) + c(0, 0) * c(2, 2) - c(0, 2) * c(0, 2) +
                   c(1, 1) * c(2, 2) - c(1, 2) * c(1, 2);
  const double d = c.determinant();
  double x = 0;
  for (int i = 0; i < 50; ++i) {
    const double p = ((x - a) * x + b) * x - d, slope = (3 * x - 2 * a) * x + b;
    if (!(slope > 0)) break;  // a double or triple root: the fallback below decides
    const double step = p / slope;
    x -= step;
    if (std::abs(step) <= 1e-12 * a) break;
  }
  // The null vector of c - x I: the largest cross product of two of its rows.
  const Eigen::Matrix3d m = c - x * Eigen::Matrix3d::Identity();
  const Eigen::Vector3d crosses[3] = {m.row(0).cross(m.row(1)), m.row(0).cross(m.row(2)),
                                      m.row(1).cross(m.row(2))};
  int best = 0;
  for (int k = 1; k < 3; ++k) {
    if (crosses[k].squaredNorm() > crosses[best].squaredNorm()) best = k;
  }
  // Rows nearly parallel: the two smallest eigenvalues (nearly) coincide and any vector of
  // their plane would do; the general solver settles it.
  if (!(crosses[best].norm() > 1e-6 * a * a)) {
    Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> eig(c);
    return eig.eigenvectors().col(0);
  }
  return crosses[best].normalized();
}

namespace {

template <typename Keep>
void Cluster::Compact(std::vector<Grid>& grids, Keep keep) {
  size_t kept = 0;
  for (size_t i = 0; i < p.size(); ++i) {
    Grid& grid = grids[view[i]];
    if (!keep(i)) {
      grid.label[pixel[i]] = -1;
      continue;
    }
    grid.slot[pixel[i]] = static_cast<std::int32_t>(kept);
    p[kept] = p[i];
    view[kept] = view[i];
    pixel[kept] = pixel[i];
    ++kept;
  }
  p.resize(kept);
  view.resize(kept);
  pixel.resize(kept);
}

// Reused across frames: no allocation once warm.
struct Buffers {
  std::array<Cluster, 3> clusters;
  std::vector<Grid> grids;
  std::vector<float> distance;
  std::vector<double> table;  // summed-area table of EstimateNormals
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
void Segment(const Observation& observation, const EstimatorOptions& o, Buffers& s) {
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
  for (int c = 0; c < 3; ++c) {  // thinned as the reference thins, every stride-th point kept
    Cluster& cluster = s.clusters[c];
    const size_t stride = ThinningStride(cluster.p.size(), o.max_cluster_points);
    if (stride > 1) cluster.Compact(s.grids, [&](size_t i) { return i % stride == 0; });
  }
}

// StatisticalOutlierRemoval's rule (mean distance to k neighbours beyond the cluster's mean +
// alpha sample standard deviations) with the k neighbours taken in the image. A point with no
// neighbour at all is an outlier.
void RemoveOutliers(int c, const EstimatorOptions& o, Buffers& s) {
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
  cluster.Compact(s.grids, [&](size_t i) { return s.distance[i] <= threshold; });
}

// Normals by PCA (smallest eigenvector) over the cluster's points in a square image window
// around each point, (2h + 1)^2 pixels with (2h + 1)^2 closest to k: 7 x 7 for PCL's K = 50,
// widened where it holds fewer points. The window's sums (count, coordinates, their products)
// come from summed-area tables over the cluster's bounding box in each view, so a point costs
// the same whatever k is. NaN where fewer than 3 points are at hand.
void EstimateNormals(int c, int k, Buffers& s, bool direct_sums = false) {
  Cluster& cluster = s.clusters[c];
  const int n = static_cast<int>(cluster.p.size());
  cluster.normal.assign(n, Eigen::Vector3f(kNaN, kNaN, kNaN));
  const int h = std::max(1, static_cast<int>(std::lround((std::sqrt(k) - 1) / 2)));
  const double full = (2.0 * h + 1) * (2 * h + 1);
  constexpr int kChannels = 10;  // 1, x, y, z, xx, xy, xz, yy, yz, zz
  constexpr int kMaxRadius = 6;
  for (size_t v = 0; v < s.grids.size(); ++v) {
    const Grid& grid = s.grids[v];
    int u0 = grid.width, v0 = grid.height, u1 = -1, v1 = -1, in_view = 0;
    for (int i = 0; i < n; ++i) {
      if (cluster.view[i] != static_cast<int>(v)) continue;
      ++in_view;
      const int u = cluster.pixel[i] % grid.width, w = cluster.pixel[i] / grid.width;
      u0 = std::min(u0, u), u1 = std::max(u1, u), v0 = std::min(v0, w), v1 = std::max(v1, w);
    }
    if (u1 < 0) continue;
    auto add_point = [&](int pixel, double* sum) {
      const Eigen::Vector3d p = cluster.p[grid.slot[pixel]].cast<double>();
      const double values[kChannels] = {1,
                                        p.x(),
                                        p.y(),
                                        p.z(),
                                        p.x() * p.x(),
                                        p.x() * p.y(),
                                        p.x() * p.z(),
                                        p.y() * p.y(),
                                        p.y() * p.z(),
                                        p.z() * p.z()};
      for (int ch = 0; ch < kChannels; ++ch) sum[ch] += values[ch];
    };
    // Table row r, column q holds the sums over pixels [u0, u0 + q) x [v0, v0 + r): doubles, as
    // the sums of squares grow with the box and the covariance is their small difference. A box
    // far larger than its points (a thinned or scattered cluster) is summed window by window
    // instead, so that the table's size stays bounded by the points'.
    const int bw = u1 - u0 + 1, bh = v1 - v0 + 1, stride = (bw + 1) * kChannels;
    const bool dense = !direct_sums && static_cast<double>(bw) * bh <= 64.0 * in_view + 4096;
    if (dense) {
      s.table.assign(static_cast<size_t>(bh + 1) * stride, 0.0);
      for (int r = 0; r < bh; ++r) {
        double row[kChannels] = {};
        const double* above = &s.table[static_cast<size_t>(r) * stride];
        double* out = &s.table[static_cast<size_t>(r + 1) * stride];
        for (int q = 0; q < bw; ++q) {
          const int pixel = (v0 + r) * grid.width + u0 + q;
          if (grid.label[pixel] == c) add_point(pixel, row);
          for (int ch = 0; ch < kChannels; ++ch) {
            out[(q + 1) * kChannels + ch] = above[(q + 1) * kChannels + ch] + row[ch];
          }
        }
      }
    }
    const double* t = s.table.data();
    auto window_sums = [&](int u, int w, int r, double* sum) {
      const int qa = std::max(0, u - r), qb = std::min(bw, u + r + 1);
      const int ra = std::max(0, w - r), rb = std::min(bh, w + r + 1);
      if (!dense) {
        std::fill(sum, sum + kChannels, 0.0);
        for (int y = ra; y < rb; ++y) {
          for (int x = qa; x < qb; ++x) {
            const int pixel = (v0 + y) * grid.width + u0 + x;
            if (grid.label[pixel] == c) add_point(pixel, sum);
          }
        }
        return;
      }
      for (int ch = 0; ch < kChannels; ++ch) {
        sum[ch] = t[static_cast<size_t>(rb) * stride + qb * kChannels + ch] -
                  t[static_cast<size_t>(ra) * stride + qb * kChannels + ch] -
                  t[static_cast<size_t>(rb) * stride + qa * kChannels + ch] +
                  t[static_cast<size_t>(ra) * stride + qa * kChannels + ch];
      }
    };
    for (int i = 0; i < n; ++i) {
      if (cluster.view[i] != static_cast<int>(v)) continue;
      const int u = cluster.pixel[i] % grid.width - u0, w = cluster.pixel[i] / grid.width - v0;
      // At the cluster's edges and holes the window holds fewer points: widen it, as a nearest-
      // neighbour search reaches further, until it holds a full window's count (or reaches the
      // radius of 6 pixels the neighbour searches stop at).
      double sum[kChannels];
      window_sums(u, w, h, sum);
      for (int r = h + 1; r <= std::max(h, kMaxRadius) && sum[0] < full; ++r) {
        window_sums(u, w, r, sum);
      }
      const double m = sum[0];
      if (m < 3) continue;
      const Eigen::Vector3d mean(sum[1] / m, sum[2] / m, sum[3] / m);
      Eigen::Matrix3d second;
      second << sum[4], sum[5], sum[6], sum[5], sum[7], sum[8], sum[6], sum[8], sum[9];
      cluster.normal[i] = SmallestEigenvector(second / m - mean * mean.transpose()).cast<float>();
    }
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

struct Stages::Scratch : Buffers {};
Stages::Stages() : s_(std::make_unique<Scratch>()) {}
Stages::~Stages() = default;
void Stages::Segment(const Observation& observation, const EstimatorOptions& o) {
  fast::Segment(observation, o, *s_);
}
void Stages::RemoveOutliers(int cluster, const EstimatorOptions& o) {
  fast::RemoveOutliers(cluster, o, *s_);
}
void Stages::EstimateNormals(int cluster, int k, bool direct_sums) {
  fast::EstimateNormals(cluster, k, *s_, direct_sums);
}
int Stages::num_points(int cluster) const {
  return static_cast<int>(s_->clusters.at(cluster).p.size());
}
const std::vector<Eigen::Vector3f>& Stages::points(int cluster) const {
  return s_->clusters.at(cluster).p;
}
const std::vector<Eigen::Vector3f>& Stages::normals(int cluster) const {
  return s_->clusters.at(cluster).normal;
}

int NormalNeighbours(const std::vector<Eigen::Vector3f>& points, int cluster,
                     const EstimatorOptions& o) {
  const int k = o.adaptive_normals
                    ? AdaptiveNeighbourCount(points, o.expected_radius_m[cluster], o.patch_fraction,
                                             o.adaptive_k_min, o.adaptive_k_max)
                    : o.normal_k;
  return std::min<int>(k, static_cast<int>(points.size()) - 1);
}

std::array<Eigen::Vector3d, 3> Measure(const Observation& observation, const EstimatorOptions& o,
                                       JointEstimate& out) {
  thread_local Stages stages;
  auto t = Clock::now();
  stages.Segment(observation, o);  // merge, crop and segmentation in one pass: all in segment_ms
  out.times.segment_ms = MsSince(t);

  t = Clock::now();
  for (int c = 0; c < 3; ++c) {
    out.cluster_points[c] = stages.num_points(c);
    if (o.outlier_removal) stages.RemoveOutliers(c, o);
    out.filtered_points[c] = stages.num_points(c);
  }
  out.times.filter_ms = MsSince(t);

  t = Clock::now();
  for (int c = 0; c < 3; ++c) {
    if (ShouldFit(out, c, o)) stages.EstimateNormals(c, NormalNeighbours(stages.points(c), c, o));
  }
  out.times.normals_ms = MsSince(t);

  t = Clock::now();
  for (int c = 0; c < 3; ++c) {
    if (ShouldFit(out, c, o)) {
      out.cylinders[c] = FitCylinder(stages.points(c), stages.normals(c), o, 1 + c);
    }
  }
  out.times.fit_ms = MsSince(t);
  std::array<Eigen::Vector3d, 3> centre;
  for (int c = 0; c < 3; ++c) centre[c] = Centroid(stages.points(c));
  return centre;
}

bool Organized(const Observation& observation) {
  for (const View& view : observation.views) {
    if (view.cloud && view.cloud->height <= 1) return false;
  }
  return true;
}

}  // namespace cylpose::estimator::fast
