// The cylpose command line: parse, call the libraries, map errors to exit codes
// (0 ok, 1 a gate failed, 2 bad input or usage: one line on stderr naming the file and field).

#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <exception>
#include <fstream>
#include <iostream>
#include <map>
#include <mutex>
#include <sstream>
#include <thread>

#include <CLI/CLI.hpp>
#include <nlohmann/json.hpp>

#include "cli/interrupt.h"
#include "core/error.h"
#include "core/files.h"
#include "core/units.h"
#include "estimator/dataset.h"
#include "estimator/estimator.h"
#include "estimator/model_fit.h"
#include "reports/csv.h"
#include "reports/evaluation.h"
#include "reports/journal.h"
#include "reports/overlay.h"
#include "reports/summary.h"
#include "robots/urdf.h"
#include "scenarios/scenario.h"
#include "simulator/dataset_writer.h"

namespace cylpose {
namespace {

constexpr int kExitOk = 0;
constexpr int kExitGateFailed = 1;
constexpr int kExitBadInput = 2;
// Interrupted by SIGINT or SIGTERM: 128 + the signal, as a shell reports it.
int ExitInterrupted(int signal) { return 128 + signal; }

// A progress line on a terminal (frames done, frames/s, time left), nothing otherwise (CI,
// pipes).
class Progress {
 public:
  explicit Progress(int total)
      : total_(total), tty_(isatty(STDERR_FILENO) != 0), start_(std::chrono::steady_clock::now()) {}
  void Update(int done) const {
    if (!tty_) return;
    const double s =
        std::chrono::duration<double>(std::chrono::steady_clock::now() - start_).count();
    const double rate = s > 0 ? done / s : 0;
    const double left = rate > 0 ? (total_ - done) / rate : 0;
    std::fprintf(stderr, "\r%d/%d frames, %.1f frames/s, %.0f s left   ", done, total_, rate, left);
  }
  ~Progress() {
    if (tty_) std::fprintf(stderr, "\n");
  }

 private:
  int total_;
  bool tty_;
  std::chrono::steady_clock::time_point start_;
};

// A frame whose clouds cannot be read is bad input (exit 2, nothing written), unless
// `skip_bad_frames`: then it is named, skipped and counted (a recording's dropped frames).
// model_fit reads the robot from `robot_urdf` (the shipped UR5 when empty).
int RunEstimate(const std::string& dataset_dir, const std::string& method_name,
                const std::string& impl, const std::string& out_path, bool skip_bad_frames,
                const std::string& robot_urdf) {
  const estimator::Method method = estimator::ParseMethod(method_name, "--method", "");
  std::unique_ptr<robots::KinematicModel> model;
  if (method == estimator::Method::kModelFit) {
    model = std::make_unique<robots::KinematicModel>(robots::ParseUrdfFile(
        robot_urdf.empty() ? robots::ShippedUrdfPath("ur5") : std::filesystem::path(robot_urdf)));
  }
  const estimator::MethodEstimator estimator(
      method, estimator::ParseImplementation(impl, "--impl", ""), model.get());
  const estimator::Dataset dataset = estimator::OpenDataset(dataset_dir);
  std::ostringstream csv;
  csv << reports::EstimatesCsvHeader(method == estimator::Method::kModelFit ? kMaxJoints
                                                                            : kPaperJoints)
      << "\n";
  int skipped = 0, done = 0;
  const Progress progress(static_cast<int>(dataset.frames.size()));
  for (int frame : dataset.frames) {
    progress.Update(done++);
    Observation observation;
    try {
      observation = estimator::ReadFrame(dataset, frame);
    } catch (const InputError& error) {
      if (!skip_bad_frames) throw;
      std::cerr << error.what() << " (frame " << frame << " skipped)\n";
      ++skipped;
      continue;
    }
    const JointEstimate e = estimator.Estimate(observation);
    csv << reports::EstimatesCsvRow(frame, e) << "\n";
  }
  progress.Update(done);
  WriteFileAtomically(out_path, csv.str());
  if (skipped > 0) {
    std::cerr << "estimated " << dataset.frames.size() - skipped << " of " << dataset.frames.size()
              << " frames; " << skipped << " skipped\n";
  }
  return kExitOk;
}

// A scenario's robot and simulator, built once per command; the model outlives the simulator
// that refers to it. Also the frame count a --frames option leaves.
struct ScenarioSimulator {
  ScenarioSimulator(const scenarios::Scenario& scenario, int threads, int max_frames)
      : model(robots::ParseUrdfFile(scenario.robot_urdf)),
        sim(model, scenario.rig, Options(scenario, threads)),
        frames(max_frames > 0 ? std::min(max_frames, scenario.num_frames())
                              : scenario.num_frames()) {}

