#pragma once
// What the view renderer's steps share (simulator/view_renderer.cpp and the lab's colour,
// internal/lab_colour.cpp): the workspace's buffers, the view's fixed setup, where its pixels
// go, and the row-parallel loop. Internal to simulator/.

#include <array>
#include <cstdint>
#include <vector>

#include <tbb/blocked_range.h>
#include <tbb/enumerable_thread_specific.h>
#include <tbb/parallel_for.h>
#include <tbb/task_arena.h>

#include "simulator/internal/frustum_grid.h"
#include "simulator/internal/link_visibility.h"
#include "simulator/internal/multipath.h"
#include "simulator/internal/pixel_kernels.h"
#include "simulator/internal/render_buffers.h"
#include "simulator/view_renderer.h"

namespace cylpose::simulator {

struct ViewWorkspace::Impl {
  internal::CentreTable centres;
  internal::FrustumGrid grid;
  std::vector<float> depth_m;  // before flying pixels; 0: no return
  // Colour registration (ColourOptions::registration): per colour-camera bin the pixel of the
  // nearest return; the colours before registration.
  std::vector<int> bin_pixel;
  std::vector<int> colour_bin;  // each return's bin after the registration offset; -1: none
  std::vector<std::uint8_t> shaded_rgb;
  std::vector<std::uint8_t> colour_taken;  // by row: its registered colours taken
  // Multipath (NoiseOptions::multipath): each pixel's hit, and the view's lit blocks.
  internal::MultipathPixels multipath;
  internal::MultipathSources multipath_sources;
  internal::MultipathReceivers multipath_receivers;
  std::vector<float> multipath_bias;  // at each 2 x 2 cell's sample
  tbb::enumerable_thread_specific<internal::Chunk> chunks;
  tbb::enumerable_thread_specific<internal::RowScratch> rows;
};

namespace internal {

// What shading needs of each object, at index + 1 (0: nothing hit): its label, its albedo, and
// the infrared albedo approximated by the mean of the visible one.
struct Materials {
  std::vector<std::uint8_t> label;
  std::vector<float> red, green, blue, albedo;
};

// What every step reads of one view; fixed while it renders.
struct ViewSetup {
  const Scene& scene;
  const SensorModel& sensor;
  const Eigen::Isometry3d& X_BC;
  int W{0}, H{0};
  Eigen::Matrix3f R_BC{Eigen::Matrix3f::Identity()};
  Eigen::Vector3f origin_B{Eigen::Vector3f::Zero()};
  std::uint64_t view_key{0};
  const CentreTable* centre{nullptr};
  bool distorted{false};
  float inv_fx{0}, inv_fy{0};
  float recast_cos{0};  // sigma_L(theta) exceeds its theta-free part by 0.05 px below this
  const FrustumGrid* grid{nullptr};
  FloorPlane floor{};
  Eigen::Vector3f light_B{Eigen::Vector3f::Zero()};
  Materials materials{};
  std::vector<AloneBox> alone_boxes{};
  int blocks_per_row{0};
  std::vector<std::uint8_t> surely_sky{};  // per row and block
  // ColourOptions: this frame's gains per channel (exposure times white balance), the camera's
  // registration offset (depth pixels), the key of the paint's random field.
  std::array<float, 3> gain{1, 1, 1};
  float registration_du{0}, registration_dv{0};
  std::uint64_t paint_key{0};
};

// Where a view's pixels go.
struct ViewTarget {
  RenderedView& out;
  CloudXYZRGB& cloud;
  std::vector<float>& depth_m;
  MultipathPixels* multipath;  // nullptr unless NoiseOptions::multipath
};

// A cloud point's rgba: opaque, 8 bits a channel.
inline std::uint32_t PackedRgb(std::uint8_t r, std::uint8_t g, std::uint8_t b) {
  return 0xff000000u | static_cast<std::uint32_t>(r) << 16 | static_cast<std::uint32_t>(g) << 8 | b;
}

// Blocks of a row checked for sky, in pixels.
constexpr int kSkyBlock = 64;

// The view's setup: its camera, pixel centres (kept in the workspace), materials, light, sky
// blocks, the occluded links' boxes and this frame's colour draws.
ViewSetup PrepareView(const Scene& scene, const SensorModel& sensor, const Eigen::Isometry3d& X_BC,
                      std::uint64_t seed, int frame, int camera, ViewWorkspace::Impl* w);

// body(r0, r1) over rows [0, rows) in blocks of 8 on `threads` threads (TBB), or at once on this
// one: in the arena it is called in when that has `threads` (the simulator's views share one),
// else in an arena of its own.
template <typename F>
void ParallelRows(int rows, int threads, F body) {
  if (threads <= 1) {
    body(0, rows);
    return;
  }
  auto rows_in_parallel = [&] {
    tbb::parallel_for(tbb::blocked_range<int>(0, rows, 8),
                      [&](const tbb::blocked_range<int>& r) { body(r.begin(), r.end()); });
  };
  if (tbb::this_task_arena::max_concurrency() == threads) {
    rows_in_parallel();
  } else {
    tbb::task_arena arena(threads);
    arena.execute(rows_in_parallel);
  }
}

}  // namespace internal
}  // namespace cylpose::simulator
