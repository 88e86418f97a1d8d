// model_fit's fit: Levenberg-Marquardt over the normal equations, through the gates. Parameters:
// the six joints (those without informative points held) and, with camera refinement, per
// camera an increment (w, t) of its correction about its corrected centre e: a point it saw
// moves to R(w) (p - e) + e + t. Residuals: each paired point's signed distance in noise sigmas
// (Huber), and per camera the prior (xi + increment) / sigma, xi the correction so far.

#include <algorithm>
#include <cmath>
#include <limits>

#include <Eigen/Cholesky>

#include "estimator/internal/camera_fit.h"
#include "estimator/internal/model_fit_geometry.h"

namespace cylpose::estimator::model_fit {
namespace {

constexpr int kCam = 6;

}  // namespace

FitResult FitGeometry::Fit(const std::vector<FitPoint>& points, Eigen::VectorXd q, Workspace* w,
                           const std::array<bool, kJoints>* allowed, Gates gates,
                           bool cameras) const {
  q = Clamp(q);
  const int C = cameras ? static_cast<int>(w->cameras.size()) : 0;
  if (C > 0 && (gates == Gates::kLast || gates == Gates::kLastPaired)) gates = Gates::kAll;
  const bool posture_only = gates == Gates::kAllPosture;
  if (posture_only) gates = Gates::kAll;
  const bool paired_already = gates == Gates::kLastPaired;
  const bool coarse = gates == Gates::kCoarse;
  const int P = kJoints + kCam * C;
  Residuals& r = w->r;
  std::array<bool, kJoints> free{};

  // Cost, gradient and Gauss-Newton matrix at x (joints absolute, camera increments) for the
  // points Pair left in w; with `points_sq`, the points' part of the cost alone (times 2).
  // A point's row has 12 columns, the joints' and its camera's, and both are linear in its
  // u = (p x n, n): the joints' through the distances' forms (Residuals::forms) on the joints
  // that move its visual, the camera's as (p - e) x n = p x n - e x n and n. So each camera's
  // 12 x 12 block is L S L^T, where S sums s^2 u u^T over the points of that camera and of
  // visuals moved by the same joints, and L stacks the forms over the camera's [I -[e]x; 0 I]:
  // a 6 x 6 outer product a point instead of a 12-column row's 12 x 12. With the cameras held, or
  // for a point of no camera, the joints' 6 columns alone, in a block of their own.
  constexpr int kRow = kJoints + kCam;
  using Vector6 = Eigen::Matrix<double, 6, 1>;
  using Matrix6 = Eigen::Matrix<double, 6, 6>;
  const int K = static_cast<int>(masks().size());
  Eigen::MatrixXd H(P, P);
  Eigen::VectorXd g(P);
  std::vector<Matrix6> S((C + 1) * K);
  std::vector<Vector6> v((C + 1) * K);
  std::vector<int> count((C + 1) * K);
  std::vector<Eigen::Matrix<double, kRow, kRow>> Hc(C + 1);
  std::vector<Eigen::Matrix<double, kRow, 1>> gc(C + 1);
  bool cameras_free = true;
  auto evaluate = [&](const Eigen::VectorXd& x, double* points_sq) {
    // Each block's pass at x: its visual's pose at x's joints, its camera's increment.
    const std::vector<Eigen::Isometry3d> X_BL = model_.LinkPoses(x.head<kJoints>());
    const std::vector<Eigen::Isometry3d> X_GB = GeometryFromBase(X_BL);
    r.forms = Forms(X_BL);
    std::vector<Eigen::Matrix3d> R(C);
    for (int c = 0; c < C; ++c) R[c] = RotationFromVector(x.segment<3>(kJoints + kCam * c));
    for (int group = 0; group < (C + 1) * K; ++group) {
      S[group].setZero();
      v[group].setZero();
      count[group] = 0;
    }
    double sum = 0;
    const Blocks& blocks = w->blocks;
    for (const Blocks::Block& block : blocks.blocks) {
      BlockPassInput in;
      in.blocks = &blocks;
      in.begin = block.begin;
      in.end = block.end;
      in.at = SurfaceAt(block.visual, X_GB[block.visual]);
      in.huber = options_.huber_sigmas;
      const int c = block.camera;
      if (c >= 0) {
        in.corrected = true;
        for (int a = 0; a < 3; ++a) {
          for (int b = 0; b < 3; ++b) in.Rc[3 * a + b] = R[c](a, b);
          in.tc[a] = x[kJoints + kCam * c + 3 + a];
        }
      }
      BlockSums sums;
      BlockPass(in, &sums);
      sum += sums.cost;
      const int group = (c >= 0 && cameras_free ? c : C) * K + MaskOf(block.visual);
      // The upper triangle alone; the lower one is copied once below.
      double* Sg = S[group].data();  // column-major: (a, b) at a + 6 b
      int index = 0;
      for (int b = 0; b < 6; ++b) {
        v[group][b] += sums.v[b];
        for (int a = 0; a <= b; ++a) Sg[a + 6 * b] += sums.S[index++];
      }
      count[group] += block.count;
    }
    for (Matrix6& m : S) {
      for (int b = 0; b < 6; ++b) {
        for (int a = b + 1; a < 6; ++a) m(a, b) = m(b, a);
      }
    }
    for (int b = 0; b <= C; ++b) {
      Hc[b].setZero();
      gc[b].setZero();
      Eigen::Matrix<double, kRow, 6> L = Eigen::Matrix<double, kRow, 6>::Zero();
      if (b < C) {  // the camera's columns: (p x n - e x n, n), e its corrected centre
        const Eigen::Vector3d e =
            w->cameras[b].T * w->cameras[b].eye + x.segment<3>(kJoints + kCam * b + 3);
        L.bottomRightCorner<3, 3>().setIdentity();
        L.block<3, 3>(kJoints, 0).setIdentity();
        L.block<3, 3>(kJoints, 3) << 0, e.z(), -e.y(), -e.z(), 0, e.x(), e.y(), -e.x(), 0;
      }
      for (int m = 0; m < K; ++m) {
        const int group = b * K + m;
        if (count[group] == 0) continue;
        for (int j = 0; j < kJoints; ++j) {
          if (free[j] && masks()[m][j]) {
            L.row(j) = r.forms.row(j);
          } else {
            L.row(j).setZero();
          }
        }
        if (b < C) {
          Hc[b].noalias() += L * S[group] * L.transpose();
          gc[b].noalias() += L * v[group];
        } else {
          const auto joints = L.topRows<kJoints>();
          Hc[b].topLeftCorner<kJoints, kJoints>().noalias() +=
              joints * S[group] * joints.transpose();
          gc[b].head<kJoints>().noalias() += joints * v[group];
        }
      }
    }
    if (points_sq) *points_sq = sum;
    H.setZero();
    g.setZero();
    H.topLeftCorner<kJoints, kJoints>() = Hc[C].topLeftCorner<kJoints, kJoints>();
    g.head<kJoints>() = gc[C].head<kJoints>();
    double cost = sum;
    for (int c = 0; c < C; ++c) {
      const int o = kJoints + kCam * c;
      H.topLeftCorner<kJoints, kJoints>() += Hc[c].topLeftCorner<kJoints, kJoints>();
      H.block<kJoints, kCam>(0, o) = Hc[c].topRightCorner<kJoints, kCam>();
      H.block<kCam, kJoints>(o, 0) = Hc[c].bottomLeftCorner<kCam, kJoints>();
      H.block<kCam, kCam>(o, o) = Hc[c].bottomRightCorner<kCam, kCam>();
      g.head<kJoints>() += gc[c].head<kJoints>();
      const Eigen::Matrix<double, kCam, kCam>& prior = w->cameras[c].precision;
      H.block<kCam, kCam>(o, o) += prior;
      const Eigen::Matrix<double, kCam, 1> xi = w->cameras[c].xi + x.segment<kCam>(o);
      g.segment<kCam>(o) = gc[c].tail<kCam>() + prior * xi;
      cost += xi.dot(prior * xi);
    }
    for (int j = 0; j < P; ++j) {  // held joints (and cameras): no step
      if (j < kJoints ? free[j] : cameras_free) continue;
      H.row(j).setZero();
      H.col(j).setZero();
      H(j, j) = 1;
      g[j] = 0;
    }
    return cost / 2;
  };

  // The gates: all, the last alone, or the first alone for a start. With the cameras free the
  // coarse fit (the first of a frame, from the nominal rig) opens with one as wide as two
  // sigmas of the stated uncertainty move a point at the views' median range.
  std::vector<double> gates_m = options_.gates_m;
  if (gates == Gates::kLast || paired_already) gates_m = {gates_m.back()};
  if (coarse) gates_m = {gates_m.front()};
  if (coarse && C > 0) {
    std::vector<double> range;
    for (size_t i = 0; i < points.size(); i += 16) {
      range.push_back((points[i].p_B - points[i].eye_B).norm());
    }
    double median = 0;
    if (!range.empty()) {
      std::nth_element(range.begin(), range.begin() + range.size() / 2, range.end());
      median = range[range.size() / 2];
    }
    double wide = 0;
    for (const CameraState& c : w->cameras) {
      wide = std::max(wide, 2 * (c.sigma_rad * median + std::sqrt(3.0) * c.sigma_m));
    }
    gates_m.insert(gates_m.begin(), std::max(wide, gates_m.front()));
  }
  const int num_gates = static_cast<int>(gates_m.size());
  // Every joint held: the cameras registered on what does not move, paired with it alone.
  const bool static_only =
      C > 0 && allowed && std::none_of(allowed->begin(), allowed->end(), [](bool a) { return a; });
  // The early gates correct the start's errors, which a quarter of the points determine as
  // well as all of them; the last one uses every point (a start's gates, a quarter).
  const int coarse_shift = std::min(2, static_cast<int>(options_.gates_m.size()) - 1);
  bool paired_all = false;
  Eigen::VectorXd x(P);
  // The iterations' matrices and factorizations, made once (a wrist's fit over its 256 points
  // spent a good part of each iteration allocating them).
  Eigen::LDLT<Eigen::MatrixXd> newton(P), damped(P);
  Eigen::MatrixXd A(P, P), H_at_x(P, P);
  Eigen::VectorXd newton_step(P), step(P), g_at_x(P), trial_x(P);
  int repairs = 0;
  for (int gate = 0; gate < num_gates; ++gate) {
    const size_t stride = size_t{1} << (coarse ? coarse_shift : std::min(2, num_gates - 1 - gate));
    if (!paired_already || repairs > 0) Pair(points, q, gates_m[gate], stride, w, static_only);
    paired_all = stride == 1;
    GateResiduals(q, C, w);
    const std::array<int, kJoints> informative = Informative(r);
    int num_free = 0;
    for (int j = 0; j < kJoints; ++j) {
      free[j] = informative[j] >= options_.min_informative_points && (!allowed || (*allowed)[j]);
      num_free += free[j];
    }
    // Nothing to fit: no joint free and no camera (with cameras the joints may all be held: a
    // rig registered on what does not move).
    if ((num_free == 0 && C == 0) || w->p_B.size() < static_cast<size_t>(num_free + kCam * C)) {
      break;
    }
    // In the first gate the joints first with the cameras held (a start's error is mostly the
    // joints', and cameras free from the start would take up part of it), then everything;
    // the later gates start from that balance and fit everything at once.
    x.setZero();
    x.head<kJoints>() = q;
    for (const bool with_cameras : {false, true}) {
      // Without cameras, or without a joint to fit, one pass.
      if (!with_cameras && (gate > 0 || C == 0 || num_free == 0)) continue;
      cameras_free = with_cameras;
      double cost = evaluate(x, nullptr), lambda = 1e-4;
      for (int evaluations = 1; evaluations < options_.max_evaluations;) {
        // Converged when the Gauss-Newton model at x cannot gain 1e-5 of the cost (g^T H^-1 g
        // / 2, the undamped step's predicted decrease; the tolerance of the measured decrease
        // below), without the evaluation that would confirm it: a cost is in squared noise
        // sigmas over two, so 1e-5 of one of some thousands moves the estimate by a few
        // hundredths of its sigma. Saves about one evaluation in four.
        newton.compute(H);
        if (newton.info() == Eigen::Success && newton.isPositive()) {
          newton_step = newton.solve(g);
          if (g.dot(newton_step) / 2 < 1e-5 * cost) break;
        }
        A = H;
        A.diagonal() += lambda * H.diagonal() + Eigen::VectorXd::Constant(P, 1e-12);
        damped.compute(A);
        step = -damped.solve(g);
        if (!step.allFinite()) break;
        H_at_x = H;
        g_at_x = g;
        trial_x = x + step;
        const double trial = evaluate(trial_x, nullptr);
        ++evaluations;
        if (trial < cost) {
          x += step;
          // Within 1e-5 of the cost, or steps of 1e-5 of the joints and a micrometre or
          // microradian of the cameras: far inside the noise.
          const bool converged =
              cost - trial < 1e-5 * cost ||
              (step.head<kJoints>().norm() < 1e-5 * (1e-3 + q.norm()) &&
               (C == 0 || step.tail(P - kJoints).lpNorm<Eigen::Infinity>() < 1e-6));
          cost = trial;
          lambda = std::max(1e-9, lambda * 0.3);
          if (converged) break;
        } else {
          H = H_at_x;  // back to x's matrices
          g = g_at_x;
          lambda *= 10;
          if (lambda > 1e8) break;
        }
      }
    }
    // The increments into the corrections, the joints clamped.
    for (int c = 0; c < C; ++c) {
      CameraState& s = w->cameras[c];
      const Eigen::Matrix<double, kCam, 1> step = x.segment<kCam>(kJoints + kCam * c);
      s.T = IncrementAbout(step, s.T * s.eye) * s.T;
      s.xi += step;
    }
    const Eigen::VectorXd moved_by = Clamp(x.head<kJoints>()) - q;
    q += moved_by;
    // The last gate's pairing was made at its start. Where the fit then moved a paired point
    // along its normal by more than half that gate (a posture sliding along a flat valley, as
    // a wrist started a few tens of degrees off does), the points are paired again where it
    // ended and the gate fitted again, as ICP iterates its correspondences; at most 3 times.
    if (gate == num_gates - 1 && !coarse && repairs < 3) {
      double most = 0;
      for (size_t i = 0; i < w->p_B.size(); ++i) {
        most = std::max(
            most, std::abs(Eigen::Map<const Eigen::Matrix<double, 1, kJoints>>(&r.J[kJoints * i])
                               .dot(moved_by)));
      }
      if (most > gates_m.back() / 2) {
        ++repairs;
        --gate;
      }
    }
  }

  FitResult out;
  out.q_rad = q;
  out.sigma_rad.fill(std::numeric_limits<double>::infinity());
  if (coarse || posture_only) return out;
  // The covariance at the last gate's pairing (every point; made again if the gates stopped
  // early): s^2 H^-1 over the free joints and the cameras (the prior included), so that a
  // joint's sigma carries the cameras' uncertainty; the residuals robustified as the fit saw
  // them.
  // (With the last gate's pairing, its blocks as that gate's residuals gathered them.)
  if (!paired_all) Pair(points, q, options_.gates_m.back(), 1, w);
  GateResiduals(q, C, w, /*gathered=*/paired_all);
  out.informative = Informative(r);
  int num_free = 0;
  for (int j = 0; j < kJoints; ++j) {
    free[j] = out.informative[j] >= options_.min_informative_points;
    num_free += free[j];
  }
  const int n = static_cast<int>(w->p_B.size());
  if (num_free == 0 || n <= num_free + kCam * C) return out;
  x.setZero();
  x.head<kJoints>() = q;
  cameras_free = true;
  double points_sq = 0;
  evaluate(x, &points_sq);
  const Eigen::LDLT<Eigen::MatrixXd> ldlt(H);
  if (ldlt.info() != Eigen::Success || !ldlt.isPositive()) return out;
  const Eigen::MatrixXd cov =
      (points_sq / (n - num_free - kCam * C)) * ldlt.solve(Eigen::MatrixXd::Identity(P, P));
  for (int j = 0; j < kJoints; ++j) {
    if (free[j] && cov(j, j) > 0 && std::isfinite(cov(j, j)))
      out.sigma_rad[j] = std::sqrt(cov(j, j));
  }
  if (C == 0) return out;
  Eigen::VectorXd xi(kCam * C);
  for (int c = 0; c < C; ++c) xi.segment<kCam>(kCam * c) = w->cameras[c].xi;
  const Eigen::MatrixXd cov_cameras = cov.bottomRightCorner(kCam * C, kCam * C);
  out.camera_chi2 = xi.dot(cov_cameras.ldlt().solve(xi));
  out.corrections.resize(C);
  for (int c = 0; c < C; ++c) {
    out.corrections[c].xi = w->cameras[c].xi;
    out.corrections[c].covariance = cov_cameras.block<kCam, kCam>(kCam * c, kCam * c);
  }
  return out;
}

}  // namespace cylpose::estimator::model_fit
