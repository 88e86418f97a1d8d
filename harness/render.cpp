#include "harness/render.h"

#include <chrono>
#include <condition_variable>
#include <exception>
#include <iostream>
#include <mutex>
#include <thread>
#include <vector>

#include <nlohmann/json.hpp>

#include "core/error.h"
#include "core/files.h"
#include "harness/fingerprint.h"
#include "harness/interrupt.h"
#include "harness/occlusion_plan.h"
#include "harness/progress.h"
#include "harness/scenario_frames.h"
#include "robots/kinematic_model.h"
#include "robots/urdf.h"
#include "simulator/dataset_writer.h"

namespace cylpose::harness {
namespace {

// Frames written on a thread of their own while the next is rendered: two frame buffers, one
// being filled by the renderer while the writer encodes and writes the other (PCD compression and
// PNG deflate are most of a frame's time on disk and run on one core). The bytes are the
// writer's, whatever the overlap: frames are written whole, in the order handed over.
class OverlappedWriter {
 public:
  explicit OverlappedWriter(simulator::DatasetWriter* writer)
      : writer_(writer), thread_([this] { Run(); }) {}
  // After a failure elsewhere (a render that threw): writes what was handed over, throws nothing.
  ~OverlappedWriter() { Stop(); }

  // A buffer free to render into: waits until the writer has let go of it. Rethrows the
  // writer's failure (a disk that is full, a folder gone).
  simulator::RenderedFrame* Free() {
    std::unique_lock<std::mutex> lock(mutex_);
    changed_.wait(lock, [&] { return failure_ || busy_[next_] == false; });
    if (failure_) std::rethrow_exception(failure_);
    return &frames_[next_];
  }
  // Hands the buffer Free() gave over to the writer.
  void Submit() {
    {
      const std::lock_guard<std::mutex> lock(mutex_);
      busy_[next_] = true;
      next_ = 1 - next_;
    }
    changed_.notify_all();
  }
  // Waits for every submitted frame to be written and stops the thread; rethrows its failure.
  void Finish() {
    Stop();
    if (failure_) std::rethrow_exception(failure_);
  }

 private:
  void Stop() {
    {
      const std::lock_guard<std::mutex> lock(mutex_);
      done_ = true;
    }
    changed_.notify_all();
    if (thread_.joinable()) thread_.join();
  }

  void Run() {
    // The buffers are handed over in turn: the next to write is the one after the last written.
    for (int slot = 0;; slot = 1 - slot) {
      {
        std::unique_lock<std::mutex> lock(mutex_);
        changed_.wait(lock, [&] { return done_ || busy_[slot]; });
        if (!busy_[slot] || failure_) return;
      }
      try {
        writer_->Write(frames_[slot]);
      } catch (...) {
        const std::lock_guard<std::mutex> lock(mutex_);
        failure_ = std::current_exception();
      }
      {
        const std::lock_guard<std::mutex> lock(mutex_);
        busy_[slot] = false;
      }
      changed_.notify_all();
    }
  }

  simulator::DatasetWriter* writer_;
  simulator::RenderedFrame frames_[2];
  bool busy_[2]{false, false};
  int next_{0};
  bool done_{false};
  std::exception_ptr failure_;
  std::mutex mutex_;
  std::condition_variable changed_;
  std::thread thread_;  // last: starts once the rest is constructed
};

}  // namespace

RenderStatus RenderDataset(const scenarios::Scenario& scenario, const RenderOptions& options) {
  const robots::RobotDescription robot = robots::ParseUrdfFile(scenario.robot_urdf);
  const robots::KinematicModel model(robot);
  simulator::DatasetFiles files = simulator::ParseDatasetFiles(options.write, "--write");
  files.pcd_encoding = simulator::ParsePcdEncoding(options.pcd_encoding, "--pcd-encoding");
  // A dataset that is not yet every frame of its scenario keeps what rendered it in
  // .resume/run.json (the description of all the scenario's frames, without methods, and the
  // files each frame holds): a resume refuses another seed, posture, sensor, scene, robot, build
  // --write or --pcd-encoding, whose frames would otherwise join the finished ones unseen
  // (cameras.json alone tells only the rig).
  nlohmann::json description =
      nlohmann::json::parse(RunDescription(scenario, robot, scenario.num_frames(), {}, "render"));
  description["write"] = simulator::ToString(files);
  description["pcd_encoding"] = simulator::ToString(files.pcd_encoding);
  const std::string run = RunFingerprint(description.dump(), {});
  const std::filesystem::path run_json = options.out_dir / ".resume" / "run.json";
  if (options.resume) {
    RefuseAnotherRun(run_json, run, "render",
                     "render into another folder, or remove this one first");
  }
  simulator::Simulator sim(model, scenario.rig, SimulatorOptionsFor(scenario, options.threads));
  RenderStatus status;
  status.total = FramesToRun(scenario, options.max_frames);
  InstallInterruptHandlers();
  // Before anything is written: a band out of reach is bad input.
  const OcclusionPlan plan(scenario, model, status.total, options.threads);
  status.interrupted_by = InterruptSignal();
  if (status.interrupted_by != 0) return status;
  std::cerr << plan.Summary();
  simulator::DatasetWriter writer(options.out_dir, sim.nominal_rig(), model.num_joints(),
                                  options.resume ? simulator::DatasetWriter::Mode::kResume
                                                 : simulator::DatasetWriter::Mode::kNew,
                                  &sim.true_rig(), files);
  if (!plan.empty()) WriteFileAtomically(options.out_dir / "occlusion.json", plan.Json());
  std::filesystem::create_directories(run_json.parent_path());
  WriteFileAtomically(run_json, run + "\n");
  // Which frames are left, decided before the writer thread starts changing what is finished.
  std::vector<int> todo;
  for (int f = 0; f < status.total; ++f) {
    if (!writer.Finished(f)) todo.push_back(f);
  }
  const int already = status.total - static_cast<int>(todo.size());
  const Progress progress(status.total);
  const auto start = std::chrono::steady_clock::now();
  {
    OverlappedWriter overlapped(&writer);
    for (size_t k = 0; k < todo.size(); ++k) {
      progress.Update(already + static_cast<int>(k));
      if (InterruptSignal() != 0) break;
      const int f = todo[k];
      sim.Render(f, scenario.postures_rad[f], plan.OccludersAt(f), overlapped.Free());
      overlapped.Submit();
    }
    overlapped.Finish();
  }
  writer.Flush();
  status.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  status.written = writer.finished_count() - already;
  status.bytes = writer.bytes_written();
  status.interrupted_by = InterruptSignal();
  status.done = writer.finished_count();
  if (status.interrupted_by == 0) progress.Update(status.total);
  if (status.done == scenario.num_frames()) {  // nothing left to resume
    std::error_code error;
    std::filesystem::remove_all(run_json.parent_path(), error);
  }
  return status;
}

}  // namespace cylpose::harness
