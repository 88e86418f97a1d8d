// The cylpose command line, and nothing else: parse each subcommand into its options struct,
// call one harness function, map the outcome to an exit code (0 ok, 1 a gate failed, 2 bad input
// or usage: one line on stderr naming the file and field, 128 + the signal when interrupted).

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <iostream>
#include <sstream>
#include <stdexcept>

#include <malloc.h>

#include <CLI/CLI.hpp>

#include "core/error.h"
#include "core/files.h"
#include "core/version.h"
#include "harness/calibrate.h"
#include "harness/estimate.h"
#include "harness/evaluate.h"
#include "harness/render.h"
#include "reports/bench_compare.h"
#include "reports/junit.h"
#include "reports/report_markdown.h"

namespace cylpose {
namespace {

constexpr int kExitOk = 0;
constexpr int kExitGateFailed = 1;
constexpr int kExitBadInput = 2;
// Interrupted by SIGINT or SIGTERM: 128 + the signal, as a shell reports it.
int ExitInterrupted(int signal) { return 128 + signal; }

std::vector<std::string> SplitComma(const std::string& text) {
  std::vector<std::string> out;
  std::stringstream s(text);
  for (std::string item; std::getline(s, item, ',');) {
    if (!item.empty()) out.push_back(item);
  }
  return out;
}

// Prints the comparison beside the paper's figures and each gate's verdict; 1 when a gate
// failed.
int Report(const reports::EvaluationResult& result) {
  if (const std::string line = reports::ComparisonLine(result.summaries); !line.empty()) {
    std::cout << line << "\n";
  }
  int exit_code = kExitOk;
  for (const reports::GateResult& g : result.gates) {
    std::cout << reports::GateLine(g) << "\n";
    if (!g.passed) exit_code = kExitGateFailed;
  }
  return exit_code;
}

// --junit FILE: the gates as JUnit XML (reports/junit.h), written atomically.
void WriteJUnit(const std::string& path, const std::string& suite,
                const reports::EvaluationResult& result) {
  if (!path.empty()) WriteFileAtomically(path, reports::JUnitXml(suite, result.gates));
}

int Finish(const harness::EvaluateOutcome& outcome, const std::string& junit,
           const std::string& suite) {
  if (const int signal = outcome.status.interrupted_by; signal != 0) {
    std::cerr << "interrupted: " << outcome.status.done << " of " << outcome.status.total
              << " frames finished; evaluate again with --resume to finish\n";
    return ExitInterrupted(signal);
  }
  WriteJUnit(junit, suite, outcome.result);
  return Report(outcome.result);
}

int Finish(const harness::RunStatus& status) {
  if (status.interrupted_by == 0) return kExitOk;
  std::cerr << "interrupted: " << status.done << " of " << status.total
            << " frames written whole; render again with --resume to finish\n";
  return ExitInterrupted(status.interrupted_by);
}

// A finished render: what it wrote, on stdout (stderr stays quiet off a terminal).
int Finish(const harness::RenderStatus& status) {
  if (status.interrupted_by == 0 && status.written > 0) {
    std::printf("rendered %d frames in %.2f s (%.1f frames/s), %.3f MB a frame\n", status.written,
                status.seconds, status.written / status.seconds,
                1e-6 * static_cast<double>(status.bytes) / status.written);
  }
  return Finish(static_cast<const harness::RunStatus&>(status));
}

int Finish(const harness::EstimateOutcome& outcome) {
  if (!outcome.tracked_rotation_deg.empty()) {
    std::string line = "tracked rig after the last frame, relative to cameras.json:";
    for (size_t c = 0; c < outcome.tracked_rotation_deg.size(); ++c) {
      char text[80];
      std::snprintf(text, sizeof text, "%s camera %zu %.3f deg %.2f mm", c ? "," : "", c,
                    outcome.tracked_rotation_deg[c], outcome.tracked_translation_mm[c]);
      line += text;
    }
    std::cerr << line << "; " << outcome.tracker_resets << " resets\n";
  }
  if (outcome.skipped > 0) {
    std::cerr << "estimated " << outcome.frames - outcome.skipped << " of " << outcome.frames
              << " frames; " << outcome.skipped << " skipped\n";
  }
  return kExitOk;
}

// What the command line collects before it knows which subcommand runs.
struct Arguments {
  std::string path, out, method{"proposed"}, impl{"fast"}, robot, methods, shard, estimates;
  std::string frame_list, joints, cameras, camera_sigma, junit, old_json, new_json;
  double threshold{0.05}, alpha{0.05};
  bool cpu_time{false};
  bool no_camera_refinement{false}, track_cameras{false};
  std::string estimate_out{"estimates.csv"}, score_method{"candidate"};
  std::string write{"pcd,depth,rgb,label"};
  std::string pcd_encoding{"binary_compressed"};
  std::vector<std::string> dirs;
  int frames{0}, threads{2};
  bool resume{false}, skip_bad_frames{false};
};

int Run(const std::string& command, const Arguments& a) {
  if (command == "estimate") {
    harness::EstimateOptions o;
    o.method = estimator::ParseMethod(a.method, "--method", "");
    o.implementation = estimator::ParseImplementation(a.impl, "--impl", "");
    o.out = a.estimate_out;
    o.skip_bad_frames = a.skip_bad_frames;
    o.robot_urdf = a.robot;
    o.cameras_json = a.cameras;
    o.cameras.refine = !a.no_camera_refinement;
    o.track_cameras = a.track_cameras;
    if (!a.camera_sigma.empty()) {
      const std::vector<std::string> v = SplitComma(a.camera_sigma);
      char* end = nullptr;
      const double deg = v.size() == 2 ? std::strtod(v[0].c_str(), &end) : -1;
      const bool deg_ok = end && *end == '\0';
      const double mm = v.size() == 2 ? std::strtod(v[1].c_str(), &end) : -1;
      if (!(deg_ok && end && *end == '\0' && deg > 0 && mm > 0 && std::isfinite(deg) &&
            std::isfinite(mm))) {
        throw InputError("--camera-sigma", "",
                         "'" + a.camera_sigma + "' is not DEG,MM (two numbers > 0)");
      }
      o.cameras.rotation_deg = deg;
      o.cameras.translation_mm = mm;
    }
    return Finish(harness::EstimateDataset(a.path, o));
  }
  if (command == "calibrate") {
    harness::CalibrateOptions o;
    o.out = a.out;
    o.frames = a.frame_list;
    o.joints_csv = a.joints;
    o.robot_urdf = a.robot;
    for (const estimator::CameraCalibration& c : harness::CalibrateDataset(a.path, o)) {
      std::printf(
          "%s: corrected by %.3f deg, %.2f mm; %d points of %d frames, residual RMS %.2f mm; "
          "sigma %.4f deg, %.3f mm\n",
          c.camera.c_str(), c.Rotation_deg(), c.Translation_mm(), c.points, c.frames,
          c.residual_rms_mm, c.sigma_rotation_deg.maxCoeff(), c.sigma_translation_mm.maxCoeff());
    }
    return kExitOk;
  }
  if (command == "render") {
    harness::RenderOptions o;
    o.out_dir = a.out;
    o.max_frames = a.frames;
    o.threads = a.threads;
    o.resume = a.resume;
    o.write = a.write;
    o.pcd_encoding = a.pcd_encoding;
    return Finish(harness::RenderDataset(scenarios::LoadScenario(a.path), o));
  }
  if (command == "evaluate") {
    harness::EvaluateOptions o;
    const scenarios::Scenario scenario = scenarios::LoadScenario(a.path);
    o.out_dir = a.out;
    o.methods = SplitComma(a.methods);
    o.implementation = estimator::ParseImplementation(a.impl, "--impl", "");
    o.max_frames = a.frames;
    o.threads = a.threads;
    if (!a.shard.empty()) o.shard = reports::ParseShard(a.shard, "--shard", std::getenv);
    o.resume = a.resume;
    return Finish(harness::Evaluate(scenario, o), a.junit, scenario.name);
  }
  if (command == "reproduce") {
    return Finish(harness::Reproduce(CYLPOSE_SOURCE_DIR, a.threads), "", "");
  }
  if (command == "merge") {
    const reports::EvaluationResult result =
        harness::MergeEvaluations({a.dirs.begin(), a.dirs.end()}, a.out);
    WriteJUnit(a.junit, std::filesystem::path(a.out).filename().string(), result);
    return Report(result);
  }
  if (command == "bench-compare") {
    reports::BenchCompareOptions o;
    o.threshold = a.threshold;
    o.alpha = a.alpha;
    o.cpu_time = a.cpu_time;
    const reports::BenchComparison c = reports::CompareBenchmarks(a.old_json, a.new_json, o);
    std::cout << reports::BenchComparisonTable(c, o);
    return c.regressed() ? kExitGateFailed : kExitOk;
  }
  if (command == "score") {
    const std::string json = harness::ScoreEstimates(a.path, a.estimates, a.score_method);
    if (a.out.empty()) {
      std::cout << json;
    } else {
      std::filesystem::create_directories(a.out);
      WriteFileAtomically(std::filesystem::path(a.out) / "summary.json", json);
    }
    return kExitOk;
  }
  throw std::logic_error("no subcommand " + command);
}

}  // namespace
}  // namespace cylpose

