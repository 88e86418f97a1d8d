#include "harness/render.h"

#include "harness/interrupt.h"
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
  simulator::DatasetWriter writer(options.out_dir, sim.nominal_rig(), model.num_joints(),
                                  options.resume ? simulator::DatasetWriter::Mode::kResume
                                                 : simulator::DatasetWriter::Mode::kNew,
                                  &sim.true_rig());
  InstallInterruptHandlers();
  const Progress progress(status.total);
  simulator::RenderedFrame frame;
  for (int f = 0; f < status.total; ++f) {
    progress.Update(f);
    if (writer.Finished(f)) continue;
    if (InterruptSignal() != 0) break;
    sim.Render(f, scenario.postures_rad[f], scenario.OccludersAt(f), &frame);
    writer.Write(frame);
  }
  status.interrupted_by = InterruptSignal();
  status.done = writer.finished_count();
  if (status.interrupted_by == 0) progress.Update(status.total);
  return status;
}

}  // namespace cylpose::harness
