#include "estimator/internal/pcl_stages.h"

#include <dlfcn.h>

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <stdexcept>

#include "estimator/internal/pcl_module.h"

namespace cylpose::estimator {

Cloud::Ptr MergeViews(const Observation& observation) {
  auto merged = std::make_shared<Cloud>();
  for (const View& view : observation.views) {
    if (!view.cloud) continue;
    const Eigen::Isometry3f X_BC = view.X_BC.cast<float>();
    merged->reserve(merged->size() + view.cloud->size() / 2);
    for (const pcl::PointXYZRGB& p : *view.cloud) {
      if (!IsReturn(p)) continue;
      pcl::PointXYZRGB q = p;
      q.getVector3fMap() = X_BC * p.getVector3fMap();
      merged->push_back(q);
    }
  }
  return merged;
}

Cloud::Ptr CropToBox(const Cloud& cloud, const Eigen::Vector3d& min_m,
                     const Eigen::Vector3d& max_m) {
  auto out = std::make_shared<Cloud>();
  const Eigen::Vector3f lo = min_m.cast<float>(), hi = max_m.cast<float>();
  for (const pcl::PointXYZRGB& p : cloud) {
    if (InBox(p.getVector3fMap(), lo, hi)) out->push_back(p);
  }
  return out;
}

Paint ClassifyColour(std::uint8_t r8, std::uint8_t g8, std::uint8_t b8, const ColourThresholds& t) {
  const double r = r8 / 255.0, g = g8 / 255.0, b = b8 / 255.0;
  const double max = std::max({r, g, b}), min = std::min({r, g, b});
  if (max < t.min_value || max <= 0) return Paint::kNone;
  const double saturation = (max - min) / max;
  if (saturation < t.min_saturation) return Paint::kNone;
  double hue;
  const double delta = max - min;
  if (max == r) {
    // The HSV formula's fmod((g - b) / delta, 6) is the quotient itself: g and b lie in [min,
    // max], so |g - b| <= delta and the quotient is within [-1, 1] (or NaN where delta is 0),
    // where fmod by 6 returns its argument. Without the library call.
    hue = 60.0 * ((g - b) / delta);
  } else if (max == g) {
    hue = 60.0 * ((b - r) / delta + 2.0);
  } else {
    hue = 60.0 * ((r - g) / delta + 4.0);
  }
  // hue in (-60, 360): red straddles 0.
  auto in = [&](const double(&window)[2]) {
    for (double h : {hue, hue - 360.0, hue + 360.0}) {
      if (h >= window[0] && h <= window[1]) return true;
    }
    return false;
  };
  if (in(t.blue_hue_deg)) return Paint::kBlue;
  if (in(t.red_hue_deg)) return Paint::kRed;
  if (in(t.green_hue_deg)) return Paint::kGreen;
  return Paint::kNone;
}

std::array<Cloud::Ptr, 3> SegmentByColour(const Cloud& cloud, const ColourThresholds& thresholds) {
  std::array<Cloud::Ptr, 3> clusters;
  for (auto& c : clusters) c = std::make_shared<Cloud>();
  for (const pcl::PointXYZRGB& p : cloud) {
    const Paint paint = ClassifyColour(p.r, p.g, p.b, thresholds);
    if (paint != Paint::kNone) clusters[static_cast<int>(paint)]->push_back(p);
  }
  return clusters;
}

// The stages on PCL's compiled classes, through the module (pcl_module.h).
Cloud::Ptr RemoveStatisticalOutliers(const Cloud& cloud, int k, double alpha) {
  return pcl_module::Loaded().remove_statistical_outliers(cloud, k, alpha);
}

Normals::Ptr EstimateNormals(const Cloud& cloud, int k) {
  return pcl_module::Loaded().estimate_normals(cloud, k);
}

CylinderFit FitCylinder(const Cloud& cloud, const Normals& normals, const EstimatorOptions& o) {
  return pcl_module::Loaded().fit_cylinder(cloud, normals, o);
}

namespace pcl_module {

std::vector<std::string> Candidates(const char* env, const std::string& object) {
  if (env != nullptr && *env != '\0') return {env};
  std::vector<std::string> out;
  const auto add = [&](const std::filesystem::path& path) {
    const std::string p = path.lexically_normal().string();
    if (std::find(out.begin(), out.end(), p) == out.end()) out.push_back(p);
  };
  if (!object.empty()) {
    const std::filesystem::path dir = std::filesystem::path(object).parent_path();
    add(dir / CYLPOSE_PCL_MODULE_FROM_BIN / CYLPOSE_PCL_MODULE_NAME);
    add(dir / CYLPOSE_PCL_MODULE_FROM_PYTHON / CYLPOSE_PCL_MODULE_NAME);
  }
  add(CYLPOSE_PCL_MODULE_INSTALLED);
  add(CYLPOSE_PCL_MODULE_BUILT);
  return out;
}

namespace {

// The file this code was loaded from: the Python extension's path, or the executable's.
std::string ThisObject() {
  Dl_info info{};
  if (dladdr(reinterpret_cast<void*>(&ThisObject), &info) != 0 && info.dli_fname != nullptr &&
      info.dli_fname[0] == '/') {
    return info.dli_fname;
  }
  std::error_code error;
  const std::filesystem::path exe = std::filesystem::read_symlink("/proc/self/exe", error);
  return error ? std::string() : exe.string();
}

const Stages* Open() {
  const std::vector<std::string> candidates =
      Candidates(std::getenv("CYLPOSE_PCL_MODULE"), ThisObject());
  std::string tried;
  for (const std::string& path : candidates) {
    tried += (tried.empty() ? "" : "; ") + path + ": ";
    void* handle = dlopen(path.c_str(), RTLD_NOW | RTLD_LOCAL);  // never closed
    if (handle == nullptr) {
      const char* why = dlerror();
      tried += why != nullptr ? why : "not loaded";
      continue;
    }
    const auto entry = reinterpret_cast<EntryPoint>(dlsym(handle, kEntryPoint));
    const Stages* stages = entry != nullptr ? entry() : nullptr;
    if (stages != nullptr && stages->abi == kAbi &&
        stages->size == static_cast<int>(sizeof(Stages))) {
      return stages;
    }
    tried += "not this build's module";
  }
  throw std::runtime_error("--impl pcl_reference: cannot load PCL's stages, " +
                           std::string(CYLPOSE_PCL_MODULE_NAME) + " (" + tried +
                           "); set CYLPOSE_PCL_MODULE to its path");
}

}  // namespace

const Stages& Loaded() {
  static const Stages* const stages = Open();  // a failed open is tried again on the next call
  return *stages;
}

}  // namespace pcl_module

}  // namespace cylpose::estimator
