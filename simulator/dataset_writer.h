#pragma once
// Writes a dataset directory (DESIGN.md section 5):
//   cameras.json                       nominal intrinsics and X_BC of every camera
//   frames.csv                         truth per frame, sorted by frame
//   frames/NNNNNN/<camera>.pcd         organized XYZRGB, camera frame, binary_compressed
//   frames/NNNNNN/<camera>_depth.png   uint16 millimetres
//   frames/NNNNNN/<camera>_rgb.png     8-bit colour
//   frames/NNNNNN/<camera>_label.png   8-bit: what each pixel's ray hit (simulator/scene.h Label)
// Every file is written under a temporary name and renamed; a frame's folder appears whole or
// not at all, and frames.csv is rewritten (atomically) after each frame.

#include <filesystem>
#include <map>
#include <string>
#include <vector>

#include "simulator/rig.h"
#include "simulator/simulator.h"

namespace cylpose::simulator {

class DatasetWriter {
 public:
  // Creates `dir` (which may exist) and writes cameras.json for the nominal rig.
  // `joint_count` is the number of q*_deg columns in frames.csv (6 for the UR5).
  DatasetWriter(const std::filesystem::path& dir, const Rig& nominal_rig, int joint_count);

  // Writes the frame's folder and the updated frames.csv. Not thread-safe.
  void Write(const RenderedFrame& frame);

  static std::string FramesCsvHeader(int joint_count);
  static std::string FramesCsvRow(const FrameTruth& truth);

 private:
  std::filesystem::path dir_;
  Rig rig_;
  int joint_count_;
  std::map<int, std::string> rows_;
};

// cameras.json text for a rig (nominal poses).
std::string CamerasJson(const Rig& rig);

// Writes `text` to `path` atomically (temporary file in the same folder, then rename).
void WriteFileAtomically(const std::filesystem::path& path, const std::string& text);

}  // namespace cylpose::simulator
