#include "harness/occlusion_plan.h"

#include <fstream>
#include <sstream>

#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "core/dataset_paths.h"
#include "core/error.h"
#include "harness/render.h"
#include "robots/urdf.h"
#include "tests/support/temp_dir.h"

namespace cylpose::harness {
namespace {
namespace fs = std::filesystem;
using ::testing::HasSubstr;

// A scenario of `frames` random postures in the paper's ranges with the given occlusion block.
scenarios::Scenario WithOcclusion(const std::string& occlusion, int frames) {
  const fs::path file = testing::TestDir() / "s.yaml";
  std::ofstream(file) << "seed: 4\npostures:\n  - random: {count: " << frames
                      << ", seed: 4, min_deg: [-90, -180, -90, -90, 0, 0], max_deg: [90, 0, 90, "
                         "-90, 0, 0]}\n"
                      << occlusion;
  return scenarios::LoadScenario(file);
}

robots::KinematicModel ModelOf(const scenarios::Scenario& s) {
  return robots::KinematicModel(robots::ParseUrdfFile(s.robot_urdf));
}

// Frames are planned on workers that each own a simulator: the occluders of a frame are the
// same whichever worker drew them.
TEST(OcclusionPlan, TheThreadCountChangesNoOccluder) {
  const scenarios::Scenario s = WithOcclusion(
      "occlusion:\n  - {link: 3, occluded_fraction: [0.4, 0.6], confusers: 0.5, seed: 3}\n"
      "  - {link: 5, visible_fraction: [0.2, 0.5], seed: 4}\n",
      6);
  const robots::KinematicModel model = ModelOf(s);
  const OcclusionPlan one(s, model, 6, 1), two(s, model, 6, 2);
  EXPECT_EQ(one.Json(), two.Json());
  for (int f = 0; f < 6; ++f) {
    const auto a = one.OccludersAt(f), b = two.OccludersAt(f);
    ASSERT_EQ(a.size(), b.size());
    ASSERT_FALSE(a.empty()) << f;
    for (size_t k = 0; k < a.size(); ++k) EXPECT_TRUE(a[k].X_BO.isApprox(b[k].X_BO, 0));
    EXPECT_EQ(one.frames()[f].target, f % 2);
  }
}

// The rendered dataset's truth is what the plan says it met: frames.csv's visible fraction of
// the target's link, in the band, frame by frame.
TEST(OcclusionPlan, TheRenderedTruthIsInEveryFramesBand) {
  const scenarios::Scenario s =
      WithOcclusion("occlusion: {link: 3, visible_fraction: [0.3, 0.6], seed: 8}\n", 4);
  RenderOptions o;
  o.out_dir = testing::TestDir() / "data";
  o.threads = 2;
  ASSERT_EQ(RenderDataset(s, o).done, 4);
  const nlohmann::json plan = nlohmann::json::parse(std::ifstream(o.out_dir / "occlusion.json"));
  EXPECT_EQ(plan["targets"][0]["frames"], 4);
  std::ifstream csv(DatasetPaths(o.out_dir).frames_csv());
  std::string line;
  std::getline(csv, line);
  std::vector<std::string> header;
  std::stringstream hs(line);
  for (std::string cell; std::getline(hs, cell, ',');) header.push_back(cell);
  const size_t column =
      std::find(header.begin(), header.end(), "link3_visible_fraction") - header.begin();
  ASSERT_LT(column, header.size());
  for (int f = 0; f < 4; ++f) {
    ASSERT_TRUE(std::getline(csv, line));
    std::stringstream rs(line);
    std::vector<std::string> cells;
    for (std::string cell; std::getline(rs, cell, ',');) cells.push_back(cell);
    const double achieved = std::stod(cells.at(column));
    // frames.csv prints 6 significant digits.
    EXPECT_NEAR(achieved, plan["per_frame"][f]["visible_fraction"].get<double>(), 1e-5);
    EXPECT_GE(achieved, 0.3 - 1e-6);
    EXPECT_LE(achieved, 0.6 + 1e-6);
  }
}

// Link 2 shows at most about half of itself (tests/simulator/occlusion_test.cpp): a band above
// that is bad input, named, before anything is written; with `unreachable: next` the frames take
// the next target instead, and the report counts them.
TEST(OcclusionPlan, ABandOutOfReachIsAnErrorOrPassesToTheNextTarget) {
  const std::string unreachable =
      "occlusion:\n  - {link: 2, visible_fraction: [0.9, 1.0]%s}\n"
      "  - {link: 3, occluded_fraction: [0.0, 0.5]}\n";
  auto with = [&](const std::string& extra) {
    std::string text = unreachable;
    text.replace(text.find("%s"), 2, extra);
    return text;
  };
  const scenarios::Scenario strict = WithOcclusion(with(""), 2);
  RenderOptions o;
  o.out_dir = testing::TestDir() / "data";
  try {
    RenderDataset(strict, o);
    FAIL() << "an unreachable band rendered";
  } catch (const InputError& e) {
    EXPECT_THAT(e.what(), HasSubstr("s.yaml:5: occlusion[0].visible_fraction: band [0.9, 1] of "
                                    "link 2 not met in frame 0, out of reach"));
  }
  EXPECT_FALSE(fs::exists(o.out_dir));

  const scenarios::Scenario lenient = WithOcclusion(with(", unreachable: next"), 2);
  const OcclusionPlan plan(lenient, ModelOf(lenient), 2, 1);
  EXPECT_EQ(plan.frames()[0].target, 1);
  EXPECT_EQ(plan.frames()[0].skipped, 1);
  EXPECT_EQ(plan.frames()[1].target, 1);  // its own
  EXPECT_EQ(plan.frames()[1].skipped, 0);
  const nlohmann::json j = nlohmann::json::parse(plan.Json());
  EXPECT_EQ(j["targets"][0]["frames"], 0);
  EXPECT_TRUE(j["targets"][0]["achieved"].is_null());
  EXPECT_EQ(j["targets"][1]["frames"], 2);
  EXPECT_EQ(j["targets"][1]["frames_from_other_targets"], 1);
}

}  // namespace
}  // namespace cylpose::harness
