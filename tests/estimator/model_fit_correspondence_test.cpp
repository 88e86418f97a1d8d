#include <gtest/gtest.h>

#include <algorithm>

#include "core/units.h"
#include "estimator/internal/camera_fit.h"
#include "robots/urdf.h"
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

// A noise-free frame at q collected with camera refinement and paired within the last gate,
// camera 0 corrected by 0.01 deg and 0.1 mm.
void PairWithASmallCorrection(const FitGeometry& g, const Eigen::VectorXd& q, Workspace* w) {
  ASSERT_TRUE(g.options().refine_cameras);
  g.Collect(cylpose::testing::NoiseFreeFrame(q), w);
  ASSERT_GE(w->cameras.size(), 1u);
  Eigen::Matrix<double, 6, 1> xi;
  xi << DegToRad(0.01), 0, 0, 0, 1e-4, 0;
  w->cameras[0].T = IncrementAbout(xi, w->cameras[0].eye);
  g.Pair(w->points, q, g.options().gates_m.back(), 1, w);
}

// A correction too small to matter (0.01 deg, 0.1 mm: the noise moves a point by millimetres)
// on one camera: Unrefine's pairing through the nominal rig, made from the corrected pairing, is
// the one Pair makes through the nominal rig but for the few points on a gate's or a surface's
// edge that 0.1 mm moves across it. Allowed: 1 % of the pairs differing (the test frame has a
// few hundred silhouette points grazing the surfaces within a millimetre of the gate).
TEST(Correspondence, UnrefineGivesThePairingOfTheNominalRig) {
  const FitGeometry& g = cylpose::testing::Ur5Geometry();
  const Eigen::VectorXd q = cylpose::testing::ModelFitPosture();
  Workspace w;
  ASSERT_NO_FATAL_FAILURE(PairWithASmallCorrection(g, q, &w));
  const double gate = g.options().gates_m.back();
  w.cameras.clear();
  g.Unrefine(w.points, q, &w);
  const std::vector<int> source = w.source, visual = w.visual;
  const std::array<int, 4> paired = w.paired;
  for (size_t k = 0; k < source.size(); ++k) {
    ASSERT_EQ(w.p_B[k], w.points[source[k]].p_B);  // back where its camera saw it
    ASSERT_EQ(w.camera[k], -1);
  }
  g.Pair(w.points, q, gate, 1, &w);
  std::vector<int> nominal(w.points.size(), -1);
  for (size_t k = 0; k < w.source.size(); ++k) nominal[w.source[k]] = w.visual[k];
  size_t differ = 0;
  for (size_t k = 0; k < source.size(); ++k) differ += nominal[source[k]] != visual[k];
  differ += w.source.size() > source.size() ? w.source.size() - source.size() : 0;
  EXPECT_LE(differ, 0.01 * w.source.size());
  for (int paint = 0; paint < 4; ++paint) {
    EXPECT_NEAR(paired[paint], w.paired[paint], 0.01 * w.paired[paint] + 1) << "paint " << paint;
  }
}

