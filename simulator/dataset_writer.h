#pragma once
// Writes a dataset directory (DESIGN.md section 5):
//   cameras.json                       nominal intrinsics and X_BC of every camera
//   cameras_true.json                  the rig that rendered, when it is not the nominal one
//   frames.csv                         truth per frame, sorted by frame
//   frames/NNNNNN/<camera>.pcd         organized XYZRGB, camera frame, binary_compressed
//                                      (or binary: DatasetFiles::pcd_encoding)
//   frames/NNNNNN/<camera>_depth.png   uint16 millimetres
//   frames/NNNNNN/<camera>_rgb.png     8-bit colour
//   frames/NNNNNN/<camera>_label.png   8-bit: what each pixel's ray hit (simulator/scene.h Label)
// `cylpose render --write` may leave out any of a view's four files (DatasetFiles). Every file
// is written under a temporary name and renamed; a frame's folder appears whole or not at all,
// and frames.csv is rewritten (atomically) at most once a second and when the writer is flushed
// or destroyed (rewriting it after every frame made a long render's bytes grow as N^2). A frame
// is finished when it has both its folder and its frames.csv row: a run killed between the two
// (by SIGKILL: an interrupted render flushes) leaves folders that a resumed run renders again.

#include <chrono>
#include <cstdint>
#include <filesystem>
#include <map>
#include <memory>
#include <string>
#include <vector>

#include "core/dataset_paths.h"
#include "simulator/rig.h"
#include "simulator/simulator.h"

namespace cylpose::simulator {

// How a view's cloud is stored: PCD's DATA binary_compressed (PCL's LZF over the fields' planes;
// about 0.7 MB a paper-rig view, 4.5 ms of a core to compress) or binary (the points' 16 bytes
// each as they are: 3.5 MB a Kinect v2 view, no compression). Either is what PCL writes.
enum class PcdEncoding { kBinaryCompressed, kBinary };
// "binary_compressed" or "binary"; InputError naming `option` for another.
PcdEncoding ParsePcdEncoding(const std::string& name, const std::string& option);
// The name ParsePcdEncoding reads back, as the PCD's DATA line spells it.
std::string ToString(PcdEncoding encoding);

// Which of a view's files a dataset holds (`--write pcd,depth,rgb,label`; all by default), and
// how its cloud is encoded (`--pcd-encoding`).
struct DatasetFiles {
  bool pcd{true}, depth{true}, rgb{true}, label{true};
  PcdEncoding pcd_encoding{PcdEncoding::kBinaryCompressed};
  bool operator==(const DatasetFiles&) const = default;
};
// "pcd,depth" -> those two (binary_compressed); InputError naming `option` for an unknown,
// repeated or no name.
DatasetFiles ParseDatasetFiles(const std::string& list, const std::string& option);
// The comma list ParseDatasetFiles reads back (the files, not the encoding).
std::string ToString(const DatasetFiles& files);

class DatasetWriter {
 public:
  enum class Mode {
    kNew,     // `dir` must not hold a dataset yet (InputError otherwise)
    kResume,  // complete the dataset in `dir`, or start one if there is none
  };

  // Creates `dir` if needed and writes cameras.json for the nominal rig. `joint_count` is the
  // number of q*_deg columns in frames.csv (6 for the UR5). Resuming, cameras.json and
  // frames.csv's header must be what this rig and joint count write (InputError otherwise);
  // finished frames are kept (Finished()), the rest of an interrupted write is removed.
  // With `true_rig` (the rig that really renders, when the scenario injects calibration error),
  // cameras_true.json too; resuming, it must match as cameras.json must. Resuming, the finished
  // frames must hold the files `files` names (InputError naming --write otherwise).
  DatasetWriter(const std::filesystem::path& dir, const Rig& nominal_rig, int joint_count,
                Mode mode = Mode::kNew, const Rig* true_rig = nullptr,
                const DatasetFiles& files = {});
  // Flushes; a failure to is not thrown (Flush() reports it).
  ~DatasetWriter();
  DatasetWriter(const DatasetWriter&) = delete;
  DatasetWriter& operator=(const DatasetWriter&) = delete;

  bool Finished(int frame) const { return rows_.count(frame) > 0; }
  // The bytes of the frame folders this writer wrote (not frames.csv, not frames kept).
  std::uint64_t bytes_written() const { return bytes_written_; }
  int finished_count() const { return static_cast<int>(rows_.size()); }

  // Writes the frame's folder, and frames.csv when a second has passed since it last was.
  // Not thread-safe.
  void Write(const RenderedFrame& frame);
  // Writes frames.csv with every finished frame's row (when one was added since).
  void Flush();

  // frames.csv's columns: frame, q1_deg.., then per paper link its visible points and fraction
  // summed over the cameras (links 2, 3 and 5 first, as DESIGN.md fixes them, then 1, 4, 6, 7,
  // 8), then per camera of `cameras` (its name a suffix) per link 1-8 the same two.
  static std::string FramesCsvHeader(int joint_count, const std::vector<std::string>& cameras);
  // A row under that header; truth.views has one entry per camera (missing ones written as 0).
  static std::string FramesCsvRow(const FrameTruth& truth, size_t num_cameras);

 private:
  std::vector<std::string> CameraNames() const;
  // A view's files as `files_` names them.
  std::vector<std::string> ViewFiles(const std::string& camera) const;
  struct ViewScratch;  // buffers a view's encoding reuses from frame to frame

  DatasetPaths paths_;
  Rig rig_;
  std::string true_cameras_;  // cameras_true.json's text, empty without one
  int joint_count_;
  DatasetFiles files_;
  std::map<int, std::string> rows_;  // frames.csv rows of the finished frames
  bool rows_unwritten_{false};       // rows_ holds a row frames.csv does not yet
  std::chrono::steady_clock::time_point csv_written_;
  std::vector<std::unique_ptr<ViewScratch>> scratch_;
  std::uint64_t bytes_written_{0};
};

// cameras.json text for a rig (nominal poses).
std::string CamerasJson(const Rig& rig);

}  // namespace cylpose::simulator