int main(int argc, char** argv) {
  using cylpose::Arguments;
  // glibc gives freed memory at the top of a thread's heap back to the kernel above 128 KiB
  // free; a frame's encoders (zlib's state, OpenCV's rows) free megabytes every frame, so the
  // render wrote 100 frames through 2,201 madvise calls and faulted the pages in again (sys
  // 0.73 s of 5.7 s). Kept up to 256 MiB: 103 calls, peak RSS 184 -> 189 MiB.
  mallopt(M_TRIM_THRESHOLD, 256 << 20);
  CLI::App app{"cylpose: posture measurement of an articulated manipulator from RGB-D clouds"};
  app.set_version_flag("--version", std::string("cylpose ") + cylpose::Version() + " (commit " +
                                        cylpose::GitCommit() + ")");
  app.require_subcommand(1);
  Arguments a;
  CLI::App* estimate = app.add_subcommand(
      "estimate",
      "Estimate q1-q3 (model_fit: q1-q6) for every frame of a dataset directory (rendered or "
      "recorded)");
  estimate->add_option("DATASET", a.path, "Dataset directory (cameras.json, frames/)")->required();
  estimate->add_option("--method", a.method, "original, proposed or model_fit")
      ->capture_default_str();
  estimate->add_option(
      "--robot", a.robot,
      "URDF of the robot: model_fit fits it, the paper's methods take its dimensions "
      "(default: the shipped UR5)");
  estimate->add_option("--out", a.estimate_out, "Where to write the estimates CSV")
      ->capture_default_str();
  estimate->add_option("--impl", a.impl, "fast or pcl_reference (PCL's stock classes)")
      ->capture_default_str();
  estimate->add_option("--cameras", a.cameras,
                       "cameras.json to use instead of the dataset's (one from `calibrate`)");
  estimate->add_option("--camera-sigma", a.camera_sigma,
                       "model_fit: the rig's calibration uncertainty per camera, DEG,MM (one "
                       "sigma; default 1,10), the camera refinement's prior");
  estimate->add_flag("--no-camera-refinement", a.no_camera_refinement,
                     "model_fit: take cameras.json as exact (no per-frame camera correction)");
  estimate->add_flag("--track-cameras", a.track_cameras,
                     "model_fit: the rig is static; carry its corrections from frame to frame "
                     "(a running estimate, in frame order)");
  estimate->add_flag("--skip-bad-frames", a.skip_bad_frames,
                     "Skip (and name) frames whose clouds are missing or unreadable instead of "
                     "failing");

  CLI::App* calibrate = app.add_subcommand(
      "calibrate",
      "Calibrate a dataset's cameras with the robot as the target, from frames of known joint "
      "angles, into a cameras.json");
  calibrate->add_option("DATASET", a.path, "Dataset directory (cameras.json: the start)")
      ->required();
  calibrate->add_option("--out", a.out, "cameras.json to write")->required();
  calibrate->add_option("--frames", a.frame_list, "Frames to use, e.g. 0,4,10-19 (default: all)");
  calibrate->add_option("--joints", a.joints,
                        "CSV of each frame's joint angles, frame,q1_deg..q6_deg (default: the "
                        "dataset's frames.csv)");
  calibrate->add_option("--robot", a.robot, "URDF of the robot (default: the shipped UR5)");

  CLI::App* render =
      app.add_subcommand("render", "Render a scenario's frames into a dataset directory");
  render->add_option("SCENARIO", a.path, "Scenario YAML")->required();
  render->add_option("--out", a.out, "Dataset directory to write")->required();
  render->add_option("--frames", a.frames, "Render only the first N frames (0: all)")
      ->capture_default_str();
  render->add_option("--threads", a.threads, "Threads per frame")->capture_default_str();
  render->add_flag("--resume", a.resume,
                   "Complete the dataset in --out: keep its finished frames, render the rest");
  render
      ->add_option("--write", a.write,
                   "The files each camera's view gets, a comma list of pcd, depth, rgb, label")
      ->capture_default_str();
  render
      ->add_option("--pcd-encoding", a.pcd_encoding,
                   "The clouds' PCD DATA: binary_compressed (a fifth of the bytes) or binary (no "
                   "compression: faster to write and to read)")
      ->capture_default_str();

  CLI::App* evaluate = app.add_subcommand(
      "evaluate",
      "Render, estimate and score a scenario; summary.json and errors.csv; exit 1 if a gate fails");
  evaluate->add_option("SCENARIO", a.path, "Scenario YAML")->required();
  evaluate->add_option("--out", a.out, "Output directory")->required();
  evaluate->add_option("--methods", a.methods, "Comma-separated methods (default: the scenario's)");
  evaluate->add_option("--frames", a.frames, "Only the first N frames (0: all)")
      ->capture_default_str();
  evaluate->add_option("--threads", a.threads, "Frames rendered and estimated in parallel")
      ->capture_default_str();
  evaluate->add_flag("--resume", a.resume,
                     "Finish an interrupted evaluation in --out without redoing its frames");
  evaluate->add_option("--impl", a.impl, "fast or pcl_reference (PCL's stock classes)")
      ->capture_default_str();
  evaluate->add_option("--shard", a.shard,
                       "i/N: only frames i, i + N, i + 2N, ... (merge the N folders with `merge`); "
                       "auto: the shard of a Slurm array job (SLURM_ARRAY_TASK_ID, _COUNT); "
                       "auto/N: of a Kubernetes Indexed Job (JOB_COMPLETION_INDEX) or Slurm");
  evaluate->add_option("--junit", a.junit, "Also write the gates as JUnit XML to this file");

  CLI::App* merge = app.add_subcommand(
      "merge", "Merge the output folders of evaluate --shard 0/N .. N-1/N into one evaluation");
  merge->add_option("SHARD_DIRS", a.dirs, "The shards' output folders")->required();
  merge->add_option("--out", a.out, "Output directory")->required();
  merge->add_option("--junit", a.junit, "Also write the gates as JUnit XML to this file");

  CLI::App* bench_compare = app.add_subcommand(
      "bench-compare",
      "Compare two Google Benchmark JSON files (--benchmark_repetitions=N): the change of each "
      "median and a Mann-Whitney U test; exit 1 on a significant regression");
  bench_compare->add_option("OLD", a.old_json, "The baseline's --benchmark_out JSON")->required();
  bench_compare->add_option("NEW", a.new_json, "The candidate's --benchmark_out JSON")->required();
  bench_compare
      ->add_option("--threshold", a.threshold, "A slowdown of the median beyond this fraction ...")
      ->capture_default_str();
  bench_compare->add_option("--alpha", a.alpha, "... with a U test p below this is a regression")
      ->capture_default_str();
  bench_compare->add_flag("--cpu-time", a.cpu_time, "Compare cpu_time instead of real_time");

  CLI::App* score = app.add_subcommand(
      "score", "Score an estimates CSV (any estimator's) against a dataset's truth");
  score->add_option("DATASET", a.path, "Dataset directory (frames.csv holds the truth)")
      ->required();
  score->add_option("ESTIMATES", a.estimates, "estimates.csv")->required();
  score->add_option("--method", a.score_method, "Name to file the results under")
      ->capture_default_str();
  score->add_option("--out", a.out, "Write summary.json here (default: print it)");

  CLI::App* reproduce = app.add_subcommand(
      "reproduce",
      "Evaluate scenarios/paper_table1.yaml into reports/paper_table1/ and compare with the paper");
  reproduce->add_option("--threads", a.threads, "Frames rendered and estimated in parallel")
      ->capture_default_str();
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    const int code = app.exit(e);
    return code == 0 ? 0 : cylpose::kExitBadInput;
  }
  try {
    return cylpose::Run(app.get_subcommands().front()->get_name(), a);
  } catch (const cylpose::InputError& e) {
    std::cerr << e.what() << "\n";
    return cylpose::kExitBadInput;
  } catch (const std::exception& e) {  // e.g. an --out folder that cannot be written
    std::cerr << "cylpose: " << e.what() << "\n";
    return cylpose::kExitBadInput;
  }
}
