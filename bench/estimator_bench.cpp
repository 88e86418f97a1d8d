// The estimator end to end on rendered paper-rig frames (Kinect v2 noise):
//   build/cylpose_bench --benchmark_filter=BM_Estimate
// Named BM_Estimate/<method>/<impl> (DESIGN.md section 5): impl fast (estimator/fast.h) or
// pcl_reference (PCL's stock classes, as the paper's was), measured in the same run.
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

void BM_Estimate(benchmark::State& state, Method method, Implementation implementation) {
  const std::vector<Observation>& frames = Frames();
  const EstimatorOptions options = EstimatorOptions::ForMethod(method, implementation);
  size_t i = 0;
  StageTimes sum;
  double points = 0;
  for (auto _ : state) {
    const JointEstimate e = Estimate(frames[i++ % frames.size()], options);
    benchmark::DoNotOptimize(e.q_deg[0]);
    sum.merge_ms += e.times.merge_ms;
    sum.crop_ms += e.times.crop_ms;
    sum.segment_ms += e.times.segment_ms;
    sum.filter_ms += e.times.filter_ms;
    sum.normals_ms += e.times.normals_ms;
    sum.fit_ms += e.times.fit_ms;
    points += e.cluster_points[0] + e.cluster_points[1] + e.cluster_points[2];
  }
  state.counters["frames_per_s"] =
      benchmark::Counter(1, benchmark::Counter::kIsIterationInvariantRate);
  // Where the time goes: mean milliseconds per frame of each stage, and the clusters' size.
  const auto mean = [&](double total) {
    return benchmark::Counter(total, benchmark::Counter::kAvgIterations);
  };
  state.counters["merge_ms"] = mean(sum.merge_ms);
  state.counters["crop_ms"] = mean(sum.crop_ms);
  state.counters["segment_ms"] = mean(sum.segment_ms);
  state.counters["filter_ms"] = mean(sum.filter_ms);
  state.counters["normals_ms"] = mean(sum.normals_ms);
  state.counters["fit_ms"] = mean(sum.fit_ms);
  state.counters["cluster_points"] = mean(points);
}
BENCHMARK_CAPTURE(BM_Estimate, original_fast, Method::kOriginal, Implementation::kFast)
    ->Name("BM_Estimate/original/fast")
    ->UseRealTime()
    ->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_Estimate, original_reference, Method::kOriginal, Implementation::kPclReference)
    ->Name("BM_Estimate/original/pcl_reference")
    ->UseRealTime()
    ->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_Estimate, proposed_fast, Method::kProposed, Implementation::kFast)
    ->Name("BM_Estimate/proposed/fast")
    ->UseRealTime()
    ->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_Estimate, proposed_reference, Method::kProposed, Implementation::kPclReference)
    ->Name("BM_Estimate/proposed/pcl_reference")
    ->UseRealTime()
    ->Unit(benchmark::kMillisecond);

}  // namespace
}  // namespace cylpose::estimator
