#include "estimator/model_fit.h"

#include <algorithm>
#include <cmath>
#include <limits>

#include <unsupported/Eigen/LevenbergMarquardt>

#include "core/error.h"
#include "core/units.h"
#include "estimator/internal/fast_stages.h"
#include "estimator/internal/pcl_stages.h"
#include "robots/kinematic_model.h"

namespace cylpose::estimator {
namespace {

constexpr int kJoints = 6;
constexpr int kUnpainted = 3;  // paint classes: 0 blue, 1 red, 2 green (Paint), 3 none

double WrapRad(double x) { return std::remainder(x, 2 * kPi); }

int PaintClass(Paint paint) { return paint == Paint::kNone ? kUnpainted : static_cast<int>(paint); }

// A visual's shape in its geometry frame G, as a signed distance function.
struct Shape {
  robots::ShapeType type{robots::ShapeType::kBox};
  Eigen::Vector3d half{Eigen::Vector3d::Zero()};  // box: half edges; cylinder: (r, r, L / 2)
  double radius_m{0};
};

// Signed distance from p_G to the shape's surface (negative inside) and its gradient n_G (unit).
double SignedDistance(const Shape& s, const Eigen::Vector3d& p, Eigen::Vector3d* n) {
  switch (s.type) {
    case robots::ShapeType::kCylinder: {
      const double rho = std::sqrt(p.x() * p.x() + p.y() * p.y());
      const Eigen::Vector3d radial =
          rho > 1e-12 ? Eigen::Vector3d(p.x() / rho, p.y() / rho, 0) : Eigen::Vector3d::UnitX();
      const Eigen::Vector3d axial(0, 0, p.z() >= 0 ? 1.0 : -1.0);
      const double dr = rho - s.radius_m, dz = std::abs(p.z()) - s.half.z();
      if (dr > 0 && dz > 0) {  // beyond the rim: distance to the circle
        const double d = std::sqrt(dr * dr + dz * dz);
        *n = (dr * radial + dz * axial) / d;
        return d;
      }
      if (dr > dz) {
        *n = radial;
        return dr;
      }
      *n = axial;
      return dz;
    }
    case robots::ShapeType::kBox: {
      const Eigen::Vector3d q = p.cwiseAbs() - s.half;
      const Eigen::Vector3d sign(p.x() >= 0 ? 1 : -1, p.y() >= 0 ? 1 : -1, p.z() >= 0 ? 1 : -1);
      const Eigen::Vector3d outside = q.cwiseMax(0.0);
      const double d = outside.norm();
      if (d > 0) {
        *n = sign.cwiseProduct(outside) / d;
        return d;
      }
      int axis = 0;
      q.maxCoeff(&axis);
      *n = Eigen::Vector3d::Zero();
      (*n)[axis] = sign[axis];
      return q[axis];
    }
    case robots::ShapeType::kSphere: {
      const double r = p.norm();
      *n = r > 1e-12 ? Eigen::Vector3d(p / r) : Eigen::Vector3d::UnitX();
      return r - s.radius_m;
    }
    case robots::ShapeType::kMesh:
      break;
  }
  *n = Eigen::Vector3d::Zero();
  return std::numeric_limits<double>::infinity();
}

// Huber's cost as a square-rooted residual: f = d inside k, sign(d) sqrt(2 k |d| - k^2)
// beyond, so that f^2 / 2 is Huber's rho(d); df / dd = 1, then k / |f|.
inline double RobustResidual(double d, double k, double* slope) {
  const double a = std::abs(d);
  if (a <= k) {
    *slope = 1;
    return d;
  }
  const double f = std::sqrt(2 * k * a - k * k);
  *slope = k / f;
  return d >= 0 ? f : -f;
}

// Eigen's Levenberg-Marquardt factors the Jacobian into a new QR object every iteration; with
// thousands of residuals that is a few hundred kilobytes allocated and freed each time, and
// glibc returns such blocks to the system and faults them in again (40 % of the fit's time,
// measured). This solver type, which the functor names, keeps one factorisation per thread.
class ReusedQr {
 public:
  using Qr = Eigen::ColPivHouseholderQR<Eigen::MatrixXd>;
  using StorageIndex = Qr::StorageIndex;
  using MatrixType = Qr::MatrixType;
  using Scalar = Qr::Scalar;
  explicit ReusedQr(const Eigen::MatrixXd& m) : qr_(Storage()) { qr_.compute(m); }
  Eigen::ComputationInfo info() const { return qr_.info(); }
  const Qr::MatrixType& matrixR() const { return qr_.matrixR(); }
  const Qr::PermutationType& colsPermutation() const { return qr_.colsPermutation(); }
  Qr::HouseholderSequenceType matrixQ() const { return qr_.matrixQ(); }
  Eigen::Index rank() const { return qr_.rank(); }

