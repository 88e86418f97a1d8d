#pragma once
// One frame of the synthetic data generator: pose the robot, place the occluders, render every
// camera of the rig, and return the observation (what the estimator gets) with the truth beside
// it.

#include <array>
#include <cstdint>
#include <memory>
#include <vector>

#include <Eigen/Core>

#include "core/observation.h"
#include "core/paper_link.h"
#include "robots/kinematic_model.h"
#include "simulator/rig.h"
#include "simulator/scene.h"
#include "simulator/view_renderer.h"

namespace cylpose::simulator {

// One paper link's visibility in a view, or summed over views (the merged truth).
struct LinkTruth {
  int visible_points{0};       // pixels of the link with a return
  int visible_pixels{0};       // pixels whose ray hit the link, returned or not
  int alone_pixels{0};         // pixels it would cover alone (occluders, other links removed)
  double visible_fraction{0};  // visible_pixels / alone_pixels (BOP's visib_fract); 0 if unseen

  void SetFraction() {
    visible_fraction = alone_pixels > 0 ? static_cast<double>(visible_pixels) / alone_pixels : 0.0;
  }
  // Adds a view's counts (the merged truth sums them; its fraction is set after).
  void Add(const LinkTruth& view) {
    visible_points += view.visible_points;
    visible_pixels += view.visible_pixels;
    alone_pixels += view.alone_pixels;
  }
};

struct FrameTruth {
  int frame{0};
  Eigen::VectorXd q_rad;
  PerPaperLink<LinkTruth> links{};               // merged: summed over the views
  std::vector<PerPaperLink<LinkTruth>> views{};  // per camera, in the rig's order
};

struct RenderedFrame {
  Observation observation;  // nominal extrinsics, as a calibrated rig reports them
  FrameTruth truth;
  std::vector<std::vector<std::uint8_t>> labels;  // per view, row-major Label per pixel
};

struct SimulatorOptions {
  SceneOptions scene;
  CalibrationError calibration_error;
  std::uint64_t seed{0};
  int threads{1};  // rays of one view in parallel; changes speed, never results
};

class Simulator {
 public:
  Simulator(const robots::KinematicModel& model, Rig nominal_rig, const SimulatorOptions& options);
  ~Simulator();
  Simulator(Simulator&&) noexcept;
  Simulator& operator=(Simulator&&) noexcept;

  // Not thread-safe (re-poses the scene): use one Simulator per thread. With threads >= 2 the
  // views render concurrently.
  RenderedFrame Render(int frame, const Eigen::VectorXd& q_rad,
                       const std::vector<Occluder>& occluders = {});
  // The same into `out`, reusing the buffers of the frame it held before (clouds only where
  // nothing else holds them): a streaming loop allocates once.
  void Render(int frame, const Eigen::VectorXd& q_rad, const std::vector<Occluder>& occluders,
              RenderedFrame* out);

  // What Render(frame, q_rad, occluders) would give as the truth of one paper link, per view
  // (in the rig's order) and merged, at a small part of its cost: CountLinkInView per camera.
  // With `rays`, one LinkRays per view. Not thread-safe, as Render.
  FrameTruth LinkVisibility(int frame, const Eigen::VectorXd& q_rad,
                            const std::vector<Occluder>& occluders, PaperLink link,
                            std::vector<LinkRays>* rays = nullptr);

  const Scene& scene() const { return scene_; }
  const Rig& nominal_rig() const { return nominal_; }
  const Rig& true_rig() const { return true_; }

 private:
  struct Arena;  // TBB's, behind a pointer: TBB stays out of this header
  Rig nominal_;
  Rig true_;
  SimulatorOptions options_;
  Scene scene_;
  std::vector<ViewWorkspace> workspaces_;  // one per camera: the views may render concurrently
  // The threads the views render on, kept from frame to frame (one made per frame cost 1-2 % of
  // a paper-rig frame on 2 threads); null on one thread.
  std::unique_ptr<Arena> arena_;
};

}  // namespace cylpose::simulator
