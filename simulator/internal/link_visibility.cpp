#include "simulator/internal/link_visibility.h"

#include <algorithm>
#include <cmath>

namespace cylpose::simulator::internal {

std::vector<AloneBox> AloneBoxes(const Scene& scene, const CameraIntrinsics& K,
                                 const Eigen::Isometry3d& X_BC) {
  const int W = K.width_px, H = K.height_px;
  const Eigen::Vector3f origin_B = X_BC.translation().cast<float>();
  std::vector<AloneBox> boxes;
  for (int link = 1; link <= 8; ++link) {
    const std::vector<Eigen::Vector3d> corners =
        scene.LabelBoundsCorners(static_cast<std::uint8_t>(link));
    if (corners.empty()) continue;
    int u0 = 0, u1 = W - 1, v0 = 0, v1 = H - 1;
    bool in_front = true;
    Eigen::Vector2d lo(1e30, 1e30), hi(-1e30, -1e30);
    double z_lo = 1e30, z_hi = -1e30;
    for (const Eigen::Vector3d& p_B : corners) {
      z_lo = std::min(z_lo, p_B.z());
      z_hi = std::max(z_hi, p_B.z());
      const Eigen::Vector3d p_C = X_BC.inverse() * p_B;
      if (p_C.z() < 1e-3) in_front = false;
      if (!in_front) continue;
      const Eigen::Vector2d uv = K.Project(p_C);
      lo = lo.cwiseMin(uv);
      hi = hi.cwiseMax(uv);
    }
    if (in_front) {
      // The rays are jittered by up to a few sigma_L: widen the box by 8 px.
      u0 = std::max(0, static_cast<int>(std::floor(lo.x())) - 8);
      v0 = std::max(0, static_cast<int>(std::floor(lo.y())) - 8);
      u1 = std::min(W - 1, static_cast<int>(std::ceil(hi.x())) + 8);
      v1 = std::min(H - 1, static_cast<int>(std::ceil(hi.y())) + 8);
    }
    if (u0 > u1 || v0 > v1) continue;
    const double camera_z = origin_B.z(), floor_z = scene.floor().z_m;
    const bool same_side =
        (camera_z > floor_z && z_lo > floor_z) || (camera_z < floor_z && z_hi < floor_z);
    boxes.push_back({link, u0, u1, v0, v1, same_side});
  }
  return boxes;
}

void CountAloneHits(const Scene& scene, const std::vector<AloneBox>& boxes,
                    const Eigen::Vector3f& origin_B, int width, int v0, int v1,
                    const std::uint8_t* label, const float* ax, const float* ay, const float* az,
                    AloneScratch* scratch, std::array<int, 9>* hits) {
  std::vector<Eigen::Vector3f>* dirs = &scratch->dirs;
  for (const AloneBox& box : boxes) {
    const int va = std::max(v0, box.v0), vb = std::min(v1 - 1, box.v1);
    if (va > vb) continue;
    dirs->clear();
    for (int v = va; v <= vb; ++v) {
      for (int u = box.u0; u <= box.u1; ++u) {
        const int j = (v - v0) * width + u;
        if (MayHitAlone(label[j], box)) dirs->emplace_back(ax[j], ay[j], az[j]);
      }
    }
    if (dirs->empty()) continue;
    bool* h = scratch->Hit(dirs->size());
    scene.IntersectLabelAlone(static_cast<std::uint8_t>(box.link), origin_B, dirs->data(),
                              static_cast<int>(dirs->size()), h);
    (*hits)[box.link] += static_cast<int>(std::count(h, h + dirs->size(), true));
  }
}

}  // namespace cylpose::simulator::internal
