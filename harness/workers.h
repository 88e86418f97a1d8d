#pragma once
// Frames on worker threads, as evaluate and the occlusion plan run them: each worker builds its
// own state (a simulator is not thread-safe) and takes the next index until none is left.

#include <algorithm>
#include <atomic>
#include <chrono>
#include <condition_variable>
#include <exception>
#include <mutex>
#include <thread>
#include <vector>

#include "harness/interrupt.h"
#include "harness/progress.h"

namespace cylpose::harness {

// Calls body(state, i) for i = 0, 1, ... count - 1 in the order taken, on
// max(1, min(workers, count)) threads, each with the state make_state() returns on it. A body
// that returns false ends its worker; every worker stops taking indices on SIGINT or SIGTERM and
// after the first exception, which is rethrown once all have stopped. A terminal shows
// already_done plus the bodies that returned true, out of progress_total. Returns that sum.
template <typename MakeState, typename Body>
int RunOnWorkers(int count, int workers, int progress_total, int already_done, MakeState make_state,
                 Body body) {
  const int threads = std::max(1, std::min(workers, count));
  std::atomic<int> next{0}, done{already_done};
  int running = threads;  // under running_mutex
  std::mutex running_mutex;
  std::condition_variable finished;
  std::atomic<bool> stop{false};
  std::exception_ptr failure;
  std::mutex failure_mutex;
  auto work = [&] {
    try {
      auto state = make_state();
      for (int i = next++; i < count && !stop; i = next++) {
        if (InterruptSignal() != 0 || !body(state, i)) break;
        ++done;
      }
    } catch (...) {
      const std::lock_guard<std::mutex> lock(failure_mutex);
      if (!failure) failure = std::current_exception();
      stop = true;
    }
    {
      const std::lock_guard<std::mutex> lock(running_mutex);
      --running;
    }
    finished.notify_one();
  };
  const Progress progress(progress_total);
  std::vector<std::thread> pool;
  for (int w = 0; w < threads; ++w) pool.emplace_back(work);
  // The terminal's line every 100 ms, and no wait once the last worker is done.
  for (std::unique_lock<std::mutex> lock(running_mutex);
       !finished.wait_for(lock, std::chrono::milliseconds(100), [&] { return running == 0; });) {
    progress.Update(done);
  }
  for (std::thread& t : pool) t.join();
  progress.Update(done);
  if (failure) std::rethrow_exception(failure);
  return done;
}

}  // namespace cylpose::harness
