// model_fit with every camera's pose correction free beside the joints (ModelFitOptions::
// refine_cameras): one Levenberg-Marquardt problem over the normal equations. Parameters: the
// six joints (those without informative points held), then per camera an increment (w, t) of
// its correction about its corrected centre e: a point it saw moves to R(w) (p - e) + e + t.
// Residuals: each paired point's signed distance in noise sigmas (Huber, as the joints-only
// fit), and per camera the prior (xi + increment) / sigma, xi the correction so far. A point's
// row touches only the joints and its own camera; the normal equations are summed in 12 x 12
// blocks, one per camera, from chunks of rows, and assembled.

#include <algorithm>
#include <cmath>
#include <limits>

#include <Eigen/Cholesky>

#include "core/units.h"
#include "estimator/internal/camera_fit.h"

namespace cylpose::estimator::model_fit {
namespace {

constexpr int kCam = 6;

}  // namespace

void FitGeometry::Corrected(const std::vector<FitPoint>& points, const Workspace& w,
                            std::vector<FitPoint>* out) const {
  out->clear();
  for (FitPoint p : points) {
    if (p.camera >= 0 && p.camera < static_cast<int>(w.cameras.size())) {
      const Eigen::Isometry3d& T = w.cameras[p.camera].T;
      p.p_B = T * p.p_B;
      p.eye_B = T * p.eye_B;
    }
    p.camera = -1;
    out->push_back(p);
  }
}

Eigen::Matrix<double, 6, 1> FitGeometry::CameraPrecision() const {
  Eigen::Matrix<double, 6, 1> precision;
  precision.head<3>().setConstant(1 / std::pow(DegToRad(options_.camera_sigma_deg), 2));
  precision.tail<3>().setConstant(1 / std::pow(1e-3 * options_.camera_sigma_mm, 2));
  return precision;
}

FitResult FitGeometry::FitWithCameras(const std::vector<FitPoint>& points, Eigen::VectorXd q,
                                      Workspace* w, const std::array<bool, kJoints>* allowed,
                                      bool coarse) const {
  q = Clamp(q);
  const int C = static_cast<int>(w->cameras.size());
  const int P = kJoints + kCam * C;
  const double k = options_.huber_sigmas;
  Residuals& r = w->r;
  std::array<bool, kJoints> free{};

  // Cost, gradient and Gauss-Newton matrix at x (joints absolute, camera increments) for the
  // points Pair left in w; with `points_sq`, the points' part of the cost alone (times 2).
  // A point's row has 12 columns, the joints' and its camera's: the rows are gathered in
  // chunks per camera and each camera's 12 x 12 block summed by one matrix product per chunk
  // (3-4x faster than an outer product per point); with the cameras held, or for a point of
  // no camera, the joints' 6 columns alone, in a chunk of their own.
  constexpr int kChunk = 64, kRow = kJoints + kCam;
  using Chunk = Eigen::Matrix<double, kChunk, kRow>;
  Eigen::MatrixXd H(P, P);
  Eigen::VectorXd g(P);
  std::vector<Chunk> rows(C + 1);
  std::vector<Eigen::Matrix<double, kChunk, 1>> values(C + 1);
  std::vector<int> filled(C + 1);
  std::vector<Eigen::Matrix<double, kRow, kRow>> Hc(C + 1);
  std::vector<Eigen::Matrix<double, kRow, 1>> gc(C + 1);
  bool cameras_free = true;
  auto evaluate = [&](const Eigen::VectorXd& x, double* points_sq) {
    std::vector<Eigen::Matrix3d> R(C);
    for (int c = 0; c < C; ++c) R[c] = RotationFromVector(x.segment<3>(kJoints + kCam * c));
    const size_t n = w->p_B.size();
    w->moved.resize(n);
    for (size_t i = 0; i < n; ++i) {
      const int c = w->camera[i];
      if (c < 0) {
        w->moved[i] = w->p_B[i];
        continue;
      }
      const Eigen::Vector3d& e = w->eye_B[i];
      w->moved[i] = R[c] * (w->p_B[i] - e) + e + x.segment<3>(kJoints + kCam * c + 3);
    }
    Distances(w->moved, w->visual, x.head<kJoints>(), true, &r, w);
    for (int b = 0; b <= C; ++b) {
      Hc[b].setZero();
      gc[b].setZero();
      filled[b] = 0;
    }
    auto flush = [&](int b) {
      const int m = filled[b];
      if (m == 0) return;
      if (b < C) {
        Hc[b].noalias() += rows[b].topRows(m).transpose() * rows[b].topRows(m);
        gc[b].noalias() += rows[b].topRows(m).transpose() * values[b].head(m);
      } else {
        const auto joints = rows[b].topLeftCorner(m, kJoints);
        Hc[b].topLeftCorner<kJoints, kJoints>().noalias() += joints.transpose() * joints;
        gc[b].head<kJoints>().noalias() += joints.transpose() * values[b].head(m);
      }
      filled[b] = 0;
    };
    double sum = 0, slope = 0;
    for (size_t i = 0; i < n; ++i) {
      const double f = HuberResidual(r.d[i] / r.sigma[i], k, &slope);
      sum += f * f;
      const double s = slope / r.sigma[i];
      const int c = w->camera[i];
      const int b = c >= 0 && cameras_free ? c : C;
      auto row = rows[b].row(filled[b]);
      for (int j = 0; j < kJoints; ++j) row[j] = free[j] ? s * r.J[kJoints * i + j] : 0.0;
      if (b < C) {
        const Eigen::Vector3d e = w->eye_B[i] + x.segment<3>(kJoints + kCam * c + 3);
        row.tail<kCam>() = s * CameraJacobian(w->moved[i], e, r.n_B[i]);
      }
      values[b][filled[b]] = f;
      if (++filled[b] == kChunk) flush(b);
    }
    for (int b = 0; b <= C; ++b) flush(b);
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

  // The gates; the coarse fit (the first of a frame, from the nominal rig) opens with one as
  // wide as two sigmas of the stated uncertainty move a point at the views' median range.
  std::vector<double> gates = options_.gates_m;
  if (coarse) {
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
    gates = {std::max(wide, gates.front()), gates.front()};
  }
  const int num_gates = static_cast<int>(gates.size());
  bool paired_all = false;
  Eigen::VectorXd x(P);
  for (int gate = 0; gate < num_gates; ++gate) {
    // A quarter of the points for the coarse and early gates, as the joints-only fit.
    const size_t stride = size_t{1} << std::min(2, coarse ? 2 : num_gates - 1 - gate);
    Pair(points, q, gates[gate], stride, w);
    paired_all = stride == 1;
    Sigmas(*w, q, &r);
    Distances(w->p_B, w->visual, q, true, &r, w);
    const std::array<int, kJoints> informative = Informative(r);
    int num_free = 0;
    for (int j = 0; j < kJoints; ++j) {
      free[j] = informative[j] >= options_.min_informative_points && (!allowed || (*allowed)[j]);
      num_free += free[j];
    }
    if (num_free == 0 || w->p_B.size() < static_cast<size_t>(num_free + kCam * C)) break;
    // In the first gate the joints first with the cameras held (a start's error is mostly the
    // joints', and cameras free from the start would take up part of it), then everything;
    // the later gates start from that balance and fit everything at once.
    x.setZero();
    x.head<kJoints>() = q;
    for (const bool with_cameras : {false, true}) {
      if (!with_cameras && gate > 0) continue;
      cameras_free = with_cameras;
      double cost = evaluate(x, nullptr), lambda = 1e-4;
      for (int evaluations = 1; evaluations < options_.max_evaluations;) {
        Eigen::MatrixXd A = H;
        A.diagonal() += lambda * H.diagonal() + Eigen::VectorXd::Constant(P, 1e-12);
        const Eigen::VectorXd step = -A.ldlt().solve(g);
        if (!step.allFinite()) break;
        const Eigen::MatrixXd H_at_x = H;
        const Eigen::VectorXd g_at_x = g;
        const double trial = evaluate(x + step, nullptr);
        ++evaluations;
        if (trial < cost) {
          x += step;
          // Within 1e-5 of the cost, or steps of 1e-5 of the joints and a micrometre or
          // microradian of the cameras: far inside the noise.
          const bool converged = cost - trial < 1e-5 * cost ||
                                 (step.head<kJoints>().norm() < 1e-5 * (1e-3 + q.norm()) &&
                                  step.tail(P - kJoints).lpNorm<Eigen::Infinity>() < 1e-6);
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
    q = Clamp(x.head<kJoints>());
  }

  FitResult out;
  out.q_rad = q;
  out.sigma_rad.fill(std::numeric_limits<double>::infinity());
  if (coarse) return out;
  // The covariance at the last gate's pairing: s^2 H^-1 over the free joints and the cameras
  // (the prior included), so that a joint's sigma carries the cameras' uncertainty.
  if (!paired_all) Pair(points, q, options_.gates_m.back(), 1, w);
  Sigmas(*w, q, &r);
  Distances(w->p_B, w->visual, q, true, &r, w);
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
