#include "harness/evaluate.h"

#include <algorithm>
#include <atomic>
#include <chrono>
#include <exception>
#include <functional>
#include <future>
#include <iostream>
#include <memory>
#include <mutex>
#include <thread>

#include "core/error.h"
#include "core/files.h"
#include "harness/fingerprint.h"
#include "harness/interrupt.h"
#include "harness/journal.h"
#include "harness/occlusion_plan.h"
#include "harness/progress.h"
#include "harness/scenario_frames.h"
#include "harness/workers.h"
#include "reports/overlay.h"
#include "reports/report_markdown.h"
#include "robots/kinematic_model.h"
#include "robots/urdf.h"

namespace cylpose::harness {
namespace {

using reports::ErrorRow;

// A method as the run calls it: a built-in method's estimator or an own estimator, by name.
struct RunMethod {
  std::string name;
  std::string description;  // for the run's fingerprint
  std::function<JointEstimate(const Observation&, int frame)> estimate;
  bool builtin{true};  // may be called again (the overlay); an own estimator is called once a frame
};

// The built-in methods (each a "<method>[/<impl>]" spec), then the own estimators, in the order
// given; InputError for a bad spec, an own estimator's bad field or a name given twice.
std::vector<RunMethod> MethodsFor(const std::vector<std::string>& specs,
                                  const std::vector<OwnEstimator>& own,
                                  estimator::Implementation impl,
                                  const robots::KinematicModel& model,
                                  const scenarios::Scenario& scenario) {
  const auto& u = scenario.calibration_uncertainty;
  const estimator::CameraRefinement cameras{u.refine, u.rotation_deg, 1e3 * u.translation_m};
  std::vector<RunMethod> out;
  for (const std::string& m : specs) {
    const estimator::MethodSpec spec = estimator::ParseMethodSpec(m, "--methods", "");
    auto e = std::make_shared<const estimator::MethodEstimator>(
        spec.method, spec.implementation.value_or(impl), &model, "--methods", cameras);
    out.push_back({m, m, [e](const Observation& o, int) { return e->Estimate(o); }});
  }
  for (const OwnEstimator& o : own) {
    o.Validate();
    out.push_back({o.name, "own:" + o.name + ":" + std::to_string(o.num_joints) + ":" + o.identity,
                   [o](const Observation& obs, int f) { return EstimateWith(o, obs, f); }, false});
  }
  for (size_t i = 0; i < out.size(); ++i) {
    for (size_t k = 0; k < i; ++k) {
      if (out[i].name == out[k].name) {
        throw InputError("--methods", "", "method '" + out[i].name + "' given twice");
      }
    }
  }
  return out;
}

std::vector<std::string> Names(const std::vector<RunMethod>& methods, bool description) {
  std::vector<std::string> out;
  for (const RunMethod& m : methods) out.push_back(description ? m.description : m.name);
  return out;
}

// The gates on the methods that run; a gate on a method left out (--methods) cannot be judged
// here, and says so.
std::vector<reports::Gate> JudgedGates(const std::vector<reports::Gate>& gates,
                                       const std::vector<std::string>& methods) {
  std::vector<reports::Gate> out;
  const auto runs = [&](const std::string& m) {
    return std::find(methods.begin(), methods.end(), m) != methods.end();
  };
  for (const reports::Gate& g : gates) {
    if (!runs(g.method)) {
      std::cerr << "gate '" << g.name << "' not judged: --methods leaves out " << g.method << "\n";
    } else if (!g.speedup_vs.empty() && !runs(g.speedup_vs)) {
      std::cerr << "gate '" << g.name << "' not judged: --methods leaves out " << g.speedup_vs
                << "\n";
    } else {
      out.push_back(g);
    }
  }
  return out;
}

// The method the overlay shows: the last built-in one (estimated again when the frame must be
// rendered again), or with own estimators only the last one (its angles from its row).
size_t OverlayMethod(const std::vector<RunMethod>& methods) {
  for (size_t m = methods.size(); m-- > 0;) {
    if (methods[m].builtin) return m;
  }
  return methods.empty() ? 0 : methods.size() - 1;
}

// The overlay's frame as the workers rendered it: the frame with the fewest link 2 points
// (reports::OverlayFrame's choice, ties to the lower frame) among those this run evaluated, its
// first view, true angles and the shown method's estimate (a built-in method's; an own
// estimator's angles are taken from its row either way). A worker swaps its view in (no copy;
// it renders its next frame into the old one's buffers), so the overlay needs no second render
// and estimate after the last frame.
class OverlayCandidate {
 public:
  void Offer(int frame, int link2_points, const JointDeg& truth, const JointEstimate& estimate,
             View* view) {
    const std::lock_guard<std::mutex> lock(mutex_);
    if (frame_ >= 0 &&
        (link2_points > link2_points_ || (link2_points == link2_points_ && frame > frame_))) {
      return;
    }
    frame_ = frame;
    link2_points_ = link2_points;
    truth_ = truth;
    estimate_ = estimate;
    std::swap(view_, *view);
  }
  // After the workers: frame -1 when this run evaluated none.
  int frame() const { return frame_; }
  const View& view() const { return view_; }
  const JointDeg& truth() const { return truth_; }
  const JointEstimate& estimate() const { return estimate_; }

