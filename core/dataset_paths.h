#pragma once
// Every file of the dataset directory (DESIGN.md section 5), named once, for its writer
// (simulator/), its reader (estimator/), the scorer and the command line:
//
//   cameras.json                        the rig (nominal when the scenario injects calibration
//                                       error)
//   cameras_true.json                   the rig that rendered, when that is not the nominal
//   frames.csv                          truth: q1_deg.., visible points and fractions
//   frames/NNNNNN/<camera>.pcd          organized XYZRGB, camera frame, NaN where invalid
//   frames/NNNNNN/<camera>_depth.png    uint16 millimetres
//   frames/NNNNNN/<camera>_rgb.png      8-bit colour
//   frames/NNNNNN/<camera>_label.png    8-bit: what each pixel's ray hit (simulator/scene.h)

#include <filesystem>
#include <string>

namespace cylpose {

// frames/<this>/ for frame `frame`: six digits, zero-padded ("000042").
std::string FrameFolderName(int frame);
// The inverse: the frame of a folder named by 1 to 9 digits; false for any other name.
bool ParseFrameFolderName(const std::string& name, int* frame);

struct DatasetPaths {
  explicit DatasetPaths(std::filesystem::path dataset_dir) : dir(std::move(dataset_dir)) {}

  std::filesystem::path cameras_json() const { return dir / "cameras.json"; }
  // The rig that really rendered, when a scenario injects calibration error (never read by
  // the estimators: a recording has no such file).
  std::filesystem::path true_cameras_json() const { return dir / "cameras_true.json"; }
  std::filesystem::path frames_csv() const { return dir / "frames.csv"; }
  std::filesystem::path frames_dir() const { return dir / "frames"; }
  std::filesystem::path frame_dir(int frame) const { return frames_dir() / FrameFolderName(frame); }

  // A camera's files inside a frame's folder (frame_dir(), or a writer's temporary folder).
  static std::string CloudFile(const std::string& camera) { return camera + ".pcd"; }
  static std::string DepthFile(const std::string& camera) { return camera + "_depth.png"; }
  static std::string RgbFile(const std::string& camera) { return camera + "_rgb.png"; }
  static std::string LabelFile(const std::string& camera) { return camera + "_label.png"; }

  std::filesystem::path cloud(int frame, const std::string& camera) const {
    return frame_dir(frame) / CloudFile(camera);
  }

  std::filesystem::path dir;
};

}  // namespace cylpose
