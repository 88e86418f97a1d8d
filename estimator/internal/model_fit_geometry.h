#pragma once
// model_fit's parts (estimator/model_fit.h says what the method is). FitGeometry is the robot as
// the fit sees it: each visual's surface, paint and the joints that move it, the signed distances
// of points to those surfaces at a posture, their Jacobian and noise. Its methods are defined by
// concept, a file each:
//   model_fit_geometry.cpp        the model: surfaces, distances, Jacobians, noise sigmas;
//   model_fit_correspondence.cpp  the points: collected from the cloud, paired with surfaces;
//   model_fit_problem.cpp         the Levenberg-Marquardt fit over the gates (the cameras'
//                                 corrections beside the joints with refinement), and the
//                                 covariance of its result;
//   model_fit_blocks.cpp          the fit's passes over the paired points, four at a time
//                                 (estimator/internal/model_fit_blocks.h);
//   model_fit_cameras.cpp         the corrections' prior;
//   wrist_search.cpp              q4 and q5's starts, and the check that the wrist is not
//                                 ambiguous;
//   model_fit_verdict.cpp         which joints the fit measured, and why the others not.
// Internal to estimator/.

#include <array>
#include <cmath>
#include <limits>
#include <vector>

#include <Eigen/Geometry>

#include "core/joint_estimate.h"
#include "core/observation.h"
#include "estimator/internal/fast_stages.h"
#include "estimator/internal/model_fit_blocks.h"
#include "estimator/model_fit.h"
#include "robots/kinematic_model.h"
#include "robots/signed_distance.h"

namespace cylpose::estimator {
enum class Paint;  // estimator/internal/pcl_stages.h
}

