#include "estimator/dataset.h"

#include <algorithm>
#include <cmath>
#include <fstream>
#include <iomanip>
#include <set>
#include <sstream>

#include <pcl/point_cloud.h>
#include <pcl/point_types.h>
#include <nlohmann/json.hpp>

#include "core/dataset_paths.h"
#include "core/error.h"
#include "estimator/internal/pcd.h"

namespace cylpose::estimator {
namespace fs = std::filesystem;
using nlohmann::json;

namespace {

const json& Field(const json& object, const char* key, const std::string& source,
                  const std::string& where) {
  if (!object.is_object() || !object.contains(key)) {
    throw InputError(source, where.empty() ? key : where + "." + key, "missing");
  }
  return object.at(key);
}

double Number(const json& object, const char* key, const std::string& source,
              const std::string& where) {
  const json& v = Field(object, key, source, where);
  if (!v.is_number()) throw InputError(source, where + "." + key, "must be a number");
  const double d = v.get<double>();
  if (!std::isfinite(d)) throw InputError(source, where + "." + key, "must be finite");
  return d;
}

int Integer(const json& object, const char* key, const std::string& source,
            const std::string& where) {
  const json& v = Field(object, key, source, where);
  if (!v.is_number_integer()) throw InputError(source, where + "." + key, "must be an integer");
  const auto i = v.get<long long>();
  if (i < 1 || i > 16384) throw InputError(source, where + "." + key, "must be 1 to 16384");
  return static_cast<int>(i);
}

}  // namespace

Dataset OpenDataset(const fs::path& dir, const fs::path& cameras_json) {
  Dataset dataset;
  dataset.dir = dir;
  const DatasetPaths paths(dir);
  const fs::path path = cameras_json.empty() ? paths.cameras_json() : cameras_json;
  const std::string source = path.string();
  std::error_code error;
  if (!fs::is_directory(dir, error)) throw InputError(dir.string(), "", "not a dataset directory");
  std::ifstream file(path);
  if (!file) throw InputError(source, "", "file not found");
  json root;
  try {
    root = json::parse(file);
  } catch (const json::exception& e) {  // syntax errors, and numbers beyond double's range
    throw InputError(source, "", std::string("not valid JSON: ") + e.what());
  }
  // {"cameras": [...]} as we write it, or a bare list of cameras.
  const json& cameras = root.is_array() ? root : Field(root, "cameras", source, "");
  if (!cameras.is_array() || cameras.empty()) {
    throw InputError(source, "cameras", "must be a non-empty list");
  }
  std::set<std::string> names;
  for (size_t i = 0; i < cameras.size(); ++i) {
    const std::string where = "cameras[" + std::to_string(i) + "]";
    const json& c = cameras[i];
    DatasetCamera camera;
    const json& name = Field(c, "name", source, where);
    if (!name.is_string() || name.get<std::string>().empty()) {
      throw InputError(source, where + ".name", "must be a non-empty string");
    }
    camera.name = name.get<std::string>();
    if (camera.name.find('/') != std::string::npos || camera.name == "." || camera.name == "..") {
      throw InputError(source, where + ".name", "must not name a path");
    }
    if (!names.insert(camera.name).second) {
      throw InputError(source, where + ".name", "duplicate camera name '" + camera.name + "'");
    }
    CameraIntrinsics& k = camera.intrinsics;
    k.width_px = Integer(c, "width_px", source, where);
    k.height_px = Integer(c, "height_px", source, where);
    k.fx_px = Number(c, "fx_px", source, where);
    k.fy_px = Number(c, "fy_px", source, where);
    k.cx_px = Number(c, "cx_px", source, where);
    k.cy_px = Number(c, "cy_px", source, where);
    if (c.contains("distortion")) {
      const json& d = c.at("distortion");
      if (!d.is_array() || d.size() != 5) {
        throw InputError(source, where + ".distortion", "must be 5 numbers (k1 k2 p1 p2 k3)");
      }
      for (int j = 0; j < 5; ++j) {
        if (!d[j].is_number()) throw InputError(source, where + ".distortion", "must be numbers");
        k.distortion[j] = d[j].get<double>();
      }
    }
    k.Validate(source + ": " + where);
    const json& X = Field(c, "X_BC", source, where);
    if (!X.is_array() || X.size() != 16) {
      throw InputError(source, where + ".X_BC", "must be 16 numbers (4x4, row-major)");
    }
    Eigen::Matrix4d M;
    for (int j = 0; j < 16; ++j) {
      if (!X[j].is_number()) throw InputError(source, where + ".X_BC", "must be numbers");
      M(j / 4, j % 4) = X[j].get<double>();
    }
    CheckRigidTransform(M, source, where + ".X_BC");
    camera.X_BC.matrix() = M;
    dataset.cameras.push_back(camera);
  }
  // Frames: the folders frames/NNNNNN (digits only; temporary ".tmp" folders are not frames).
  if (fs::is_directory(paths.frames_dir(), error)) {
    for (const auto& entry : fs::directory_iterator(paths.frames_dir())) {
      int frame = 0;
      if (entry.is_directory() && ParseFrameFolderName(entry.path().filename().string(), &frame)) {
        dataset.frames.push_back(frame);
      }
    }
  }
  std::sort(dataset.frames.begin(), dataset.frames.end());
  return dataset;
}

struct FrameReader::Buffers {
  PcdBuffers pcd;
};

FrameReader::FrameReader(const Dataset& dataset)
    : dataset_(dataset), buffers_(std::make_unique<Buffers>()) {}
FrameReader::~FrameReader() = default;

void FrameReader::Read(int frame, Observation* observation) {
  const Dataset& dataset = dataset_;
  const DatasetPaths paths(dataset.dir);
  std::vector<View>& views = observation->views;
  views.resize(dataset.cameras.size());
  for (size_t c = 0; c < dataset.cameras.size(); ++c) {
    const DatasetCamera& camera = dataset.cameras[c];
    const fs::path path = paths.cloud(frame, camera.name);
    std::error_code error;
    if (!fs::is_regular_file(path, error)) throw InputError(path.string(), "", "file not found");
    // The header first, checked against the camera before any point is read
    // (estimator/internal/pcd.h: PCL's reader allocates whatever a header claims, and crashes on
    // some malformed ones).
    const PcdHeader header = ReadPcdHeader(path);
    // Organized at the camera's size, as we write them; or, from another recorder, unorganized
    // (height 1) with no more points than the camera has pixels.
    const std::uint64_t claimed = header.width * header.height;
    const auto pixels = static_cast<std::uint64_t>(camera.intrinsics.num_pixels());
    const bool organized = header.width == static_cast<std::uint64_t>(camera.intrinsics.width_px) &&
                           header.height == static_cast<std::uint64_t>(camera.intrinsics.height_px);
    const bool unorganized = header.height == 1 && claimed <= pixels;
    if (!organized && !unorganized) {
      throw InputError(path.string(), "WIDTH/HEIGHT",
                       "is " + std::to_string(header.width) + " x " +
                           std::to_string(header.height) + ", camera '" + camera.name + "' is " +
                           std::to_string(camera.intrinsics.width_px) + " x " +
                           std::to_string(camera.intrinsics.height_px) + " (" +
                           std::to_string(claimed) + " points claimed)");
    }
    // Every field as a fresh View has it (a tracker may have set the covariance), but the
    // cloud's memory when nobody else holds it.
    std::shared_ptr<CloudXYZRGB> cloud = std::move(views[c].cloud);
    if (!cloud || cloud.use_count() > 1) cloud = std::make_shared<CloudXYZRGB>();
    View& view = views[c] = View{};
    ReadPcdPoints(path, header, cloud.get(), &buffers_->pcd);
    view.camera_name = camera.name;
    view.intrinsics = camera.intrinsics;
    view.X_BC = camera.X_BC;
    view.cloud = std::move(cloud);
  }
}

Observation ReadFrame(const Dataset& dataset, int frame) {
  Observation observation;
  FrameReader(dataset).Read(frame, &observation);
  return observation;
}

}  // namespace cylpose::estimator
