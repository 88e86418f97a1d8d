#include "reports/shard.h"

#include <map>
#include <string>

#include <gtest/gtest.h>

#include "core/error.h"

namespace cylpose::reports {
namespace {

// An environment of exactly these variables.
Environment Env(std::map<std::string, std::string> vars) {
  return [vars = std::move(vars)](const char* name) -> const char* {
    const auto it = vars.find(name);
    return it == vars.end() ? nullptr : it->second.c_str();
  };
}

TEST(Shard, ParsesIOverNAndRejectsTheRest) {
  const Shard s = ParseShard("2/5", "--shard", Env({}));
  EXPECT_EQ(s.index, 2);
  EXPECT_EQ(s.count, 5);
  EXPECT_TRUE(s.Contains(7));
  EXPECT_FALSE(s.Contains(8));
  for (const char* bad : {"5/5", "-1/3", "1/0", "1", "1/2x", "a/b", "", "auto/", "auto/0"}) {
    EXPECT_THROW(ParseShard(bad, "--shard", Env({{"JOB_COMPLETION_INDEX", "0"}})), InputError)
        << bad;
  }
}

TEST(Shard, AutoTakesASlurmArrayTask) {
  Shard s = ParseShard("auto", "--shard",
                       Env({{"SLURM_ARRAY_TASK_ID", "3"}, {"SLURM_ARRAY_TASK_COUNT", "4"}}));
  EXPECT_EQ(s.index, 3);
  EXPECT_EQ(s.count, 4);
  // --array=1-8: task ids 1..8 are shards 0..7.
  s = ParseShard("auto", "--shard",
                 Env({{"SLURM_ARRAY_TASK_ID", "1"},
                      {"SLURM_ARRAY_TASK_MIN", "1"},
                      {"SLURM_ARRAY_TASK_COUNT", "8"}}));
  EXPECT_EQ(s.index, 0);
  // --array=10-16:2: ids 10, 12, 14, 16 are shards 0..3.
  s = ParseShard("auto", "--shard",
                 Env({{"SLURM_ARRAY_TASK_ID", "14"},
                      {"SLURM_ARRAY_TASK_MIN", "10"},
                      {"SLURM_ARRAY_TASK_STEP", "2"},
                      {"SLURM_ARRAY_TASK_COUNT", "4"}}));
  EXPECT_EQ(s.index, 2);
  EXPECT_EQ(s.count, 4);
}

TEST(Shard, AutoOverNTakesAKubernetesIndexFirst) {
  Shard s = ParseShard("auto/6", "--shard",
                       Env({{"JOB_COMPLETION_INDEX", "5"}, {"SLURM_ARRAY_TASK_ID", "1"}}));
  EXPECT_EQ(s.index, 5);
  EXPECT_EQ(s.count, 6);
  s = ParseShard("auto/6", "--shard", Env({{"SLURM_ARRAY_TASK_ID", "1"}}));
  EXPECT_EQ(s.index, 1);
}

// Without the variables, or with values that are no shard, the option and the variable are
// named rather than a shard guessed (a job array that runs every task as shard 0 would evaluate
// the same frames N times).
TEST(Shard, AutoWithoutItsVariablesIsBadInput) {
  const auto message = [](const std::string& text, const Environment& env) {
    try {
      ParseShard(text, "--shard", env);
    } catch (const InputError& e) {
      return std::string(e.what());
    }
    return std::string("no error");
  };
  EXPECT_NE(message("auto", Env({})).find("SLURM_ARRAY_TASK_ID"), std::string::npos);
  EXPECT_NE(message("auto/4", Env({})).find("JOB_COMPLETION_INDEX"), std::string::npos);
  EXPECT_NE(message("auto/4", Env({{"JOB_COMPLETION_INDEX", "4"}})).find("not 0 <= i < N"),
            std::string::npos);
  EXPECT_NE(message("auto/4", Env({{"JOB_COMPLETION_INDEX", "x1"}})).find("JOB_COMPLETION_INDEX"),
            std::string::npos);
  EXPECT_NE(message("auto", Env({{"SLURM_ARRAY_TASK_ID", "3"},
                                 {"SLURM_ARRAY_TASK_MIN", "0"},
                                 {"SLURM_ARRAY_TASK_STEP", "2"},
                                 {"SLURM_ARRAY_TASK_COUNT", "4"}}))
                .find("not a task of the array"),
            std::string::npos);
}

}  // namespace
}  // namespace cylpose::reports
