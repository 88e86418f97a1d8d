#include "harness/occlusion_plan.h"

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <limits>

#include <nlohmann/json.hpp>

#include "core/error.h"
#include "harness/interrupt.h"
#include "harness/progress.h"
#include "harness/scenario_frames.h"
#include "harness/workers.h"
#include "simulator/simulator.h"

namespace cylpose::harness {
namespace {

double Achieved(const simulator::OcclusionTarget& t, const OcclusionPlan::Frame& f) {
  return t.measure == simulator::OcclusionTarget::Measure::kVisibleFraction ? f.visible_fraction
                                                                            : f.occluded_fraction;
}

std::string Format(double v) {
  char text[32];
  std::snprintf(text, sizeof text, "%.4g", v);
  return text;
}

}  // namespace

OcclusionPlan::OcclusionPlan(const scenarios::Scenario& scenario,
                             const robots::KinematicModel& model, int num_frames, int threads)
    : scenario_(&scenario) {
  if (scenario.occlusion.empty() || num_frames <= 0) return;
  const auto start = std::chrono::steady_clock::now();
  frames_.resize(num_frames);
  occluders_.resize(num_frames);
  std::atomic<int> failed{std::numeric_limits<int>::max()};  // the lowest frame out of reach
  std::vector<double> unoccluded(num_frames, 0.0);
  std::vector<int> first_tries(num_frames, 0);  // the draws the frame's own target took
  struct Worker {
    simulator::Simulator sim;
    std::vector<Eigen::Vector3d> paint;
  };
  threads_ = std::max(1, std::min(threads, num_frames));
  RunOnWorkers(
      num_frames, threads, num_frames, 0,
      [&] {
        simulator::Simulator sim(model, scenario.rig, SimulatorOptionsFor(scenario, 1));
        std::vector<Eigen::Vector3d> paint = simulator::PaintColours(sim.scene());
        return Worker{std::move(sim), std::move(paint)};
      },
      [&](Worker& w, int f) {
        if (f > failed) return false;
        // The frame's target, or while it cannot be met and says so, the next ones.
        const int num_targets = static_cast<int>(scenario.occlusion.size());
        const int first = scenario.OcclusionAt(f);
        const std::vector<simulator::Occluder> fixed = scenario.OccludersAt(f);
        Frame& out = frames_[f];
        for (int step = 0; step < num_targets; ++step) {
          const int k = (first + step) % num_targets;
          const simulator::OcclusionTarget& target = scenario.occlusion[k].target;
          const simulator::OcclusionDraw draw =
              simulator::DrawOcclusion(w.sim, f, scenario.postures_rad[f], target, fixed, w.paint);
          out.draws += draw.tries;
          out.exact_checks += draw.exact_checks;
          if (step == 0) first_tries[f] = draw.tries;
          if (draw.found) {
            out.target = k;
            out.skipped = step;
            out.visible_fraction = draw.visible_fraction;
            out.occluded_fraction = draw.occluded_fraction;
            occluders_[f] = draw.occluders;
            break;
          }
          if (!target.next_when_unreachable) break;
        }
        if (out.target < 0) {
          const PaperLink link = scenario.occlusion[first].target.link;
          unoccluded[f] = w.sim.LinkVisibility(f, scenario.postures_rad[f], fixed, link)
                              .links[link]
                              .visible_fraction;
          int seen = failed.load();
          while (f < seen && !failed.compare_exchange_weak(seen, f)) {
          }
        }
        return true;
      });
  seconds_ = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  if (failed != std::numeric_limits<int>::max()) {
    const int f = failed;
    const scenarios::Scenario::Occlusion& o = scenario.occlusion[scenario.OcclusionAt(f)];
    const simulator::OcclusionTarget& t = o.target;
    const std::string how =
        first_tries[f] == 0
            ? "out of reach: without the drawn occluders the link's visible fraction is " +
                  Format(unoccluded[f]) + ", and occluders only lower it"
            : "within " + std::to_string(t.max_tries) +
                  " draws (max_tries; without the drawn occluders the link's visible fraction "
                  "is " +
                  Format(unoccluded[f]) + ")";
    throw InputError(o.where, o.field + "." + simulator::MeasureName(t.measure),
                     "band [" + Format(t.lo) + ", " + Format(t.hi) + "] of link " +
                         std::to_string(cylpose::Number(t.link)) + " not met in frame " +
                         std::to_string(f) + ", " + how +
                         (t.next_when_unreachable ? "; nor any other target" : ""));
  }
}

std::vector<simulator::Occluder> OcclusionPlan::OccludersAt(int frame) const {
  if (frame >= 0 && frame < static_cast<int>(occluders_.size()) && frames_[frame].target >= 0) {
    return occluders_[frame];
  }
  return scenario_->OccludersAt(frame);
}

std::vector<OcclusionPlan::TargetStats> OcclusionPlan::Stats() const {
  const auto& targets = scenario_->occlusion;
  std::vector<TargetStats> out(targets.size());
  for (size_t k = 0; k < targets.size(); ++k) {
    const simulator::OcclusionTarget& t = targets[k].target;
    TargetStats& st = out[k];
    for (const Frame& f : frames_) {
      if (f.target != static_cast<int>(k)) continue;
      ++st.frames;
      st.passed += f.skipped > 0;
      st.draws += f.draws;
      st.exact += f.exact_checks;
      const double a = Achieved(t, f);
      st.lo = std::min(st.lo, a);
      st.hi = std::max(st.hi, a);
      st.sum += a;
      const double width = t.hi - t.lo;
      const int bin = width > 0 ? static_cast<int>((a - t.lo) / width * 10) : 0;
      ++st.histogram[std::clamp(bin, 0, 9)];
    }
  }
  return out;
}

std::string OcclusionPlan::Json() const {
  nlohmann::ordered_json root;
  const auto& targets = scenario_->occlusion;
  const std::vector<TargetStats> stats = Stats();
  long long all_draws = 0;
  nlohmann::ordered_json list = nlohmann::ordered_json::array();
  for (size_t k = 0; k < targets.size(); ++k) {
    const simulator::OcclusionTarget& t = targets[k].target;
    const TargetStats& st = stats[k];
    all_draws += st.draws;
    nlohmann::ordered_json j;
    j["field"] = targets[k].field;
    j["link"] = cylpose::Number(t.link);
    j["measure"] = simulator::MeasureName(t.measure);
    j["band"] = {t.lo, t.hi};
    j["frames"] = st.frames;
    j["frames_from_other_targets"] = st.passed;
    j["draws"] = st.draws;
    j["exact_checks"] = st.exact;
    j["acceptance_rate"] = st.draws > 0
                               ? nlohmann::ordered_json(static_cast<double>(st.frames) / st.draws)
                               : nlohmann::ordered_json(nullptr);
    if (st.frames > 0) {
      j["achieved"] = {{"min", st.lo}, {"mean", st.sum / st.frames}, {"max", st.hi}};
    } else {
      j["achieved"] = nullptr;
    }
    j["histogram"] = st.histogram;
    list.push_back(j);
  }
  root["frames"] = static_cast<int>(frames_.size());
  root["draws"] = all_draws;
  root["acceptance_rate"] =
      all_draws > 0 ? nlohmann::ordered_json(static_cast<double>(frames_.size()) / all_draws)
                    : nlohmann::ordered_json(nullptr);
  root["targets"] = list;
  nlohmann::ordered_json per_frame = nlohmann::ordered_json::array();
  for (size_t f = 0; f < frames_.size(); ++f) {
    const Frame& r = frames_[f];
    per_frame.push_back({{"frame", f},
                         {"target", r.target},
                         {"draws", r.draws},
                         {"targets_passed", r.skipped},
                         {"visible_fraction", r.visible_fraction},
                         {"occluded_fraction", r.occluded_fraction}});
  }
  root["per_frame"] = per_frame;
  return root.dump(1) + "\n";
}

std::string OcclusionPlan::Summary() const {
  std::string out;
  const auto& targets = scenario_->occlusion;
  const std::vector<TargetStats> stats = Stats();
  long long all_draws = 0;
  for (size_t k = 0; k < targets.size(); ++k) {
    const simulator::OcclusionTarget& t = targets[k].target;
    const TargetStats& st = stats[k];
    all_draws += st.draws;
    out += "occlusion: " + targets[k].field + " link " + std::to_string(cylpose::Number(t.link)) +
           " " + simulator::MeasureName(t.measure) + " [" + Format(t.lo) + ", " + Format(t.hi) +
           "]: " + std::to_string(st.frames) + " frames, " + std::to_string(st.draws) + " draws";
    if (st.draws > 0 && st.frames > 0) {
      out += " (acceptance " + Format(100.0 * st.frames / st.draws) + " %), achieved " +
             Format(st.lo) + " to " + Format(st.hi);
    }
    out += "\n";
  }
  if (all_draws > 0) {
    out += "occlusion: " + std::to_string(frames_.size()) + " frames planned from " +
           std::to_string(all_draws) + " draws (acceptance " +
           Format(100.0 * static_cast<double>(frames_.size()) / all_draws) + " %) in " +
           Format(seconds_) + " s on " + std::to_string(threads_) + " threads\n";
  }
  return out;
}

}  // namespace cylpose::harness
