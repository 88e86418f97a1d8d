#include "simulator/simulator.h"

#include "core/error.h"

namespace cylpose::simulator {

Simulator::Simulator(const robots::KinematicModel& model, Rig nominal_rig,
                     const SimulatorOptions& options)
    : nominal_(std::move(nominal_rig)), options_(options), scene_(model, options.scene) {
  nominal_.Validate("rig");
  options_.calibration_error.Validate("calibration_error");
  if (options_.threads < 1) throw InputError("simulator", "threads", "must be >= 1");
  true_ = PerturbRig(nominal_, options_.calibration_error, options_.seed);
}

RenderedFrame Simulator::Render(int frame, const Eigen::VectorXd& q_rad,
                                const std::vector<Occluder>& occluders) {
  scene_.SetPosture(q_rad);
  scene_.SetOccluders(occluders);
  RenderedFrame out;
  out.truth.frame = frame;
  out.truth.q_rad = q_rad;
  for (size_t c = 0; c < nominal_.cameras.size(); ++c) {
    const RigCamera& nominal = nominal_.cameras[c];
    RenderedView rendered = RenderView(scene_, nominal.sensor, true_.cameras[c].X_BC, options_.seed,
                                       frame, static_cast<int>(c), options_.threads);
    View view;
    view.camera_name = nominal.name;
    view.intrinsics = nominal.sensor.intrinsics;
    view.X_BC = nominal.X_BC;
    view.cloud = std::move(rendered.cloud);
    view.depth_mm = std::move(rendered.depth_mm);
    view.rgb = std::move(rendered.rgb);
    out.observation.views.push_back(std::move(view));
    out.labels.push_back(std::move(rendered.label));
    for (int link = 1; link <= 8; ++link) {
      LinkTruth& t = out.truth.links[link];
      t.visible_points += rendered.visible_points[link];
      t.visible_pixels += rendered.labelled_pixels[link];
      t.alone_pixels += rendered.alone_pixels[link];
    }
  }
  for (LinkTruth& t : out.truth.links) {
    t.visible_fraction =
        t.alone_pixels > 0 ? static_cast<double>(t.visible_pixels) / t.alone_pixels : 0.0;
  }
  return out;
}

}  // namespace cylpose::simulator
