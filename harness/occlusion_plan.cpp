#include "harness/occlusion_plan.h"

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <exception>
#include <limits>
#include <mutex>
#include <thread>

#include <nlohmann/json.hpp>

#include "core/error.h"
#include "harness/interrupt.h"
#include "harness/progress.h"
#include "harness/scenario_frames.h"
#include "simulator/simulator.h"

namespace cylpose::harness {
namespace {

const char* MeasureName(const simulator::OcclusionTarget& t) {
  return t.measure == simulator::OcclusionTarget::Measure::kVisibleFraction ? "visible_fraction"
                                                                            : "occluded_fraction";
}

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
  std::atomic<int> next{0}, done{0};
  std::atomic<int> failed{std::numeric_limits<int>::max()};  // the lowest frame out of reach
  std::vector<double> unoccluded(num_frames, 0.0);
  std::vector<int> first_tries(num_frames, 0);  // the draws the frame's own target took
  std::exception_ptr error;
  std::mutex error_mutex;
  auto work = [&] {
    try {
      simulator::Simulator sim(model, scenario.rig, SimulatorOptionsFor(scenario, 1));
      const std::vector<Eigen::Vector3d> paint = simulator::PaintColours(sim.scene());
      for (int f = next++; f < num_frames; f = next++) {
        if (f > failed || InterruptSignal() != 0) break;
        // The frame's target, or while it cannot be met and says so, the next ones.
        const int num_targets = static_cast<int>(scenario.occlusion.size());
        const int first = scenario.OcclusionAt(f);
        const std::vector<simulator::Occluder> fixed = scenario.OccludersAt(f);
        Frame& out = frames_[f];
        for (int step = 0; step < num_targets; ++step) {
          const int k = (first + step) % num_targets;
          const simulator::OcclusionTarget& target = scenario.occlusion[k].target;
          const simulator::OcclusionDraw draw =
              simulator::DrawOcclusion(sim, f, scenario.postures_rad[f], target, fixed, paint);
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
          unoccluded[f] = sim.LinkVisibility(f, scenario.postures_rad[f], fixed, link)
                              .links[link]
                              .visible_fraction;
          int seen = failed.load();
          while (f < seen && !failed.compare_exchange_weak(seen, f)) {
          }
        }
        ++done;
      }
    } catch (...) {
      const std::lock_guard<std::mutex> lock(error_mutex);
      if (!error) error = std::current_exception();
      failed = -1;
    }
  };
  const int workers = std::max(1, std::min(threads, num_frames));
  threads_ = workers;
  {
    const Progress progress(num_frames);
    std::vector<std::thread> pool;
    for (int w = 0; w < workers; ++w) pool.emplace_back(work);
    while (done < num_frames && failed == std::numeric_limits<int>::max() &&
           InterruptSignal() == 0) {
      progress.Update(done);
      std::this_thread::sleep_for(std::chrono::milliseconds(100));
    }
    for (std::thread& t : pool) t.join();
  }
  seconds_ = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  if (error) std::rethrow_exception(error);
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
    throw InputError(o.where, o.field + "." + MeasureName(t),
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

std::string OcclusionPlan::Json() const {
  nlohmann::ordered_json root;
  const auto& targets = scenario_->occlusion;
  long long all_draws = 0;
  nlohmann::ordered_json list = nlohmann::ordered_json::array();
  for (size_t k = 0; k < targets.size(); ++k) {
    const simulator::OcclusionTarget& t = targets[k].target;
    int frames = 0, passed = 0;
    long long draws = 0, exact = 0;
    double lo = std::numeric_limits<double>::infinity(), hi = -lo, sum = 0;
    std::vector<int> histogram(10, 0);
    for (const Frame& f : frames_) {
      if (f.target != static_cast<int>(k)) continue;
      ++frames;
      passed += f.skipped > 0;
      draws += f.draws;
      exact += f.exact_checks;
      const double a = Achieved(t, f);
      lo = std::min(lo, a);
      hi = std::max(hi, a);
      sum += a;
      const double width = t.hi - t.lo;
      const int bin = width > 0 ? static_cast<int>((a - t.lo) / width * 10) : 0;
      ++histogram[std::clamp(bin, 0, 9)];
    }
    all_draws += draws;
    nlohmann::ordered_json j;
    j["field"] = targets[k].field;
    j["link"] = cylpose::Number(t.link);
    j["measure"] = MeasureName(t);
    j["band"] = {t.lo, t.hi};
    j["frames"] = frames;
    j["frames_from_other_targets"] = passed;
    j["draws"] = draws;
    j["exact_checks"] = exact;
    j["acceptance_rate"] = draws > 0 ? nlohmann::ordered_json(static_cast<double>(frames) / draws)
                                     : nlohmann::ordered_json(nullptr);
    if (frames > 0) {
      j["achieved"] = {{"min", lo}, {"mean", sum / frames}, {"max", hi}};
    } else {
      j["achieved"] = nullptr;
    }
    j["histogram"] = histogram;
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
  const nlohmann::json j = nlohmann::json::parse(Json());
  for (const auto& t : j["targets"]) {
    out += "occlusion: " + t["field"].get<std::string>() + " link " +
           std::to_string(t["link"].get<int>()) + " " + t["measure"].get<std::string>() + " [" +
           Format(t["band"][0].get<double>()) + ", " + Format(t["band"][1].get<double>()) +
           "]: " + std::to_string(t["frames"].get<int>()) + " frames, " +
           std::to_string(t["draws"].get<long long>()) + " draws";
    if (!t["acceptance_rate"].is_null()) {
      out += " (acceptance " + Format(100 * t["acceptance_rate"].get<double>()) + " %), achieved " +
             Format(t["achieved"]["min"].get<double>()) + " to " +
             Format(t["achieved"]["max"].get<double>());
    }
    out += "\n";
  }
  if (!j["acceptance_rate"].is_null()) {
    out += "occlusion: " + std::to_string(j["frames"].get<int>()) + " frames planned from " +
           std::to_string(j["draws"].get<long long>()) + " draws (acceptance " +
           Format(100 * j["acceptance_rate"].get<double>()) + " %) in " + Format(seconds_) +
           " s on " + std::to_string(threads_) + " threads\n";
  }
  return out;
}

}  // namespace cylpose::harness