namespace cylpose::estimator::model_fit {

constexpr int kJoints = 6;
constexpr int kUnpainted = 3;  // paint classes: 0 blue, 1 red, 2 green (Paint), 3 none

// A colour class (estimator/internal/pcl_stages.h: kNone -1, blue 0, red 1, green 2) as a paint
// index, kUnpainted for none.
inline int PaintClass(Paint paint) {
  const int p = static_cast<int>(paint);
  return p < 0 ? kUnpainted : p;
}

// Huber's cost as a square-rooted residual: f = d inside k, sign(d) sqrt(2 k |d| - k^2)
// beyond, so that f^2 / 2 is Huber's rho(d); df / dd = 1, then k / |f|.
inline double HuberResidual(double d, double k, double* slope) {
  const double a = std::abs(d);
  if (a <= k) {
    *slope = 1;
    return d;
  }
  const double f = std::sqrt(2 * k * a - k * k);
  *slope = k / f;
  return d >= 0 ? f : -f;
}

// x wrapped to [-pi, pi].
double WrapRad(double x);

struct FitPoint {
  Eigen::Vector3d p_B;
  Eigen::Vector3d eye_B;  // the camera that saw it
  int paint{kUnpainted};
  int camera{-1};  // the view's index; -1: not to be corrected (already, or no camera)
};

// An unpainted return as Collect keeps it, before the thinning that takes one in four or so:
// its position in B as the cloud's floats give it (a FitPoint's p_B is their exact double) and
// its view; 16 bytes where a FitPoint is 56.
struct UnpaintedReturn {
  Eigen::Vector3f p_B;
  int camera{-1};
};

struct Residuals {
  std::vector<double> d;      // signed distances, m
  std::vector<double> sigma;  // their standard deviations by the noise model, m (1 without one)
  std::vector<double> J;      // their derivatives, row-major points x joints, m / rad
  // With the derivatives: each point's surface normal in B (Distances only: the fit's gates,
  // GateResiduals, fill d, sigma and J).
  std::vector<Eigen::Vector3d> n_B;
  // With the derivatives: each joint's derivative of a distance as a linear form on the point's
  // u = (p x n, n) in B, J_ij = forms.row(j) . u_i for the joints that move its visual (the
  // screw of joint j acting on the plane through p with normal n). model_fit's refinement sums
  // its normal equations as u u^T per group of points instead of row by row.
  Eigen::Matrix<double, 6, 6> forms{Eigen::Matrix<double, 6, 6>::Zero()};
};

// What Distances computes beside the distances: nothing, or the normals, the forms and the
// Jacobian's rows.
enum class Derivatives { kNone, kJacobian };

// A camera's correction while a frame is fitted: points it saw are moved by T (in B) before
// pairing; xi is the correction's (rotation vector, centre shift) from the nominal pose, which
// the prior sees.
struct CameraState {
  Eigen::Vector3d eye{Eigen::Vector3d::Zero()};  // the nominal centre, in B
  Eigen::Isometry3d T{Eigen::Isometry3d::Identity()};
  Eigen::Matrix<double, 6, 1> xi{Eigen::Matrix<double, 6, 1>::Zero()};
  // The prior on xi: its precision (the view's X_BC_covariance inverted, else the stated
  // uncertainty's), and the largest one-sigma rotation (rad) and centre shift (m) it allows.
  Eigen::Matrix<double, 6, 6> precision{Eigen::Matrix<double, 6, 6>::Identity()};
  double sigma_rad{0}, sigma_m{0};
};

// Pair's points by coordinate in groups of one paint (padded to whole lanes), each one's nearest
// surface so far and its distance, the nearest static one's distance, and a mesh's sample.
struct PairSample {
  Eigen::Vector3d p_G{Eigen::Vector3d::Zero()}, n_G{Eigen::Vector3d::Zero()};
  double d{0};
};
struct PairScratch {
  std::vector<double> px, py, pz, best, best_static;
  std::vector<int> visual;
  std::vector<PairSample> sample;
  std::vector<size_t> slot;         // each point's place in the groups
  std::vector<size_t> group, next;  // each group's start (padded), and its next slot
};

// A frame's buffers, kept per thread across frames: allocating and freeing them (megabytes per
// frame) cost the page faults of memory glibc hands back to the system and takes again, which
// on this machine was as much time as the fit.
struct Workspace {
  std::array<std::vector<FitPoint>, 4> by_paint;
  std::vector<Eigen::Vector3d> p_B, eye_B;  // the paired points
  std::vector<UnpaintedReturn> unpainted;   // Collect's, every one (Unpainted(): as a FitPoint)
  std::vector<Eigen::Vector3d> eyes;        // each view's camera centre in B
  std::vector<FitPoint> near, painted;
  std::vector<FitPoint> near_uncorrected;  // NearWrist's
  std::vector<FitPoint> on_wrist;          // WithWrist's: those of them on the wrist's surfaces
  std::vector<FitPoint> with_wrist;        // points with the wrist's at full density (WithWrist)
  // Collect's unpainted points on static visuals, thinned: the anchors at the end of points.
  std::vector<FitPoint> anchors;
  std::vector<FitPoint> points;  // collected (with refinement, the anchors last)
  // With camera refinement: one state per view, identity at each start; empty without.
  std::vector<CameraState> cameras;
  size_t num_anchors{0};    // the anchors at the end of points
  std::vector<int> camera;  // each paired point's camera (-1: none)
  std::vector<int> visual;  // each paired point's surface
  std::vector<int> source;  // each paired point's index in the points Pair was given
  std::vector<int> hint;    // Unrefine's: each point's surface in the refined pairing
  // For a paired point on a mesh visual, its distance linearised at the pairing's posture (the
  // sample's value, normal and point in G): the fit's passes use d + n . (p - p0) instead of
  // sampling the field again, the point-to-plane step of ICP. Re-made by every Pair and
  // Unrefine. linear: each paired point's index into linear_samples, -1 for a point on a
  // primitive, whose closed form is evaluated exactly (and which stores no sample).
  std::vector<int> linear;
  std::vector<PairSample> linear_samples;
  std::array<int, 4> paired{};  // by the last Pair(), per paint
  std::vector<double> scratch;
  Residuals r;
  Blocks blocks;  // the pairing as the fit's evaluations read it (GatherBlocks)
  PairScratch pair;
  fast::Crop crop;  // Collect's returns in the crop box, for the start's segmentation

