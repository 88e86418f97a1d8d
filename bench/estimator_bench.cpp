// The estimator end to end and stage by stage on rendered paper-rig frames (Kinect v2 noise):
//   build/cylpose_bench --benchmark_filter='BM_Estimate|BM_Stage'
// Named BM_Estimate/<method>/<impl> (DESIGN.md section 5) and BM_Stage/<stage>/<impl>: impl fast
// (estimator/internal/fast_stages.h) or pcl_reference (PCL's stock classes, as the paper's was),
// measured in the same run.
#include <benchmark/benchmark.h>

#include <memory>

#include "core/units.h"
#include "estimator/estimator.h"
#include "estimator/internal/fast_stages.h"
#include "estimator/internal/pcl_stages.h"
#include "estimator/model_fit.h"
#include "robots/urdf.h"
#include "simulator/simulator.h"

namespace cylpose::estimator {
namespace {

// The shipped UR5 of cylinders, or (detailed) of meshes (robots/ur5_detailed/).
const robots::KinematicModel& Robot(bool detailed = false) {
  static const robots::KinematicModel robot(robots::ParseUrdfFile(robots::ShippedUrdfPath("ur5")));
  static const robots::KinematicModel meshes(
      robots::ParseUrdfFile(robots::ShippedUrdfPath("ur5_detailed")));
  return detailed ? meshes : robot;
}

std::vector<Observation> Render(bool detailed, bool miscalibrated = false) {
  simulator::SimulatorOptions options;
  options.seed = 1;
  if (miscalibrated) options.calibration_error = {1.0, 0.01};
  simulator::Simulator sim(Robot(detailed), simulator::PaperRig(), options);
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
}

// Eight paper postures (two from each sweep and the rest pose), rendered once per robot; or
// (miscalibrated) the cylinder UR5's through cameras 1 deg / 10 mm from their calibration.
const std::vector<Observation>& Frames(bool detailed = false, bool miscalibrated = false) {
  if (miscalibrated) {
    static const std::vector<Observation> off = Render(false, true);
    return off;
  }
  static const std::vector<Observation> cylinders = Render(false);
  if (!detailed) return cylinders;
  static const std::vector<Observation> meshes = Render(true);
  return meshes;
}

void BM_Estimate(benchmark::State& state, Method method, Implementation implementation,
                 bool detailed = false, bool miscalibrated = false, bool refine = true) {
  const std::vector<Observation>& frames = Frames(detailed, miscalibrated);
  CameraRefinement cameras;
  cameras.refine = refine;
  const MethodEstimator estimator(method, implementation, &Robot(detailed), "bench", cameras);
  size_t i = 0;
  StageTimes sum;
  double points = 0;
  for (auto _ : state) {
    const JointEstimate e = estimator.Estimate(frames[i++ % frames.size()]);
    benchmark::DoNotOptimize(e.q_deg[0]);
    sum.merge_ms += e.times.merge_ms;
    sum.crop_ms += e.times.crop_ms;
    sum.segment_ms += e.times.segment_ms;
    sum.filter_ms += e.times.filter_ms;
    sum.normals_ms += e.times.normals_ms;
    sum.fit_ms += e.times.fit_ms;
    sum.model_ms += e.times.model_ms;
    for (PaperLink link : kPaintedLinks) points += e.cluster_points[link];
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
  if (method == Method::kModelFit) state.counters["model_ms"] = mean(sum.model_ms);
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
// model_fit starts from proposed by the same implementation; model_ms is its own part.
BENCHMARK_CAPTURE(BM_Estimate, model_fit_fast, Method::kModelFit, Implementation::kFast)
    ->Name("BM_Estimate/model_fit/fast")
    ->UseRealTime()
    ->Unit(benchmark::kMillisecond);
// The same on the detailed UR5 (meshes: distance fields instead of closed forms).
BENCHMARK_CAPTURE(BM_Estimate, proposed_fast_detailed, Method::kProposed, Implementation::kFast,
                  true)
    ->Name("BM_Estimate/proposed/fast/detailed")
    ->UseRealTime()
    ->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_Estimate, model_fit_fast_detailed, Method::kModelFit, Implementation::kFast,
                  true)
    ->Name("BM_Estimate/model_fit/fast/detailed")
    ->UseRealTime()
    ->Unit(benchmark::kMillisecond);
// Camera refinement: model_fit (refining, as by default) through a rig 1 deg / 10 mm off, and on
// the calibrated frames without it (what the refinement's test and fallback cost there).
BENCHMARK_CAPTURE(BM_Estimate, model_fit_fast_miscalibrated, Method::kModelFit,
                  Implementation::kFast, false, true)
    ->Name("BM_Estimate/model_fit/fast/miscalibrated")
    ->UseRealTime()
    ->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_Estimate, model_fit_fast_no_refinement, Method::kModelFit,
                  Implementation::kFast, false, false, false)
    ->Name("BM_Estimate/model_fit/fast/no_refinement")
    ->UseRealTime()
    ->Unit(benchmark::kMillisecond);

// Each stage alone, on its real input: the same eight frames, the proposed method's options
// (its adaptive normal neighbourhoods). Inputs are prepared before timing; counter points_per_s
// counts the stage's input points (segment: every pixel of both views).
struct ReferenceFrame {
  Cloud::Ptr merged, cropped;
  std::array<Cloud::Ptr, 3> clusters, filtered;
  std::array<Normals::Ptr, 3> normals;
  std::array<int, 3> k{};
};
const EstimatorOptions& Proposed(Implementation implementation) {
  static const EstimatorOptions fast = EstimatorOptions::ForMethod(Method::kProposed);
  static const EstimatorOptions reference =
      EstimatorOptions::ForMethod(Method::kProposed, Implementation::kPclReference);
  return implementation == Implementation::kFast ? fast : reference;
}
const std::vector<ReferenceFrame>& ReferenceFrames() {
  static const std::vector<ReferenceFrame> frames = [] {
    const EstimatorOptions& o = Proposed(Implementation::kPclReference);
    std::vector<ReferenceFrame> out;
    for (const Observation& observation : Frames()) {
      ReferenceFrame f;
      f.merged = MergeViews(observation);
      f.cropped = CropToBox(*f.merged, o.crop_min_m, o.crop_max_m);
      f.clusters = SegmentByColour(*f.cropped, o.colour);
      for (int c = 0; c < 3; ++c) {
        f.filtered[c] = RemoveStatisticalOutliers(*f.clusters[c], o.outlier_k, o.outlier_alpha);
        f.k[c] = std::min<int>(
            AdaptiveNeighbourCount(*f.filtered[c], o.expected_radius_m[c], o.patch_fraction,
                                   o.adaptive_k_min, o.adaptive_k_max),
            static_cast<int>(f.filtered[c]->size()) - 1);
        f.normals[c] = EstimateNormals(*f.filtered[c], f.k[c]);
      }
      out.push_back(std::move(f));
    }
    return out;
  }();
  return frames;
}
// The fast stages, each frame segmented and filtered once (for the normals and fit stages).
std::vector<std::unique_ptr<fast::Stages>>& FastFrames() {
  static std::vector<std::unique_ptr<fast::Stages>> frames = [] {
    const EstimatorOptions& o = Proposed(Implementation::kFast);
    std::vector<std::unique_ptr<fast::Stages>> out;
    for (const Observation& observation : Frames()) {
      auto stages = std::make_unique<fast::Stages>();
      stages->Segment(observation, o);
      for (int c = 0; c < 3; ++c) {
        stages->RemoveOutliers(c, o);
        stages->EstimateNormals(c, fast::NormalNeighbours(stages->points(c), c, o));
      }
      out.push_back(std::move(stages));
    }
    return out;
  }();
  return frames;
}

enum class Stage { kSegment, kFilter, kNormals, kFit };

void BM_Stage(benchmark::State& state, Stage stage, Implementation implementation) {
  const std::vector<Observation>& frames = Frames();
  const EstimatorOptions& o = Proposed(implementation);
  const bool reference = implementation == Implementation::kPclReference;
  if (reference) ReferenceFrames();
  if (!reference) FastFrames();
  fast::Stages scratch;  // the fast segment and filter stages' own, rebuilt every iteration
  size_t i = 0;
  double points = 0;
  for (auto _ : state) {
    const size_t f = i++ % frames.size();
    if (reference) {
      const ReferenceFrame& r = ReferenceFrames()[f];
      switch (stage) {
        case Stage::kSegment: {
          const Cloud::Ptr merged = MergeViews(frames[f]);
          const Cloud::Ptr cropped = CropToBox(*merged, o.crop_min_m, o.crop_max_m);
          benchmark::DoNotOptimize(SegmentByColour(*cropped, o.colour));
          for (const View& v : frames[f].views) points += v.cloud->size();
          break;
        }
        case Stage::kFilter:
          for (int c = 0; c < 3; ++c) {
            benchmark::DoNotOptimize(
                RemoveStatisticalOutliers(*r.clusters[c], o.outlier_k, o.outlier_alpha));
            points += r.clusters[c]->size();
          }
          break;
        case Stage::kNormals:
          for (int c = 0; c < 3; ++c) {
            benchmark::DoNotOptimize(EstimateNormals(*r.filtered[c], r.k[c]));
            points += r.filtered[c]->size();
          }
          break;
        case Stage::kFit:
          for (int c = 0; c < 3; ++c) {
            benchmark::DoNotOptimize(FitCylinder(*r.filtered[c], *r.normals[c], o).inliers);
            points += r.filtered[c]->size();
          }
          break;
      }
      continue;
    }
    fast::Stages& prepared = *FastFrames()[f];
    switch (stage) {
      case Stage::kSegment:
        scratch.Segment(frames[f], o);
        for (const View& v : frames[f].views) points += v.cloud->size();
        break;
      case Stage::kFilter:
        state.PauseTiming();
        scratch.Segment(frames[f], o);
        state.ResumeTiming();
        for (int c = 0; c < 3; ++c) {
          points += scratch.num_points(c);
          scratch.RemoveOutliers(c, o);
        }
        break;
      case Stage::kNormals:
        // Recomputes the prepared frame's normals in place: the same input every time.
        for (int c = 0; c < 3; ++c) {
          prepared.EstimateNormals(c, fast::NormalNeighbours(prepared.points(c), c, o));
          points += prepared.num_points(c);
        }
        break;
      case Stage::kFit:
        for (int c = 0; c < 3; ++c) {
          benchmark::DoNotOptimize(
              fast::FitCylinder(prepared.points(c), prepared.normals(c), o, 1 + c).inliers);
          points += prepared.num_points(c);
        }
        break;
    }
  }
  state.counters["points_per_s"] = benchmark::Counter(points, benchmark::Counter::kIsRate);
}

#define CYLPOSE_STAGE(stage, name)                                                           \
  BENCHMARK_CAPTURE(BM_Stage, name##_fast, Stage::stage, Implementation::kFast)              \
      ->Name("BM_Stage/" #name "/fast")                                                      \
      ->UseRealTime()                                                                        \
      ->Unit(benchmark::kMillisecond);                                                       \
  BENCHMARK_CAPTURE(BM_Stage, name##_reference, Stage::stage, Implementation::kPclReference) \
      ->Name("BM_Stage/" #name "/pcl_reference")                                             \
      ->UseRealTime()                                                                        \
      ->Unit(benchmark::kMillisecond)
CYLPOSE_STAGE(kSegment, segment);
CYLPOSE_STAGE(kFilter, filter);
CYLPOSE_STAGE(kNormals, normals);
CYLPOSE_STAGE(kFit, fit);

}  // namespace
}  // namespace cylpose::estimator
