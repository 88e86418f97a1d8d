#include "simulator/simulator.h"

#include <algorithm>

#include <tbb/parallel_for.h>
#include <tbb/task_arena.h>

#include "core/error.h"

namespace cylpose::simulator {

struct Simulator::Arena {
  explicit Arena(int threads) : arena(threads) {}
  tbb::task_arena arena;
};

Simulator::Simulator(const robots::KinematicModel& model, Rig nominal_rig,
                     const SimulatorOptions& options)
    : nominal_(std::move(nominal_rig)), options_(options), scene_(model, options.scene) {
  nominal_.Validate("rig");
  options_.calibration_error.Validate("calibration_error");
  if (options_.threads < 1) throw InputError("simulator", "threads", "must be >= 1");
  true_ = PerturbRig(nominal_, options_.calibration_error, options_.seed);
  workspaces_.resize(nominal_.cameras.size());
  if (options_.threads > 1 && nominal_.cameras.size() > 1) {
    arena_ = std::make_unique<Arena>(options_.threads);
  }
}

Simulator::~Simulator() = default;
Simulator::Simulator(Simulator&&) noexcept = default;
Simulator& Simulator::operator=(Simulator&&) noexcept = default;

RenderedFrame Simulator::Render(int frame, const Eigen::VectorXd& q_rad,
                                const std::vector<Occluder>& occluders) {
  RenderedFrame out;
  Render(frame, q_rad, occluders, &out);
  return out;
}

void Simulator::Render(int frame, const Eigen::VectorXd& q_rad,
                       const std::vector<Occluder>& occluders, RenderedFrame* out) {
  scene_.SetPosture(q_rad);
  scene_.SetOccluders(occluders);
  const int num_views = static_cast<int>(nominal_.cameras.size());
  out->observation.views.resize(num_views);
  out->labels.resize(num_views);
  out->truth = FrameTruth{};
  out->truth.frame = frame;
  out->truth.q_rad = q_rad;
  out->truth.views.resize(num_views);
  std::vector<RenderedView> rendered(num_views);
  // Views in parallel when there are threads for it, in one arena whose threads also split each
  // view's row passes (ParallelRows runs them in the arena it is called in): a thread whose view
  // is done takes rows of the other's, where views of one thread each waited for the slower view
  // (an operator seen by one camera: 1.13x). Results do not depend on the split.
  const bool parallel_views = arena_ != nullptr;
  auto render = [&](int c) {
    View& view = out->observation.views[c];
    RenderedView& r = rendered[c];
    r.cloud = std::move(view.cloud);
    r.depth_mm = std::move(view.depth_mm);
    r.rgb = std::move(view.rgb);
    r.label = std::move(out->labels[c]);
    RenderView(scene_, nominal_.cameras[c].sensor, true_.cameras[c].X_BC, options_.seed, frame, c,
               options_.threads, &workspaces_[c], &r);
  };
  if (parallel_views) {
    arena_->arena.execute([&] { tbb::parallel_for(0, num_views, render); });
  } else {
    for (int c = 0; c < num_views; ++c) render(c);
  }
  for (int c = 0; c < num_views; ++c) {
    const RigCamera& nominal = nominal_.cameras[c];
    View& view = out->observation.views[c];
    RenderedView& r = rendered[c];
    view.camera_name = nominal.name;
    view.intrinsics = nominal.sensor.intrinsics;
    view.X_BC = nominal.X_BC;
    view.cloud = std::move(r.cloud);
    view.depth_mm = std::move(r.depth_mm);
    view.rgb = std::move(r.rgb);
    out->labels[c] = std::move(r.label);
    for (PaperLink link : kAllPaperLinks) {  // the label of a paper link is its number
      LinkTruth& in_view = out->truth.views[c][link];
      in_view.visible_points = r.visible_points[Number(link)];
      in_view.visible_pixels = r.labelled_pixels[Number(link)];
      in_view.alone_pixels = r.alone_pixels[Number(link)];
      in_view.SetFraction();
      out->truth.links[link].Add(in_view);
    }
  }
  for (LinkTruth& t : out->truth.links.by_number) t.SetFraction();
}

FrameTruth Simulator::LinkVisibility(int frame, const Eigen::VectorXd& q_rad,
                                     const std::vector<Occluder>& occluders, PaperLink link,
                                     std::vector<LinkRays>* rays) {
  scene_.SetPosture(q_rad);
  scene_.SetOccluders(occluders);
  const int num_views = static_cast<int>(nominal_.cameras.size());
  FrameTruth truth;
  truth.frame = frame;
  truth.q_rad = q_rad;
  truth.views.resize(num_views);
  if (rays != nullptr) rays->resize(num_views);
  LinkTruth& merged = truth.links[link];
  for (int c = 0; c < num_views; ++c) {
    const LinkCount count = CountLinkInView(
        scene_, nominal_.cameras[c].sensor, true_.cameras[c].X_BC, options_.seed, frame, c,
        Number(link), &workspaces_[c], rays != nullptr ? &(*rays)[c] : nullptr);
    LinkTruth& in_view = truth.views[c][link];
    in_view.visible_pixels = count.labelled_pixels;
    in_view.alone_pixels = count.alone_pixels;
    in_view.SetFraction();
    merged.Add(in_view);
  }
  merged.SetFraction();
  return truth;
}

}  // namespace cylpose::simulator