  FitPoint Unpainted(size_t i) const {
    const UnpaintedReturn& u = unpainted[i];
    return {u.p_B.cast<double>(), eyes[u.camera], kUnpainted, u.camera};
  }
};

// The workspace of the calling thread.
Workspace& ThreadWorkspace();

// A surface for the blocks' passes (model_fit_blocks.h) at its pose X_GB: a primitive's closed
// form, a mesh's linearisation.
BlockSurfaceInput SurfaceInput(const robots::SurfaceShape& shape, const Eigen::Isometry3d& X_GB);

// What the gates' fits found.
struct FitResult {
  Eigen::VectorXd q_rad;  // clamped to the joint limits
  // One standard deviation per joint from the covariance at the last gate; +infinity where the
  // points do not determine it.
  std::array<double, kJoints> sigma_rad{};
  // Per joint, the paired points that move with it by at least informative_m_per_rad.
  std::array<int, kJoints> informative{};
  // With camera refinement: the corrections' Wald statistic xi^T Cov^-1 xi (chi-square with
  // 6 per camera degrees of freedom if the rig is the nominal one); NaN without.
  double camera_chi2{std::numeric_limits<double>::quiet_NaN()};
  // With camera refinement: per camera the correction and its covariance (the prior included).
  std::vector<CameraCorrection> corrections;
};

// A fit judged: the estimate, and whether the fit was rejected whole (a wrong posture or views
// that disagree), so that another start may be tried.
struct Verdict {
  JointEstimate estimate;
  bool rejected{false};
};

class FitGeometry {
 public:
  // Throws InputError when the model has not six movable joints or the options are invalid.
  FitGeometry(const robots::KinematicModel& model, ModelFitOptions options);

  const robots::KinematicModel& model() const { return model_; }
  const ModelFitOptions& options() const { return options_; }
  int num_visuals() const { return static_cast<int>(visuals_.size()); }
  // The wrist's surfaces' reach from joint 5's origin, plus the first gate (NearWrist's ball).
  double wrist_radius_m() const { return wrist_radius_m_; }
  // Every visual with a distance that carries paint class `paint`, moved or static: a
  // calibration pairs the pedestal's points too (estimator/calibrate.h).
  const std::vector<int>& SurfacesOfPaint(int paint) const { return of_paint_[paint]; }
  // The moved visuals of a paint class, and the static ones: Pair's candidates without camera
  // refinement.
  const std::vector<int>& MovedSurfacesOfPaint(int paint) const { return by_paint_[paint]; }
  const std::vector<int>& StaticSurfaces() const { return static_visuals_; }
  Eigen::VectorXd Clamp(Eigen::VectorXd q) const { return q.cwiseMax(lower_).cwiseMin(upper_); }

  // --- model_fit_geometry.cpp

