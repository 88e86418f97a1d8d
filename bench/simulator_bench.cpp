// The simulator's speed: one Kinect v2 view, and a two-view paper-rig frame (with and without an
// operator), with full noise.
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

// The detailed UR5: meshes of about 14,000 triangles in all (robots/generate_ur.py).
const robots::KinematicModel& Ur5Detailed() {
  static const robots::KinematicModel model(
      robots::ParseUrdfFile(robots::ShippedUrdfPath("ur5_detailed")));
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
  RenderedView view;  // reused across iterations
  ViewWorkspace workspace;
  // A first view outside the timing: it allocates the buffers (thousands of page faults) that
  // every later view reuses, as a dataset's or an evaluation's views do.
  scene.SetPosture(PaperPosture(frame));
  RenderView(scene, rig.cameras[0].sensor, rig.cameras[0].X_BC, 1, frame, 0,
             static_cast<int>(state.range(0)), &workspace, &view);
  for (auto _ : state) {
    scene.SetPosture(PaperPosture(frame));
    RenderView(scene, rig.cameras[0].sensor, rig.cameras[0].X_BC, 1, frame++, 0,
               static_cast<int>(state.range(0)), &workspace, &view);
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

// Scene::Intersect alone: the pixel-centre rays of one Kinect v2 view against the posed UR5 and
// floor, without the renderer's frustum grid (since session 33 the UR5's shapes are closed forms,
// each against every ray; Embree holds meshes only).
void BM_RenderRays(benchmark::State& state) {
  Scene scene(Ur5());
  scene.SetPosture(PaperPosture(0));
  const Rig rig = PaperRig();
  const CameraIntrinsics& K = rig.cameras[0].sensor.intrinsics;
  std::vector<Eigen::Vector3f> dirs;
  for (int v = 0; v < K.height_px; ++v) {
    for (int u = 0; u < K.width_px; ++u) {
      const Eigen::Vector2d xy = K.Undistort(u, v);
      dirs.push_back(
          (rig.cameras[0].X_BC.linear() * Eigen::Vector3d(xy.x(), xy.y(), 1).normalized())
              .cast<float>());
    }
  }
  std::vector<RayHit> hits(dirs.size());
  const Eigen::Vector3f origin = rig.cameras[0].X_BC.translation().cast<float>();
  for (auto _ : state) {
    scene.Intersect(origin, dirs.data(), static_cast<int>(dirs.size()), hits.data());
    benchmark::DoNotOptimize(hits.data());
  }
  state.counters["rays_per_s"] = benchmark::Counter(static_cast<double>(dirs.size()),
                                                    benchmark::Counter::kIsIterationInvariantRate);
}
BENCHMARK(BM_RenderRays)
    ->Name("BM_Render/rays/kinect_v2")
    ->UseRealTime()
    ->Unit(benchmark::kMillisecond);

// A two-view paper-rig frame, full noise and truth; arg: threads, and whether an operator stands
// beside the arm (paper_table1 has none; occlusion scenarios do), the robot, and the lab's colour
// (every ColourOptions artefact on and multipath, as scenarios/paper_lab.yaml has them).
void BM_RenderFrame(benchmark::State& state, bool with_operator, bool detailed, bool lab = false) {
  SimulatorOptions options;
  options.threads = static_cast<int>(state.range(0));
  Rig rig = PaperRig();
  if (lab) {
    for (RigCamera& c : rig.cameras) {
      c.sensor.colour = ColourOptions::All();
      c.sensor.noise.multipath = true;
    }
  }
  Simulator sim(detailed ? Ur5Detailed() : Ur5(), rig, options);
  Eigen::Isometry3d X_BF = Eigen::Isometry3d::Identity();
  X_BF.translation() = Eigen::Vector3d(0.2, -0.8, -0.7);
  const std::vector<Occluder> occluders =
      with_operator ? HumanOperator(X_BF) : std::vector<Occluder>{};
  int frame = 0;
  RenderedFrame f;  // reused, as a streaming evaluation reuses it
  // A first frame outside the timing: it allocates the clouds and the workspaces' buffers (with
  // the lab's colour and multipath about 15,000 page faults, some 30 ms on this VM, 0.3-0.7 ms
  // a frame over a one-second run) that a dataset's or an evaluation's later frames reuse.
  sim.Render(frame, PaperPosture(frame), occluders, &f);
  for (auto _ : state) {
    sim.Render(frame, PaperPosture(frame), occluders, &f);
    ++frame;
    benchmark::DoNotOptimize(f.truth.links[PaperLink::kShoulder].visible_points);
  }
  state.counters["frames_per_s"] =
      benchmark::Counter(1, benchmark::Counter::kIsIterationInvariantRate);
}
BENCHMARK_CAPTURE(BM_RenderFrame, paper_rig, false, false)
    ->Name("BM_Render/frame/paper_rig")
    ->Arg(1)
    ->Arg(2)
    ->ArgName("threads")
    ->UseRealTime()
    ->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_RenderFrame, paper_rig_operator, true, false)
    ->Name("BM_Render/frame/paper_rig_operator")
    ->Arg(1)
    ->Arg(2)
    ->ArgName("threads")
    ->UseRealTime()
    ->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_RenderFrame, paper_rig_detailed, false, true)
    ->Name("BM_Render/frame/paper_rig/detailed")
    ->Arg(1)
    ->Arg(2)
    ->ArgName("threads")
    ->UseRealTime()
    ->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_RenderFrame, paper_lab, false, true, true)
    ->Name("BM_Render/frame/paper_lab")
    ->Arg(1)
    ->Arg(2)
    ->ArgName("threads")
    ->UseRealTime()
    ->Unit(benchmark::kMillisecond);

}  // namespace
}  // namespace cylpose::simulator

BENCHMARK_MAIN();
