#include "estimator/internal/wall_fit.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <cstring>
#include <limits>

#include <Eigen/Cholesky>
#include <Eigen/Geometry>

#include "core/avx2_clones.h"
#include "estimator/internal/radial_lanes.h"

namespace cylpose::estimator {
namespace {

// Levenberg-Marquardt on sum f_i^2, f = |radial| - (r + s t): the axis moved in its normal
// plane (2) and turned (2), the radius and, for a cone (kCone), the slope (analytic Jacobian).
// Without the slope the problem is the cylinder's 5 parameters, solved as such.
//
// One pass over the points per attempt: a candidate's cost, and with it the normal equations the
// next iteration solves if the candidate is taken (they are those at the point it moves to), so
// an accepted step costs one pass, not two. The pass takes the points four at a time (GCC's
// vector extension), lane l summing points l, l + 4, ..., and the symmetric H by its upper
// triangle. Each point's terms are those of Cone::Residual and its derivative; only the order of
// the sums differs from one pass in point order (tests/estimator/wall_fit_test.cpp holds that
// form as the oracle). The pass is compiled twice, for AVX2 (one register per four lanes) and
// for the baseline (two SSE2 registers), without FMA contraction: the same operations lane by
// lane and the lanes summed in one fixed order, so the same bits on either CPU.
template <int kN>
struct Linearization {
  Eigen::Matrix<double, kN, kN> H;
  Eigen::Matrix<double, kN, 1> g;
  Eigen::Vector3d u, v;  // the axis's normal plane, in which the point moves and the axis turns
  double cost;
};

// The kept points as doubles (the cast is exact), by coordinate, padded to a multiple of four
// with copies of the last point of weight 0.
struct Gathered {
  std::vector<double> x, y, z, weight;
};
constexpr size_t kLanes = 4;

}  // namespace

namespace wall_kernels {

using lanes::Lanes;

// By reference, not by value: a 32-byte vector in a register is an AVX calling convention.
inline void Load(const std::vector<double>& values, size_t i, Lanes& out) {
  std::memcpy(&out, &values[i], sizeof out);
}

inline double Sum(const Lanes& x) { return (x[0] + x[1]) + (x[2] + x[3]); }

// A chunk of the pass's blocks of four points (each block's residual f and its Jacobian's kN
// entries: lanes::AccumulateChunk).
constexpr size_t kChunk = 32;

// H's upper triangle and g, row by row, and the cost, at m; u, v span the axis's normal plane.
// Each block's terms by the weighted forms (J[r] wj, J[4] = -wj, w f^2): where a lane's weights
// are 1 (every block but the padded last, in practice) the products by 1 and by -1 are exact
// (x 1 = x, x (-1) = -x, a + (-x) = a - x), so one form serves all blocks.
template <bool kCone>
[[gnu::always_inline]] inline void Pass(const Cone& m, const Eigen::Vector3d& u,
                                        const Eigen::Vector3d& v, const Gathered& points,
                                        double* H_upper, double* g_out, double* cost_out) {
  constexpr int kN = kCone ? 6 : 5;
  const double px = m.point.x(), py = m.point.y(), pz = m.point.z();
  const double ux = u.x(), uy = u.y(), uz = u.z(), vx = v.x(), vy = v.y(), vz = v.z();
  const double radius = m.radius, slope = m.slope;
  const Lanes zero = {0, 0, 0, 0}, one = {1, 1, 1, 1}, tiny = {1e-12, 1e-12, 1e-12, 1e-12};
  Lanes H[kN * (kN + 1) / 2] = {}, g[kN] = {}, cost = {};
  Lanes terms[kChunk][lanes::kMaxTerms];
  for (size_t i = 0; i < points.x.size();) {
    size_t blocks = 0;
    for (; blocks < kChunk && i < points.x.size(); ++blocks, i += kLanes) {
      Lanes w, qx, qy, qz;
      Load(points.weight, i, w);
      Load(points.x, i, qx);
      Load(points.y, i, qy);
      Load(points.z, i, qz);
      qx -= px;
      qy -= py;
      qz -= pz;
      lanes::Radial radial;
      lanes::RadialOf(qx, qy, qz, m.axis, radial);
      const Lanes &t = radial.t, &rx = radial.x, &ry = radial.y, &rz = radial.z;
      const Lanes& distance = radial.distance;
      const Lanes f = distance - (radius + slope * t);
      // A point on the axis has no direction from it: it counts in the cost only.
      const Lanes wj = distance > tiny ? w : zero;
      const Lanes safe = distance > tiny ? distance : one;
      const Lanes ex = rx / safe, ey = ry / safe, ez = rz / safe;
      const Lanes eu = ex * ux + ey * uy + ez * uz, ev = ex * vx + ey * vy + ez * vz;
      // Turning the axis by a u changes t by a (q . u) and |radial| by -a t (e . u).
      const Lanes qu = qx * ux + qy * uy + qz * uz, qv = qx * vx + qy * vy + qz * vz;
      cost += w * (f * f);
      Lanes* J = terms[blocks] + 1;
      terms[blocks][0] = f;
      J[0] = -eu * wj;
      J[1] = -ev * wj;
      J[2] = (-t * eu - slope * qu) * wj;
      J[3] = (-t * ev - slope * qv) * wj;
      J[4] = -wj;
      if constexpr (kCone) J[5] = -t * wj;
    }
    lanes::AccumulateChunk<kN, lanes::Upper::kByRow>(terms, blocks, H, g);
  }
  for (int k = 0; k < kN * (kN + 1) / 2; ++k) H_upper[k] = Sum(H[k]);
  for (int r = 0; r < kN; ++r) g_out[r] = Sum(g[r]);
  *cost_out = Sum(cost);
}

CYLPOSE_AVX2_CLONES void ConePass(const Cone& m, const Eigen::Vector3d& u, const Eigen::Vector3d& v,
                                  const Gathered& points, double* H, double* g, double* cost) {
  Pass<true>(m, u, v, points, H, g, cost);
}

CYLPOSE_AVX2_CLONES void CylinderPass(const Cone& m, const Eigen::Vector3d& u,
                                      const Eigen::Vector3d& v, const Gathered& points, double* H,
                                      double* g, double* cost) {
  Pass<false>(m, u, v, points, H, g, cost);
}

// The same passes built for the baseline alone, for the test that the two builds agree
// (RefineOnBaseline).
void ConePassBaseline(const Cone& m, const Eigen::Vector3d& u, const Eigen::Vector3d& v,
                      const Gathered& points, double* H, double* g, double* cost) {
  Pass<true>(m, u, v, points, H, g, cost);
}

void CylinderPassBaseline(const Cone& m, const Eigen::Vector3d& u, const Eigen::Vector3d& v,
                          const Gathered& points, double* H, double* g, double* cost) {
  Pass<false>(m, u, v, points, H, g, cost);
}

// out[i] = |Residual(points[i])| for every point, four at a time: Cone::Residual's operations
// lane by lane in Eigen's order (the dot product and the squared norm (x^2 + y^2) + z^2, a
// correctly rounded root), so the same values.
CYLPOSE_AVX2_CLONES void AbsResiduals(const Cone& m, const Eigen::Vector3f* points, size_t n,
                                      double* out) {
  const double px = m.point.x(), py = m.point.y(), pz = m.point.z();
  size_t i = 0;
  for (; i + kLanes <= n; i += kLanes) {
    const Eigen::Vector3f* p = points + i;
    const Lanes qx = Lanes{p[0].x(), p[1].x(), p[2].x(), p[3].x()} - px;
    const Lanes qy = Lanes{p[0].y(), p[1].y(), p[2].y(), p[3].y()} - py;
    const Lanes qz = Lanes{p[0].z(), p[1].z(), p[2].z(), p[3].z()} - pz;
    lanes::Radial radial;
    lanes::RadialOf(qx, qy, qz, m.axis, radial);
    const Lanes f = radial.distance - (m.radius + m.slope * radial.t);
    using Bits = long long __attribute__((vector_size(32)));
    const Bits no_sign = {~(1ll << 63), ~(1ll << 63), ~(1ll << 63), ~(1ll << 63)};
    const Lanes magnitude = (Lanes)((Bits)f & no_sign);  // std::abs's bits, -0 to +0 included
    std::memcpy(out + i, &magnitude, sizeof magnitude);
  }
  for (; i < n; ++i) out[i] = std::abs(m.Residual(points[i]));
}

}  // namespace wall_kernels

namespace {

thread_local bool t_baseline = false;  // RefineOnBaseline's: the baseline passes on this thread

template <bool kCone>
void Linearize(const Cone& m, const Gathered& points, Linearization<kCone ? 6 : 5>& out) {
  constexpr int kN = kCone ? 6 : 5;
  out.u = m.axis.unitOrthogonal();
  out.v = m.axis.cross(out.u);
  double H[kN * (kN + 1) / 2], g[kN];
  if constexpr (kCone) {
    (t_baseline ? wall_kernels::ConePassBaseline : wall_kernels::ConePass)(m, out.u, out.v, points,
                                                                           H, g, &out.cost);
  } else {
    (t_baseline ? wall_kernels::CylinderPassBaseline : wall_kernels::CylinderPass)(
        m, out.u, out.v, points, H, g, &out.cost);
  }
  int k = 0;
  for (int r = 0; r < kN; ++r) {
    out.g[r] = g[r];
    for (int c = r; c < kN; ++c, ++k) out.H(r, c) = out.H(c, r) = H[k];
  }
}

template <bool kCone>
Cone RefineTemplate(Cone m, const std::vector<Eigen::Vector3f>& points,
                    const std::vector<int>& kept) {
  constexpr int kN = kCone ? 6 : 5;
  using Vec = Eigen::Matrix<double, kN, 1>;
  if (kept.empty()) return m;
  thread_local Gathered gathered;  // kept between calls: no allocation and zeroing per refinement
  const size_t padded = (kept.size() + kLanes - 1) / kLanes * kLanes;
  for (std::vector<double>* values : {&gathered.x, &gathered.y, &gathered.z, &gathered.weight}) {
    values->resize(padded);
  }
  for (size_t k = 0; k < padded; ++k) {
    const Eigen::Vector3f& p = points[kept[std::min(k, kept.size() - 1)]];
    gathered.x[k] = p.x();
    gathered.y[k] = p.y();
    gathered.z[k] = p.z();
    gathered.weight[k] = k < kept.size() ? 1.0 : 0.0;
  }
  Linearization<kN> here, there;
  Linearize<kCone>(m, gathered, here);
  double lambda = 1e-3;
  for (int iteration = 0; iteration < 30; ++iteration) {
    bool improved = false;
    for (int attempt = 0; attempt < 10 && !improved; ++attempt) {
      Eigen::Matrix<double, kN, kN> A = here.H;
      A.diagonal() *= 1 + lambda;
      const Vec step = A.ldlt().solve(-here.g);
      if (!step.allFinite()) return m;
      Cone next = m;
      next.point = m.point + step[0] * here.u + step[1] * here.v;
      next.axis = (m.axis + step[2] * here.u + step[3] * here.v).normalized();
      next.radius = m.radius + step[4];
      if constexpr (kCone) next.slope = m.slope + step[5];
      // A step whose decrease by the quadratic model, 2 (-g . step) - step' H step (>= 0 for this
      // step), is below the convergence tolerance is the last: taken without a pass of its own,
      // which would only confirm it (about one pass in four).
      const double current = here.cost;
      const double predicted = -2 * here.g.dot(step) - step.dot(here.H * step);
      if (predicted < 1e-12 * (1 + current) || step.norm() < 1e-12) return next;
      Linearize<kCone>(next, gathered, there);
      const double c = there.cost;
      if (c < current) {
        // (A step below 1e-12 in norm returned above, unconfirmed.)
        const bool converged = current - c < 1e-12 * (1 + current);
        m = next;
        std::swap(here, there);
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

}  // namespace

double KthSmallest(const std::vector<double>& values, size_t k, double bound,
                   std::vector<double>* scratch) {
  // A histogram of 1024 bins over [0, bound) finds the bin the k-th smallest falls in, and
  // nth_element orders only that bin's values: the bin of a value is monotone in it, so the k-th
  // smallest is the (k - those below)-th of its bin. Ordering all of them was a sixth of the
  // proposed method's fit.
  constexpr int kBins = 1024;
  const double scale = kBins / bound;
  const auto bin = [&](double v) { return std::min(kBins - 1, static_cast<int>(v * scale)); };
  std::array<int, kBins> count{};
  for (double v : values) ++count[bin(v)];
  int b = 0;
  size_t below = 0;
  while (below + count[b] <= k) below += count[b++];
  scratch->clear();
  for (double v : values) {
    if (bin(v) == b) scratch->push_back(v);
  }
  std::nth_element(scratch->begin(), scratch->begin() + (k - below), scratch->end());
  return (*scratch)[k - below];
}

double Cone::Residual(const Eigen::Vector3f& p) const {
  const Eigen::Vector3d q = p.cast<double>() - point;
  const double t = q.dot(axis);
  return (q - t * axis).norm() - (radius + slope * t);
}

void AbsResiduals(const Cone& m, const std::vector<Eigen::Vector3f>& points,
                  std::vector<double>& out) {
  out.resize(points.size());
  wall_kernels::AbsResiduals(m, points.data(), points.size(), out.data());
}

Cone Refine(const Cone& start, const std::vector<Eigen::Vector3f>& points,
            const std::vector<int>& kept, bool cone) {
  if (!cone) {
    Cone cylinder = start;
    cylinder.slope = 0;
    return RefineTemplate<false>(cylinder, points, kept);
  }
  return RefineTemplate<true>(start, points, kept);
}

Cone RefineOnBaseline(const Cone& start, const std::vector<Eigen::Vector3f>& points,
                      const std::vector<int>& kept, bool cone) {
  t_baseline = true;
  const Cone out = Refine(start, points, kept, cone);
  t_baseline = false;
  return out;
}

namespace {

// The indices of the residuals below limit into kept, and with `values` the residuals too, in
// order: without a branch per point (a trimmed wall's points about the limit made it a coin
// toss), every point written and the count moved on by the comparison.
void Below(const std::vector<double>& residual, double limit, std::vector<int>& kept,
           std::vector<double>* values = nullptr) {
  const size_t n = residual.size();
  kept.resize(n);
  if (values) values->resize(n);
  size_t count = 0;
  for (size_t i = 0; i < n; ++i) {
    kept[count] = static_cast<int>(i);
    if (values) (*values)[count] = residual[i];
    count += residual[i] < limit;
  }
  kept.resize(count);
  if (values) values->resize(count);
}

}  // namespace

CylinderFit FitToWall(const std::vector<Eigen::Vector3f>& points, const CylinderFit& start,
                      const WallFitOptions& options) {
  if (!start.valid || static_cast<int>(points.size()) < options.min_points) return start;
  Cone m;
  m.point = start.point_B;
  m.axis = start.axis_B.normalized();
  m.radius = start.radius_m;
  // Kept between calls: no allocation and zeroing per fit.
  thread_local std::vector<int> kept;
  thread_local std::vector<double> magnitude, residual, scratch, cylinder_residual;
  // Round 0's scale from the RANSAC inliers' slack: those within 5 cm, as PCL's tutorial keeps.
  double limit = 0.05;
  for (int round = 0; round < options.rounds; ++round) {
    AbsResiduals(m, points, residual);
    Below(residual, limit, kept, &magnitude);
    if (static_cast<int>(magnitude.size()) < options.min_points) return start;
    const double sigma = 1.4826 * KthSmallest(magnitude, magnitude.size() / 2, limit, &scratch);
    limit = std::max(options.trim_sigmas * sigma, options.min_trim_m);
    Below(residual, limit, kept);
    if (static_cast<int>(kept.size()) < options.min_points) return start;
    const Cone next = Refine(m, points, kept, options.cone);
    if (!(next.point.allFinite() && next.axis.allFinite() && std::isfinite(next.radius) &&
          std::isfinite(next.slope))) {
      return start;
    }
    m = next;
  }
  AbsResiduals(m, points, residual);
  Below(residual, limit, kept);
  if (static_cast<int>(kept.size()) < options.min_points) return start;
  if (options.cone) {
    // The slope is one parameter more: kept only where it explains the wall better than a
    // cylinder by more than that costs (Schwarz's criterion, n ln(RSS_cylinder / RSS_cone) >
    // ln n). A short housing seen from one side cannot tell a cone from a tilted cylinder, and a
    // free slope would turn the noise into tilt.
    Cone cylinder = m;
    cylinder.slope = 0;
    cylinder = Refine(cylinder, points, kept, false);
    AbsResiduals(cylinder, points, cylinder_residual);
    double rss_cone = 0, rss_cylinder = 0;
    for (int i : kept) {
      rss_cone += residual[i] * residual[i];
      rss_cylinder += cylinder_residual[i] * cylinder_residual[i];
    }
    const double n = static_cast<double>(kept.size());
    if (cylinder.axis.allFinite() && std::isfinite(cylinder.radius) && rss_cone > 0 &&
        n * std::log(rss_cylinder / rss_cone) <= std::log(n)) {
      m = cylinder;
    }
  }
  double t_min = std::numeric_limits<double>::infinity(), t_max = -t_min;
  for (int i : kept) {
    const double t = (points[i].cast<double>() - m.point).dot(m.axis);
    t_min = std::min(t_min, t);
    t_max = std::max(t_max, t);
  }
  CylinderFit out = start;
  // The axis keeps the sense the start had: the methods orient it afterwards from that.
  out.axis_B = m.axis.dot(start.axis_B) >= 0 ? m.axis : Eigen::Vector3d(-m.axis);
  const double t_lo = m.axis.dot(out.axis_B) > 0 ? t_min : -t_max;
  const Eigen::Vector3d on_axis = m.point;
  out.point_B = on_axis + t_lo * out.axis_B;
  out.length_m = t_max - t_min;
  out.radius_m = m.radius + m.slope * (t_min + t_max) / 2;
  out.inliers = static_cast<int>(kept.size());
  return out;
}

}  // namespace cylpose::estimator