 private:
  static Qr& Storage() {
    thread_local Qr qr;
    return qr;
  }
  Qr& qr_;
};

struct FitPoint {
  Eigen::Vector3d p_B;
  Eigen::Vector3d eye_B;  // the camera that saw it
  int paint{kUnpainted};
};

struct Residuals {
  std::vector<double> d;      // signed distances, m
  std::vector<double> sigma;  // their standard deviations by the noise model, m (1 without one)
  std::vector<double> J;      // their derivatives, row-major points x joints, m / rad
};

// A frame's buffers, kept per thread across frames: allocating and freeing them (megabytes per
// frame) cost the page faults of memory glibc hands back to the system and takes again, which
// on this machine was as much time as the fit.
struct Workspace {
  std::array<std::vector<FitPoint>, 4> by_paint;
  std::vector<Eigen::Vector3d> p_B, eye_B;
  std::vector<FitPoint> unpainted, near;
  std::vector<FitPoint> points;
  std::vector<int> visual;
  std::array<int, 4> paired{};  // by the last Pair(), per paint
  std::vector<double> scratch;
  Residuals r;
};

Workspace& ThreadWorkspace() {
  thread_local Workspace w;
  return w;
}

}  // namespace

struct ModelFit::Impl {
  const robots::KinematicModel& model;
  ModelFitOptions options;
  struct FitVisual {
    Shape shape;
    int link{0};
    int paint{kUnpainted};
    bool moved{false};                     // by some joint
    std::array<bool, kJoints> moved_by{};  // by each joint
  };
  std::vector<FitVisual> visuals;            // indexed like the model's visuals
  std::array<std::vector<int>, 4> by_paint;  // moved visuals of each paint class
  std::vector<int> static_visuals;
  std::vector<int> wrist_visuals;  // moved by joint 4
  Eigen::VectorXd lower, upper;

  Impl(const robots::KinematicModel& m, ModelFitOptions o) : model(m), options(std::move(o)) {
    options.Validate("model_fit options");
    if (model.num_joints() != kJoints) {
      throw InputError(model.source(), "joints",
                       "model_fit needs six movable joints, the model has " +
                           std::to_string(model.num_joints()));
    }
    lower = model.lower_limits_rad();
    upper = model.upper_limits_rad();
    for (size_t v = 0; v < model.visuals().size(); ++v) {
      const robots::ModelVisual& mv = model.visuals()[v];
      FitVisual f;
      f.link = mv.link;
      f.shape.type = mv.visual.type;
      f.shape.radius_m = mv.visual.radius_m;
      if (mv.visual.type == robots::ShapeType::kBox) f.shape.half = mv.visual.box_size_m / 2;
      if (mv.visual.type == robots::ShapeType::kCylinder) {
        f.shape.half =
            Eigen::Vector3d(mv.visual.radius_m, mv.visual.radius_m, mv.visual.length_m / 2);
      }
      const Eigen::Vector3d rgb = 255.0 * mv.visual.rgba.head<3>().cwiseMax(0.0).cwiseMin(1.0);
      f.paint = PaintClass(ClassifyColour(static_cast<std::uint8_t>(std::lround(rgb.x())),
                                          static_cast<std::uint8_t>(std::lround(rgb.y())),
                                          static_cast<std::uint8_t>(std::lround(rgb.z())),
                                          options.start.colour));
      for (int j = 0; j < kJoints; ++j) {
        f.moved_by[j] = model.MovedBy(f.link, j);
        f.moved = f.moved || f.moved_by[j];
      }
      visuals.push_back(f);
      if (mv.visual.type == robots::ShapeType::kMesh) continue;  // no distance function
      if (f.moved) {
        by_paint[f.paint].push_back(static_cast<int>(v));
      } else {
        static_visuals.push_back(static_cast<int>(v));
      }
      if (f.moved_by[3]) wrist_visuals.push_back(static_cast<int>(v));
    }
  }

  Eigen::VectorXd Clamp(Eigen::VectorXd q) const { return q.cwiseMax(lower).cwiseMin(upper); }

  // Each visual's X_GB (B to geometry) at link poses X_BL.
  std::vector<Eigen::Isometry3d> GeometryFromBase(
      const std::vector<Eigen::Isometry3d>& X_BL) const {
    std::vector<Eigen::Isometry3d> X_GB(visuals.size());
    for (size_t v = 0; v < visuals.size(); ++v) {
      X_GB[v] = (X_BL[visuals[v].link] * model.visuals()[v].visual.X_LG).inverse();
    }
    return X_GB;
  }

  double Distance(int v, const std::vector<Eigen::Isometry3d>& X_GB, const Eigen::Vector3d& p_B,
                  Eigen::Vector3d* n_G) const {
    return SignedDistance(visuals[v].shape, X_GB[v] * p_B, n_G);
  }