// Unrefine's rule for a point the corrected pairing put on a moved surface: kept, with that
// surface, exactly where its distance to it at q is within the gate (Distances: the scalar
// distance; Unrefine takes a primitive's four points at a time, and must decide as it does, bit
// for bit). The points are moved after the corrected pairing by up to two gates each way along
// x, so that both outcomes are common.
TEST(Correspondence, UnrefineKeepsAKnownSurfacesPointExactlyWhereItIsWithinTheGate) {
  const FitGeometry& g = cylpose::testing::Ur5Geometry();
  const Eigen::VectorXd q = cylpose::testing::ModelFitPosture();
  Workspace w;
  ASSERT_NO_FATAL_FAILURE(PairWithASmallCorrection(g, q, &w));
  const double gate = g.options().gates_m.back();
  for (size_t i = 0; i < w.points.size(); ++i) {
    w.points[i].p_B.x() += 2 * gate * (static_cast<double>(i % 64) / 32.0 - 1.0);
  }
  std::vector<int> known(w.points.size(), -1);
  for (size_t k = 0; k < w.source.size(); ++k) {
    const std::array<bool, kJoints>& moved_by = g.masks()[g.MaskOf(w.visual[k])];
    if (std::find(moved_by.begin(), moved_by.end(), true) != moved_by.end()) {
      known[w.source[k]] = w.visual[k];
    }
  }
  w.cameras.clear();
  g.Unrefine(w.points, q, &w);
  std::vector<int> unrefined(w.points.size(), -1);
  for (size_t k = 0; k < w.source.size(); ++k) unrefined[w.source[k]] = w.visual[k];
  std::vector<Eigen::Vector3d> p_B;
  std::vector<int> visual;
  std::vector<size_t> index;
  for (size_t i = 0; i < known.size(); ++i) {
    if (known[i] < 0) continue;
    p_B.push_back(w.points[i].p_B);
    visual.push_back(known[i]);
    index.push_back(i);
  }
  Residuals r;
  g.Distances(p_B, visual, q, Derivatives::kNone, &r);
  int kept = 0, dropped = 0, wrong = 0;
  for (size_t k = 0; k < index.size(); ++k) {
    const bool within = std::abs(r.d[k]) < gate;
    (within ? kept : dropped) += 1;
    wrong += unrefined[index[k]] != (within ? visual[k] : -1);
  }
  EXPECT_EQ(wrong, 0) << kept << " within the gate, " << dropped << " beyond";
  EXPECT_GT(kept, 1000);  // both outcomes tested
  EXPECT_GT(dropped, 100);
}

// The start's estimate from Collect's crop is the estimate from the clouds, field for field: the
// same painted returns in the same order, with the same paints. A crop of other colours or of
// another box is not taken for the options' own.
TEST(Correspondence, TheStartFromCollectsCropIsTheStartFromTheClouds) {
  const FitGeometry& g = cylpose::testing::Ur5Geometry();
  const Observation frame = cylpose::testing::NoiseFreeFrame(cylpose::testing::ModelFitPosture());
  Workspace w;
  g.Collect(frame, &w);
  EstimatorOptions o = g.options().start;
  ASSERT_EQ(o.implementation, Implementation::kFast);
  size_t returns = 0;
  for (const auto& view : w.crop.views) returns += view.size();
  EXPECT_GT(returns, 1000u);
  auto same = [](const JointEstimate& a, const JointEstimate& b) {
    for (int j = 0; j < kPaperJoints; ++j) {
      EXPECT_EQ(a.status[j], b.status[j]);
      if (a.status[j] != JointStatus::kUnmeasurable) {
        EXPECT_EQ(a.q_deg[j], b.q_deg[j]);
      }
    }
    for (PaperLink l : kAllPaperLinks) {
      EXPECT_EQ(a.cluster_points[l], b.cluster_points[l]);
      EXPECT_EQ(a.filtered_points[l], b.filtered_points[l]);
      EXPECT_EQ(a.cylinders[l].valid, b.cylinders[l].valid);
      EXPECT_EQ(a.cylinders[l].point_B, b.cylinders[l].point_B);
      EXPECT_EQ(a.cylinders[l].axis_B, b.cylinders[l].axis_B);
      EXPECT_EQ(a.cylinders[l].radius_m, b.cylinders[l].radius_m);
    }
  };
  const JointEstimate from_clouds = Estimate(frame, o);
  EXPECT_GT(from_clouds.cluster_points[PaperLink::kShoulder], 100);
  same(EstimateFromCrop(frame, o, &w.crop), from_clouds);
  EstimatorOptions other_colours = o;
  other_colours.colour.min_value = 0.6;  // the shaded side of each link no longer painted
  EXPECT_FALSE(w.crop.Of(other_colours, frame.views.size()));
  const JointEstimate strict = Estimate(frame, other_colours);
  EXPECT_LT(strict.cluster_points[PaperLink::kShoulder],
            from_clouds.cluster_points[PaperLink::kShoulder]);  // not an idle change
  same(EstimateFromCrop(frame, other_colours, &w.crop), strict);
  o.crop_min_m.z() += 0.3;  // a box the crop was not made with: the clouds are read
  same(EstimateFromCrop(frame, o, &w.crop), Estimate(frame, o));
  EXPECT_FALSE(w.crop.Of(o, frame.views.size()));
}

