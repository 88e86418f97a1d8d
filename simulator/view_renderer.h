#pragma once
// Rendering one view of a Scene through a SensorModel (simulator/sensor.h). Its steps, in order,
// are the functions of view_renderer.cpp:
//
//   PrepareView    the pixel-centre rays, the frustum grid (which rays may meet an object other
//                  than the floor), the materials, the paper links' boxes for the visibility truth
//                  and the blocks of sky, whose rays meet nothing however the noise moves them;
//   per chunk of rows, over the spans of blocks that are not sky:
//     CastRays       lateral noise (each ray leaves from a jittered pixel position, with the
//                    incidence-free part of sigma_L), the floor, Embree for the rays the grid
//                    does not clear;
//     RecastGrazing  hits at grazing incidence cast again with their full sigma_L;
//     ShadeAndDepth  colour (Lambertian shading under one directional light plus ambient, with
//                    Gaussian noise), range limits (no return outside), return-amplitude dropout
//                    (amplitude ~ albedo cos(theta) / z^2 against a threshold: dark links and
//                    grazing incidence lose returns), axial noise;
//     CountAloneHits what each paper link would cover alone (simulator/internal/link_visibility.h);
//   multipath      (NoiseOptions::multipath) the robot's and occluders' returns moved by one
//                  diffuse bounce from the lit surfaces (simulator/internal/multipath.h);
//   per row, FinishRow:
//     FlyingPixels   at depth edges a pixel takes a depth between the two sides;
//     Quantise       disparity (Kinect v1) or millimetres, and the cloud's points;
//   then the per-label counts.
//
// Every random draw is a function of (seed, frame, camera, pixel): the thread count changes the
// speed, never a byte.

#include <array>
#include <cstdint>
#include <memory>
#include <vector>

#include <Eigen/Geometry>

#include "core/observation.h"
#include "simulator/scene.h"
#include "simulator/sensor.h"

namespace cylpose::simulator {

struct RenderedView {
  std::vector<std::uint16_t> depth_mm;  // row-major, 0 = no return
  std::vector<std::uint8_t> rgb;        // 3 per pixel
  std::vector<std::uint8_t> label;      // what each pixel's ray hit (Label / paper link)
  std::shared_ptr<CloudXYZRGB> cloud;   // organized, camera frame, NaN where no return
  // Per label: pixels whose ray hit it; of those, pixels with a return (points in the cloud);
  // pixels it would cover with everything else removed (paper links 1-8 only).
  std::array<int, kNumLabels> labelled_pixels{};
  std::array<int, kNumLabels> visible_points{};
  std::array<int, kNumLabels> alone_pixels{};
};

// The scratch space of rendering views (Pinocchio's Data): pixel-centre tables, the frustum grid
// and per-thread chunk buffers, kept from one view to the next because allocating (and
// page-faulting) them per view cost more than the ray casting. One workspace serves one
// RenderView call at a time; it changes no result.
class ViewWorkspace {
 public:
  ViewWorkspace();
  ~ViewWorkspace();
  ViewWorkspace(ViewWorkspace&&) noexcept;
  ViewWorkspace& operator=(ViewWorkspace&&) noexcept;

  struct Impl;
  Impl& impl() { return *impl_; }

 private:
  std::unique_ptr<Impl> impl_;
};

// Renders what `sensor` at true pose X_BC sees of the scene as posed, into `out`, reusing its
// buffers (and its cloud when nothing else holds it). Random draws come from
// (seed, frame, camera); `threads` only changes speed.
void RenderView(const Scene& scene, const SensorModel& sensor, const Eigen::Isometry3d& X_BC,
                std::uint64_t seed, int frame, int camera, int threads, ViewWorkspace* workspace,
                RenderedView* out);
// The same with a workspace and a view of its own.
RenderedView RenderView(const Scene& scene, const SensorModel& sensor,
                        const Eigen::Isometry3d& X_BC, std::uint64_t seed, int frame, int camera,
                        int threads = 1);

// What RenderView counts of one paper link, without rendering the rest of the view: the rays of
// the link's box (the pixels it may cover, widened for the jitter) cast exactly as RenderView
// casts them, then those that did not hit it cast against it alone. Equal to RenderView's
// labelled_pixels[link] and alone_pixels[link] for the same scene, seed, frame and camera
// (occlusion targets search with it; tests/simulator/occlusion_test.cpp holds it to RenderView).
// With `rays`, the directions (B) and depths of the rays that hit the link.
struct LinkCount {
  int labelled_pixels{0};
  int alone_pixels{0};
};
struct LinkRays {
  Eigen::Vector3f origin_B{Eigen::Vector3f::Zero()};
  std::vector<Eigen::Vector3f> dirs_B;
  std::vector<float> t;  // origin_B + t dirs_B is the hit
};
LinkCount CountLinkInView(const Scene& scene, const SensorModel& sensor,
                          const Eigen::Isometry3d& X_BC, std::uint64_t seed, int frame, int camera,
                          int link, ViewWorkspace* workspace, LinkRays* rays = nullptr);

}  // namespace cylpose::simulator
