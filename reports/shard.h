#pragma once
// A shard of an evaluation: every count-th frame starting at index, one job of an array of count
// (evaluate --shard i/N; merged back by `merge`).

#include <functional>
#include <string>

namespace cylpose::reports {

struct Shard {
  int index{0};
  int count{1};
  bool Contains(int frame) const { return frame % count == index; }
};

// Reads an environment variable: null when unset (std::getenv, or a test's map).
using Environment = std::function<const char*(const char* name)>;

// "i/N" with 0 <= i < N; or the shard an array job's scheduler gives this process:
//   "auto"   Slurm: SLURM_ARRAY_TASK_ID and SLURM_ARRAY_TASK_COUNT (the index counted from
//            SLURM_ARRAY_TASK_MIN in steps of SLURM_ARRAY_TASK_STEP when those are set, so that
//            --array=1-8 or 0-14:2 work);
//   "auto/N" N shards, the index from JOB_COMPLETION_INDEX (a Kubernetes Indexed Job) or else
//            SLURM_ARRAY_TASK_ID (as above).
// InputError naming `option` (and the variable) otherwise.
Shard ParseShard(const std::string& text, const std::string& option, const Environment& env);

}  // namespace cylpose::reports