  // The nearest visual among `candidates` and |distance| to it; -1 if none.
  int Nearest(const std::vector<int>& candidates, const std::vector<Eigen::Isometry3d>& X_GB,
              const Eigen::Vector3d& p_B, double* abs_distance) const {
    int best = -1;
    *abs_distance = std::numeric_limits<double>::infinity();
    Eigen::Vector3d n;
    for (int v : candidates) {
      const double d = std::abs(Distance(v, X_GB, p_B, &n));
      if (d < *abs_distance) {
        *abs_distance = d;
        best = v;
      }
    }
    return best;
  }

  // The depth noise's standard deviation along the surface normal n_B of a point seen from
  // eye_B: the axial part projected on the normal plus the lateral part.
  double NormalSigma(const Eigen::Vector3d& p_B, const Eigen::Vector3d& eye_B,
                     const Eigen::Vector3d& n_B) const {
    const Eigen::Vector3d ray = p_B - eye_B;
    const double range = ray.norm();
    const double c = std::min(1.0, std::abs(n_B.dot(ray)) / std::max(range, 1e-9));
    const auto& a = options.axial_sigma_mm;
    const double axial = 1e-3 * std::max(0.1, a[0] + range * (a[1] + range * a[2]));
    const double lateral = options.lateral_sigma_rad * range;
    return std::sqrt(axial * axial * c * c + lateral * lateral * (1 - c * c));
  }

  // Each paired point's noise sigma along its surface's normal at q into r->sigma. Computed
  // once per gate: the weights stay fixed while Levenberg-Marquardt iterates.
  void Sigmas(const Workspace& w, const Eigen::VectorXd& q, Residuals* r) const {
    const std::vector<Eigen::Isometry3d> X_GB = GeometryFromBase(model.LinkPoses(q));
    r->sigma.resize(w.p_B.size());
    Eigen::Vector3d n_G;
    for (size_t i = 0; i < w.p_B.size(); ++i) {
      const int v = w.visual[i];
      Distance(v, X_GB, w.p_B[i], &n_G);
      r->sigma[i] = NormalSigma(w.p_B[i], w.eye_B[i], X_GB[v].linear().transpose() * n_G);
    }
  }

  // The signed distance of each point to its visual at q and, with `jacobian`, the derivatives
  // (row-major, points x joints) into r.
  void Distances(const std::vector<Eigen::Vector3d>& p_B, const std::vector<int>& visual,
                 const Eigen::VectorXd& q, bool jacobian, Residuals* r) const {
    const std::vector<Eigen::Isometry3d> X_BL = model.LinkPoses(q);
    const std::vector<Eigen::Isometry3d> X_GB = GeometryFromBase(X_BL);
    std::array<Eigen::Vector3d, kJoints> axis, moment;  // the joint axes' Pluecker coordinates
    if (jacobian) {
      std::vector<Eigen::Vector3d> a, o;
      model.JointAxes(X_BL, &a, &o);
      for (int j = 0; j < kJoints; ++j) {
        axis[j] = a[j];
        moment[j] = o[j].cross(a[j]);
      }
      r->J.assign(kJoints * p_B.size(), 0.0);
    }
    r->d.resize(p_B.size());
    Eigen::Vector3d n_G;
    for (size_t i = 0; i < p_B.size(); ++i) {
      const int v = visual[i];
      r->d[i] = Distance(v, X_GB, p_B[i], &n_G);
      if (!jacobian) continue;
      const Eigen::Vector3d n_B = X_GB[v].linear().transpose() * n_G;
      // -n . (w x (p - o)) = -w . (p x n) - n . (o x w): one cross product per point.
      const Eigen::Vector3d m = p_B[i].cross(n_B);
      double* row = &r->J[kJoints * i];
      for (int j = 0; j < kJoints; ++j) {
        if (visuals[v].moved_by[j]) row[j] = -axis[j].dot(m) - n_B.dot(moment[j]);
      }
    }
  }

