#pragma once
// `cylpose render`: a scenario's frames rendered into a dataset directory (DESIGN.md section 5).

#include <cstdint>
#include <filesystem>
#include <string>

#include "harness/run_status.h"
#include "scenarios/scenario.h"

namespace cylpose::harness {

struct RenderOptions {
  std::filesystem::path out_dir;
  int max_frames{0};   // the first N frames; 0: all
  int threads{2};      // views of a frame rendered in parallel; changes speed, never bytes
  bool resume{false};  // keep the finished frames of a dataset in out_dir, render the rest
  // The files of each view a frame holds: a comma list of pcd, depth, rgb, label
  // (simulator::ParseDatasetFiles; InputError naming --write otherwise).
  std::string write{"pcd,depth,rgb,label"};
  // The clouds' PCD encoding: binary_compressed or binary (simulator::ParsePcdEncoding;
  // InputError naming --pcd-encoding otherwise).
  std::string pcd_encoding{"binary_compressed"};
};

// What a render wrote in this run (frames a resume kept not counted): the frame folders' bytes
// and the wall time from the first frame rendered to the last written.
struct RenderStatus : RunStatus {
  int written{0};
  std::uint64_t bytes{0};
  double seconds{0};
};

// Renders frame after frame, each written whole (simulator::DatasetWriter); stops between
// frames when interrupted. InputError for bad options or a dataset that is not this one.
RenderStatus RenderDataset(const scenarios::Scenario& scenario, const RenderOptions& options);

}  // namespace cylpose::harness
