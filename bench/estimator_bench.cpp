// The estimator end to end on rendered paper-rig frames (Kinect v2 noise):
//   build/cylpose_bench --benchmark_filter=BM_Estimate
// Named BM_Estimate/<method>/<impl> (DESIGN.md section 5). Today's only implementation is the
// one built from PCL's stock classes, as the paper's was: pcl_reference.
#include <benchmark/benchmark.h>

#include "core/units.h"
#include "estimator/estimator.h"
#include "robots/urdf.h"
#include "simulator/simulator.h"

namespace cylpose::estimator {
namespace {

// Eight paper postures (two from each sweep and the rest pose), rendered once.
const std::vector<Observation>& Frames() {
  static const std::vector<Observation> frames = [] {
    const robots::KinematicModel robot(robots::ParseUrdfFile(robots::ShippedUrdfPath("ur5")));
    simulator::SimulatorOptions options;
    options.seed = 1;
    simulator::Simulator sim(robot, simulator::PaperRig(), options);
    const double postures[8][3] = {{-60, -90, 0}, {0, -90, 0},   {45, -90, 0}, {0, -150, 0},
                                   {0, -30, 0},   {0, -90, -60}, {0, -90, 45}, {80, -90, 0}};
    std::vector<Observation> out;
    for (int i = 0; i < 8; ++i) {
      Eigen::VectorXd q(6);
      q << DegToRad(postures[i][0]), DegToRad(postures[i][1]), DegToRad(postures[i][2]),
          DegToRad(-90), 0, 0;
      out.push_back(sim.Render(i, q).observation);
    }
    return out;
  }();
  return frames;
}

void BM_Estimate(benchmark::State& state, Method method) {
  const std::vector<Observation>& frames = Frames();
  const EstimatorOptions options = EstimatorOptions::ForMethod(method);
  size_t i = 0;
  for (auto _ : state) {
    const JointEstimate e = Estimate(frames[i++ % frames.size()], options);
    benchmark::DoNotOptimize(e.q_deg[0]);
  }
  state.counters["frames_per_s"] =
      benchmark::Counter(1, benchmark::Counter::kIsIterationInvariantRate);
}
BENCHMARK_CAPTURE(BM_Estimate, original, Method::kOriginal)
    ->Name("BM_Estimate/original/pcl_reference")
    ->UseRealTime()
    ->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_Estimate, proposed, Method::kProposed)
    ->Name("BM_Estimate/proposed/pcl_reference")
    ->UseRealTime()
    ->Unit(benchmark::kMillisecond);

}  // namespace
}  // namespace cylpose::estimator