  // Every return in the crop box, in B, with its paint; unpainted points on static visuals
  // dropped; each paint thinned to max_points_per_paint.
  void Collect(const Observation& observation, Workspace* w) const {
    const EstimatorOptions& o = options.start;
    const Eigen::Vector3f lo = o.crop_min_m.cast<float>(), hi = o.crop_max_m.cast<float>();
    std::array<std::vector<FitPoint>, 4>& by = w->by_paint;
    for (auto& b : by) b.clear();
    std::vector<FitPoint>& unpainted = w->unpainted;
    unpainted.clear();
    const std::vector<Eigen::Isometry3d> X_GB = GeometryFromBase(
        model.LinkPoses(Eigen::VectorXd::Zero(kJoints)));  // static visuals: any posture
    // Memory stays bounded on a hostile cloud (millions of points in the box): past 2 x 64
    // times a paint's quota, every other point kept is dropped and only every (doubled)
    // stride-th one taken, which still samples the cloud evenly. A Kinect frame never gets there.
    std::array<size_t, 4> stride{1, 1, 1, 1}, seen{};
    auto keep = [&](std::vector<FitPoint>* v, int paint, const FitPoint& p) {
      if (seen[paint]++ % stride[paint] != 0) return;
      v->push_back(p);
      const size_t bound =
          64 * static_cast<size_t>(paint == kUnpainted ? 4 * options.max_unpainted_points
                                                       : options.max_points_per_paint);
      if (v->size() < 2 * bound) return;
      size_t k = 0;
      for (size_t i = 0; i < v->size(); i += 2) (*v)[k++] = (*v)[i];
      v->resize(k);
      stride[paint] *= 2;
    };
    for (const View& view : observation.views) {
      if (!view.cloud) continue;
      const Eigen::Matrix3f R = view.X_BC.linear().cast<float>();
      const Eigen::Vector3f t = view.X_BC.translation().cast<float>();
      const Eigen::Vector3d eye = view.X_BC.translation();
      for (const pcl::PointXYZRGB& p : view.cloud->points) {
        if (!IsReturn(p)) continue;
        const Eigen::Vector3f p_B = R * p.getVector3fMap() + t;
        if (!InBox(p_B, lo, hi)) continue;
        const int paint = PaintClass(ClassifyColour(p.r, p.g, p.b, o.colour));
        keep(paint == kUnpainted ? &unpainted : &by[paint], paint,
             {p_B.cast<double>(), eye, paint});
      }
    }
    // Most unpainted points are the pedestal's: thin them to a few times the quota before the
    // distance test that drops them, then to the quota.
    const size_t pre = ThinningStride(unpainted.size(), 4 * options.max_unpainted_points);
    for (size_t i = 0; i < unpainted.size(); i += pre) {
      double d = 0;
      if (Nearest(static_visuals, X_GB, unpainted[i].p_B, &d) >= 0 && d < options.static_margin_m) {
        continue;
      }
      by[kUnpainted].push_back(unpainted[i]);
    }
    std::vector<FitPoint>& out = w->points;
    out.clear();
    for (int paint = 0; paint < 4; ++paint) {
      const std::vector<FitPoint>& points = by[paint];
      const size_t stride =
          ThinningStride(points.size(), paint == kUnpainted ? options.max_unpainted_points
                                                            : options.max_points_per_paint);
      for (size_t i = 0; i < points.size(); i += stride) out.push_back(points[i]);
    }
  }

  // The paired points at q: each point with the nearest moved visual of its paint, unless a
  // static one is nearer or it is beyond the gate.
  // Every stride-th point only, for the early, coarse gates.
  void Pair(const std::vector<FitPoint>& points, const Eigen::VectorXd& q, double gate_m,
            size_t stride, Workspace* w) const {
    const std::vector<Eigen::Isometry3d> X_GB = GeometryFromBase(model.LinkPoses(q));
    w->p_B.clear();
    w->eye_B.clear();
    w->visual.clear();
    w->paired.fill(0);
    for (size_t i = 0; i < points.size(); i += stride) {
      const FitPoint& p = points[i];
      double d = 0, d_static = std::numeric_limits<double>::infinity();
      const int v = Nearest(by_paint[p.paint], X_GB, p.p_B, &d);
      if (v < 0 || d > gate_m) continue;
      if (p.paint == kUnpainted && Nearest(static_visuals, X_GB, p.p_B, &d_static) >= 0 &&
          d_static < d) {
        continue;
      }
      w->p_B.push_back(p.p_B);
      w->eye_B.push_back(p.eye_B);
      w->visual.push_back(v);
      ++w->paired[p.paint];
    }
  }

  // The unpainted points around the wrist: joint 5's origin does not move with q4 or q5, and the
  // wrist's housings lie within 0.25 m of it.
  void NearWrist(const std::vector<FitPoint>& points, const Eigen::VectorXd& q,
                 std::vector<FitPoint>* near) const {
    std::vector<Eigen::Vector3d> axis, origin;
    model.JointAxes(model.LinkPoses(q), &axis, &origin);
    near->clear();
    for (const FitPoint& p : points) {
      if (p.paint == kUnpainted && (p.p_B - origin[4]).norm() < 0.25) near->push_back(p);
    }
  }

  // How well the wrist at q explains the points near it: each point's squared distance to the
  // nearest wrist surface in noise sigmas, at most 3 sigma.
  double WristCost(const std::vector<FitPoint>& near, const Eigen::VectorXd& q) const {
    const std::vector<Eigen::Isometry3d> X_GB = GeometryFromBase(model.LinkPoses(q));
    double cost = 0;
    Eigen::Vector3d n_G;
    for (const FitPoint& p : near) {
      double d = 0;
      const int v = Nearest(wrist_visuals, X_GB, p.p_B, &d);
      Distance(v, X_GB, p.p_B, &n_G);
      const double e = d / NormalSigma(p.p_B, p.eye_B, X_GB[v].linear().transpose() * n_G);
      cost += std::min(e * e, 9.0);
    }
    return cost;
  }

