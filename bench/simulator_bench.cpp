// The simulator's speed: one Kinect v2 view, and a two-view paper-rig frame, with full noise.
//   build/cylpose_bench --benchmark_filter=BM_Render
#include <benchmark/benchmark.h>

#include "core/units.h"
#include "robots/urdf.h"
#include "simulator/simulator.h"

namespace cylpose::simulator {
namespace {

const robots::KinematicModel& Ur5() {
  static const robots::KinematicModel model(robots::ParseUrdfFile(robots::ShippedUrdfPath("ur5")));
  return model;
}

Eigen::VectorXd PaperPosture(int i) {
  Eigen::VectorXd q(6);
  q << DegToRad(-90 + i % 181), DegToRad(-90), 0, DegToRad(-90), 0, 0;
  return q;
}

// One view, full Kinect v2 noise; arg: threads.
void BM_RenderView(benchmark::State& state) {
  Scene scene(Ur5());
  const Rig rig = PaperRig();
  int frame = 0;
  for (auto _ : state) {
    scene.SetPosture(PaperPosture(frame));
    RenderedView view = RenderView(scene, rig.cameras[0].sensor, rig.cameras[0].X_BC, 1, frame++, 0,
                                   static_cast<int>(state.range(0)));
    benchmark::DoNotOptimize(view.depth_mm.data());
  }
  const double rays = static_cast<double>(rig.cameras[0].sensor.intrinsics.num_pixels());
  state.counters["rays_per_s"] =
      benchmark::Counter(rays, benchmark::Counter::kIsIterationInvariantRate);
}
BENCHMARK(BM_RenderView)
    ->Name("BM_Render/view/kinect_v2")
    ->Arg(1)
    ->Arg(2)
    ->ArgName("threads")
    ->UseRealTime()
    ->Unit(benchmark::kMillisecond);

// A two-view paper-rig frame with an operator, full noise and truth; arg: threads.
void BM_RenderFrame(benchmark::State& state) {
  SimulatorOptions options;
  options.threads = static_cast<int>(state.range(0));
  Simulator sim(Ur5(), PaperRig(), options);
  Eigen::Isometry3d X_BF = Eigen::Isometry3d::Identity();
  X_BF.translation() = Eigen::Vector3d(0.2, -0.8, -0.7);
  const std::vector<Occluder> person = HumanOperator(X_BF);
  int frame = 0;
  for (auto _ : state) {
    RenderedFrame f = sim.Render(frame, PaperPosture(frame), person);
    ++frame;
    benchmark::DoNotOptimize(f.truth.links[2].visible_points);
  }
  state.counters["frames_per_s"] =
      benchmark::Counter(1, benchmark::Counter::kIsIterationInvariantRate);
}
BENCHMARK(BM_RenderFrame)
    ->Name("BM_Render/frame/paper_rig")
    ->Arg(1)
    ->Arg(2)
    ->ArgName("threads")
    ->UseRealTime()
    ->Unit(benchmark::kMillisecond);

}  // namespace
}  // namespace cylpose::simulator

BENCHMARK_MAIN();