  // Each visual's X_GB (B to geometry) at link poses X_BL.
  std::vector<Eigen::Isometry3d> GeometryFromBase(const std::vector<Eigen::Isometry3d>& X_BL) const;
  double Distance(int v, const std::vector<Eigen::Isometry3d>& X_GB, const Eigen::Vector3d& p_B,
                  Eigen::Vector3d* n_G) const {
    return robots::SignedDistance(visuals_[v].shape, X_GB[v] * p_B, n_G);
  }
  // The nearest visual among `candidates` and |distance| to it, if nearer than `bound`; -1 (and
  // *abs_distance = bound) if none. A visual whose bounding box is no nearer than the best so
  // far is not sampled: its surface lies inside the box, so it cannot be nearer either. (Taking
  // the candidates nearest box first saved 14 % of the samples on the detailed UR5 and no time
  // measurably.) With `best_sample`, the nearest one's sample: the point in its G, the signed
  // distance, the normal.
  using Sample = PairSample;
  int Nearest(const std::vector<int>& candidates, const std::vector<Eigen::Isometry3d>& X_GB,
              const Eigen::Vector3d& p_B, double* abs_distance,
              double bound = std::numeric_limits<double>::infinity(),
              Sample* best_sample = nullptr) const {
    int best = -1;
    *abs_distance = bound;
    for (int v : candidates) {
      if (Nearer(v, X_GB[v] * p_B, abs_distance, best_sample)) best = v;
    }
    return best;
  }
  // Asks ahead for the samples Nearest(candidates, X_GB, p_B, bound) will likely take: the
  // fields of the mesh visuals whose boxes lie within `bound` of p_B (robots::PrefetchDistance).
  // A sample of a field waits for main memory (a third of DistanceField::Sample's time on the
  // detailed UR5 when not asked ahead): the loops over points ask kAhead points ahead.
  static constexpr size_t kAhead = 4;
  void Prefetch(const std::vector<int>& candidates, const std::vector<Eigen::Isometry3d>& X_GB,
                const Eigen::Vector3d& p_B, double bound) const {
    for (int v : candidates) {
      const FitVisual& f = visuals_[v];
      if (f.shape.type != robots::ShapeType::kMesh) continue;
      const Eigen::Vector3d p_G = X_GB[v] * p_B;
      if (f.BoxDistanceSq(p_G) < bound * bound) robots::PrefetchDistance(f.shape, p_G);
    }
  }
  // The depth noise's standard deviation along the surface normal n_B of a point seen from
  // eye_B: the axial part projected on the normal plus the lateral part.
  double NormalSigma(const Eigen::Vector3d& p_B, const Eigen::Vector3d& eye_B,
                     const Eigen::Vector3d& n_B) const {
    const Eigen::Vector3d ray = p_B - eye_B;
    const double range = ray.norm();
    const double c = std::min(1.0, std::abs(n_B.dot(ray)) / std::max(range, 1e-9));
    const auto& a = options_.axial_sigma_mm;
    const double axial = 1e-3 * std::max(0.1, a[0] + range * (a[1] + range * a[2]));
    const double lateral = options_.lateral_sigma_rad * range;
    return std::sqrt(axial * axial * c * c + lateral * lateral * (1 - c * c));
  }
  // Each paired point's noise sigma along its surface's normal into r->sigma, the normals
  // Distances with derivatives left in r. (The fit's gates take theirs from GateResiduals;
  // this and Distances are its reference, and ModelFit::Distances'.)
  void Sigmas(const Workspace& w, Residuals* r) const;
  // The signed distance of each point to its visual at q into r and, as `want` says, the
  // normals, the forms and the derivatives (row-major, points x joints): every surface's own
  // distance (a mesh's field sampled).
  void Distances(const std::vector<Eigen::Vector3d>& p_B, const std::vector<int>& visual,
                 const Eigen::VectorXd& q, Derivatives want, Residuals* r) const;
  // Each joint's derivative of a distance as a linear form on u = (p x n, n) at link poses X_BL
  // (Residuals::forms).
  Eigen::Matrix<double, 6, 6> Forms(const std::vector<Eigen::Isometry3d>& X_BL) const;
  // The pairing w holds into blocks for the passes over it: corrected by cameras
  // 0..num_cameras-1 (others and -1: not corrected). (model_fit_blocks.cpp)
  void GatherBlocks(const Workspace& w, int num_cameras, Blocks* b) const;
  // A gate's residuals at q, the posture its pairing was made at: the pairing gathered into
  // w->blocks, and each paired point's distance, noise sigma (NormalSigma, along its surface's
  // normal) and Jacobian row into w->r, in the pairing's order (what Distances with the
  // Jacobian and Sigmas give, to rounding), and the inverse sigmas into the blocks for the
  // fit's evaluations. With `gathered`, w->blocks already holds this pairing's blocks (for
  // these num_cameras): they are not gathered again.
  void GateResiduals(const Eigen::VectorXd& q, int num_cameras, Workspace* w,
                     bool gathered = false) const;
  // A visual's surface for the blocks' passes, at its pose X_GB.
  BlockSurfaceInput SurfaceAt(int visual, const Eigen::Isometry3d& X_GB) const;
  // Which joints move visual v, as an index into masks(): visuals moved by the same joints
  // share one.
  int MaskOf(int v) const { return visuals_[v].mask; }
  const std::vector<std::array<bool, kJoints>>& masks() const { return masks_; }
  // Per joint, the paired points that move with it by at least informative_m_per_rad.
  std::array<int, kJoints> Informative(const Residuals& r) const;

  // --- model_fit_correspondence.cpp