  // Starts for q4 and q5 from a grid over both: the cells that explain the points near the wrist
  // best among their eight neighbours (the turn wraps), best first, at most `count`. Just q
  // without enough points there.
  std::vector<Eigen::VectorXd> SearchWrist(const std::vector<FitPoint>& near,
                                           const Eigen::VectorXd& q, int count) const {
    if (static_cast<int>(near.size()) < options.min_informative_points) return {q};
    const double cap = options.gates_m.front();
    const int n4 = options.wrist_steps, n5 = std::max(1, options.wrist_steps / 2);
    std::vector<double> cost(n4 * n5, 0.0);
    // The grid needs only the coarse shape of the cost: 64 of the points give it.
    const size_t stride = ThinningStride(near.size(), 64);
    auto cell = [&](int a, int b) {
      Eigen::VectorXd c = q;
      c[3] = -kPi + 2 * kPi * a / n4;
      c[4] = -kPi + 2 * kPi * b / n5;
      return Clamp(c);
    };
    for (int a = 0; a < n4; ++a) {
      for (int b = 0; b < n5; ++b) {
        const std::vector<Eigen::Isometry3d> X_GB = GeometryFromBase(model.LinkPoses(cell(a, b)));
        double sum = 0;
        for (size_t i = 0; i < near.size(); i += stride) {
          double d = 0;
          Nearest(wrist_visuals, X_GB, near[i].p_B, &d);
          sum += std::min(d, cap) * std::min(d, cap);
        }
        cost[a * n5 + b] = sum;
      }
    }
    std::vector<std::pair<double, int>> minima;
    for (int a = 0; a < n4; ++a) {
      for (int b = 0; b < n5; ++b) {
        bool lowest = true;
        for (int da = -1; da <= 1 && lowest; ++da) {
          for (int db = -1; db <= 1 && lowest; ++db) {
            if (da == 0 && db == 0) continue;
            const int k = ((a + da + n4) % n4) * n5 + (b + db + n5) % n5;
            lowest = cost[a * n5 + b] < cost[k] || (cost[a * n5 + b] == cost[k] && a * n5 + b < k);
          }
        }
        if (lowest) minima.push_back({cost[a * n5 + b], a * n5 + b});
      }
    }
    std::sort(minima.begin(), minima.end());
    std::vector<Eigen::VectorXd> starts;
    for (size_t m = 0; m < minima.size() && static_cast<int>(starts.size()) < count; ++m) {
      starts.push_back(cell(minima[m].second / n5, minima[m].second % n5));
    }
    return starts;
  }

  // Levenberg-Marquardt over the joints in `free`, the others held.
  struct Problem : Eigen::DenseFunctor<double> {
    using QRSolver = ReusedQr;
    const Impl& impl;
    const Workspace& w;
    Eigen::VectorXd q;
    std::vector<int> free;
    Residuals& r;

    Problem(const Impl& i, Workspace* workspace, Eigen::VectorXd q0, std::vector<int> f)
        : DenseFunctor<double>(static_cast<int>(f.size()), static_cast<int>(workspace->p_B.size())),
          impl(i),
          w(*workspace),
          q(std::move(q0)),
          free(std::move(f)),
          r(workspace->r) {}

    Eigen::VectorXd Full(const Eigen::VectorXd& x) const {
      Eigen::VectorXd full = q;
      for (size_t k = 0; k < free.size(); ++k) full[free[k]] = x[k];
      return full;
    }
    int operator()(const Eigen::VectorXd& x, Eigen::VectorXd& f) {
      impl.Distances(w.p_B, w.visual, Full(x), false, &r);
      double slope = 0;
      for (size_t i = 0; i < r.d.size(); ++i) {
        f[static_cast<Eigen::Index>(i)] =
            RobustResidual(r.d[i] / r.sigma[i], impl.options.huber_sigmas, &slope);
      }
      return 0;
    }
    int df(const Eigen::VectorXd& x, Eigen::MatrixXd& fjac) {
      impl.Distances(w.p_B, w.visual, Full(x), true, &r);
      double slope = 0;
      for (size_t i = 0; i < r.d.size(); ++i) {
        RobustResidual(r.d[i] / r.sigma[i], impl.options.huber_sigmas, &slope);
        for (size_t k = 0; k < free.size(); ++k) {
          fjac(static_cast<Eigen::Index>(i), static_cast<Eigen::Index>(k)) =
              slope * r.J[kJoints * i + free[k]] / r.sigma[i];
        }
      }
      return 0;
    }
  };

  // Per joint, the paired points that move with it by at least informative_m_per_rad.
  std::array<int, kJoints> Informative(const Residuals& r) const {
    std::array<int, kJoints> count{};
    for (size_t i = 0; i < r.d.size(); ++i) {
      for (int j = 0; j < kJoints; ++j) {
        if (std::abs(r.J[kJoints * i + j]) >= options.informative_m_per_rad) ++count[j];
      }
    }
    return count;
  }