  static simulator::SimulatorOptions Options(const scenarios::Scenario& scenario, int threads) {
    if (threads < 1) throw InputError("--threads", "", "must be >= 1");
    simulator::SimulatorOptions options;
    options.scene = scenario.scene;
    options.calibration_error = scenario.calibration_error;
    options.seed = scenario.seed;
    options.threads = threads;
    return options;
  }

  robots::KinematicModel model;
  simulator::Simulator sim;
  int frames;
};

int RunRender(const std::string& scenario_path, const std::string& out_dir, int max_frames,
              int threads, bool resume) {
  const scenarios::Scenario scenario = scenarios::LoadScenario(scenario_path);
  ScenarioSimulator run(scenario, threads, max_frames);
  simulator::DatasetWriter writer(
      out_dir, run.sim.nominal_rig(), run.model.num_joints(),
      resume ? simulator::DatasetWriter::Mode::kResume : simulator::DatasetWriter::Mode::kNew);
  cli::InstallInterruptHandlers();
  const Progress progress(run.frames);
  simulator::RenderedFrame frame;
  for (int f = 0; f < run.frames; ++f) {
    progress.Update(f);
    if (writer.Finished(f)) continue;
    if (cli::InterruptSignal() != 0) break;
    run.sim.Render(f, scenario.postures_rad[f], scenario.OccludersAt(f), &frame);
    writer.Write(frame);
  }
  if (const int signal = cli::InterruptSignal(); signal != 0) {
    std::cerr << "interrupted: " << writer.finished_count() << " of " << run.frames
              << " frames written whole; render again with --resume to finish\n";
    return ExitInterrupted(signal);
  }
  progress.Update(run.frames);
  return kExitOk;
}

std::vector<std::string> SplitComma(const std::string& text) {
  std::vector<std::string> out;
  std::stringstream s(text);
  for (std::string item; std::getline(s, item, ',');) {
    if (!item.empty()) out.push_back(item);
  }
  return out;
}

// Prints the comparison beside the paper's figures and each gate's verdict; returns the exit
// code (1 when a gate failed).
int Report(const reports::EvaluationResult& result) {
  const auto& summaries = result.summaries;
  if (summaries.count("original") && summaries.count("proposed")) {
    const auto& b = summaries.at("original").all;
    const auto& c = summaries.at("proposed").all;
    std::printf(
        "proposed vs original: MAE %.3f -> %.3f deg (%.2f %% reduction; paper 27.97 %%), "
        "std %.3f -> %.3f deg (%.2f %% reduction; paper 54.21 %%)\n",
        b.mae_deg, c.mae_deg, reports::ReductionPct(b.mae_deg, c.mae_deg), b.std_deg, c.std_deg,
        reports::ReductionPct(b.std_deg, c.std_deg));
  }
  int exit_code = kExitOk;
  for (const reports::GateResult& g : result.gates) {
    std::cout << (g.passed ? "pass " : "FAIL ") << g.gate.name << ": " << g.gate.method << " "
              << g.gate.metric << " = " << g.value << " " << g.gate.op << " " << g.gate.threshold
              << "\n";
    if (!g.passed) exit_code = kExitGateFailed;
  }
  return exit_code;
}

// A rendered frame's true q1-q6 in degrees, as errors.csv and the overlay give them.
JointDeg TruthDeg(const simulator::RenderedFrame& frame) {
  JointDeg truth = kNoJointDeg;
  for (int j = 0; j < kMaxJoints && j < frame.truth.q_rad.size(); ++j) {
    truth[j] = RadToDeg(frame.truth.q_rad[j]);
  }
  return truth;
}

// What an evaluation run evaluates, for its journal: resuming must continue the same run.
std::string Fingerprint(const scenarios::Scenario& scenario, int num_frames,
                        const std::vector<std::string>& methods, const std::string& impl,
                        const reports::Shard& shard) {
  std::uint64_t hash = 1469598103934665603ULL;  // FNV-1a over the postures' bytes
  for (int f = 0; f < num_frames; ++f) {
    const Eigen::VectorXd& q = scenario.postures_rad[f];
    const auto* bytes = reinterpret_cast<const unsigned char*>(q.data());
    for (size_t i = 0; i < q.size() * sizeof(double); ++i)
      hash = (hash ^ bytes[i]) * 1099511628211ULL;
  }
  nlohmann::json j;
  j["scenario"] = scenario.name;
  j["seed"] = scenario.seed;
  j["frames"] = num_frames;
  j["postures_fnv1a"] = hash;
  j["methods"] = methods;
  j["implementation"] = impl;
  j["shard"] = std::to_string(shard.index) + "/" + std::to_string(shard.count);
  return j.dump();
}

// Streams simulator -> estimators -> scores on `threads` workers, each with its own simulator
// rendering and estimating whole frames on one thread (less waiting than splitting a frame).
// A frame's clouds are dropped once it is scored, so memory grows only by one errors.csv row per
// frame and method; rows are kept per frame and joined in frame order, so the output does not
// depend on the thread count. Finished frames go to a journal (reports/journal.h): interrupted,
// the run exits 130/143 and --resume finishes it.
int RunEvaluate(const std::string& scenario_path, const std::string& out_dir,
                const std::string& methods_arg, int max_frames, int threads,
                const std::string& shard_arg, const std::string& impl_arg, bool resume) {
  const scenarios::Scenario scenario = scenarios::LoadScenario(scenario_path);
  std::vector<std::string> methods =
      methods_arg.empty() ? scenario.methods : SplitComma(methods_arg);
  const estimator::Implementation impl = estimator::ParseImplementation(impl_arg, "--impl", "");
  const robots::KinematicModel model(robots::ParseUrdfFile(scenario.robot_urdf));
  std::vector<estimator::MethodEstimator> estimators;
  for (const std::string& m : methods) {
    estimators.emplace_back(estimator::ParseMethod(m, "--methods", ""), impl, &model);
  }
  const reports::Shard shard =
      shard_arg.empty() ? reports::Shard{} : reports::ParseShard(shard_arg, "--shard");
  if (threads < 1) throw InputError("--threads", "", "must be >= 1");

  reports::Evaluation evaluation;
  evaluation.scenario = scenario.name;
  evaluation.implementation = estimator::ToString(impl);
  evaluation.shard = shard;
  for (const scenarios::Gate& g : scenario.gates) {
    // A gate on a method this run leaves out (--methods) cannot be judged here.
    if (std::find(methods.begin(), methods.end(), g.method) != methods.end()) {
      evaluation.gates.push_back(g);
    } else {
      std::cerr << "gate '" << g.name << "' not judged: --methods leaves out " << g.method << "\n";
    }
  }
  const int num_frames =
      max_frames > 0 ? std::min(max_frames, scenario.num_frames()) : scenario.num_frames();
  std::vector<int> frames;  // this shard's
  for (int f = shard.index; f < num_frames; f += shard.count) frames.push_back(f);
  const int total = static_cast<int>(frames.size());
  reports::Journal journal(
      out_dir, Fingerprint(scenario, num_frames, methods, evaluation.implementation, shard),
      static_cast<int>(methods.size()), resume);
  std::vector<int> todo;  // indices into frames
  for (int k = 0; k < total; ++k) {
    if (!journal.finished().count(frames[k])) todo.push_back(k);
  }
  const int workers = std::max(1, std::min(threads, static_cast<int>(todo.size())));

  cli::InstallInterruptHandlers();
  std::vector<std::vector<reports::ErrorRow>> rows(frames.size());
  std::atomic<int> next{0}, done{total - static_cast<int>(todo.size())};
  std::atomic<bool> stop{false};
  std::exception_ptr failure;
  std::mutex failure_mutex;
  auto work = [&] {
    try {
      simulator::Simulator sim(model, scenario.rig, ScenarioSimulator::Options(scenario, 1));
      simulator::RenderedFrame frame;
      for (int t = next++; t < static_cast<int>(todo.size()) && !stop; t = next++) {
        if (cli::InterruptSignal() != 0) break;
        const int k = todo[t], f = frames[k];
        sim.Render(f, scenario.postures_rad[f], scenario.OccludersAt(f), &frame);
        const JointDeg truth = TruthDeg(frame);
        const int link2 = frame.truth.links[2].visible_points;
        for (size_t m = 0; m < methods.size(); ++m) {
          const JointEstimate e = estimators[m].Estimate(frame.observation);
          rows[k].push_back(
              reports::MakeErrorRow(f, methods[m], truth, e, link2, scenario.swept_joint[f]));
        }
        journal.Append(rows[k]);
        ++done;
      }
    } catch (...) {
      const std::lock_guard<std::mutex> lock(failure_mutex);
      if (!failure) failure = std::current_exception();
      stop = true;
    }
  };
  {
    const Progress progress(total);
    std::vector<std::thread> pool;
    for (int w = 0; w < workers; ++w) pool.emplace_back(work);
    while (done < total && !stop && cli::InterruptSignal() == 0) {
      progress.Update(done);
      std::this_thread::sleep_for(std::chrono::milliseconds(100));
    }
    for (std::thread& t : pool) t.join();
    progress.Update(done);
  }
  if (failure) std::rethrow_exception(failure);
  if (const int signal = cli::InterruptSignal(); signal != 0) {
    std::cerr << "interrupted: " << done << " of " << total
              << " frames finished; evaluate again with --resume to finish\n";
    return ExitInterrupted(signal);
  }
  for (int k = 0; k < total; ++k) {
    const auto it = journal.finished().find(frames[k]);
    for (const reports::ErrorRow& row : it != journal.finished().end() ? it->second : rows[k]) {
      evaluation.rows.push_back(row);
    }
  }
  evaluation.frames = total;

  // The overlay's frame is rendered again (the same bytes: every draw comes from the seed).
  std::filesystem::create_directories(out_dir);
  const std::filesystem::path overlay_path = std::filesystem::path(out_dir) / "overlay.png";
  std::error_code ignored;
  std::filesystem::remove(overlay_path, ignored);
  if (const int f = reports::OverlayFrame(evaluation.rows); f >= 0) {
    simulator::Simulator sim(model, scenario.rig, ScenarioSimulator::Options(scenario, threads));
    const simulator::RenderedFrame frame =
        sim.Render(f, scenario.postures_rad[f], scenario.OccludersAt(f));
    const JointEstimate e = estimators.back().Estimate(frame.observation);
    const JointDeg truth = TruthDeg(frame);
    const std::vector<std::uint8_t> png =
        reports::OverlayPng(frame.observation.views[0], e, truth,
                            scenario.name + " frame " + std::to_string(f) + ", " + methods.back());
    if (!png.empty()) WriteFileAtomically(overlay_path, std::string(png.begin(), png.end()));
  }
  const int exit_code = Report(reports::WriteEvaluation(out_dir, evaluation));
  journal.Remove();
  return exit_code;
}

// Merges the output folders of `evaluate --shard i/N` for i = 0..N-1 into one.
int RunMerge(const std::vector<std::string>& shard_dirs, const std::string& out_dir) {
  std::vector<std::filesystem::path> dirs(shard_dirs.begin(), shard_dirs.end());
  const reports::Evaluation merged = reports::MergeShards(dirs, out_dir);
  return Report(reports::WriteEvaluation(out_dir, merged));
}

// Scores any estimator's estimates.csv against a dataset's truth; a frame with truth but no
// estimate counts as unmeasurable.
int RunScore(const std::string& dataset_dir, const std::string& estimates_path,
             const std::string& method, const std::string& out_dir) {
  const auto truth = reports::ReadTruth(std::filesystem::path(dataset_dir) / "frames.csv");
  const auto estimates = reports::ReadEstimates(estimates_path);
  for (const auto& [frame, e] : estimates) {
    if (!truth.count(frame)) {
      throw InputError(estimates_path, "frame",
                       "frame " + std::to_string(frame) + " has no truth in frames.csv");
    }
  }
  reports::MethodResults results;
  for (const auto& [frame, t] : truth) {
    const auto it = estimates.find(frame);
    results.Add(t, it != estimates.end() ? it->second : JointEstimate{});
  }
  const std::map<std::string, reports::MethodSummary> summaries = {
      {method, reports::Summarize(results)}};
  const std::string json =
      reports::SummaryJson(std::filesystem::path(dataset_dir).filename().string(),
                           static_cast<int>(truth.size()), summaries, {});
  if (out_dir.empty()) {
    std::cout << json;
  } else {
    std::filesystem::create_directories(out_dir);
    WriteFileAtomically(std::filesystem::path(out_dir) / "summary.json", json);
  }
  return kExitOk;
}

}  // namespace
}  // namespace cylpose

