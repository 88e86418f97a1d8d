#pragma once
// How a long run (render, evaluate) ended: finished, or stopped between frames by SIGINT or
// SIGTERM (harness/interrupt.h) with its outputs whole and resumable.

namespace cylpose::harness {

struct RunStatus {
  int interrupted_by{0};  // the signal that stopped the run; 0 when it finished
  int done{0};            // frames finished (with those a resume kept)
  int total{0};           // frames the run has
};

}  // namespace cylpose::harness