  // Every return in the crop box, in B, with its paint, into w->points; unpainted points on
  // static visuals dropped; each paint thinned to max_points_per_paint. Every such return also
  // into w->crop, for the start's segmentation.
  void Collect(const Observation& observation, Workspace* w) const;
  // The paired points at q: each point with the nearest moved visual of its paint, unless a
  // static one is nearer or it is beyond the gate (with camera refinement, the nearest of its
  // paint, moved or static; with `static_only`, of the static visuals). Every stride-th point
  // only, for the early, coarse gates.
  void Pair(const std::vector<FitPoint>& points, const Eigen::VectorXd& q, double gate_m,
            size_t stride, Workspace* w, bool static_only = false) const;
  // Pair(points, q, last gate, 1, w) through the nominal rig, from the pairing a
  // camera-refined Fit of the same points left in w: a point that was paired with a moved
  // surface is sampled on that surface alone (a correction found insignificant moves it by far
  // less than the noise) and kept if within the gate; every other point is paired as Pair
  // pairs it. Saves the refit through the nominal rig most of the candidates' search.
  void Unrefine(const std::vector<FitPoint>& points, const Eigen::VectorXd& q, Workspace* w) const;

  // --- model_fit_cameras.cpp

  // The prior's precision (1 / sigma^2) of a camera correction's (rotation vector, centre
  // shift), from the stated calibration uncertainty.
  Eigen::Matrix<double, 6, 1> CameraPrecision() const;

  // --- model_fit_problem.cpp

  // Which of the gates a fit runs: all; the first alone, on its thinned points, and no
  // covariance (a start); the last alone (a start already within the last gate).
  // kLastPaired: the last alone from the pairing w holds (Unrefine's), paired again only where
  // the fit moves a point by more than half the gate. kAllPosture: all, and no covariance (the
  // wrist's candidates, of which only the posture is read).
  enum class Gates { kAll, kCoarse, kLast, kLastPaired, kAllPosture };
  // The gates' fits from q over `points`, of the joints `allowed` (all when null), and the
  // covariance at the last gate's pairing.
  // With camera refinement on (w->cameras not empty) and `cameras`, w->cameras' corrections
  // are fitted beside the joints (see ModelFitOptions::refine_cameras; kLast is then kAll) and
  // left in w->cameras.
  FitResult Fit(const std::vector<FitPoint>& points, Eigen::VectorXd q, Workspace* w,
                const std::array<bool, kJoints>* allowed = nullptr, Gates gates = Gates::kAll,
                bool cameras = true) const;

  // --- wrist_search.cpp

  // The unpainted points around the wrist at q (joint 5's origin does not move with q4 or q5,
  // and the wrist's surfaces lie within wrist_radius_m_ of it), taken from every unpainted point
  // Collect saw (w->unpainted) rather than from its thinned quota, which the wrist shares with
  // the grey housings: a wrist seen from afar kept too few of them to be measured (the UR10 in
  // the paper's rig: 60-75 points, q5 measured in 50 % of frames). At most max_unpainted_points
  // of them, taken evenly, and none on a static visual: into w->near_uncorrected, and into
  // w->near as the cameras' current corrections move them (the wrist search's).
  void NearWrist(const Eigen::VectorXd& q, Workspace* w) const;
  // The whole fit's points from the wrist at q (the search's choice): w->points with those
  // within the last gate of the wrist's surfaces replaced by w->near_uncorrected's there. Only
  // those, and only when they are at least min_paired_fraction of w->near_uncorrected: the rest
  // of the ball keeps Collect's thinning, so that what lies near the wrist but is not it (an
  // operator beside a hidden wrist: occlusion_heavy's frames) weighs no more than before.
  void WithWrist(const Eigen::VectorXd& q, Workspace* w, std::vector<FitPoint>* fit) const;
  // How well the wrist at q explains the points near it: each point's squared distance to the
  // nearest wrist surface in noise sigmas, at most 3 sigma.
  double WristCost(const std::vector<FitPoint>& near, const Eigen::VectorXd& q) const;
  // Starts for q4 and q5 from a grid over both, among the cells that explain the points near
  // the wrist best among their eight neighbours (the turn wraps): the best first, then for q4
  // and for q5 up to `alternatives` more, the best of those at least two cells in that joint
  // from every start before them. Just q without enough points there.
  std::vector<Eigen::VectorXd> SearchWrist(const std::vector<FitPoint>& near,
                                           const Eigen::VectorXd& q, int alternatives) const;
  // q4 and q5 to start the whole fit from: each of the wrist search's starts fitted (q4 and q5
  // only, on the points near the wrist in w->near), the one that explains those points best.
  // Sets (*ambiguous)[0] (q4) or [1] (q5) when another explains them within
  // wrist_ambiguity_ratio of its cost with that joint more than wrist_ambiguity_deg away: a few
  // dark points on the wrist's cylinders often fit two postures alike, which the covariance
  // cannot see. Each joint on its own: a wrist whose third housing is hidden fits any q5 alike
  // and still fixes q4 (the UR10 upright in the paper's rig).
  Eigen::VectorXd ChooseWrist(const std::vector<Eigen::VectorXd>& starts, Workspace* w,
                              std::array<bool, 2>* ambiguous) const;