  // q4 and q5 to start the whole fit from: each of the wrist search's starts fitted (q4 and q5
  // only, on the points near the wrist), the one that explains those points best. Sets
  // *ambiguous when another explains them within wrist_ambiguity_ratio of its cost with q4 or
  // q5 more than wrist_ambiguity_deg away: a few dark points on the wrist's cylinders often fit
  // two postures alike, which the covariance cannot see.
  Eigen::VectorXd ChooseWrist(const std::vector<Eigen::VectorXd>& starts, Workspace* w,
                              bool* ambiguous) const {
    *ambiguous = false;
    if (starts.size() < 2) return starts.front();
    const std::vector<FitPoint>& near = w->near;  // Fit writes only the pairing buffers
    std::array<bool, kJoints> wrist{};
    wrist[3] = wrist[4] = true;
    std::vector<std::pair<double, Eigen::VectorXd>> fits;
    for (const Eigen::VectorXd& start : starts) {
      Eigen::VectorXd q = start;
      Fit(near, start, w, &wrist, &q);
      fits.push_back({WristCost(near, q), q});
    }
    std::sort(fits.begin(), fits.end(),
              [](const auto& a, const auto& b) { return a.first < b.first; });
    const Eigen::VectorXd& best = fits.front().second;
    for (size_t k = 1; k < fits.size(); ++k) {
      const Eigen::VectorXd& alt = fits[k].second;
      const double apart =
          std::max(std::abs(WrapRad(alt[3] - best[3])), std::abs(WrapRad(alt[4] - best[4])));
      if (fits[k].first <= options.wrist_ambiguity_ratio * fits.front().first &&
          RadToDeg(apart) > options.wrist_ambiguity_deg) {
        *ambiguous = true;
      }
    }
    return best;
  }

