// The colour a Kinect v2 delivers in the lab (ColourOptions): registration from a colour camera
// beside the depth camera, glossy highlights, shadows, per-frame gains, paint that is not
// uniform; and, with all of it off, the bytes the renderer gave before it existed.
#include <cmath>
#include <cstdint>
#include <memory>
#include <random>
#include <vector>

#include <gtest/gtest.h>
#include <pcl/point_cloud.h>
#include <pcl/point_types.h>

#include "core/error.h"
#include "core/units.h"
#include "robots/kinematic_model.h"
#include "robots/urdf.h"
#include "simulator/internal/lab_colour.h"
#include "simulator/rig.h"
#include "simulator/scene.h"
#include "simulator/view_renderer.h"
#include "tests/support/ur5_view.h"

namespace cylpose::simulator {
namespace {

// The UR5 from camera 1 (tests/support/ur5_view.h) through a Kinect v2 with `colour`, its noise
// off unless asked for.
struct World : testing::Ur5View {
  using Ur5View::Ur5View;
  RenderedView Render(const ColourOptions& colour, bool noise = false, int frame = 7,
                      int camera = 0) const {
    SensorModel s = KinectV2Sensor();
    if (!noise) s.noise = NoiseOptions::None();
    s.colour = colour;
    return Ur5View::Render(s, frame, camera);
  }
};

std::uint64_t Hash(const RenderedView& v) {
  std::uint64_t h = 1469598103934665603ULL;
  auto add = [&](const std::uint8_t* p, size_t n) {
    for (size_t i = 0; i < n; ++i) h = (h ^ p[i]) * 1099511628211ULL;
  };
  add(reinterpret_cast<const std::uint8_t*>(v.depth_mm.data()), 2 * v.depth_mm.size());
  add(v.rgb.data(), v.rgb.size());
  add(v.label.data(), v.label.size());
  return h;
}

// The largest difference of pixel i's three channels between two views.
int ChannelDiff(const RenderedView& a, const RenderedView& b, size_t i) {
  int diff = 0;
  for (int k = 0; k < 3; ++k) diff = std::max(diff, std::abs(a.rgb[3 * i + k] - b.rgb[3 * i + k]));
  return diff;
}

bool IsRobot(std::uint8_t label) { return label >= 1 && label <= 10; }

TEST(Colour, EveryArtefactOffGivesTheBytesOfTheRendererBeforeThem) {
  // The hash of this view (Kinect v2 noise, seed 3, frame 7) as the renderer of commit 42a52b8
  // gave it, before ColourOptions existed, the robot tessellated as it then was; and with the
  // robot's exact shapes (session 33). A change that moves either changes every dataset.
  SceneOptions tessellated;
  tessellated.exact_primitives = false;
  EXPECT_EQ(Hash(World(tessellated).Render(ColourOptions{}, true)), 0x9ff4afae702a5372ULL);
  EXPECT_EQ(Hash(World().Render(ColourOptions{}, true)), 0x2e9c5afb7e4be5d2ULL);
}

// Without the colour camera's registration a point's colour is its own pixel's, sky (black)
// included, and the point is NaN exactly where the depth image has no return: the row pass
// writes each point whole, colour and all.
TEST(Colour, WithoutRegistrationEachPointHasItsPixelsColour) {
  const RenderedView v = World().Render(ColourOptions{}, true);
  int returns = 0;
  for (size_t i = 0; i < v.label.size(); ++i) {
    const pcl::PointXYZRGB& p = v.cloud->points[i];
    ASSERT_EQ(p.r, v.rgb[3 * i]) << i;
    ASSERT_EQ(p.g, v.rgb[3 * i + 1]) << i;
    ASSERT_EQ(p.b, v.rgb[3 * i + 2]) << i;
    ASSERT_EQ(p.a, 255) << i;
    ASSERT_EQ(std::isnan(p.z), v.depth_mm[i] == 0) << i;
    returns += v.depth_mm[i] != 0;
  }
  // Both kinds are tested: 39,420 of the 217,088 pixels return (the arm and the nearer floor).
  EXPECT_GT(returns, 10000);
}

// The largest colour-camera parallax in this view: fx b / z at the nearest return.
double MaxParallaxPx(const World& world, const RenderedView& v, double baseline_m) {
  float nearest = 1e9f;
  for (const auto& p : v.cloud->points) {
    if (p.z > 0) nearest = std::min(nearest, p.z);
  }
  return world.rig.cameras[0].sensor.intrinsics.fx_px * baseline_m / nearest;
}

// Whether pixel i of a W-wide view has a depth jump of more than `jump_m` within `reach` pixels
// along its row.
bool NearRowEdge(const RenderedView& v, int W, int i, int reach, float jump_m) {
  const int u = i % W;
  const float z = v.cloud->points[i].z;
  for (int d = -reach; d <= reach; ++d) {
    if (u + d < 0 || u + d >= W) continue;
    const float other = v.cloud->points[i + d].z;
    if (!(other > 0) || std::abs(other - z) > jump_m) return true;
  }
  return false;
}

// Registration without error: a return keeps its own surface's colour, except within the
// parallax of a depth edge, where the colour camera sees the other side's.
TEST(Colour, RegistrationGivesTheOtherSurfacesColourOnlyNearDepthEdges) {
  const World world;
  const RenderedView plain = world.Render(ColourOptions{});
  ColourOptions colour;
  colour.registration = true;
  colour.registration_error_px = 0;
  const RenderedView registered = world.Render(colour);
  const int W = world.width();
  // Noise-free: a neighbour on the same surface differs by a few levels of shading; another
  // surface (paint, floor) by far more.
  constexpr int kOtherSurface = 40;
  const int reach = static_cast<int>(std::ceil(MaxParallaxPx(world, plain, 0.052))) + 2;
  int returns = 0, other = 0;
  for (size_t i = 0; i < plain.label.size(); ++i) {
    const bool has_return = plain.cloud->points[i].z > 0;
    if (!has_return) {  // no depth, no registered colour
      EXPECT_EQ(registered.rgb[3 * i] + registered.rgb[3 * i + 1] + registered.rgb[3 * i + 2], 0);
      continue;
    }
    ++returns;
    if (ChannelDiff(plain, registered, i) <= kOtherSurface) continue;
    ++other;
    EXPECT_TRUE(NearRowEdge(plain, W, static_cast<int>(i), reach, 0.05f)) << "pixel " << i;
  }
  // Some returns beside the links' edges take another surface's colour; few of all.
  EXPECT_GT(other, 20);
  EXPECT_LT(other, returns / 20);
}

// A registration offset moves colour across more edges than none, in every camera.
TEST(Colour, ARegistrationOffsetMovesColourAcrossEdges) {
  const World world;
  const RenderedView plain = world.Render(ColourOptions{});
  ColourOptions exact, offset;
  exact.registration = offset.registration = true;
  exact.registration_error_px = 0;
  offset.registration_error_px = 3;  // per camera N(0, 3 px) per axis: both under 0.5 px in
                                     // all four cameras has probability 1e-7
  int with_exact = 0, with_offset = 0;
  for (int camera = 0; camera < 4; ++camera) {
    const RenderedView a = world.Render(exact, false, 7, camera);
    const RenderedView b = world.Render(offset, false, 7, camera);
    for (size_t i = 0; i < plain.label.size(); ++i) {
      for (const auto* v : {&a, &b}) {
        if (plain.cloud->points[i].z > 0 && ChannelDiff(plain, *v, i) > 40) {
          ++(v == &a ? with_exact : with_offset);
        }
      }
    }
  }
  EXPECT_GT(with_offset, 2 * with_exact);
}

// Shadows take light away and never add it; the floor is not shadowed.
TEST(Colour, ShadowsOnlyDarkenTheRobot) {
  const World world;
  const RenderedView plain = world.Render(ColourOptions{});
  ColourOptions colour;
  colour.shadows = true;
  const RenderedView shadowed = world.Render(colour);
  int darker = 0;
  for (size_t i = 0; i < plain.label.size(); ++i) {
    int sum_plain = 0, sum_shadowed = 0;
    for (int k = 0; k < 3; ++k) {
      EXPECT_LE(shadowed.rgb[3 * i + k], plain.rgb[3 * i + k]) << "pixel " << i;
      sum_plain += plain.rgb[3 * i + k];
      sum_shadowed += shadowed.rgb[3 * i + k];
    }
    if (sum_shadowed == sum_plain) continue;
    EXPECT_TRUE(IsRobot(plain.label[i])) << "pixel " << i << " label " << int{plain.label[i]};
    ++darker;
  }
  // The folded arm's links shade each other under the light from above.
  EXPECT_GT(darker, 100);
  EXPECT_EQ(shadowed.depth_mm, plain.depth_mm);  // colour only
}

// A highlight is white light added: every channel by the same amount (within rounding), none
// decreased, on the robot only.
TEST(Colour, SpecularHighlightsAddWhiteLightToTheRobot) {
  const World world;
  const RenderedView plain = world.Render(ColourOptions{});
  ColourOptions colour;
  colour.specular = true;
  colour.shininess = 10;  // a broad lobe, so that the view surely holds some highlights
  const RenderedView glossy = world.Render(colour);
  int lit = 0;
  for (size_t i = 0; i < plain.label.size(); ++i) {
    int added[3];
    for (int k = 0; k < 3; ++k) added[k] = glossy.rgb[3 * i + k] - plain.rgb[3 * i + k];
    if (added[0] == 0 && added[1] == 0 && added[2] == 0) continue;
    EXPECT_TRUE(IsRobot(plain.label[i]));
    for (int k = 0; k < 3; ++k) {
      EXPECT_GE(added[k], 0);
      // The same light on each channel, unless a channel saturates; rounding moves each by 1.
      if (glossy.rgb[3 * i + k] < 255 && glossy.rgb[3 * i] < 255) {
        EXPECT_NEAR(added[k], added[0], 2);
      }
    }
    ++lit;
  }
  EXPECT_GT(lit, 50);
}

// Exposure and white balance: one gain per channel and frame, the same for the same seed.
TEST(Colour, ExposureScalesEachChannelByOneGainPerFrame) {
  const World world;
  ColourOptions colour;
  colour.exposure = true;
  colour.exposure_sigma = 0.3;
  const RenderedView plain = world.Render(ColourOptions{});
  const RenderedView a = world.Render(colour, false, 1), b = world.Render(colour, false, 2);
  EXPECT_EQ(a.rgb, world.Render(colour, false, 1).rgb);
  double ratio[2][3] = {};
  for (int f = 0; f < 2; ++f) {
    const RenderedView& v = f == 0 ? a : b;
    for (int k = 0; k < 3; ++k) {
      double num = 0, den = 0;
      for (size_t i = 0; i < plain.label.size(); ++i) {
        const int level = plain.rgb[3 * i + k];
        if (level < 40 || level > 200 || v.rgb[3 * i + k] == 255) continue;  // clear of clipping
        num += v.rgb[3 * i + k];
        den += level;
      }
      ASSERT_GT(den, 0);
      ratio[f][k] = num / den;
      // One gain a channel: each pixel's level is the plain one times it, to rounding.
      for (size_t i = 0; i < plain.label.size(); i += 97) {
        const int level = plain.rgb[3 * i + k];
        if (level == 0 || v.rgb[3 * i + k] == 255) continue;
        EXPECT_NEAR(v.rgb[3 * i + k], ratio[f][k] * level, 1.5 + 0.01 * level) << "pixel " << i;
      }
    }
  }
  // Two frames, two draws of a gain with sigma 0.3: the same to 1 % has probability ~2 %, for
  // all three channels far less.
  const bool same = std::abs(ratio[0][0] - ratio[1][0]) < 0.01 &&
                    std::abs(ratio[0][1] - ratio[1][1]) < 0.01 &&
                    std::abs(ratio[0][2] - ratio[1][2]) < 0.01;
  EXPECT_FALSE(same);
}

// Paint variation: the robot's colours vary about their uniform value by about paint_sigma
// (the field's standard deviation is 1 at its lattice nodes and less between them), slowly
// over the surface; the floor keeps its colour.
// The paint field keeps its last lattice cell's node values: along a walk of small steps (most
// in the cell before, some across into the next, some jumps, negative coordinates included)
// every value is the one a field that has seen no other point gives, bit for bit.
TEST(Colour, ThePaintFieldsKeptCellGivesWhatAFreshFieldGives) {
  std::mt19937 rng(5);
  std::uniform_real_distribution<float> step(-0.3f, 0.3f), jump(-40.0f, 40.0f);
  internal::PaintField kept(0x1234abcdULL);
  Eigen::Vector3f p(-1.2f, 0.4f, 7.9f);
  int differ = 0, reused = 0;
  Eigen::Vector3f cell = p.array().floor();
  for (int i = 0; i < 20000; ++i) {
    if (i % 500 == 0) p = Eigen::Vector3f(jump(rng), jump(rng), jump(rng));
    p += Eigen::Vector3f(step(rng), step(rng), step(rng));
    const Eigen::Vector3f here = p.array().floor();
    reused += here == cell;
    cell = here;
    differ += kept(p) != internal::PaintField(0x1234abcdULL)(p);
  }
  EXPECT_EQ(differ, 0);
  EXPECT_GT(reused, 5000);  // the walk does revisit its cell: the kept values are exercised
}

// The field keeps many cells: one walked back to after others (a row's cells met again a row
// later) gives what a fresh field gives, and a field given another key forgets its cells and
// gives the other key's values.
TEST(Colour, ThePaintFieldsCellsKeptAndForgottenGiveAFreshFieldsValues) {
  internal::PaintField kept(0x1234abcdULL);
  std::vector<Eigen::Vector3f> row;
  for (int u = 0; u < 60; ++u) row.emplace_back(0.3f * u - 9.0f, 2.2f, 0.05f * u + 3.1f);
  int differ = 0;
  for (int pass = 0; pass < 3; ++pass) {  // the same cells, each pass after all the others
    for (const Eigen::Vector3f& p : row)
      differ += kept(p) != internal::PaintField(0x1234abcdULL)(p);
  }
  EXPECT_EQ(differ, 0);
  kept.Rekey(0x5eedULL);
  int other = 0, changed = 0;
  for (const Eigen::Vector3f& p : row) {
    other += kept(p) != internal::PaintField(0x5eedULL)(p);
    changed += internal::PaintField(0x5eedULL)(p) != internal::PaintField(0x1234abcdULL)(p);
  }
  EXPECT_EQ(other, 0);
  EXPECT_GT(changed, 50);  // the two keys' fields differ: keeping the old cells would show
}

// A copy of a field that has kept cells (a chunk's buffers copied) is whole: it outlives the
// field it was copied from and gives a fresh field's values (a copied pointer to the old
// field's last cell would read freed memory, which the sanitizer build reports).
TEST(Colour, ACopiedPaintFieldOutlivesItsOriginal) {
  const Eigen::Vector3f p(0.37f, -4.2f, 1.9f);
  auto copied = [&] {
    auto original = std::make_unique<internal::PaintField>(0x1234abcdULL);
    (*original)(p);  // its last cell is p's
    internal::PaintField copy = *original;
    return copy;
  }();
  EXPECT_EQ(copied(p), internal::PaintField(0x1234abcdULL)(p));
}

// The field of many points blended at once (BlendPaint over Terms, as the shading takes it) is
// the field of each point alone, bit for bit, over a count that is not whole vectors.
TEST(Colour, ThePaintFieldBlendedManyAtOnceIsEachPointsField) {
  std::mt19937 rng(9);
  std::uniform_real_distribution<float> coordinate(-30.0f, 30.0f);
  constexpr int n = 1003;
  std::vector<float> terms(static_cast<size_t>(n) * internal::kPaintTerms), blended(n);
  std::vector<Eigen::Vector3f> points(n);
  internal::PaintField field(0x5eedULL);
  for (int k = 0; k < n; ++k) {
    points[k] = Eigen::Vector3f(coordinate(rng), coordinate(rng), coordinate(rng));
    if (k % 3 == 1) points[k] = points[k - 1] + Eigen::Vector3f(0.01f, -0.02f, 0.005f);
    field.Terms(points[k], terms.data(), n, k);
  }
  internal::BlendPaint(n, terms.data(), n, blended.data());
  int differ = 0;
  for (int k = 0; k < n; ++k) differ += blended[k] != internal::PaintField(0x5eedULL)(points[k]);
  EXPECT_EQ(differ, 0);
}

TEST(Colour, PaintVariesSmoothlyOverTheRobotAndNotOnTheFloor) {
  const World world;
  const RenderedView plain = world.Render(ColourOptions{});
  ColourOptions colour;
  colour.paint_variation = true;
  colour.paint_sigma = 0.2;
  colour.paint_scale_m = 0.05;
  const RenderedView painted = world.Render(colour);
  const int W = world.width();
  double sum = 0, sum_sq = 0, step_sq = 0;
  int n = 0, steps = 0;
  for (size_t i = 0; i + 1 < plain.label.size(); ++i) {
    // The brightest channel of the link's paint (its hue), clear of black and of clipping.
    int c = 0;
    for (int j = 1; j < 3; ++j) {
      if (plain.rgb[3 * i + j] > plain.rgb[3 * i + c]) c = j;
    }
    const int level = plain.rgb[3 * i + c];
    if (!IsRobot(plain.label[i])) {
      for (int j = 0; j < 3; ++j) EXPECT_EQ(painted.rgb[3 * i + j], plain.rgb[3 * i + j]);
      continue;
    }
    if (level < 60 || level > 200) continue;
    const double r = static_cast<double>(painted.rgb[3 * i + c]) / level - 1;
    sum += r;
    sum_sq += r * r;
    ++n;
    // The next pixel of the row on the same link: about 2.5 mm away at 1.3 m, a fiftieth of the
    // field's scale.
    if ((i + 1) % W != 0 && plain.label[i + 1] == plain.label[i] &&
        plain.rgb[3 * (i + 1) + c] == level) {
      const double r_next = static_cast<double>(painted.rgb[3 * (i + 1) + c]) / level - 1;
      step_sq += (r_next - r) * (r_next - r);
      ++steps;
    }
  }
  ASSERT_GT(n, 1000);
  ASSERT_GT(steps, 100);
  const double sd = std::sqrt(sum_sq / n - (sum / n) * (sum / n));
  EXPECT_GT(sd, 0.3 * colour.paint_sigma);
  EXPECT_LT(sd, 1.2 * colour.paint_sigma);
  // Neighbours differ by a small part of the spread: the field is smooth.
  EXPECT_LT(std::sqrt(step_sq / steps), 0.3 * sd);
}

TEST(Colour, EveryLevelIsValidated) {
  const auto error_of = [](ColourOptions c) {
    try {
      c.Validate("rig.colour");
    } catch (const InputError& e) {
      return e.field();
    }
    return std::string();
  };
  EXPECT_EQ(error_of({}), "");
  EXPECT_EQ(error_of(ColourOptions::All()), "");
  ColourOptions c;
  c.shininess = 0;
  EXPECT_EQ(error_of(c), "shininess");
  c = {};
  c.baseline_m = std::nan("");
  EXPECT_EQ(error_of(c), "baseline_m");
  c = {};
  c.registration_error_px = -1;
  EXPECT_EQ(error_of(c), "registration_error_px");
  c = {};
  c.paint_scale_m = 0;
  EXPECT_EQ(error_of(c), "paint_scale_m");
  c = {};
  c.exposure_sigma = 3;
  EXPECT_EQ(error_of(c), "exposure_sigma");
}

}  // namespace
}  // namespace cylpose::simulator