  // --- model_fit_verdict.cpp

  // The fit of `points` judged: rejected whole when many of a paint's points are left off its
  // link or the points spread beyond the noise model; else each joint measured when enough
  // points move with it and its sigma is small enough, unmeasurable with a note otherwise.
  Verdict Judge(const std::vector<FitPoint>& points, const FitResult& fit, Workspace* w) const;

 private:
  // The pairing's buffers emptied; one pair appended (a primitive's linearisation zero).
  static void ClearPairing(Workspace* w);
  void AddPair(const Eigen::Vector3d& p_B, const Eigen::Vector3d& eye_B, int camera, int visual,
               size_t source, int paint, const Sample& sample, Workspace* w) const;

  struct FitVisual {
    robots::SurfaceShape shape;
    int link{0};
    std::array<bool, 4> paints{};                         // the paint classes it carries
    Eigen::Vector3d box_centre{Eigen::Vector3d::Zero()};  // its bounding box in G
    Eigen::Vector3d box_half{Eigen::Vector3d::Constant(std::numeric_limits<double>::infinity())};
    bool moved{false};                     // by some joint
    std::array<bool, kJoints> moved_by{};  // by each joint
    int mask{0};                           // moved_by's index in masks_
    // The squared distance from p_G to the bounding box (0 inside), a lower bound of the
    // surface's: compared squared, it costs no square root (whose latency was a quarter of
    // Pair's own time on the detailed UR5).
    double BoxDistanceSq(const Eigen::Vector3d& p_G) const {
      return ((p_G - box_centre).cwiseAbs() - box_half).cwiseMax(0.0).squaredNorm();
    }
  };

  // Whether visual v's surface is nearer p_G (in its G) than *best, which it then becomes, with
  // the sample in *sample when given: Nearest's and Pair's test of one candidate. A visual whose
  // bounding box is no nearer is not sampled.
  bool Nearer(int v, const Eigen::Vector3d& p_G, double* best, Sample* sample) const {
    const FitVisual& f = visuals_[v];
    if (f.BoxDistanceSq(p_G) >= *best * *best) return false;
    Eigen::Vector3d n;
    const double signed_d =
        sample ? robots::SignedDistance(f.shape, p_G, &n) : robots::SignedDistance(f.shape, p_G);
    const double d = std::abs(signed_d);
    if (!(d < *best)) return false;
    *best = d;
    if (sample) *sample = {p_G, n, signed_d};
    return true;
  }

  const robots::KinematicModel& model_;
  ModelFitOptions options_;
  std::vector<FitVisual> visuals_;                // indexed like the model's visuals
  std::vector<std::array<bool, kJoints>> masks_;  // the visuals' distinct moved_by
  std::array<std::vector<int>, 4> by_paint_;      // moved visuals of each paint class
  std::vector<int> static_visuals_;
  std::array<std::vector<int>, 4> of_paint_;  // moved and static visuals of each paint class
  std::vector<int> wrist_visuals_;            // moved by joint 4
  double wrist_radius_m_{0};  // their reach from joint 5's origin, plus the first gate
  Eigen::VectorXd lower_, upper_;
};

}  // namespace cylpose::estimator::model_fit
