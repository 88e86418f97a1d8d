// `cylpose calibrate` end to end: render a miscalibrated rig, calibrate from its cameras.json,
// and the written rig is the one that rendered (cameras_true.json); `estimate --cameras` reads it.
#include <cmath>
#include <fstream>
#include <map>
#include <string>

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

}  // namespace
}  // namespace cylpose
