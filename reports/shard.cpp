#include "reports/shard.h"

#include <charconv>
#include <cstdio>
#include <optional>

#include "core/error.h"

namespace cylpose::reports {
namespace {

// A variable's value as a whole non-negative number; none when unset; InputError when set to
// anything else.
std::optional<int> Count(const Environment& env, const char* name, const std::string& option) {
  const char* text = env(name);
  if (text == nullptr) return std::nullopt;
  const std::string s = text;
  int value = -1;
  const auto [end, error] = std::from_chars(s.data(), s.data() + s.size(), value);
  if (error != std::errc() || end != s.data() + s.size() || value < 0) {
    throw InputError(option, name, "'" + s + "' is not a whole number >= 0");
  }
  return value;
}

// Slurm's task index counted from the array's first task in its step.
std::optional<int> SlurmIndex(const Environment& env, const std::string& option) {
  const std::optional<int> id = Count(env, "SLURM_ARRAY_TASK_ID", option);
  if (!id) return std::nullopt;
  const int min = Count(env, "SLURM_ARRAY_TASK_MIN", option).value_or(0);
  const int step = Count(env, "SLURM_ARRAY_TASK_STEP", option).value_or(1);
  if (step < 1 || *id < min || (*id - min) % step != 0) {
    throw InputError(option, "SLURM_ARRAY_TASK_ID",
                     std::to_string(*id) + " is not a task of the array from " +
                         std::to_string(min) + " in steps of " + std::to_string(step));
  }
  return (*id - min) / step;
}

Shard Checked(Shard s, const std::string& option, const std::string& what) {
  if (s.count < 1 || s.index < 0 || s.index >= s.count) {
    throw InputError(option, "",
                     what + " gives shard " + std::to_string(s.index) + " of " +
                         std::to_string(s.count) + ": not 0 <= i < N");
  }
  return s;
}

}  // namespace

Shard ParseShard(const std::string& text, const std::string& option, const Environment& env) {
  Shard s;
  if (text == "auto") {
    const std::optional<int> index = SlurmIndex(env, option);
    const std::optional<int> count = Count(env, "SLURM_ARRAY_TASK_COUNT", option);
    if (!index || !count) {
      throw InputError(option, "auto",
                       "needs SLURM_ARRAY_TASK_ID and SLURM_ARRAY_TASK_COUNT (a Slurm array job); "
                       "elsewhere give auto/N");
    }
    return Checked({*index, *count}, option, "the Slurm array");
  }
  int used = 0;
  if (std::sscanf(text.c_str(), "auto/%d%n", &s.count, &used) == 1 &&
      used == static_cast<int>(text.size())) {
    std::optional<int> index = Count(env, "JOB_COMPLETION_INDEX", option);
    if (!index) index = SlurmIndex(env, option);
    if (!index) {
      throw InputError(option, text,
                       "needs JOB_COMPLETION_INDEX (a Kubernetes Indexed Job) or "
                       "SLURM_ARRAY_TASK_ID (a Slurm array job)");
    }
    s.index = *index;
    return Checked(s, option, "the job's index");
  }
  used = 0;
  if (std::sscanf(text.c_str(), "%d/%d%n", &s.index, &s.count, &used) != 2 ||
      used != static_cast<int>(text.size()) || s.count < 1 || s.index < 0 || s.index >= s.count) {
    throw InputError(option, "", "'" + text + "' is not i/N with 0 <= i < N, auto or auto/N");
  }
  return s;
}

}  // namespace cylpose::reports
