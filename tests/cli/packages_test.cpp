// What CI systems and clusters see of the command line: --version, --junit, bench-compare's exit
// codes, and --shard auto taking its shard from an array job's environment.
#include <cstdlib>
#include <fstream>

#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "core/files.h"
#include "tests/support/command.h"
#include "tests/support/temp_dir.h"

namespace cylpose {
namespace {
namespace fs = std::filesystem;
using testing::CommandResult;
using testing::Cylpose;
using ::testing::HasSubstr;
using ::testing::MatchesRegex;
using testing::TestDir;

const std::string kSmoke = std::string(CYLPOSE_SOURCE_DIR) + "/scenarios/smoke.yaml";

std::string Read(const fs::path& path) { return ReadFileBytes(path); }

// The variables of one array task, set for the commands this test runs; all unset after.
class ArrayTask {
 public:
  explicit ArrayTask(std::map<std::string, std::string> vars) : vars_(std::move(vars)) {
    for (const auto& [k, v] : vars_) setenv(k.c_str(), v.c_str(), 1);
  }
  ~ArrayTask() {
    for (const auto& [k, v] : vars_) unsetenv(k.c_str());
  }

 private:
  std::map<std::string, std::string> vars_;
};

nlohmann::json Summary(const fs::path& dir) {
  nlohmann::json j = nlohmann::json::parse(Read(dir / "summary.json"));
  for (auto& [name, m] : j["methods"].items()) {
    m.erase("frames_per_second");
    m.erase("ms_per_frame_median");
  }
  j.erase("shard");
  return j;
}

TEST(CliVersion, NamesTheVersionAndTheCommit) {
  const fs::path dir = TestDir();
  ASSERT_EQ(Cylpose("--version > " + (dir / "v.txt").string(), dir).exit_code, 0);
  EXPECT_THAT(Read(dir / "v.txt"), MatchesRegex("cylpose [0-9]+\\.[0-9]+\\.[0-9]+ \\(commit "
                                                "([0-9a-f]{12}(\\+dirty)?|unknown)\\)\n"));
}

// Shards as separate processes, each taking its shard from the scheduler's variables: a Slurm
// array --array=1-3 and a Kubernetes Indexed Job of 2; merged, each equals the unsharded run.
TEST(CliShard, AutoTakesSlurmAndKubernetesArrayTasksAndMergesIntoTheWhole) {
  const fs::path dir = TestDir();
  // Without gates: smoke's accuracy gates are not meant for shards of two frames.
  std::ofstream(dir / "s.yaml") << "include: " << kSmoke << "\nmethods: [proposed]\ngates: []\n";
  const std::string common = "evaluate " + (dir / "s.yaml").string() + " --frames 5";
  ASSERT_EQ(Cylpose(common + " --out " + (dir / "whole").string(), dir).exit_code, 0);
  std::string slurm, k8s;
  for (int id = 1; id <= 3; ++id) {
    const ArrayTask task({{"SLURM_ARRAY_TASK_ID", std::to_string(id)},
                          {"SLURM_ARRAY_TASK_MIN", "1"},
                          {"SLURM_ARRAY_TASK_COUNT", "3"}});
    const fs::path out = dir / ("slurm" + std::to_string(id));
    const CommandResult r = Cylpose(common + " --shard auto --out " + out.string(), dir);
    ASSERT_EQ(r.exit_code, 0) << r.err;
    const nlohmann::json j = nlohmann::json::parse(Read(out / "summary.json"));
    EXPECT_EQ(j["shard"]["index"], id - 1);
    EXPECT_EQ(j["shard"]["count"], 3);
    slurm += " " + out.string();
  }
  for (int index = 0; index < 2; ++index) {
    const ArrayTask task({{"JOB_COMPLETION_INDEX", std::to_string(index)}});
    const fs::path out = dir / ("k8s" + std::to_string(index));
    ASSERT_EQ(Cylpose(common + " --shard auto/2 --out " + out.string(), dir).exit_code, 0);
    k8s += " " + out.string();
  }
  ASSERT_EQ(Cylpose("merge" + slurm + " --out " + (dir / "m_slurm").string(), dir).exit_code, 0);
  ASSERT_EQ(Cylpose("merge" + k8s + " --out " + (dir / "m_k8s").string(), dir).exit_code, 0);
  EXPECT_EQ(Summary(dir / "whole"), Summary(dir / "m_slurm"));
  EXPECT_EQ(Summary(dir / "whole"), Summary(dir / "m_k8s"));
  // A Slurm shard beside Kubernetes ones is another split of the frames: refused.
  const CommandResult mixed =
      Cylpose("merge " + (dir / "slurm1").string() + " " + (dir / "k8s1").string() + " --out " +
                  (dir / "m_mixed").string(),
              dir);
  EXPECT_EQ(mixed.exit_code, 2);
  EXPECT_FALSE(fs::exists(dir / "m_mixed"));
  // Outside an array job there is no shard to take: bad input, nothing written.
  const CommandResult none =
      Cylpose(common + " --shard auto --out " + (dir / "none").string(), dir);
  EXPECT_EQ(none.exit_code, 2);
  EXPECT_THAT(none.err, HasSubstr("--shard: auto: needs SLURM_ARRAY_TASK_ID"));
  EXPECT_FALSE(fs::exists(dir / "none"));
}

TEST(CliJUnit, WritesEachGateAndAFailedGateAsAFailure) {
  const fs::path dir = TestDir();
  std::ofstream(dir / "s.yaml")
      << "include: " << kSmoke << "\nmethods: [proposed]\ngates:\n"
      << "  - {name: loose, method: proposed, metric: all.mae_deg, op: '<=', threshold: 5}\n"
      << "  - {name: impossible, method: proposed, metric: all.mae_deg, op: '<', threshold: 0}\n";
  const fs::path xml = dir / "gates.xml";
  const CommandResult r = Cylpose("evaluate " + (dir / "s.yaml").string() + " --frames 2 --out " +
                                      (dir / "out").string() + " --junit " + xml.string(),
                                  dir);
  EXPECT_EQ(r.exit_code, 1);  // a gate failed
  const std::string text = Read(xml);
  EXPECT_THAT(text, HasSubstr("tests=\"2\" failures=\"1\""));
  EXPECT_THAT(text, HasSubstr("name=\"loose\">"));
  EXPECT_THAT(text, HasSubstr("<failure message=\"FAIL impossible: proposed all.mae_deg = "));
}

void WriteBench(const fs::path& path, double ms, int repetitions) {
  nlohmann::json j;
  j["benchmarks"] = nlohmann::json::array();
  for (int i = 0; i < repetitions; ++i) {
    j["benchmarks"].push_back({{"name", "BM_Estimate/proposed/fast"},
                               {"run_name", "BM_Estimate/proposed/fast"},
                               {"run_type", "iteration"},
                               {"real_time", ms * (1 + 0.01 * i)},
                               {"cpu_time", ms},
                               {"time_unit", "ms"}});
  }
  std::ofstream(path) << j.dump();
}

TEST(CliBenchCompare, ExitsOneOnARegressionZeroOtherwiseTwoOnBadInput) {
  const fs::path dir = TestDir();
  WriteBench(dir / "old.json", 3.5, 9);
  WriteBench(dir / "same.json", 3.5, 9);
  WriteBench(dir / "slow.json", 4.2, 9);
  WriteBench(dir / "short.json", 4.2, 1);
  std::ofstream(dir / "bad.json") << "not json";
  const auto run = [&](const std::string& a, const std::string& b) {
    return Cylpose("bench-compare " + (dir / a).string() + " " + (dir / b).string() + " > " +
                       (dir / "table.txt").string(),
                   dir);
  };
  EXPECT_EQ(run("old.json", "same.json").exit_code, 0);
  EXPECT_EQ(run("old.json", "slow.json").exit_code, 1);
  EXPECT_THAT(Read(dir / "table.txt"), HasSubstr("BM_Estimate/proposed/fast"));
  EXPECT_THAT(Read(dir / "table.txt"), HasSubstr("+20.00%"));
  EXPECT_THAT(Read(dir / "table.txt"), HasSubstr("REGRESSION"));
  EXPECT_EQ(run("slow.json", "old.json").exit_code, 0);  // faster is no regression
  CommandResult r = run("old.json", "bad.json");
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_THAT(r.err, HasSubstr("bad.json: not JSON"));
  r = run("old.json", "short.json");
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_THAT(
      r.err,
      HasSubstr("short.json: BM_Estimate/proposed/fast: 1 repetitions here, 9 in the other"));
}

}  // namespace
}  // namespace cylpose
