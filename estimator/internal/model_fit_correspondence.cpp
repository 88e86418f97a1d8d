#include <algorithm>
#include <cmath>
#include <cstdint>
#include <limits>

#include "core/error.h"
#include "estimator/internal/fast_stages.h"
#include "estimator/internal/model_fit_geometry.h"
#include "estimator/internal/pcl_stages.h"

namespace cylpose::estimator::model_fit {
namespace {

// Points k = 0 .. n-1 (key(k) their group, -1: in none) by coordinate (position(k)) into s->px,
// py, pz in groups of one key in key order, each group padded to whole lanes with copies of its
// last point: group g's slots are [s->group[g], s->group[g + 1]), point k's is s->slot[k]. The
// passes then take a group four points at a time.
template <typename Key, typename Position>
void GroupByKey(size_t n, int num_keys, Key key, Position position, PairScratch* s) {
  std::vector<size_t>& group = s->group;
  group.assign(num_keys + 1, 0);
  for (size_t k = 0; k < n; ++k) {
    if (key(k) >= 0) ++group[key(k) + 1];
  }
  for (int g = 0; g < num_keys; ++g) {
    group[g + 1] = group[g] + (group[g + 1] + Blocks::kLanes - 1) / Blocks::kLanes * Blocks::kLanes;
  }
  const size_t padded = group[num_keys];
  for (std::vector<double>* v : {&s->px, &s->py, &s->pz}) v->resize(padded);
  s->slot.resize(n);
  std::vector<size_t>& next = s->next;
  next.assign(group.begin(), group.end() - 1);
  for (size_t k = 0; k < n; ++k) {
    const int g = key(k);
    if (g < 0) continue;
    const size_t slot = next[g]++;
    s->slot[k] = slot;
    const Eigen::Vector3d p = position(k);
    s->px[slot] = p.x();
    s->py[slot] = p.y();
    s->pz[slot] = p.z();
  }
  for (int g = 0; g < num_keys; ++g) {  // the padding
    for (size_t slot = next[g]; slot < group[g + 1]; ++slot) {
      s->px[slot] = s->px[slot - 1];
      s->py[slot] = s->py[slot - 1];
      s->pz[slot] = s->pz[slot - 1];
    }
  }
}

}  // namespace

void FitGeometry::Collect(const Observation& observation, Workspace* w) const {
  const EstimatorOptions& o = options_.start;
  const Eigen::Vector3f lo = o.crop_min_m.cast<float>(), hi = o.crop_max_m.cast<float>();
  std::array<std::vector<FitPoint>, 4>& by = w->by_paint;
  for (auto& b : by) b.clear();
  std::vector<UnpaintedReturn>& unpainted = w->unpainted;
  unpainted.clear();
  w->eyes.clear();
  for (const View& view : observation.views) w->eyes.push_back(view.X_BC.translation());
  const std::vector<Eigen::Isometry3d> X_GB = GeometryFromBase(
      model_.LinkPoses(Eigen::VectorXd::Zero(kJoints)));  // static visuals: any posture
  // Memory stays bounded on a hostile cloud (millions of points in the box): past 2 x 64
  // times a paint's quota, every other point kept is dropped and only every (doubled)
  // stride-th one taken, which still samples the cloud evenly. A Kinect frame never gets there.
  std::array<size_t, 4> stride{1, 1, 1, 1}, seen{};
  auto keep = [&](auto* v, int paint, const auto& p) {
    if (seen[paint]++ % stride[paint] != 0) return;
    v->push_back(p);
    const size_t bound =
        64 * static_cast<size_t>(paint == kUnpainted ? 4 * options_.max_unpainted_points
                                                     : options_.max_points_per_paint);
    if (v->size() < 2 * bound) return;
    size_t k = 0;
    for (size_t i = 0; i < v->size(); i += 2) (*v)[k++] = (*v)[i];
    v->resize(k);
    stride[paint] *= 2;
  };
  const ReachGate gate(o);
  fast::Crop& crop = w->crop;  // for the start's segmentation (fast::Crop)
  crop.lo = lo;
  crop.hi = hi;
  crop.colour = o.colour;
  crop.views.resize(observation.views.size());
  crop.complete = true;
  size_t cropped = 0;
  int camera = -1;
  for (const View& view : observation.views) {
    ++camera;
    crop.views[camera].clear();
    if (!view.cloud) continue;
    const Eigen::Matrix3f R = view.X_BC.linear().cast<float>();
    const Eigen::Vector3f t = view.X_BC.translation().cast<float>();
    const Eigen::Vector3d& eye = w->eyes[camera];  // a FitPoint's eye_B, as Unpainted() gives it
    const std::vector<pcl::PointXYZRGB, Eigen::aligned_allocator<pcl::PointXYZRGB>>& cloud =
        view.cloud->points;
    const auto visit = [&](size_t i) {
      const pcl::PointXYZRGB& p = cloud[i];
      if (!IsReturn(p)) return;
      const Eigen::Vector3f p_B = R * p.getVector3fMap() + t;
      if (!InBox(p_B, lo, hi)) return;
      const Paint colour = ClassifyColour(p.r, p.g, p.b, o.colour);
      if (colour != Paint::kNone && crop.complete) {
        if (++cropped <= fast::Crop::kMaxReturns) {
          crop.views[camera].push_back(
              {static_cast<int>(i), p_B, static_cast<std::int8_t>(colour)});
        } else {
          crop.complete = false;
          for (std::vector<fast::Crop::Return>& returns : crop.views) {
            std::vector<fast::Crop::Return>().swap(returns);
          }
        }
      }
      const int paint = PaintClass(colour);
      // A point painted like a link but beyond that link's reach is something else painted so
      // (a colour confuser): neither the fit's nor its coverage's.
      if (paint != kUnpainted && !gate.Within(paint, p_B)) return;
      if (paint == kUnpainted) {
        keep(&unpainted, paint, UnpaintedReturn{p_B, camera});
      } else {
        keep(&by[paint], paint, FitPoint{p_B.cast<double>(), eye, paint, camera});
      }
    };
    // Most of a view's pixels are sky or outside the box: eight at a time the points that may be
    // returns in it are found (a superset), and only those are tested one by one, in pixel order.
    static_assert(sizeof(pcl::PointXYZRGB) == 8 * sizeof(float), "x, y, z then 5 floats");
    const float* xyz = reinterpret_cast<const float*>(cloud.data());
    fast::VisitMasked(
        cloud.size(),
        [&](size_t first, size_t groups, std::uint8_t* masks) {
          fast::BoxCandidateMasks(xyz + 64 * first, 8, groups, R, t, lo, hi, masks);
        },
        visit);
  }
  // Most unpainted points are the pedestal's: thin them to a few times the quota before the
  // distance test that drops them, then to the quota.
  // With camera refinement the static ones are kept, thinned alike, as the cameras' anchors.
  const size_t pre = ThinningStride(unpainted.size(), 4 * options_.max_unpainted_points);
  std::vector<FitPoint>& anchors = w->anchors;
  anchors.clear();
  for (size_t i = 0; i < unpainted.size(); i += pre) {
    const FitPoint p = w->Unpainted(i);
    double d = 0;
    if (Nearest(static_visuals_, X_GB, p.p_B, &d, options_.static_margin_m) >= 0) {
      if (options_.refine_cameras) anchors.push_back(p);
      continue;
    }
    by[kUnpainted].push_back(p);
  }
  std::vector<FitPoint>& out = w->points;
  out.clear();
  for (int paint = 0; paint < 4; ++paint) {
    const std::vector<FitPoint>& points = by[paint];
    const size_t stride =
        ThinningStride(points.size(), paint == kUnpainted ? options_.max_unpainted_points
                                                          : options_.max_points_per_paint);
    for (size_t i = 0; i < points.size(); i += stride) out.push_back(points[i]);
  }
  const size_t every = ThinningStride(anchors.size(), options_.max_unpainted_points);
  size_t kept = 0;
  for (size_t i = 0; i < anchors.size(); i += every) anchors[kept++] = anchors[i];
  anchors.resize(kept);
  out.insert(out.end(), anchors.begin(), anchors.end());
  w->num_anchors = anchors.size();
  w->cameras.assign(options_.refine_cameras ? observation.views.size() : 0, CameraState{});
  const Eigen::Matrix<double, 6, 1> stated = CameraPrecision();
  for (size_t c = 0; c < w->cameras.size(); ++c) {
    CameraState& s = w->cameras[c];
    const View& view = observation.views[c];
    s.eye = view.X_BC.translation();
    Eigen::Matrix<double, 6, 6> covariance = stated.cwiseInverse().asDiagonal();
    s.precision = stated.asDiagonal();
    if (!view.X_BC_covariance.isZero()) {
      covariance = view.X_BC_covariance;
      const Eigen::LDLT<Eigen::Matrix<double, 6, 6>> ldlt(covariance);
      if (!covariance.allFinite() || ldlt.info() != Eigen::Success || !ldlt.isPositive()) {
        throw InputError(view.camera_name, "X_BC_covariance", "is not a positive covariance");
      }
      s.precision = ldlt.solve(Eigen::Matrix<double, 6, 6>::Identity());
      s.precision = (s.precision + s.precision.transpose()).eval() / 2;
    }
    s.sigma_rad = std::sqrt(covariance.diagonal().head<3>().maxCoeff());
    s.sigma_m = std::sqrt(covariance.diagonal().tail<3>().maxCoeff());
  }
}

void FitGeometry::ClearPairing(Workspace* w) {
  w->p_B.clear();
  w->eye_B.clear();
  w->visual.clear();
  w->linear.clear();
  w->linear_samples.clear();
  w->camera.clear();
  w->source.clear();
  w->paired.fill(0);
}

void FitGeometry::AddPair(const Eigen::Vector3d& p_B, const Eigen::Vector3d& eye_B, int camera,
                          int visual, size_t source, int paint, const Sample& sample,
                          Workspace* w) const {
  w->p_B.push_back(p_B);
  w->eye_B.push_back(eye_B);
  w->camera.push_back(camera);
  w->visual.push_back(visual);
  w->source.push_back(static_cast<int>(source));
  ++w->paired[paint];
  // The linearisation is a mesh's alone; a closed form is evaluated exactly.
  const bool mesh = visuals_[visual].shape.type == robots::ShapeType::kMesh;
  w->linear.push_back(mesh ? static_cast<int>(w->linear_samples.size()) : -1);
  if (mesh) w->linear_samples.push_back(sample);
}

void FitGeometry::Pair(const std::vector<FitPoint>& points, const Eigen::VectorXd& q, double gate_m,
                       size_t stride, Workspace* w, bool static_only) const {
  const std::vector<Eigen::Isometry3d> X_GB = GeometryFromBase(model_.LinkPoses(q));
  ClearPairing(w);
  // With camera refinement a point is moved by its camera's correction first, and may pair with
  // a static visual (an anchor: it moves with no joint, only with its camera).
  const bool refine = !w->cameras.empty();
  auto corrected = [&](const FitPoint& p) { return refine && p.camera >= 0; };
  auto candidates = [&](int paint) -> const std::vector<int>& {
    return static_only ? static_visuals_ : refine ? of_paint_[paint] : by_paint_[paint];
  };
  // The points taken (every stride-th), moved, by coordinate in groups of one paint, each padded
  // to whole lanes: every candidate of a paint is then one pass over its group, visuals in the
  // candidates' order, so each point's nearest is Nearest's (the earlier of a tie).
  PairScratch& s = w->pair;
  GroupByKey((points.size() + stride - 1) / stride, 4,
             [&](size_t k) { return points[k * stride].paint; },
             [&](size_t k) {
               const FitPoint& p = points[k * stride];
               return corrected(p) ? Eigen::Vector3d(w->cameras[p.camera].T * p.p_B) : p.p_B;
             },
             &s);
  const std::vector<size_t>& group = s.group;  // the paints' groups
  const size_t padded = group[4];
  s.best.assign(padded, gate_m);
  s.best_static.assign(padded, std::numeric_limits<double>::infinity());
  s.visual.assign(padded, -1);
  s.sample.resize(padded);
  // Each candidate over its group, four points at a time (a mesh's field sampled only where its
  // box is nearer than the best so far, as Nearer does).
  auto pass = [&](int v, size_t begin, size_t end, std::vector<double>& best, bool keep_sample) {
    NearestPass(SurfaceAt(v, X_GB[v]), s.px.data(), s.py.data(), s.pz.data(), begin, end, v,
                best.data(), keep_sample ? s.visual.data() : nullptr,
                keep_sample ? s.sample.data() : nullptr);
  };
  for (int paint = 0; paint < 4; ++paint) {
    if (group[paint] == group[paint + 1]) continue;
    for (int v : candidates(paint)) pass(v, group[paint], group[paint + 1], s.best, true);
    // Without camera refinement an unpainted point nearer a static visual than its moved one is
    // the static one's, and not paired.
    if (!refine && !static_only && paint == kUnpainted) {
      for (int v : static_visuals_) {
        pass(v, group[paint], group[paint + 1], s.best_static, false);
      }
    }
  }
  for (size_t i = 0, k = 0; i < points.size(); i += stride, ++k) {
    const size_t slot = s.slot[k];
    const int v = s.visual[slot];
    if (v < 0) continue;  // none within the gate
    if (s.best_static[slot] < s.best[slot]) continue;
    const FitPoint& p = points[i];
    const Eigen::Vector3d p_B(s.px[slot], s.py[slot], s.pz[slot]);
    // (A primitive's sample slot is not written; AddPair keeps a mesh's alone.)
    AddPair(p_B, corrected(p) ? w->cameras[p.camera].T * p.eye_B : p.eye_B,
            corrected(p) ? p.camera : -1, v, i, p.paint, s.sample[slot], w);
  }
}

void FitGeometry::Unrefine(const std::vector<FitPoint>& points, const Eigen::VectorXd& q,
                           Workspace* w) const {
  std::vector<int>& surface = w->hint;  // each point's moved surface in the refined pairing
  surface.assign(points.size(), -1);
  for (size_t k = 0; k < w->source.size(); ++k) {
    if (visuals_[w->visual[k]].moved) surface[w->source[k]] = w->visual[k];
  }
  const std::vector<Eigen::Isometry3d> X_GB = GeometryFromBase(model_.LinkPoses(q));
  const double gate_m = options_.gates_m.back();
  ClearPairing(w);
  const auto mesh = [&](int v) { return visuals_[v].shape.type == robots::ShapeType::kMesh; };
  // The points whose known surface is a primitive, by surface in groups padded to whole lanes:
  // each surface's distances four at a time (NearestPass from best = the gate, so that best stays
  // the gate exactly where !(|d| < gate), the test below; AddPair keeps no primitive's sample).
  PairScratch& s = w->pair;
  GroupByKey(
      points.size(), num_visuals(),
      [&](size_t i) { return surface[i] >= 0 && !mesh(surface[i]) ? surface[i] : -1; },
      [&](size_t i) { return points[i].p_B; }, &s);
  const std::vector<size_t>& group = s.group;  // the surfaces' groups
  s.best.assign(group[num_visuals()], gate_m);
  for (int v = 0; v < num_visuals(); ++v) {
    if (group[v] == group[v + 1]) continue;
    NearestPass(SurfaceAt(v, X_GB[v]), s.px.data(), s.py.data(), s.pz.data(), group[v],
                group[v + 1], v, s.best.data(), nullptr);
  }
  auto ahead = [&](const FitPoint& p, int v) {
    if (v >= 0) {  // (a primitive has nothing to ask for: not even its point transformed)
      if (mesh(v)) robots::PrefetchDistance(visuals_[v].shape, X_GB[v] * p.p_B);
    } else {
      Prefetch(by_paint_[p.paint], X_GB, p.p_B, gate_m);
    }
  };
  for (size_t i = 0; i < points.size(); ++i) {
    if (i + kAhead < points.size()) ahead(points[i + kAhead], surface[i + kAhead]);
    const FitPoint& p = points[i];
    Sample sample;
    int v = surface[i];
    if (v >= 0 && !mesh(v)) {  // its surface a primitive: kept if within the gate
      if (!(s.best[s.slot[i]] < gate_m)) continue;
    } else if (v >= 0) {  // a mesh: sampled there, kept if within the gate
      sample.p_G = X_GB[v] * p.p_B;
      sample.d = robots::SignedDistance(visuals_[v].shape, sample.p_G, &sample.n_G);
      if (!(std::abs(sample.d) < gate_m)) continue;
    } else {  // else as Pair pairs it without cameras
      double d = 0, d_static = 0;
      v = Nearest(by_paint_[p.paint], X_GB, p.p_B, &d, gate_m, &sample);
      if (v < 0) continue;
      if (p.paint == kUnpainted && Nearest(static_visuals_, X_GB, p.p_B, &d_static, d) >= 0) {
        continue;
      }
    }
    AddPair(p.p_B, p.eye_B, -1, v, i, p.paint, sample, w);
  }
}

}  // namespace cylpose::estimator::model_fit
