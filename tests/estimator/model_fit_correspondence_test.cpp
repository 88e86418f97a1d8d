#include <gtest/gtest.h>

#include "tests/support/model_fit_frames.h"

namespace cylpose::estimator::model_fit {
namespace {

// A noise-free frame: the painted points collected are the three painted links', and paired at
// the true posture within the last gate (8 mm) nearly all of them find their link. The rest are
// silhouette pixels whose ray grazed the polygonal surface.
TEST(Correspondence, PaintedPointsPairWithTheirLinksAtTheTruth) {
  const FitGeometry& g = cylpose::testing::Ur5Geometry();
  const Eigen::VectorXd q = cylpose::testing::ModelFitPosture();
  Workspace w;
  g.Collect(cylpose::testing::NoiseFreeFrame(q), &w);
  std::array<int, 4> collected{};
  for (const FitPoint& p : w.points) ++collected[p.paint];
  for (int paint = 0; paint < kUnpainted; ++paint) {
    EXPECT_GT(collected[paint], 300) << "paint " << paint;
    EXPECT_LE(collected[paint], g.options().max_points_per_paint) << "paint " << paint;
  }
  // The unpainted ones thinned to the quota, the static visuals' (the cameras' anchors, kept
  // with camera refinement) to the quota too.
  EXPECT_LE(w.num_anchors, static_cast<size_t>(g.options().max_unpainted_points));
  EXPECT_LE(collected[kUnpainted] - static_cast<int>(w.num_anchors),
            g.options().max_unpainted_points);
  if (g.options().refine_cameras) {
    EXPECT_GT(w.num_anchors, 100u);  // the pedestal is in view
  }
  g.Pair(w.points, q, g.options().gates_m.back(), 1, &w);
  for (int paint = 0; paint < kUnpainted; ++paint) {
    EXPECT_GE(w.paired[paint], 0.97 * collected[paint]) << "paint " << paint;
  }
  // Every other point (stride 2) for a coarse gate: half of them, as many paired.
  const int all_paired = w.paired[0];
  g.Pair(w.points, q, g.options().gates_m.back(), 2, &w);
  EXPECT_NEAR(w.paired[0], all_paired / 2.0, 0.02 * all_paired);
}

TEST(Correspondence, AnEmptyObservationCollectsNothing) {
  const FitGeometry& g = cylpose::testing::Ur5Geometry();
  Workspace w;
  g.Collect(Observation{}, &w);
  EXPECT_TRUE(w.points.empty());
}

}  // namespace
}  // namespace cylpose::estimator::model_fit
