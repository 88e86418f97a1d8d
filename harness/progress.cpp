#include "harness/progress.h"

#include <unistd.h>

#include <cstdio>

namespace cylpose::harness {

Progress::Progress(int total)
    : total_(total), tty_(isatty(STDERR_FILENO) != 0), start_(std::chrono::steady_clock::now()) {}

Progress::~Progress() {
  if (tty_) std::fprintf(stderr, "\n");
}

void Progress::Update(int done) const {
  if (!tty_) return;
  const double s = std::chrono::duration<double>(std::chrono::steady_clock::now() - start_).count();
  const double rate = s > 0 ? done / s : 0;
  const double left = rate > 0 ? (total_ - done) / rate : 0;
  std::fprintf(stderr, "\r%d/%d frames, %.1f frames/s, %.0f s left   ", done, total_, rate, left);
}

}  // namespace cylpose::harness
