#pragma once
// Reading a dataset directory (DESIGN.md section 5), rendered or recorded by real cameras:
//   cameras.json, frames.csv (optional for a recording: truth), frames/NNNNNN/<camera>.pcd.
// Only the clouds are needed to estimate; depth and colour PNGs are for people and other tools.

#include <filesystem>
#include <memory>
#include <string>
#include <vector>

#include "core/observation.h"

namespace cylpose::estimator {

struct DatasetCamera {
  std::string name;
  CameraIntrinsics intrinsics;
  Eigen::Isometry3d X_BC{Eigen::Isometry3d::Identity()};
};

struct Dataset {
  std::filesystem::path dir;
  std::vector<DatasetCamera> cameras;
  std::vector<int> frames;  // frame numbers found under frames/, ascending
};

// Reads and validates cameras.json and lists the frames. InputError naming the file and field
// for anything malformed: missing keys, wrong types, non-finite numbers, duplicate names, a
// pose that is not rigid.
// With `cameras_json`, that file instead of the dataset's (a rig from `cylpose calibrate`).
Dataset OpenDataset(const std::filesystem::path& dir,
                    const std::filesystem::path& cameras_json = {});

// One frame's observation: every camera's cloud, with the dataset's intrinsics and poses.
// InputError naming the file when a cloud is missing, unreadable or not the camera's size.
Observation ReadFrame(const Dataset& dataset, int frame);

// ReadFrame for frame after frame: into the same observation, whose clouds (7 MB a Kinect v2
// view) are overwritten where nobody else holds them, and the files' bytes read through buffers
// it keeps, so a long dataset is read without allocating (and faulting in) them every frame.
class FrameReader {
 public:
  explicit FrameReader(const Dataset& dataset);  // kept by reference
  ~FrameReader();
  FrameReader(const FrameReader&) = delete;
  FrameReader& operator=(const FrameReader&) = delete;

  // ReadFrame(dataset, frame), into *observation; on InputError *observation is unspecified.
  void Read(int frame, Observation* observation);

 private:
  struct Buffers;
  const Dataset& dataset_;
  std::unique_ptr<Buffers> buffers_;
};

}  // namespace cylpose::estimator
