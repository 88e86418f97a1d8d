#include <algorithm>
#include <limits>

#include <unsupported/Eigen/LevenbergMarquardt>

#include "estimator/internal/model_fit_geometry.h"

namespace cylpose::estimator::model_fit {
namespace {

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

// Levenberg-Marquardt over the joints in `free`, the others held.
struct Problem : Eigen::DenseFunctor<double> {
  using QRSolver = ReusedQr;
  const FitGeometry& impl;
  const Workspace& w;
  Eigen::VectorXd q;
  std::vector<int> free;
  Residuals& r;

  Problem(const FitGeometry& i, Workspace* workspace, Eigen::VectorXd q0, std::vector<int> f)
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
    impl.Distances(w.p_B, w.visual, Full(x), false, &r, &w);
    double slope = 0;
    for (size_t i = 0; i < r.d.size(); ++i) {
      f[static_cast<Eigen::Index>(i)] =
          HuberResidual(r.d[i] / r.sigma[i], impl.options().huber_sigmas, &slope);
    }
    return 0;
  }
  int df(const Eigen::VectorXd& x, Eigen::MatrixXd& fjac) {
    impl.Distances(w.p_B, w.visual, Full(x), true, &r, &w);
    double slope = 0;
    for (size_t i = 0; i < r.d.size(); ++i) {
      HuberResidual(r.d[i] / r.sigma[i], impl.options().huber_sigmas, &slope);
      for (size_t k = 0; k < free.size(); ++k) {
        fjac(static_cast<Eigen::Index>(i), static_cast<Eigen::Index>(k)) =
            slope * r.J[kJoints * i + free[k]] / r.sigma[i];
      }
    }
    return 0;
  }
};

}  // namespace

FitResult FitGeometry::Fit(const std::vector<FitPoint>& points, Eigen::VectorXd q, Workspace* w,
                           const std::array<bool, kJoints>* allowed, Gates gates,
                           bool cameras) const {
  const bool coarse = gates == Gates::kCoarse;
  if (cameras && !w->cameras.empty()) return FitWithCameras(points, q, w, allowed, coarse);
  q = Clamp(q);
  const std::vector<Eigen::Vector3d>& p_B = w->p_B;
  Residuals& r = w->r;
  std::vector<int> free;
  const int num_gates = static_cast<int>(options_.gates_m.size());
  bool paired_all = false;
  for (int g = gates == Gates::kLast ? num_gates - 1 : 0; g < (coarse ? 1 : num_gates); ++g) {
    // The early gates correct the start's errors, which a quarter of the points determine as
    // well as all of them; the last one uses every point.
    const double gate = options_.gates_m[g];
    const size_t stride = size_t{1} << std::min(2, num_gates - 1 - g);
    Pair(points, q, gate, stride, w);
    paired_all = stride == 1;
    Sigmas(*w, q, &r);
    Distances(p_B, w->visual, q, true, &r, w);
    const std::array<int, kJoints> informative = Informative(r);
    free.clear();
    for (int j = 0; j < kJoints; ++j) {
      if (informative[j] >= options_.min_informative_points && (!allowed || (*allowed)[j])) {
        free.push_back(j);
      }
    }
    if (free.empty() || p_B.size() < free.size()) break;
    Problem problem(*this, w, q, free);
    Eigen::VectorXd x(free.size());
    for (size_t k = 0; k < free.size(); ++k) x[k] = q[free[k]];
    Eigen::LevenbergMarquardt<Problem> lm(problem);
    lm.setMaxfev(options_.max_evaluations);
    // Relative steps and cost reductions below 1e-5 are far inside the noise: 1e-5 of a
    // joint vector of about a radian is 6e-4 degrees.
    lm.setXtol(1e-5);
    lm.setFtol(1e-5);
    lm.minimize(x);
    q = Clamp(problem.Full(x));
  }

  if (coarse) {
    FitResult out;
    out.q_rad = q;
    out.sigma_rad.fill(std::numeric_limits<double>::infinity());
    return out;
  }
  // The covariance at the last gate's pairing (every point; made again if the gates stopped
  // early): s^2 (J^T J)^-1 over the free joints, J and the residuals robustified as the fit
  // saw them.
  if (!paired_all) Pair(points, q, options_.gates_m.back(), 1, w);
  Sigmas(*w, q, &r);
  Distances(p_B, w->visual, q, true, &r, w);
  FitResult out;
  out.q_rad = q;
  out.informative = Informative(r);
  free.clear();
  for (int j = 0; j < kJoints; ++j) {
    if (out.informative[j] >= options_.min_informative_points) free.push_back(j);
  }
  const int n = static_cast<int>(p_B.size()), m = static_cast<int>(free.size());
  std::array<double, kJoints>& sigma_rad = out.sigma_rad;
  sigma_rad.fill(std::numeric_limits<double>::infinity());
  if (m > 0 && n > m) {
    Eigen::MatrixXd H = Eigen::MatrixXd::Zero(m, m);
    Eigen::VectorXd row(m);
    double sum_sq = 0, slope = 0;
    for (int i = 0; i < n; ++i) {
      const double f = HuberResidual(r.d[i] / r.sigma[i], options_.huber_sigmas, &slope);
      sum_sq += f * f;
      for (int k = 0; k < m; ++k) row[k] = slope * r.J[kJoints * i + free[k]] / r.sigma[i];
      H.selfadjointView<Eigen::Lower>().rankUpdate(row);
    }
    H = H.selfadjointView<Eigen::Lower>();
    const Eigen::LDLT<Eigen::MatrixXd> ldlt(H);
    if (ldlt.info() == Eigen::Success && ldlt.isPositive()) {
      const Eigen::MatrixXd cov = (sum_sq / (n - m)) * ldlt.solve(Eigen::MatrixXd::Identity(m, m));
      for (int k = 0; k < m; ++k) {
        if (cov(k, k) > 0 && std::isfinite(cov(k, k))) sigma_rad[free[k]] = std::sqrt(cov(k, k));
      }
    }
  }
  return out;
}

}  // namespace cylpose::estimator::model_fit
