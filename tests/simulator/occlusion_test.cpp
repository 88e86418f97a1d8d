// Occlusion on demand: the link-only count is the renderer's truth, and drawn occluders meet
// their band, deterministically.
#include "simulator/occlusion_sampler.h"

#include <gtest/gtest.h>

#include "simulator/rig.h"
#include "tests/support/one_cylinder.h"
#include "tests/support/ur5.h"

namespace cylpose::simulator {
namespace {

using cylpose::testing::Posture;
using cylpose::testing::Ur5;

// The search may only call a draw in band if the rendered frame says so: the link-only count
// must be RenderView's own, pixel for pixel, with and without occluders, in both views.
TEST(Occlusion, LinkVisibilityIsTheRenderedTruth) {
  SimulatorOptions options;
  options.seed = 5;
  Simulator sim(Ur5(), PaperRig(), options);
  Eigen::Isometry3d X_BF = Eigen::Isometry3d::Identity();
  X_BF.translation() = Eigen::Vector3d(0.1, -0.7, -0.7);
  const std::vector<Occluder> person = HumanOperator(X_BF);
  for (const std::vector<Occluder>& occluders : {std::vector<Occluder>{}, person}) {
    const Eigen::VectorXd q = Posture(60, -70, 40);
    const RenderedFrame frame = sim.Render(3, q, occluders);
    for (PaperLink link : kAllPaperLinks) {
      const FrameTruth t = sim.LinkVisibility(3, q, occluders, link);
      for (size_t c = 0; c < t.views.size(); ++c) {
        EXPECT_EQ(t.views[c][link].visible_pixels, frame.truth.views[c][link].visible_pixels)
            << "link " << Number(link) << " camera " << c;
        EXPECT_EQ(t.views[c][link].alone_pixels, frame.truth.views[c][link].alone_pixels)
            << "link " << Number(link) << " camera " << c;
      }
      EXPECT_EQ(t.links[link].visible_fraction, frame.truth.links[link].visible_fraction);
    }
  }
}

// Bands across the range, for each painted link and several postures, of the share the
// occluders hide (link 2 shows at most half of itself unoccluded, so visible-fraction bands
// above that are out of reach; see ABandAboveWhatThePostureShowsIsNotFound): every draw found
// is in its band when the frame is rendered with it, and the same seed draws the same occluders.
TEST(Occlusion, DrawsMeetTheirBandInTheRenderedFrame) {
  SimulatorOptions options;
  options.seed = 2;
  Simulator sim(Ur5(), PaperRig(), options);
  const std::vector<Eigen::Vector3d> paint = PaintColours(sim.scene());
  ASSERT_EQ(paint.size(), 3u);
  const std::vector<Eigen::VectorXd> postures = {Posture(30, -100, 60), Posture(-45, -60, 20),
                                                 Posture(70, -120, 80)};
  const double bands[][2] = {{0.0, 0.2}, {0.4, 0.6}, {0.8, 0.95}};
  int frame = 0;
  for (PaperLink link : kPaintedLinks) {
    for (const auto& band : bands) {
      const Eigen::VectorXd& q = postures[frame % postures.size()];
      OcclusionTarget target;
      target.link = link;
      target.measure = OcclusionTarget::Measure::kOccludedFraction;
      target.lo = band[0];
      target.hi = band[1];
      target.confusers = 0.5;
      target.seed = 17;
      const OcclusionDraw draw = DrawOcclusion(sim, frame, q, target, {}, paint);
      ASSERT_TRUE(draw.found) << "link " << Number(link) << " band " << band[0] << "-" << band[1]
                              << " after " << draw.tries << " tries";
      const RenderedFrame bare = sim.Render(frame, q);
      const RenderedFrame rendered = sim.Render(frame, q, draw.occluders);
      EXPECT_EQ(rendered.truth.links[link].visible_fraction, draw.visible_fraction);
      const double hidden = 1 - static_cast<double>(rendered.truth.links[link].visible_pixels) /
                                    bare.truth.links[link].visible_pixels;
      EXPECT_EQ(hidden, draw.occluded_fraction);
      EXPECT_GE(hidden, band[0]);
      EXPECT_LE(hidden, band[1]);
      const OcclusionDraw again = DrawOcclusion(sim, frame, q, target, {}, paint);
      ASSERT_EQ(again.occluders.size(), draw.occluders.size());
      for (size_t k = 0; k < draw.occluders.size(); ++k) {
        EXPECT_TRUE(again.occluders[k].X_BO.isApprox(draw.occluders[k].X_BO, 0));
        EXPECT_EQ(again.occluders[k].rgb, draw.occluders[k].rgb);
      }
      ++frame;
    }
  }
}

// A link no camera sees has visible fraction 0 whatever is drawn: a band above 0 is never met,
// and the search says so at once, without drawing.
TEST(Occlusion, ABandNoDrawCanMeetIsNotFound) {
  const robots::KinematicModel model = cylpose::testing::OneCylinder();
  Rig rig;
  RigCamera camera;
  camera.name = "away";
  camera.X_BC =
      LookAt(Eigen::Vector3d(2, 0, 0), Eigen::Vector3d(4, 0, 0), Eigen::Vector3d::UnitZ());
  rig.cameras.push_back(camera);
  Simulator sim(model, rig, SimulatorOptions{});
  OcclusionTarget target;
  target.link = PaperLink::kUpperArm;
  target.lo = 0.4;
  target.hi = 0.8;
  target.max_tries = 50;
  const OcclusionDraw draw = DrawOcclusion(sim, 0, Eigen::VectorXd::Zero(0), target, {}, {});
  EXPECT_FALSE(draw.found);
  EXPECT_EQ(draw.tries, 0);
  EXPECT_TRUE(draw.occluders.empty());
}

// Link 2 of the UR5 at (30, -100, 60) shows 0.35 of itself with nothing in the way (measured by
// LinkVisibility; its inner half is in link 1's housing): no occluder can raise that to 0.6.
TEST(Occlusion, ABandAboveWhatThePostureShowsIsNotFound) {
  SimulatorOptions options;
  options.seed = 2;
  Simulator sim(Ur5(), PaperRig(), options);
  const Eigen::VectorXd q = Posture(30, -100, 60);
  ASSERT_LT(sim.LinkVisibility(0, q, {}, PaperLink::kShoulder)
                .links[PaperLink::kShoulder]
                .visible_fraction,
            0.5);
  OcclusionTarget target;
  target.link = PaperLink::kShoulder;
  target.lo = 0.6;
  target.hi = 1.0;
  target.max_tries = 300;
  EXPECT_FALSE(DrawOcclusion(sim, 0, q, target, {}, PaintColours(sim.scene())).found);
  target.lo = 0.1;  // while a band below it is met
  target.hi = 0.3;
  EXPECT_TRUE(DrawOcclusion(sim, 0, q, target, {}, PaintColours(sim.scene())).found);
}

}  // namespace
}  // namespace cylpose::simulator
