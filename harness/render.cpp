#include "harness/render.h"

#include <iostream>

#include "core/files.h"
#include "harness/interrupt.h"
#include "harness/occlusion_plan.h"
#include "harness/progress.h"
#include "harness/scenario_frames.h"
#include "robots/kinematic_model.h"
#include "robots/urdf.h"
#include "simulator/dataset_writer.h"

namespace cylpose::harness {

RunStatus RenderDataset(const scenarios::Scenario& scenario, const RenderOptions& options) {
  const robots::KinematicModel model(robots::ParseUrdfFile(scenario.robot_urdf));
  simulator::Simulator sim(model, scenario.rig, SimulatorOptionsFor(scenario, options.threads));
  RunStatus status;
  status.total = FramesToRun(scenario, options.max_frames);
  InstallInterruptHandlers();
  // Before anything is written: a band out of reach is bad input.
  const OcclusionPlan plan(scenario, model, status.total, options.threads);
  status.interrupted_by = InterruptSignal();
  if (status.interrupted_by != 0) return status;
  std::cerr << plan.Summary();
  simulator::DatasetWriter writer(options.out_dir, sim.nominal_rig(), model.num_joints(),
                                  options.resume ? simulator::DatasetWriter::Mode::kResume
                                                 : simulator::DatasetWriter::Mode::kNew,
                                  &sim.true_rig());
  if (!plan.empty()) WriteFileAtomically(options.out_dir / "occlusion.json", plan.Json());
  const Progress progress(status.total);
  simulator::RenderedFrame frame;
  for (int f = 0; f < status.total; ++f) {
    progress.Update(f);
    if (writer.Finished(f)) continue;
    if (InterruptSignal() != 0) break;
    sim.Render(f, scenario.postures_rad[f], plan.OccludersAt(f), &frame);
    writer.Write(frame);
  }
  status.interrupted_by = InterruptSignal();
  status.done = writer.finished_count();
  if (status.interrupted_by == 0) progress.Update(status.total);
  return status;
}

}  // namespace cylpose::harness