  // The gates' fits from q over `points`, of the joints `allowed` (all when null); the fitted
  // vector into q_out when given.
  JointEstimate Fit(const std::vector<FitPoint>& points, Eigen::VectorXd q, Workspace* w,
                    const std::array<bool, kJoints>* allowed = nullptr,
                    Eigen::VectorXd* q_out = nullptr, bool* rejected = nullptr) const {
    if (rejected) *rejected = false;
    JointEstimate out;
    out.num_joints = kJoints;
    q = Clamp(q);
    const std::vector<Eigen::Vector3d>& p_B = w->p_B;
    Residuals& r = w->r;
    std::vector<int> free;
    const int num_gates = static_cast<int>(options.gates_m.size());
    bool paired_all = false;
    for (int g = 0; g < num_gates; ++g) {
      // The early gates correct the start's errors, which a quarter of the points determine as
      // well as all of them; the last one uses every point.
      const double gate = options.gates_m[g];
      const size_t stride = size_t{1} << std::min(2, num_gates - 1 - g);
      Pair(points, q, gate, stride, w);
      paired_all = stride == 1;
      Sigmas(*w, q, &r);
      Distances(p_B, w->visual, q, true, &r);
      const std::array<int, kJoints> informative = Informative(r);
      free.clear();
      for (int j = 0; j < kJoints; ++j) {
        if (informative[j] >= options.min_informative_points && (!allowed || (*allowed)[j])) {
          free.push_back(j);
        }
      }
      if (free.empty() || p_B.size() < free.size()) break;
      Problem problem(*this, w, q, free);
      Eigen::VectorXd x(free.size());
      for (size_t k = 0; k < free.size(); ++k) x[k] = q[free[k]];
      Eigen::LevenbergMarquardt<Problem> lm(problem);
      lm.setMaxfev(options.max_evaluations);
      // Relative steps and cost reductions below 1e-5 are far inside the noise: 1e-5 of a
      // joint vector of about a radian is 6e-4 degrees.
      lm.setXtol(1e-5);
      lm.setFtol(1e-5);
      lm.minimize(x);
      q = Clamp(problem.Full(x));
    }

    // The covariance at the last gate's pairing (every point; made again if the gates stopped
    // early): s^2 (J^T J)^-1 over the free joints, J and the residuals robustified as the fit
    // saw them.
    if (!paired_all) Pair(points, q, options.gates_m.back(), 1, w);
    Sigmas(*w, q, &r);
    Distances(p_B, w->visual, q, true, &r);
    const std::array<int, kJoints> informative = Informative(r);
    free.clear();
    for (int j = 0; j < kJoints; ++j) {
      if (informative[j] >= options.min_informative_points) free.push_back(j);
    }
    if (q_out) *q_out = q;
    const int n = static_cast<int>(p_B.size()), m = static_cast<int>(free.size());
    std::array<double, kJoints> sigma_rad;
    sigma_rad.fill(std::numeric_limits<double>::infinity());
    if (m > 0 && n > m) {
      Eigen::MatrixXd H = Eigen::MatrixXd::Zero(m, m);
      Eigen::VectorXd row(m);
      double sum_sq = 0, slope = 0;
      for (int i = 0; i < n; ++i) {
        const double f = RobustResidual(r.d[i] / r.sigma[i], options.huber_sigmas, &slope);
        sum_sq += f * f;
        for (int k = 0; k < m; ++k) row[k] = slope * r.J[kJoints * i + free[k]] / r.sigma[i];
        H.selfadjointView<Eigen::Lower>().rankUpdate(row);
      }
      H = H.selfadjointView<Eigen::Lower>();
      const Eigen::LDLT<Eigen::MatrixXd> ldlt(H);
      if (ldlt.info() == Eigen::Success && ldlt.isPositive()) {
        const Eigen::MatrixXd cov =
            (sum_sq / (n - m)) * ldlt.solve(Eigen::MatrixXd::Identity(m, m));
        for (int k = 0; k < m; ++k) {
          if (cov(k, k) > 0 && std::isfinite(cov(k, k))) sigma_rad[free[k]] = std::sqrt(cov(k, k));
        }
      }
    }
    // A fit that leaves many of a paint's points off its link has found the wrong posture (a
    // start too far off, which the covariance cannot tell): nothing is measured.
    std::array<int, 4> collected{};
    for (const FitPoint& p : points) ++collected[p.paint];
    for (int paint = 0; paint < kUnpainted; ++paint) {
      if (collected[paint] < options.min_informative_points ||
          w->paired[paint] >= options.min_paired_fraction * collected[paint]) {
        continue;
      }
      const char* names[3] = {"blue", "red", "green"};
      char text[160];
      std::snprintf(text, sizeof text,
                    "the fit pairs %d of %d %s points with their link (at least %.0f %% needed)",
                    w->paired[paint], collected[paint], names[paint],
                    100 * options.min_paired_fraction);
      out.note = text;
      if (rejected) *rejected = true;
      return out;
    }
    // The distances, in noise sigmas, spread as the noise model says when the model explains
    // the cloud; much wider, the views disagree (a calibration error) or the model is not the
    // robot, and positions through the chain would turn that into angle errors of degrees.
    if (n > 0) {
      std::vector<double>& e = w->scratch;
      e.resize(n);
      for (int i = 0; i < n; ++i) e[i] = std::abs(r.d[i] / r.sigma[i]);
      std::nth_element(e.begin(), e.begin() + n / 2, e.end());
      const double spread = 1.4826 * e[n / 2];
      if (spread > options.max_spread_sigmas) {
        char text[160];
        std::snprintf(text, sizeof text,
                      "the points lie %.2f noise sigmas from the model (robust spread; at most "
                      "%.2f): the views disagree with each other or with the model",
                      spread, options.max_spread_sigmas);
        out.note = text;
        if (rejected) *rejected = true;
        return out;
      }
    }
    for (int j = 0; j < kJoints; ++j) {
      const double sigma_deg = RadToDeg(sigma_rad[j]);
      if (informative[j] >= options.min_informative_points && sigma_deg <= options.max_sigma_deg) {
        out.q_deg[j] = RadToDeg(q[j]);
        out.sigma_deg[j] = sigma_deg;
        out.status[j] = JointStatus::kMeasured;
        continue;
      }
      if (!out.note.empty()) out.note += "; ";
      out.note += "q" + std::to_string(j + 1) + ": ";
      if (informative[j] < options.min_informative_points) {
        out.note += std::to_string(informative[j]) + " points move with it";
      } else {
        char text[64];
        std::snprintf(text, sizeof text, "sigma %.2g deg", sigma_deg);
        out.note += text;
      }
    }
    return out;
  }
};

void ModelFitOptions::Validate(const std::string& source) const {
  start.Validate(source);
  if (start.method == Method::kModelFit) {
    throw InputError(source, "start", "must be original or proposed");
  }
  if (max_points_per_paint < 10) throw InputError(source, "max_points_per_paint", "must be >= 10");
  if (max_unpainted_points < 10) throw InputError(source, "max_unpainted_points", "must be >= 10");
  auto positive = [&](double v, const char* field) {
    if (!(v > 0 && std::isfinite(v))) throw InputError(source, field, "must be finite and > 0");
  };
  positive(huber_sigmas, "huber_sigmas");
  positive(lateral_sigma_rad, "lateral_sigma_rad");
  for (double a : axial_sigma_mm) {
    if (!std::isfinite(a)) throw InputError(source, "axial_sigma_mm", "must be finite");
  }
  positive(informative_m_per_rad, "informative_m_per_rad");
  positive(max_sigma_deg, "max_sigma_deg");
  if (!(static_margin_m >= 0 && std::isfinite(static_margin_m))) {
    throw InputError(source, "static_margin_m", "must be finite and >= 0");
  }
  if (gates_m.empty()) throw InputError(source, "gates_m", "needs at least one gate");
  for (double g : gates_m) positive(g, "gates_m");
  if (max_evaluations < 1) throw InputError(source, "max_evaluations", "must be >= 1");
  if (wrist_steps < 2) throw InputError(source, "wrist_steps", "must be >= 2");
  if (min_informative_points < 1)
    throw InputError(source, "min_informative_points", "must be >= 1");
  positive(max_spread_sigmas, "max_spread_sigmas");
  if (!(min_paired_fraction >= 0 && min_paired_fraction <= 1)) {
    throw InputError(source, "min_paired_fraction", "must be in [0, 1]");
  }
}

ModelFit::ModelFit(const robots::KinematicModel& model, ModelFitOptions options)
    : impl_(std::make_unique<Impl>(model, std::move(options))) {}
ModelFit::~ModelFit() = default;

void ModelFit::Distances(const std::vector<Eigen::Vector3d>& p_B, const std::vector<int>& visual,
                         const Eigen::VectorXd& q_rad, Eigen::VectorXd* distance_m,
                         Eigen::MatrixXd* jacobian) const {
  impl_->model.CheckJointVector(q_rad);
  for (int v : visual) {
    if (v < 0 || v >= static_cast<int>(impl_->visuals.size())) {
      throw std::invalid_argument("ModelFit::Distances: no visual " + std::to_string(v));
    }
  }
  if (p_B.size() != visual.size()) {
    throw std::invalid_argument("ModelFit::Distances: points and visuals differ in number");
  }
  Residuals r;
  impl_->Distances(p_B, visual, q_rad, jacobian != nullptr, &r);
  *distance_m =
      Eigen::Map<const Eigen::VectorXd>(r.d.data(), static_cast<Eigen::Index>(r.d.size()));
  if (jacobian) {
    *jacobian = Eigen::Map<const Eigen::Matrix<double, Eigen::Dynamic, kJoints, Eigen::RowMajor>>(
        r.J.data(), static_cast<Eigen::Index>(r.d.size()), kJoints);
  }
}

JointEstimate ModelFit::FitFrom(const Observation& observation,
                                const Eigen::VectorXd& q0_rad) const {
  impl_->model.CheckJointVector(q0_rad);
  const auto start = Clock::now();
  Workspace& w = ThreadWorkspace();
  impl_->Collect(observation, &w);
  JointEstimate out = impl_->Fit(w.points, q0_rad, &w);
  out.times.total_ms = MsSince(start);
  return out;
}

JointEstimate ModelFit::Estimate(const Observation& observation) const {
  const auto start = Clock::now();
  const JointEstimate first = estimator::Estimate(observation, impl_->options.start);
  JointEstimate out;
  out.num_joints = kJoints;
  for (int j = 0; j < kPaperJoints; ++j) {
    if (first.status[j] != JointStatus::kUnmeasurable) continue;
    out.note = "no start: " + std::string(ToString(impl_->options.start.method)) +
               " did not measure q" + std::to_string(j + 1) +
               (first.note.empty() ? "" : " (" + first.note + ")");
  }
  const auto model_start = Clock::now();
  if (out.note.empty()) {
    Workspace& w = ThreadWorkspace();
    impl_->Collect(observation, &w);
    // The start's axes may point the wrong way (proposed orients them by the clusters' centres,
    // which a folded arm confuses): when the fit cannot pair the paint, the start with link 5's
    // axis flipped (q3 + 180), link 3's (q2 + 180, q3 + 180) or both (q2 + 180) is tried.
    const double flips[4][2] = {{0, 0}, {0, 180}, {180, 180}, {180, 0}};
    for (const auto& flip : flips) {
      Eigen::VectorXd q0 = Eigen::VectorXd::Zero(kJoints);
      for (int j = 0; j < kPaperJoints; ++j) q0[j] = DegToRad(first.q_deg[j]);
      q0[1] = WrapRad(q0[1] + DegToRad(flip[0]));
      q0[2] = WrapRad(q0[2] + DegToRad(flip[1]));
      q0 = impl_->Clamp(q0);
      impl_->NearWrist(w.points, q0, &w.near);
      bool ambiguous = false, rejected = false;
      const Eigen::VectorXd start = impl_->ChooseWrist(
          impl_->SearchWrist(w.near, q0, impl_->options.wrist_alternatives + 1), &w, &ambiguous);
      out = impl_->Fit(w.points, start, &w, nullptr, nullptr, &rejected);
      if (rejected) continue;
      if (ambiguous &&
          (out.status[3] == JointStatus::kMeasured || out.status[4] == JointStatus::kMeasured)) {
        for (int j = 3; j <= 4; ++j) {
          out.status[j] = JointStatus::kUnmeasurable;
          out.q_deg[j] = out.sigma_deg[j] = kNaN;
        }
        out.note += std::string(out.note.empty() ? "" : "; ") +
                    "q4, q5: ambiguous, another wrist posture fits the wrist's points as well";
      }
      break;
    }
  }
  out.cluster_points = first.cluster_points;
  out.filtered_points = first.filtered_points;
  out.cylinders = first.cylinders;
  out.times = first.times;
  out.times.model_ms = MsSince(model_start);
  out.times.total_ms = MsSince(start);
  return out;
}

}  // namespace cylpose::estimator
