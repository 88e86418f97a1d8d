#include "robots/distance_field.h"

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <limits>
#include <new>

#include <sys/mman.h>

#include "core/error.h"

namespace cylpose::robots {

namespace {
constexpr std::size_t kLargePage = std::size_t{2} << 20;
std::size_t LargeBytes(std::size_t bytes) {
  return (bytes + kLargePage - 1) / kLargePage * kLargePage;
}
}  // namespace

void* AllocateLarge(std::size_t bytes) {
  if (bytes < kLargePage) return ::operator new(bytes);
  void* p = std::aligned_alloc(kLargePage, LargeBytes(bytes));
  if (!p) throw std::bad_alloc();
  madvise(p, LargeBytes(bytes), MADV_HUGEPAGE);  // a hint: ignored where huge pages are off
  return p;
}

void FreeLarge(void* p, std::size_t bytes) {
  if (bytes < kLargePage) {
    ::operator delete(p);
  } else {
    std::free(p);
  }
}
namespace {

using Vec3 = Eigen::Vector3d;

// Twice the signed area of (0, p1, p2), with ties broken so that a point on an edge or a vertex
// falls in exactly one of the triangles that share it (SDFGen's rule): 0 only for p1 == p2.
int Orientation(double x1, double y1, double x2, double y2, double* twice_area) {
  *twice_area = y1 * x2 - x1 * y2;
  if (*twice_area > 0) return 1;
  if (*twice_area < 0) return -1;
  if (y2 > y1) return 1;
  if (y2 < y1) return -1;
  if (x1 > x2) return 1;
  if (x1 < x2) return -1;
  return 0;
}

// Whether (x0, y0) lies in the 2D triangle, and its barycentric coordinates there.
bool PointInTriangle2d(double x0, double y0, double x1, double y1, double x2, double y2, double x3,
                       double y3, double* a, double* b, double* c) {
  x1 -= x0, x2 -= x0, x3 -= x0;
  y1 -= y0, y2 -= y0, y3 -= y0;
  const int sa = Orientation(x2, y2, x3, y3, a);
  if (sa == 0) return false;
  if (Orientation(x3, y3, x1, y1, b) != sa) return false;
  if (Orientation(x1, y1, x2, y2, c) != sa) return false;
  const double sum = *a + *b + *c;
  if (sum == 0) return false;  // a degenerate triangle seen edge-on
  *a /= sum, *b /= sum, *c /= sum;
  return true;
}

}  // namespace

Vec3 ClosestPointOnTriangle(const Vec3& p, const Vec3& a, const Vec3& b, const Vec3& c) {
  const Vec3 ab = b - a, ac = c - a, ap = p - a;
  const double d1 = ab.dot(ap), d2 = ac.dot(ap);
  if (d1 <= 0 && d2 <= 0) return a;
  const Vec3 bp = p - b;
  const double d3 = ab.dot(bp), d4 = ac.dot(bp);
  if (d3 >= 0 && d4 <= d3) return b;
  const double vc = d1 * d4 - d3 * d2;
  if (vc <= 0 && d1 >= 0 && d3 <= 0) return a + (d1 / (d1 - d3)) * ab;
  const Vec3 cp = p - c;
  const double d5 = ab.dot(cp), d6 = ac.dot(cp);
  if (d6 >= 0 && d5 <= d6) return c;
  const double vb = d5 * d2 - d1 * d6;
  if (vb <= 0 && d2 >= 0 && d6 <= 0) return a + (d2 / (d2 - d6)) * ac;
  const double va = d3 * d6 - d5 * d4;
  if (va <= 0 && (d4 - d3) >= 0 && (d5 - d6) >= 0) {
    return b + ((d4 - d3) / ((d4 - d3) + (d5 - d6))) * (c - b);
  }
  const double denom = va + vb + vc;
  if (!(std::abs(denom) > 0)) return a;  // a degenerate triangle: its first vertex will do
  return a + ab * (vb / denom) + ac * (vc / denom);
}

double ExactMeshDistance(const TriangleMesh& mesh, const Vec3& p) {
  double best = std::numeric_limits<double>::infinity();
  for (const Eigen::Vector3i& t : mesh.triangles) {
    const Vec3 q = ClosestPointOnTriangle(p, mesh.vertices_G_m[t[0]].cast<double>(),
                                          mesh.vertices_G_m[t[1]].cast<double>(),
                                          mesh.vertices_G_m[t[2]].cast<double>());
    best = std::min(best, (p - q).norm());
  }
  return best;
}

DistanceField::DistanceField(const TriangleMesh& mesh, const DistanceFieldOptions& options,
                             const std::string& source) {
  if (mesh.triangles.empty() || mesh.vertices_G_m.empty()) {
    throw InputError(source, "mesh", "holds no triangles");
  }
  if (!(options.resolution_m > 0) || !(options.padding_m >= 0) || options.max_nodes < 8) {
    throw InputError(source, "distance field", "needs resolution > 0, padding >= 0, 8+ nodes");
  }
  std::vector<Vec3> x(mesh.vertices_G_m.size());
  Vec3 lo = Vec3::Constant(std::numeric_limits<double>::infinity()), hi = -lo;
  for (size_t i = 0; i < x.size(); ++i) {
    x[i] = mesh.vertices_G_m[i].cast<double>();
    lo = lo.cwiseMin(x[i]);
    hi = hi.cwiseMax(x[i]);
  }
  h_ = options.resolution_m;
  const Vec3 extent = hi - lo + Vec3::Constant(2 * options.padding_m);
  auto nodes = [&](double h) {
    Eigen::Vector3i n;
    for (int a = 0; a < 3; ++a) n[a] = static_cast<int>(std::ceil(extent[a] / h)) + 1;
    return n;
  };
  n_ = nodes(h_);
  while (static_cast<std::int64_t>(n_.x()) * n_.y() * n_.z() > options.max_nodes) {
    h_ *= 1.1;
    n_ = nodes(h_);
  }
  inv_h_ = 1 / h_;
  origin_ = lo - Vec3::Constant(options.padding_m);
  const int nx = n_.x(), ny = n_.y(), nz = n_.z();
  const size_t total = static_cast<size_t>(nx) * ny * nz;
  auto index = [&](int i, int j, int k) { return (static_cast<size_t>(k) * ny + j) * nx + i; };
  auto node = [&](int i, int j, int k) -> Vec3 { return origin_ + h_ * Vec3(i, j, k); };
  auto distance = [&](const Vec3& p, int t) {
    const Eigen::Vector3i& tri = mesh.triangles[t];
    return (p - ClosestPointOnTriangle(p, x[tri[0]], x[tri[1]], x[tri[2]])).norm();
  };

  // 1. Exact distances within a cell of each triangle.
  std::vector<double> phi(total, std::numeric_limits<double>::infinity());
  std::vector<int> closest(total, -1);
  for (int t = 0; t < static_cast<int>(mesh.triangles.size()); ++t) {
    const Eigen::Vector3i& tri = mesh.triangles[t];
    const Vec3 tlo = x[tri[0]].cwiseMin(x[tri[1]]).cwiseMin(x[tri[2]]);
    const Vec3 thi = x[tri[0]].cwiseMax(x[tri[1]]).cwiseMax(x[tri[2]]);
    Eigen::Vector3i a, b;
    for (int d = 0; d < 3; ++d) {
      a[d] = std::clamp(static_cast<int>(std::floor((tlo[d] - origin_[d]) / h_)) - 1, 0, n_[d] - 1);
      b[d] = std::clamp(static_cast<int>(std::ceil((thi[d] - origin_[d]) / h_)) + 1, 0, n_[d] - 1);
    }
    for (int k = a.z(); k <= b.z(); ++k) {
      for (int j = a.y(); j <= b.y(); ++j) {
        for (int i = a.x(); i <= b.x(); ++i) {
          const double d = distance(node(i, j, k), t);
          const size_t at = index(i, j, k);
          if (d < phi[at]) {
            phi[at] = d;
            closest[at] = t;
          }
        }
      }
    }
  }

  // 2. Fast sweeping: each node tries its already-swept neighbours' triangles, in the eight
  // diagonal directions, twice.
  auto sweep = [&](int di, int dj, int dk) {
    const int i0 = di > 0 ? 1 : nx - 2, i1 = di > 0 ? nx : -1;
    const int j0 = dj > 0 ? 1 : ny - 2, j1 = dj > 0 ? ny : -1;
    const int k0 = dk > 0 ? 1 : nz - 2, k1 = dk > 0 ? nz : -1;
    for (int k = k0; k != k1; k += dk) {
      for (int j = j0; j != j1; j += dj) {
        for (int i = i0; i != i1; i += di) {
          const size_t at = index(i, j, k);
          const Vec3 p = node(i, j, k);
          const size_t neighbours[7] = {index(i - di, j, k),          index(i, j - dj, k),
                                        index(i, j, k - dk),          index(i - di, j - dj, k),
                                        index(i - di, j, k - dk),     index(i, j - dj, k - dk),
                                        index(i - di, j - dj, k - dk)};
          for (size_t nb : neighbours) {
            const int t = closest[nb];
            if (t < 0 || t == closest[at]) continue;
            const double d = distance(p, t);
            if (d < phi[at]) {
              phi[at] = d;
              closest[at] = t;
            }
          }
        }
      }
    }
  };
  if (nx > 1 && ny > 1 && nz > 1) {
    for (int pass = 0; pass < 1; ++pass) {
      for (int dk : {1, -1}) {
        for (int dj : {1, -1}) {
          for (int di : {1, -1}) sweep(di, dj, dk);
        }
      }
    }
  }

  // 3. Inside or out: along every grid line of each axis, the crossings with the mesh counted
  // into the first node past each; odd running count = inside. Two of three axes decide.
  std::vector<std::uint8_t> votes(total, 0);
  std::vector<std::uint16_t> crossings(total);
  for (int axis = 0; axis < 3; ++axis) {
    const int u = (axis + 1) % 3, v = (axis + 2) % 3;  // the line's fixed coordinates
    std::fill(crossings.begin(), crossings.end(), 0);
    auto line_index = [&](int along, int cu, int cv) {
      Eigen::Vector3i c;
      c[axis] = along, c[u] = cu, c[v] = cv;
      return index(c.x(), c.y(), c.z());
    };
    for (const Eigen::Vector3i& tri : mesh.triangles) {
      // The triangle in grid units.
      Vec3 g[3];
      for (int m = 0; m < 3; ++m) g[m] = (x[tri[m]] - origin_) / h_;
      const int ua =
          std::max(0, static_cast<int>(std::ceil(std::min({g[0][u], g[1][u], g[2][u]}))));
      const int ub =
          std::min(n_[u] - 1, static_cast<int>(std::floor(std::max({g[0][u], g[1][u], g[2][u]}))));
      const int va =
          std::max(0, static_cast<int>(std::ceil(std::min({g[0][v], g[1][v], g[2][v]}))));
      const int vb =
          std::min(n_[v] - 1, static_cast<int>(std::floor(std::max({g[0][v], g[1][v], g[2][v]}))));
      for (int cv = va; cv <= vb; ++cv) {
        for (int cu = ua; cu <= ub; ++cu) {
          double a = 0, b = 0, c = 0;
          if (!PointInTriangle2d(cu, cv, g[0][u], g[0][v], g[1][u], g[1][v], g[2][u], g[2][v], &a,
                                 &b, &c)) {
            continue;
          }
          const double at = a * g[0][axis] + b * g[1][axis] + c * g[2][axis];
          const int first = static_cast<int>(std::ceil(at));
          if (first < 0) {
            ++crossings[line_index(0, cu, cv)];
          } else if (first < n_[axis]) {
            ++crossings[line_index(first, cu, cv)];
          }
        }
      }
    }
    for (int cv = 0; cv < n_[v]; ++cv) {
      for (int cu = 0; cu < n_[u]; ++cu) {
        unsigned count = 0;
        for (int along = 0; along < n_[axis]; ++along) {
          const size_t at = line_index(along, cu, cv);
          count += crossings[at];
          if (count % 2 == 1) ++votes[at];
        }
      }
    }
  }
  // 4. Into bricks, quantised.
  const Eigen::Vector3i cells = n_ - Eigen::Vector3i::Ones();
  for (int a = 0; a < 3; ++a) bricks_[a] = std::max(1, (cells[a] + kBrick - 1) / kBrick);
  values_.assign(static_cast<size_t>(bricks_.x()) * bricks_.y() * bricks_.z() * kBrickValues, 0);
  const double saturation = 32767 * kUnit_m;
  for (int bz = 0; bz < bricks_.z(); ++bz) {
    for (int by = 0; by < bricks_.y(); ++by) {
      for (int bx = 0; bx < bricks_.x(); ++bx) {
        std::int16_t* brick =
            &values_[((static_cast<size_t>(bz) * bricks_.y() + by) * bricks_.x() + bx) *
                     kBrickValues];
        for (int k = 0; k < kBrickNodes; ++k) {
          for (int j = 0; j < kBrickNodes; ++j) {
            for (int i = 0; i < kBrickNodes; ++i) {
              const int gi = std::min(bx * kBrick + i, nx - 1);
              const int gj = std::min(by * kBrick + j, ny - 1);
              const int gk = std::min(bz * kBrick + k, nz - 1);
              const size_t at = index(gi, gj, gk);
              const double d = std::isfinite(phi[at]) ? phi[at] : saturation;
              const double signed_d = std::clamp(votes[at] >= 2 ? -d : d, -saturation, saturation);
              brick[(k * kBrickNodes + j) * kBrickNodes + i] =
                  static_cast<std::int16_t>(std::lround(signed_d / kUnit_m));
            }
          }
        }
      }
    }
  }
}

inline const std::int16_t* DistanceField::Cell(const Eigen::Vector3d& u, Eigen::Vector3d* c,
                                               double f[3]) const {
  int b[3], l[3];  // the cell's brick and its place in it
  for (int a = 0; a < 3; ++a) {
    (*c)[a] = std::clamp(u[a], 0.0, static_cast<double>(n_[a] - 1));
    const int cell = std::min(static_cast<int>((*c)[a]), std::max(0, n_[a] - 2));
    f[a] = (*c)[a] - cell;
    b[a] = std::min(cell / kBrick, bricks_[a] - 1);
    l[a] = cell - b[a] * kBrick;
  }
  return &values_[((static_cast<size_t>(b[2]) * bricks_.y() + b[1]) * bricks_.x() + b[0]) *
                      kBrickValues +
                  (l[2] * kBrickNodes + l[1]) * kBrickNodes + l[0]];
}

void DistanceField::Prefetch(const Eigen::Vector3d& p_G) const {
  if (values_.empty()) return;
  Eigen::Vector3d c;
  double f[3];
  const std::int16_t* v = Cell((p_G - origin_) * inv_h_, &c, f);
  // The eight corners span 62 bytes from v: one or two cache lines.
  __builtin_prefetch(v);
  __builtin_prefetch(v + kBrickNodes * kBrickNodes + kBrickNodes + 1);
}

double DistanceField::Sample(const Eigen::Vector3d& p_G, Eigen::Vector3d* n_G) const {
  const Eigen::Vector3d u = (p_G - origin_) * inv_h_;
  Eigen::Vector3d c;  // u clamped into the grid
  double f[3];
  const std::int16_t* v = Cell(u, &c, f);
  constexpr int dy = kBrickNodes, dz = kBrickNodes * kBrickNodes;
  const double v000 = v[0], v100 = v[1], v010 = v[dy], v110 = v[dy + 1];
  const double v001 = v[dz], v101 = v[dz + 1], v011 = v[dz + dy], v111 = v[dz + dy + 1];
  const double fx = f[0], fy = f[1], fz = f[2];
  const double x00 = v000 + fx * (v100 - v000), x10 = v010 + fx * (v110 - v010);
  const double x01 = v001 + fx * (v101 - v001), x11 = v011 + fx * (v111 - v011);
  const double y0 = x00 + fy * (x10 - x00), y1 = x01 + fy * (x11 - x01);
  double d = kUnit_m * (y0 + fz * (y1 - y0));
  Eigen::Vector3d g;
  g.x() = (1 - fz) * ((1 - fy) * (v100 - v000) + fy * (v110 - v010)) +
          fz * ((1 - fy) * (v101 - v001) + fy * (v111 - v011));
  g.y() = (1 - fz) * (x10 - x00) + fz * (x11 - x01);
  g.z() = y1 - y0;
  const Eigen::Vector3d outside = (u - c) * h_;
  const double beyond = outside.norm();
  if (beyond > 0) {  // off the grid: the distance to it added, and its direction
    d += beyond;
    g = outside;
  }
  const double norm = g.norm();
  *n_G = norm > 0 ? Eigen::Vector3d(g / norm) : Eigen::Vector3d::UnitX();
  return d;
}

}  // namespace cylpose::robots
