#pragma once
// The truth of how much of each paper link a view shows (BOP's visib_fract): the pixels the link
// would cover alone, with occluders and the other links removed. A ray that hit the link in the
// full scene hits it alone; one that hit nothing misses it; one that hit the floor misses it when
// the link is on the camera's side of the floor (the cast stopped at the floor with nothing
// before it). Only the rest, inside the link's projected bounds, are cast against the link
// alone. Internal to simulator/.

#include <algorithm>
#include <array>
#include <cstdint>
#include <memory>
#include <vector>

#include <Eigen/Geometry>

#include "core/camera.h"
#include "simulator/scene.h"

namespace cylpose::simulator::internal {

// A paper link's projected bounds in one view, widened for the rays' jitter, in pixels.
struct AloneBox {
  int link, u0, u1, v0, v1;
  bool floor_hides_nothing;  // the link is on the camera's side of the floor
};

// The boxes of the paper links 1-8 the scene has, seen by a camera of intrinsics K at X_BC.
std::vector<AloneBox> AloneBoxes(const Scene& scene, const CameraIntrinsics& K,
                                 const Eigen::Isometry3d& X_BC);

// The rays cast against one link alone, and their answers; reused across chunks.
struct AloneScratch {
  std::vector<Eigen::Vector3f> dirs;
  std::unique_ptr<bool[]> hit;
  size_t capacity{0};

  bool* Hit(size_t n) {
    if (n > capacity) {
      capacity = std::max(n, 2 * capacity);
      hit.reset(new bool[capacity]);
    }
    return hit.get();
  }
};

// Whether a ray that hit `label` in the full scene is cast against the box's link alone: not if
// it hit the link (it meets it alone too), nothing (it misses it), or the floor with the link on
// the camera's side of it (the cast stopped at the floor with nothing before it).
inline bool MayHitAlone(std::uint8_t label, const AloneBox& box) {
  return label != box.link && label != kLabelNothing &&
         !(label == kLabelFloor && box.floor_hides_nothing);
}

// Adds to hits[link] the rays of rows [v0, v1) that meet the link alone but did not hit it in
// the full scene. `label` holds the rows' labels and (ax, ay, az) their rays' directions, both
// indexed from row v0.
void CountAloneHits(const Scene& scene, const std::vector<AloneBox>& boxes,
                    const Eigen::Vector3f& origin_B, int width, int v0, int v1,
                    const std::uint8_t* label, const float* ax, const float* ay, const float* az,
                    AloneScratch* scratch, std::array<int, 9>* hits);

}  // namespace cylpose::simulator::internal
