#pragma once
// `cylpose calibrate`: a dataset's cameras calibrated with the robot as the target
// (estimator/calibrate.h), from frames whose joint angles are known, into a cameras.json that
// `estimate` reads.

#include <filesystem>
#include <string>
#include <vector>

#include "estimator/calibrate.h"

namespace cylpose::harness {

struct CalibrateOptions {
  std::filesystem::path out;  // the cameras.json to write
  // Frames to use: "0,4,10-19" (ranges inclusive); empty: every frame of the dataset.
  std::string frames;
  // The joint angles of each frame: a CSV with frame,q1_deg..qN_deg (frames.csv's columns; a
  // controller's readings); empty: the dataset's frames.csv.
  std::filesystem::path joints_csv;
  std::filesystem::path robot_urdf;  // empty: the shipped UR5
};

// The calibrations, after writing them to options.out: the dataset's cameras.json with each
// camera's X_BC replaced and a "calibration" object added (start, correction, residual RMS,
// sigmas). InputError, and nothing written, for a frame without all joints, a frame list naming
// a frame the dataset lacks, or a camera the fit cannot calibrate.
std::vector<estimator::CameraCalibration> CalibrateDataset(const std::filesystem::path& dataset_dir,
                                                           const CalibrateOptions& options);

// "0,4,10-19" as frame numbers, ascending and unique. InputError naming `field`.
std::vector<int> ParseFrameList(const std::string& text, const std::string& field);

}  // namespace cylpose::harness
