#pragma once
// The cylinder a painted cluster's wall describes, after RANSAC: a painted link is not all
// cylinder wall (collars flare where a tube meets its housings, a forearm tapers, caps and
// fillets round its ends), and a least-squares fit over every RANSAC inlier (5 cm of slack, the
// PCL tutorial's) tilts the axis towards whichever of those parts the cameras see. Here the
// points are trimmed to those within a few robust sigmas of the surface and the axis refitted to
// them, as a cone (radius linear along the axis, which a cylinder is with slope 0) so that a
// tapering tube seen from one side does not tilt it either; three rounds. Both implementations
// call it after their RANSAC, so that they compute the same method. Internal to estimator/.

#include <vector>

#include <Eigen/Core>

#include "core/joint_estimate.h"

namespace cylpose::estimator {

struct WallFitOptions {
  double trim_sigmas{2.5};   // kept: |radial residual| below this many robust sigmas ...
  double min_trim_m{0.001};  // ... or this, whichever is larger
  int rounds{3};
  bool cone{true};     // fit the radius's slope along the axis too
  int min_points{20};  // fewer kept: the RANSAC fit is returned as it was
};

// A cone about an axis: radius + slope t at t = (p - point) . axis; slope 0 is a cylinder.
struct Cone {
  Eigen::Vector3d point{Eigen::Vector3d::Zero()}, axis{Eigen::Vector3d::UnitZ()};  // axis unit
  double radius{0}, slope{0};

  // Distance from the axis minus the radius there.
  double Residual(const Eigen::Vector3f& p) const;
};

// Levenberg-Marquardt on the squared residuals of points[kept]: the axis moved and turned, the
// radius and, with `cone`, the slope (else held at 0). Also the RANSAC fit's refinement
// (estimator/internal/cylinder_ransac.cpp).
Cone Refine(const Cone& start, const std::vector<Eigen::Vector3f>& points,
            const std::vector<int>& kept, bool cone);

// Refine with its passes built for the baseline x86-64 alone, whatever the CPU: the test that
// the AVX2 build Refine takes on this machine gives the same bits.
Cone RefineOnBaseline(const Cone& start, const std::vector<Eigen::Vector3f>& points,
                      const std::vector<int>& kept, bool cone);

// out[i] = |m.Residual(points[i])| for every point, the same values, four points at a time.
void AbsResiduals(const Cone& m, const std::vector<Eigen::Vector3f>& points,
                  std::vector<double>& out);

// The k-th smallest (from 0) of `values`, each in [0, bound), k < values.size(): the value
// std::nth_element puts at k, found by a histogram and nth_element within one bin of it.
double KthSmallest(const std::vector<double>& values, size_t k, double bound,
                   std::vector<double>* scratch);

// `start` refitted to the wall among `points` (the whole cluster); `start` itself when it is
// invalid or too few points stay.
CylinderFit FitToWall(const std::vector<Eigen::Vector3f>& points, const CylinderFit& start,
                      const WallFitOptions& options = {});

}  // namespace cylpose::estimator