 private:
  std::mutex mutex_;
  int frame_{-1};
  int link2_points_{0};
  JointDeg truth_{};
  JointEstimate estimate_;
  View view_;
};

// What the workers share: the run's inputs and the rows they fill.
struct FrameRun {
  const scenarios::Scenario& scenario;
  const OcclusionPlan& plan;
  const robots::KinematicModel& model;
  const std::vector<RunMethod>& methods;
  const std::vector<int>& frames;  // this shard's
  const std::vector<int>& todo;    // indices into frames still to evaluate
  Journal& journal;
  std::vector<std::vector<ErrorRow>>& rows;  // per index into frames
  OverlayCandidate& overlay;
};

// Renders and estimates the frames of `run.todo` on `threads` workers; returns how many of the
// shard's frames are finished. The first worker's exception is rethrown after all have stopped.
int EvaluateFrames(const FrameRun& run, int threads, int already_done) {
  struct Worker {
    simulator::Simulator sim;
    simulator::RenderedFrame frame;
  };
  return RunOnWorkers(
      static_cast<int>(run.todo.size()), threads, static_cast<int>(run.frames.size()), already_done,
      [&] {
        return Worker{
            simulator::Simulator(run.model, run.scenario.rig, SimulatorOptionsFor(run.scenario, 1)),
            {}};
      },
      [&](Worker& w, int t) {
        const int k = run.todo[t], f = run.frames[k];
        w.sim.Render(f, run.scenario.postures_rad[f], run.plan.OccludersAt(f), &w.frame);
        const JointDeg truth = TruthDeg(w.frame);
        const int link2 = w.frame.truth.links[PaperLink::kShoulder].visible_points;
        reports::PerLinkFraction fraction = reports::NoFractions();
        for (PaperLink l : kAllPaperLinks)
          fraction[Number(l)] = w.frame.truth.links[l].visible_fraction;
        const size_t shown = OverlayMethod(run.methods);
        JointEstimate shown_estimate;
        for (size_t m = 0; m < run.methods.size(); ++m) {
          JointEstimate e = run.methods[m].estimate(w.frame.observation, f);
          run.rows[k].push_back(reports::MakeErrorRow(f, run.methods[m].name, truth, e, link2,
                                                      run.scenario.swept_joint[f], fraction));
          if (m == shown) shown_estimate = std::move(e);
        }
        run.journal.Append(run.rows[k]);
        run.overlay.Offer(f, link2, truth, shown_estimate, &w.frame.observation.views[0]);
        return true;
      });
}

// The overlay of the frame with the fewest link 2 points, as the shown method (OverlayMethod)
// saw it, with its cylinders: the workers' candidate when it is that frame, else (the frame was
// evaluated before a resume) rendered and estimated again, on one thread (the thread count
// changes no byte); an own estimator is not called twice on a frame, its angles come from its
// row. Empty without rows. It runs while gnuplot draws.
std::vector<std::uint8_t> OverlayPng(const scenarios::Scenario& scenario, const OcclusionPlan& plan,
                                     const robots::KinematicModel& model,
                                     const std::vector<RunMethod>& methods,
                                     const std::vector<ErrorRow>& rows,
                                     const OverlayCandidate& candidate) {
  const int f = reports::OverlayFrame(rows);
  if (f < 0) return {};
  const RunMethod& shown = methods[OverlayMethod(methods)];
  const std::string title = scenario.name + " frame " + std::to_string(f) + ", " + shown.name;
  JointEstimate e;
  if (!shown.builtin) {
    for (const ErrorRow& row : rows) {
      if (row.frame == f && row.method == shown.name) e = row.estimate;
    }
  }
  if (candidate.frame() == f) {
    return reports::OverlayPng(candidate.view(), shown.builtin ? candidate.estimate() : e,
                               candidate.truth(), title);
  }
  simulator::Simulator sim(model, scenario.rig, SimulatorOptionsFor(scenario, 1));
  const simulator::RenderedFrame frame =
      sim.Render(f, scenario.postures_rad[f], plan.OccludersAt(f));
  if (shown.builtin) e = shown.estimate(frame.observation, f);
  return reports::OverlayPng(frame.observation.views[0], e, TruthDeg(frame), title);
}

}  // namespace

EvaluateOutcome Evaluate(const scenarios::Scenario& scenario, const EvaluateOptions& options) {
  const bool own_only =
      options.methods.empty() && !options.own.empty() && !options.scenario_methods;
  const std::vector<std::string> specs = !options.methods.empty() ? options.methods
                                         : own_only               ? std::vector<std::string>{}
                                                                  : scenario.methods;
  if (options.threads < 1) throw InputError("--threads", "", "must be >= 1");
  robots::RobotDescription robot = robots::ParseUrdfFile(scenario.robot_urdf);
  const int num_frames = FramesToRun(scenario, options.max_frames);
  const std::string implementation = estimator::ToString(options.implementation);
  const robots::KinematicModel model(robot);
  const std::vector<RunMethod> methods =
      MethodsFor(specs, options.own, options.implementation, model, scenario);
  const std::string run =
      RunDescription(scenario, robot, num_frames, Names(methods, true), implementation);
  // Only own estimators: the scenario's gates are on methods the caller chose not to run.
  std::vector<reports::Gate> gates = own_only ? std::vector<reports::Gate>{} : scenario.gates;
  gates.insert(gates.end(), options.gates.begin(), options.gates.end());

  // Before anything is written: a band out of reach is bad input.
  InstallInterruptHandlers();
  const OcclusionPlan plan(scenario, model, num_frames, options.threads);
  EvaluateOutcome out;
  out.status.interrupted_by = InterruptSignal();
  if (out.status.interrupted_by != 0) return out;
  std::cerr << plan.Summary();

  reports::Evaluation evaluation;
  evaluation.scenario = scenario.name;
  evaluation.implementation = implementation;
  evaluation.run = run;
  evaluation.shard = options.shard;

  std::vector<int> frames;
  for (int f = options.shard.index; f < num_frames; f += options.shard.count) frames.push_back(f);
  Journal journal(options.out_dir, RunFingerprint(run, options.shard),
                  static_cast<int>(methods.size()), options.resume);
  evaluation.gates = JudgedGates(gates, Names(methods, false));
  std::vector<int> todo;
  for (int k = 0; k < static_cast<int>(frames.size()); ++k) {
    if (!journal.finished().count(frames[k])) todo.push_back(k);
  }

  std::vector<std::vector<ErrorRow>> rows(frames.size());
  OverlayCandidate candidate;
  out.status.total = static_cast<int>(frames.size());
  out.status.done =
      EvaluateFrames({scenario, plan, model, methods, frames, todo, journal, rows, candidate},
                     options.threads, out.status.total - static_cast<int>(todo.size()));
  out.status.interrupted_by = InterruptSignal();
  if (out.status.interrupted_by != 0) return out;

  for (size_t k = 0; k < frames.size(); ++k) {
    const auto it = journal.finished().find(frames[k]);
    for (const ErrorRow& row : it != journal.finished().end() ? it->second : rows[k]) {
      evaluation.rows.push_back(row);
    }
  }
  evaluation.frames = out.status.total;
  // The overlay is drawn while gnuplot draws the plots.
  std::future<std::vector<std::uint8_t>> overlay = std::async(std::launch::async, [&] {
    return OverlayPng(scenario, plan, model, methods, evaluation.rows, candidate);
  });
  evaluation.overlay_later = [&] { return overlay.get(); };
  evaluation.plot_processes = options.threads;
  out.result = reports::WriteEvaluation(options.out_dir, evaluation);
  if (!plan.empty()) WriteFileAtomically(options.out_dir / "occlusion.json", plan.Json());
  journal.Remove();
  return out;
}

EvaluateOutcome Reproduce(const std::filesystem::path& source_dir, int threads) {
  EvaluateOptions options;
  options.threads = threads;
  options.implementation = estimator::Implementation::kPclReference;
  const std::filesystem::path reports = source_dir / "reports";
  options.out_dir = reports / "paper_table1";
  const EvaluateOutcome ideal =
      Evaluate(scenarios::LoadScenario(source_dir / "scenarios" / "paper_table1.yaml"), options);
  if (ideal.status.interrupted_by != 0) return ideal;
  options.out_dir = reports / "paper_table1_detailed";
  const EvaluateOutcome detailed = Evaluate(
      scenarios::LoadScenario(source_dir / "scenarios" / "paper_table1_detailed.yaml"), options);
  if (detailed.status.interrupted_by != 0) return detailed;
  options.out_dir = reports / "paper_lab";
  const EvaluateOutcome lab =
      Evaluate(scenarios::LoadScenario(source_dir / "scenarios" / "paper_lab.yaml"), options);
  if (lab.status.interrupted_by != 0) return lab;
  // The cylinder UR5's report gains the three worlds side by side.
  const std::filesystem::path md = reports / "paper_table1" / "report.md";
  WriteFileAtomically(md,
                      ReadFileBytes(md) + "\n" +
                          reports::WorldsMarkdown(
                              {{"ideal, cylinder UR5", &ideal.result},
                               {"ideal, detailed UR5 (paper_table1_detailed/)", &detailed.result},
                               {"lab (paper_lab/)", &lab.result}}));
  return ideal;
}

reports::EvaluationResult MergeEvaluations(const std::vector<std::filesystem::path>& shard_dirs,
                                           const std::filesystem::path& out_dir) {
  return reports::WriteEvaluation(out_dir, reports::MergeShards(shard_dirs));
}

}  // namespace cylpose::harness