// Pair pairs what Nearest, one point and one candidate at a time, pairs: the same points with
// the same surfaces, in the same order, with and without camera refinement (a camera off by
// a small correction), every point or every third, on the cylinder UR5 and on the detailed one
// (meshes: their fields sampled four points at a time, their boxes skipped as Nearest skips
// them).
TEST(Correspondence, PairIsNearestPointByPoint) {
  const FitGeometry& cylinders = cylpose::testing::Ur5Geometry();
  static const robots::KinematicModel detailed_model(
      robots::ParseUrdfFile(robots::ShippedUrdfPath("ur5_detailed")));
  const FitGeometry meshes(detailed_model, ModelFitOptions{});
  const Eigen::VectorXd q = cylpose::testing::ModelFitPosture();
  const Observation frame = cylpose::testing::NoiseFreeFrame(q);
  for (const FitGeometry* g : {&cylinders, &meshes}) {
    Workspace w;
    g->Collect(frame, &w);
    ASSERT_GE(w.cameras.size(), 1u);
    Eigen::Matrix<double, 6, 1> xi;
    xi << DegToRad(0.5), 0, DegToRad(-0.3), 0.004, 0, -0.002;
    w.cameras[0].T = IncrementAbout(xi, w.cameras[0].eye);
    const std::vector<CameraState> cameras = w.cameras;
    for (bool refine : {true, false}) {
      w.cameras = refine ? cameras : std::vector<CameraState>{};
      for (size_t stride : {size_t{1}, size_t{3}}) {
        const double gate = g->options().gates_m.front();
        const std::vector<Eigen::Isometry3d> X_GB = g->GeometryFromBase(g->model().LinkPoses(q));
        std::vector<int> source, visual;
        for (size_t i = 0; i < w.points.size(); i += stride) {
          const FitPoint& p = w.points[i];
          const bool corrected = refine && p.camera >= 0;
          const Eigen::Vector3d p_B = corrected ? w.cameras[p.camera].T * p.p_B : p.p_B;
          double d = 0, d_static = 0;
          const std::vector<int>& candidates =
              refine ? g->SurfacesOfPaint(p.paint) : g->MovedSurfacesOfPaint(p.paint);
          const int v = g->Nearest(candidates, X_GB, p_B, &d, gate);
          if (v < 0) continue;
          if (!refine && p.paint == kUnpainted &&
              g->Nearest(g->StaticSurfaces(), X_GB, p_B, &d_static, d) >= 0) {
            continue;
          }
          source.push_back(static_cast<int>(i));
          visual.push_back(v);
        }
        g->Pair(w.points, q, gate, stride, &w);
        EXPECT_GT(source.size(), 1000 / stride);
        EXPECT_EQ(w.source, source) << (refine ? "refined" : "nominal") << " stride " << stride;
        EXPECT_EQ(w.visual, visual) << (refine ? "refined" : "nominal") << " stride " << stride;
      }
    }
  }
}

TEST(Correspondence, AnEmptyObservationCollectsNothing) {
  const FitGeometry& g = cylpose::testing::Ur5Geometry();
  Workspace w;
  g.Collect(Observation{}, &w);
  EXPECT_TRUE(w.points.empty());
}

}  // namespace
}  // namespace cylpose::estimator::model_fit