int main(int argc, char** argv) {
  CLI::App app{"cylpose: posture measurement of an articulated manipulator from RGB-D clouds"};
  app.require_subcommand(1);
  std::string dataset, method = "proposed", out = "estimates.csv";
  CLI::App* estimate = app.add_subcommand(
      "estimate",
      "Estimate q1-q3 (model_fit: q1-q6) for every frame of a dataset directory (rendered or "
      "recorded)");
  estimate->add_option("DATASET", dataset, "Dataset directory (cameras.json, frames/)")->required();
  estimate->add_option("--method", method, "original, proposed or model_fit")
      ->capture_default_str();
  std::string robot_urdf;
  estimate->add_option("--robot", robot_urdf,
                       "URDF of the robot model_fit fits (default: the shipped UR5)");
  estimate->add_option("--out", out, "Where to write the estimates CSV")->capture_default_str();
  std::string impl = "fast";
  estimate->add_option("--impl", impl, "fast or pcl_reference (PCL's stock classes)")
      ->capture_default_str();
  bool skip_bad_frames = false;
  estimate->add_flag("--skip-bad-frames", skip_bad_frames,
                     "Skip (and name) frames whose clouds are missing or unreadable instead of "
                     "failing");
  std::string scenario, render_out;
  int frames = 0, threads = 2;
  CLI::App* render =
      app.add_subcommand("render", "Render a scenario's frames into a dataset directory");
  render->add_option("SCENARIO", scenario, "Scenario YAML")->required();
  render->add_option("--out", render_out, "Dataset directory to write")->required();
  render->add_option("--frames", frames, "Render only the first N frames (0: all)")
      ->capture_default_str();
  render->add_option("--threads", threads, "Threads per frame")->capture_default_str();
  bool resume = false;
  render->add_flag("--resume", resume,
                   "Complete the dataset in --out: keep its finished frames, render the rest");
  std::string eval_scenario, eval_out, eval_methods;
  int eval_frames = 0, eval_threads = 2;
  CLI::App* evaluate = app.add_subcommand(
      "evaluate",
      "Render, estimate and score a scenario; summary.json and errors.csv; exit 1 if a gate fails");
  evaluate->add_option("SCENARIO", eval_scenario, "Scenario YAML")->required();
  evaluate->add_option("--out", eval_out, "Output directory")->required();
  evaluate->add_option("--methods", eval_methods,
                       "Comma-separated methods (default: the scenario's)");
  evaluate->add_option("--frames", eval_frames, "Only the first N frames (0: all)")
      ->capture_default_str();
  evaluate->add_option("--threads", eval_threads, "Frames rendered and estimated in parallel")
      ->capture_default_str();
  std::string eval_shard, eval_impl = "fast";
  bool eval_resume = false;
  evaluate->add_flag("--resume", eval_resume,
                     "Finish an interrupted evaluation in --out without redoing its frames");
  evaluate->add_option("--impl", eval_impl, "fast or pcl_reference (PCL's stock classes)")
      ->capture_default_str();
  evaluate->add_option("--shard", eval_shard,
                       "i/N: only frames i, i + N, i + 2N, ... (merge the N folders with `merge`)");
  std::vector<std::string> merge_dirs;
  std::string merge_out;
  CLI::App* merge = app.add_subcommand(
      "merge", "Merge the output folders of evaluate --shard 0/N .. N-1/N into one evaluation");
  merge->add_option("SHARD_DIRS", merge_dirs, "The shards' output folders")->required();
  merge->add_option("--out", merge_out, "Output directory")->required();
  std::string score_dataset, score_estimates, score_method = "candidate", score_out;
  CLI::App* score = app.add_subcommand(
      "score", "Score an estimates CSV (any estimator's) against a dataset's truth");
  score->add_option("DATASET", score_dataset, "Dataset directory (frames.csv holds the truth)")
      ->required();
  score->add_option("ESTIMATES", score_estimates, "estimates.csv")->required();
  score->add_option("--method", score_method, "Name to file the results under")
      ->capture_default_str();
  score->add_option("--out", score_out, "Write summary.json here (default: print it)");
  int reproduce_threads = 2;
  CLI::App* reproduce = app.add_subcommand(
      "reproduce",
      "Evaluate scenarios/paper_table1.yaml into reports/paper_table1/ and compare with the paper");
  reproduce->add_option("--threads", reproduce_threads, "Frames rendered and estimated in parallel")
      ->capture_default_str();
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    const int code = app.exit(e);
    return code == 0 ? 0 : cylpose::kExitBadInput;
  }
  try {
    if (*estimate)
      return cylpose::RunEstimate(dataset, method, impl, out, skip_bad_frames, robot_urdf);
    if (*render) return cylpose::RunRender(scenario, render_out, frames, threads, resume);
    if (*merge) return cylpose::RunMerge(merge_dirs, merge_out);
    if (*score) return cylpose::RunScore(score_dataset, score_estimates, score_method, score_out);
    if (*reproduce) {
      const std::string root = CYLPOSE_SOURCE_DIR;
      return cylpose::RunEvaluate(root + "/scenarios/paper_table1.yaml",
                                  root + "/reports/paper_table1", "", 0, reproduce_threads, "",
                                  "pcl_reference", false);
    }
    if (*evaluate) {
      return cylpose::RunEvaluate(eval_scenario, eval_out, eval_methods, eval_frames, eval_threads,
                                  eval_shard, eval_impl, eval_resume);
    }
  } catch (const cylpose::InputError& e) {
    std::cerr << e.what() << "\n";
    return cylpose::kExitBadInput;
  } catch (const std::exception& e) {  // e.g. an --out folder that cannot be written
    std::cerr << "cylpose: " << e.what() << "\n";
    return cylpose::kExitBadInput;
  }
  return cylpose::kExitOk;
}
