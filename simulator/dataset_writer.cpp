#include "simulator/dataset_writer.h"

#include <algorithm>
#include <exception>
#include <fstream>
#include <iomanip>
#include <set>
#include <sstream>
#include <thread>
#include <vector>

#include <nlohmann/json.hpp>

#include "core/dataset_paths.h"
#include "core/error.h"
#include "core/files.h"
#include "core/internal/png.h"
#include "core/units.h"
#include "simulator/internal/pcd_writer.h"

namespace cylpose::simulator {
namespace fs = std::filesystem;
namespace {

constexpr const char* kFileNames[] = {"pcd", "depth", "rgb", "label"};

}  // namespace

DatasetFiles ParseDatasetFiles(const std::string& list, const std::string& option) {
  DatasetFiles files{false, false, false, false};
  bool* flags[] = {&files.pcd, &files.depth, &files.rgb, &files.label};
  std::istringstream in(list);
  std::string name;
  int named = 0;
  while (std::getline(in, name, ',')) {
    const auto* it = std::find(std::begin(kFileNames), std::end(kFileNames), name);
    if (it == std::end(kFileNames)) {
      throw InputError(option, "", "'" + name + "' is not one of pcd, depth, rgb, label");
    }
    bool& flag = *flags[it - std::begin(kFileNames)];
    if (flag) throw InputError(option, "", "names '" + name + "' twice");
    flag = true;
    ++named;
  }
  if (named == 0 || list.back() == ',') {
    throw InputError(option, "",
                     "'" + list + "' names no file: a comma list of pcd, depth, rgb, label");
  }
  return files;
}

PcdEncoding ParsePcdEncoding(const std::string& name, const std::string& option) {
  if (name == "binary_compressed") return PcdEncoding::kBinaryCompressed;
  if (name == "binary") return PcdEncoding::kBinary;
  throw InputError(option, "", "'" + name + "' is not binary_compressed or binary");
}

std::string ToString(PcdEncoding encoding) {
  return encoding == PcdEncoding::kBinary ? "binary" : "binary_compressed";
}

std::string ToString(const DatasetFiles& files) {
  const bool flags[] = {files.pcd, files.depth, files.rgb, files.label};
  std::string list;
  for (int i = 0; i < 4; ++i) {
    if (flags[i]) list += (list.empty() ? "" : ",") + std::string(kFileNames[i]);
  }
  return list;
}

struct DatasetWriter::ViewScratch {
  PcdScratch pcd;
  PngScratch png;
};

std::string CamerasJson(const Rig& rig) {
  nlohmann::ordered_json cameras = nlohmann::ordered_json::array();
  for (const RigCamera& c : rig.cameras) {
    const CameraIntrinsics& k = c.sensor.intrinsics;
    nlohmann::ordered_json j;
    j["name"] = c.name;
    j["sensor"] = c.sensor.name;
    j["width_px"] = k.width_px;
    j["height_px"] = k.height_px;
    j["fx_px"] = k.fx_px;
    j["fy_px"] = k.fy_px;
    j["cx_px"] = k.cx_px;
    j["cy_px"] = k.cy_px;
    j["distortion"] = k.distortion;
    std::vector<double> X(16);
    for (int r = 0; r < 4; ++r) {
      for (int col = 0; col < 4; ++col) X[4 * r + col] = c.X_BC.matrix()(r, col);
    }
    j["X_BC"] = X;
    cameras.push_back(j);
  }
  nlohmann::ordered_json root;
  root["cameras"] = cameras;
  return root.dump(2) + "\n";
}

DatasetWriter::DatasetWriter(const fs::path& dir, const Rig& nominal_rig, int joint_count,
                             Mode mode, const Rig* true_rig, const DatasetFiles& files)
    : paths_(dir),
      rig_(nominal_rig),
      true_cameras_(true_rig ? CamerasJson(*true_rig) : ""),
      joint_count_(joint_count),
      files_(files) {
  const fs::path cameras_json = paths_.cameras_json(), frames_csv = paths_.frames_csv(),
                 frames = paths_.frames_dir(), true_json = paths_.true_cameras_json();
  const std::string cameras = CamerasJson(rig_);
  if (true_cameras_ == cameras) true_cameras_.clear();  // no error injected: one file
  const bool exists = fs::exists(cameras_json) || fs::exists(frames_csv) ||
                      (fs::exists(frames) && !fs::is_empty(frames));
  if (exists && mode == Mode::kNew) {
    throw InputError(paths_.dir.string(), "",
                     "already holds a dataset; --resume completes it, or remove it first");
  }
  if (exists) {
    if (ReadFileBytes(cameras_json) != cameras ||
        (fs::exists(true_json) ? ReadFileBytes(true_json) : "") != true_cameras_) {
      throw InputError(cameras_json.string(), "",
                       "is not the scenario's rig; not resuming into another dataset");
    }
    // Finished frames: a frames.csv row and a folder.
    std::ifstream csv(frames_csv);
    std::string line;
    if (csv && std::getline(csv, line) && line != FramesCsvHeader(joint_count_, CameraNames())) {
      throw InputError(frames_csv.string() + ":1", "",
                       "is not the header this robot's frames.csv has");
    }
    for (int n = 2; std::getline(csv, line); ++n) {
      const size_t comma = line.find(',');
      const std::string head = line.substr(0, comma);
      if (comma == std::string::npos || head.empty() ||
          head.find_first_not_of("0123456789") != std::string::npos || head.size() > 9) {
        throw InputError(frames_csv.string() + ":" + std::to_string(n), "frame",
                         "'" + head + "' is not a frame number");
      }
      const int frame = std::stoi(head);
      if (fs::is_directory(paths_.frame_dir(frame))) rows_[frame] = line;
    }
    // Everything else under frames/ is an unfinished write.
    if (fs::exists(frames)) {
      std::vector<fs::path> unfinished;
      for (const auto& entry : fs::directory_iterator(frames)) {
        int frame = 0;
        const bool finished =
            ParseFrameFolderName(entry.path().filename().string(), &frame) && rows_.count(frame);
        if (!finished) unfinished.push_back(entry.path());
      }
      for (const fs::path& p : unfinished) fs::remove_all(p);
    }
    // The finished frames hold the files this render writes (one folder stands for all).
    if (!rows_.empty()) {
      const fs::path first = paths_.frame_dir(rows_.begin()->first);
      std::set<std::string> held, expected;
      for (const auto& entry : fs::directory_iterator(first)) {
        held.insert(entry.path().filename().string());
      }
      for (const std::string& camera : CameraNames()) {
        for (const std::string& file : ViewFiles(camera)) expected.insert(file);
      }
      if (held != expected) {
        throw InputError(first.string(), "--write",
                         "holds other files than --write " + ToString(files_) +
                             " writes; resume with the --write that rendered it");
      }
    }
  }
  fs::create_directories(frames);
  WriteFileAtomically(cameras_json, cameras);
  if (!true_cameras_.empty()) WriteFileAtomically(true_json, true_cameras_);
}

namespace {

// The merged columns' order: the painted links first (the contract's columns), then the rest.
std::vector<PaperLink> MergedColumnsOrder() {
  std::vector<PaperLink> order(kPaintedLinks.begin(), kPaintedLinks.end());
  for (PaperLink link : kAllPaperLinks) {
    if (PaintIndex(Number(link)) < 0) order.push_back(link);
  }
  return order;
}

}  // namespace

std::vector<std::string> DatasetWriter::ViewFiles(const std::string& camera) const {
  std::vector<std::string> names;
  if (files_.pcd) names.push_back(DatasetPaths::CloudFile(camera));
  if (files_.depth) names.push_back(DatasetPaths::DepthFile(camera));
  if (files_.rgb) names.push_back(DatasetPaths::RgbFile(camera));
  if (files_.label) names.push_back(DatasetPaths::LabelFile(camera));
  return names;
}

std::vector<std::string> DatasetWriter::CameraNames() const {
  std::vector<std::string> names;
  for (const RigCamera& camera : rig_.cameras) names.push_back(camera.name);
  return names;
}

std::string DatasetWriter::FramesCsvHeader(int joint_count,
                                           const std::vector<std::string>& cameras) {
  std::string header = "frame";
  for (int j = 1; j <= joint_count; ++j) header += ",q" + std::to_string(j) + "_deg";
  auto link_columns = [&](PaperLink link, const std::string& suffix) {
    const std::string l = "link" + std::to_string(Number(link));
    header += "," + l + "_visible_points" + suffix + "," + l + "_visible_fraction" + suffix;
  };
  for (PaperLink link : MergedColumnsOrder()) link_columns(link, "");
  for (const std::string& camera : cameras) {
    for (PaperLink link : kAllPaperLinks) link_columns(link, "_" + camera);
  }
  return header;
}

std::string DatasetWriter::FramesCsvRow(const FrameTruth& truth, size_t num_cameras) {
  std::ostringstream row;
  row << truth.frame;
  // 17 significant digits: a double read back is the same double.
  row << std::setprecision(17);
  for (int j = 0; j < truth.q_rad.size(); ++j) row << "," << RadToDeg(truth.q_rad[j]);
  row << std::setprecision(6);
  auto link_columns = [&](const LinkTruth& t) {
    row << "," << t.visible_points << "," << t.visible_fraction;
  };
  for (PaperLink link : MergedColumnsOrder()) link_columns(truth.links[link]);
  for (size_t c = 0; c < num_cameras; ++c) {
    for (PaperLink link : kAllPaperLinks) {
      link_columns(c < truth.views.size() ? truth.views[c][link] : LinkTruth{});
    }
  }
  return row.str();
}

void DatasetWriter::Write(const RenderedFrame& frame) {
  const fs::path final_dir = paths_.frame_dir(frame.truth.frame);
  const fs::path temp_dir = final_dir.string() + ".tmp";
  fs::remove_all(temp_dir);
  fs::create_directories(temp_dir);
  // One view's files. The views are encoded at once, each on a thread (PCD compression and PNG
  // deflate run on one core each); every file's bytes are the same whatever the order. PNGs are
  // SUB-filtered and deflated with zlib's run-length parse (core/internal/png.h), as OpenCV's
  // default: of the zlib levels and strategies measured (bench/dataset_writer_bench.cpp) the
  // fastest for each image, and the smallest but by 1 %; our encoder of that parse is faster.
  const auto write_view = [&](size_t v) {
    const View& view = frame.observation.views[v];
    ViewScratch& scratch = *scratch_[v];
    const int W = view.intrinsics.width_px, H = view.intrinsics.height_px;
    const std::string& camera = view.camera_name;
    if (files_.pcd) {
      WritePcd(temp_dir / DatasetPaths::CloudFile(camera), *view.cloud, files_.pcd_encoding,
               &scratch.pcd);
    }
    const auto write_png = [&](const std::string& name, const void* pixels, int channels,
                               int bit_depth) {
      WritePng(temp_dir / name, {pixels, W, H, channels, bit_depth}, &scratch.png);
    };
    if (files_.depth) write_png(DatasetPaths::DepthFile(camera), view.depth_mm.data(), 1, 16);
    if (files_.rgb) write_png(DatasetPaths::RgbFile(camera), view.rgb.data(), 3, 8);
    if (files_.label) write_png(DatasetPaths::LabelFile(camera), frame.labels[v].data(), 1, 8);
  };
  const size_t num_views = frame.observation.views.size();
  while (scratch_.size() < num_views) scratch_.push_back(std::make_unique<ViewScratch>());
  std::vector<std::exception_ptr> failures(num_views);
  std::vector<std::thread> others;
  for (size_t v = 1; v < num_views; ++v) {
    others.emplace_back([&, v] {
      try {
        write_view(v);
      } catch (...) {
        failures[v] = std::current_exception();
      }
    });
  }
  try {
    if (num_views > 0) write_view(0);
  } catch (...) {
    failures[0] = std::current_exception();
  }
  for (std::thread& t : others) t.join();
  for (const std::exception_ptr& failure : failures) {
    if (failure) std::rethrow_exception(failure);
  }
  for (const fs::directory_entry& file : fs::directory_iterator(temp_dir)) {
    bytes_written_ += file.file_size();
  }
  fs::remove_all(final_dir);
  fs::rename(temp_dir, final_dir);

  rows_[frame.truth.frame] = FramesCsvRow(frame.truth, rig_.cameras.size());
  rows_unwritten_ = true;
  if (std::chrono::steady_clock::now() - csv_written_ >= std::chrono::seconds(1)) Flush();
}

void DatasetWriter::Flush() {
  if (!rows_unwritten_) return;
  std::string csv = FramesCsvHeader(joint_count_, CameraNames()) + "\n";
  for (const auto& [index, row] : rows_) csv += row + "\n";
  WriteFileAtomically(paths_.frames_csv(), csv);
  rows_unwritten_ = false;
  csv_written_ = std::chrono::steady_clock::now();
}

DatasetWriter::~DatasetWriter() {
  try {
    Flush();
  } catch (...) {
    // The frames whose rows are lost are rendered again by a resume.
  }
}

}  // namespace cylpose::simulator
