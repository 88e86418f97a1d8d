// `cylpose calibrate` end to end: render a miscalibrated rig, calibrate from its cameras.json,
// and the written rig is the one that rendered (cameras_true.json); `estimate --cameras` reads it.
#include <algorithm>
#include <cmath>
#include <fstream>
#include <map>
#include <string>
#include <vector>

#include <Eigen/Geometry>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "core/units.h"
#include "tests/support/command.h"
#include "tests/support/temp_dir.h"

namespace cylpose {
namespace {
namespace fs = std::filesystem;
using testing::CommandResult;
using testing::Cylpose;
using testing::TestDir;

struct Pose {
  Eigen::Matrix3d R;
  Eigen::Vector3d t;
};

std::map<std::string, Pose> ReadRig(const fs::path& path) {
  std::ifstream file(path);
  const nlohmann::json j = nlohmann::json::parse(file);
  std::map<std::string, Pose> out;
  for (const auto& c : j["cameras"]) {
    Pose p;
    for (int r = 0; r < 3; ++r) {
      for (int k = 0; k < 3; ++k) p.R(r, k) = c["X_BC"][4 * r + k].get<double>();
      p.t[r] = c["X_BC"][4 * r + 3].get<double>();
    }
    out[c["name"].get<std::string>()] = p;
  }
  return out;
}

double AngleDeg(const Pose& a, const Pose& b) {
  return RadToDeg(Eigen::AngleAxisd(a.R * b.R.transpose()).angle());
}

TEST(CliCalibrate, RecoversTheTrueRigAndEstimateReadsIt) {
  const fs::path dir = TestDir();
  CommandResult r =
      Cylpose("render " + std::string(CYLPOSE_SOURCE_DIR) +
                  "/scenarios/calibrate.yaml --frames 8 --out " + (dir / "data").string(),
              dir);
  ASSERT_EQ(r.exit_code, 0) << r.err;
  r = Cylpose("calibrate " + (dir / "data").string() + " --frames 0-7 --out " +
                  (dir / "calibrated.json").string(),
              dir);
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const auto nominal = ReadRig(dir / "data/cameras.json");
  const auto truth = ReadRig(dir / "data/cameras_true.json");
  const auto calibrated = ReadRig(dir / "calibrated.json");
  ASSERT_EQ(calibrated.size(), 2u);
  for (const auto& [name, t] : truth) {
    // The scenario's 1 deg / 10 mm (sigma) error, undone to within the goal (0.05 deg,
    // 1 mm; 20 frames gave 0.006-0.02 deg and 0.15-0.5 mm, these 8 some more).
    EXPECT_GT(AngleDeg(nominal.at(name), t) + 1e3 * (nominal.at(name).t - t.t).norm(), 1.0);
    EXPECT_LT(AngleDeg(calibrated.at(name), t), 0.05) << name;
    EXPECT_LT(1e3 * (calibrated.at(name).t - t.t).norm(), 1.0) << name;
  }
  // The rest of cameras.json is kept, with the calibration's figures added.
  std::ifstream file(dir / "calibrated.json");
  const nlohmann::json j = nlohmann::json::parse(file);
  EXPECT_EQ(j["cameras"][0]["width_px"].get<int>(), 512);
  EXPECT_EQ(j["cameras"][0]["calibration"]["frames"].get<int>(), 8);
  EXPECT_GT(j["cameras"][0]["calibration"]["residual_rms_mm"].get<double>(), 0.5);

  r = Cylpose("estimate " + (dir / "data").string() + " --cameras " +
                  (dir / "calibrated.json").string() + " --out " + (dir / "e.csv").string(),
              dir);
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_EQ(testing::ReadCsv(dir / "e.csv").size(), 9u);
}

// The injected error (1 deg / 10 mm sigma) undone by carrying model_fit's corrections from
// frame to frame: the last frames are measured through a rig near the one that rendered.
TEST(CliEstimate, TrackCamerasCarriesTheRigToTheTrueOne) {
  const fs::path dir = TestDir();
  CommandResult r =
      Cylpose("render " + std::string(CYLPOSE_SOURCE_DIR) +
                  "/scenarios/calibrate.yaml --frames 10 --out " + (dir / "data").string(),
              dir);
  ASSERT_EQ(r.exit_code, 0) << r.err;
  r = Cylpose("estimate " + (dir / "data").string() + " --method model_fit --track-cameras --out " +
                  (dir / "e.csv").string(),
              dir);
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(r.err.find("tracked rig after the last frame"), std::string::npos) << r.err;
  const auto nominal = ReadRig(dir / "data/cameras.json");
  const auto truth = ReadRig(dir / "data/cameras_true.json");
  double rotation_deg = 0, shift_mm = 0;  // the largest true error, as the columns report it
  for (const auto& [name, t] : truth) {
    rotation_deg = std::max(rotation_deg, AngleDeg(nominal.at(name), t));
    shift_mm = std::max(shift_mm, 1e3 * (nominal.at(name).t - t.t).norm());
  }
  const auto rows = testing::ReadCsv(dir / "e.csv");
  ASSERT_EQ(rows.size(), 11u);
  const std::vector<std::string>& header = rows[0];
  const auto column = [&](const std::string& name) {
    return static_cast<size_t>(std::find(header.begin(), header.end(), name) - header.begin());
  };
  const std::vector<std::string>& last = rows.back();
  // One frame of model_fit resolves a camera to about 0.05 deg / 1 mm (reports/robustness);
  // ten fused are tighter. 0.15 deg / 3 mm of the truth is what the check allows: still a
  // tenth of the injected error, which the untracked rig's columns would show whole.
  EXPECT_NEAR(std::stod(last[column("camera_rotation_deg")]), rotation_deg, 0.15);
  EXPECT_NEAR(std::stod(last[column("camera_translation_mm")]), shift_mm, 3.0);
  EXPECT_EQ(last[column("q2_status")], "measured");
  // What only tracking does: from the fourth frame on the rig it hands a frame is so near the
  // truth that the frame's own correction is insignificant (the Wald statistic under twice
  // chi-square's 99.9 % quantile for 12 degrees of freedom, 65.8, model_fit's test; untracked
  // frames give 26,000-60,000 here), and the rig stays put (0.01 deg spread over those frames
  // here, 0.2 deg untracked).
  double low = 1e9, high = -1e9;
  for (size_t i = 4; i < rows.size(); ++i) {
    EXPECT_LT(std::stod(rows[i][column("camera_chi2")]), 65.8) << "row " << i;
    const double deg = std::stod(rows[i][column("camera_rotation_deg")]);
    low = std::min(low, deg);
    high = std::max(high, deg);
  }
  EXPECT_LT(high - low, 0.05);
  // Tracking needs model_fit's refinement.
  r = Cylpose(
      "estimate " + (dir / "data").string() + " --track-cameras --out " + (dir / "p.csv").string(),
      dir);
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.err.find("--track-cameras"), std::string::npos) << r.err;
  EXPECT_FALSE(fs::exists(dir / "p.csv"));
}

}  // namespace
}  // namespace cylpose
