#pragma once
// `cylpose render`: a scenario's frames rendered into a dataset directory (DESIGN.md section 5).

#include <filesystem>

#include "harness/run_status.h"
#include "scenarios/scenario.h"

namespace cylpose::harness {

struct RenderOptions {
  std::filesystem::path out_dir;
  int max_frames{0};   // the first N frames; 0: all
  int threads{2};      // views of a frame rendered in parallel; changes speed, never bytes
  bool resume{false};  // keep the finished frames of a dataset in out_dir, render the rest
};

// Renders frame after frame, each written whole (simulator::DatasetWriter); stops between
// frames when interrupted. InputError for bad options or a dataset that is not this one.
RunStatus RenderDataset(const scenarios::Scenario& scenario, const RenderOptions& options);

}  // namespace cylpose::harness
