#include "reports/bench_compare.h"

#include <cmath>
#include <fstream>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "core/error.h"
#include "tests/support/temp_dir.h"

namespace cylpose::reports {
namespace {
namespace fs = std::filesystem;

// Reference p-values from scipy.stats.mannwhitneyu (two-sided): exact for small samples
// without ties, the normal approximation with continuity correction otherwise.
TEST(MannWhitney, MatchesScipysTwoSidedPValues) {
  // Fully separated, 5 and 5: exact p = 2 / C(10, 5) = 2 / 252.
  EXPECT_NEAR(MannWhitneyPValue({1, 2, 3, 4, 5}, {6, 7, 8, 9, 10}), 2.0 / 252, 1e-12);
  // Interleaved 1..8 into two halves: U = 8 of 16, p = 1.
  EXPECT_NEAR(MannWhitneyPValue({1, 4, 5, 8}, {2, 3, 6, 7}), 1.0, 1e-12);
  // 10 and 10 fully separated, asymptotic: z = (50 - 0.5) / sqrt(175), p = erfc(z / sqrt 2).
  std::vector<double> a, b;
  for (int i = 0; i < 10; ++i) {
    a.push_back(i);
    b.push_back(10 + i);
  }
  EXPECT_NEAR(MannWhitneyPValue(a, b), std::erfc(49.5 / std::sqrt(175.0) / std::sqrt(2.0)), 1e-12);
  EXPECT_NEAR(MannWhitneyPValue(a, b), 1.8267e-4, 1e-7);  // scipy's figure
  // All equal: no evidence of a difference.
  EXPECT_EQ(MannWhitneyPValue({3, 3, 3}, {3, 3, 3}), 1.0);
}

TEST(MannWhitney, MinimumPValueIsTwoOverTheOrderings) {
  EXPECT_NEAR(MinimumPValue(3, 3), 0.1, 1e-12);       // cannot reach 0.05
  EXPECT_NEAR(MinimumPValue(4, 4), 2.0 / 70, 1e-12);  // can
  EXPECT_EQ(MinimumPValue(1, 20), 2.0 / 21);
}

// A Google Benchmark JSON file with `times` (ms) as the repetitions of each benchmark, and the
// aggregates a real run adds (which the comparison must skip).
fs::path BenchJson(const fs::path& path, const std::map<std::string, std::vector<double>>& times) {
  nlohmann::json j;
  j["context"] = {{"date", "2026-12-21"}, {"num_cpus", 2}};
  j["benchmarks"] = nlohmann::json::array();
  for (const auto& [name, reps] : times) {
    for (size_t i = 0; i < reps.size(); ++i) {
      j["benchmarks"].push_back({{"name", name + "/repeats:9"},
                                 {"run_name", name},
                                 {"run_type", "iteration"},
                                 {"repetitions", reps.size()},
                                 {"repetition_index", i},
                                 {"iterations", 100},
                                 {"real_time", reps[i]},
                                 {"cpu_time", reps[i]},
                                 {"time_unit", "ms"}});
    }
    j["benchmarks"].push_back({{"name", name + "/repeats:9_median"},
                               {"run_name", name},
                               {"run_type", "aggregate"},
                               {"aggregate_name", "median"},
                               {"real_time", 1e9},
                               {"cpu_time", 1e9},
                               {"time_unit", "ms"}});
  }
  std::ofstream(path) << j.dump(2);
  return path;
}

std::vector<double> Around(double ms, double spread) {
  std::vector<double> v;
  for (int i = 0; i < 9; ++i) v.push_back(ms * (1 + spread * (i - 4) / 4.0));
  return v;
}

TEST(BenchCompare, ASignificantSlowdownBeyondTheThresholdIsARegression) {
  const fs::path dir = testing::TestDir();
  const fs::path old_json =
      BenchJson(dir / "old.json", {{"BM_A", Around(10, 0.02)}, {"BM_B", Around(5, 0.02)}});
  const fs::path new_json =
      BenchJson(dir / "new.json",
                {{"BM_A", Around(11, 0.02)}, {"BM_B", Around(5.1, 0.02)}, {"BM_C", Around(1, 0)}});
  const BenchComparison c = CompareBenchmarks(old_json, new_json, {});
  ASSERT_EQ(c.changes.size(), 2u);
  EXPECT_EQ(c.changes[0].name, "BM_A");
  EXPECT_NEAR(c.changes[0].change, 0.10, 1e-12);
  EXPECT_TRUE(c.changes[0].regression);  // +10 %, separated samples
  EXPECT_NEAR(c.changes[1].change, 0.02, 1e-12);
  EXPECT_FALSE(c.changes[1].regression);  // +2 %: within the 5 % threshold
  EXPECT_TRUE(c.regressed());
  EXPECT_EQ(c.only_new, std::vector<std::string>{"BM_C"});
  // A threshold above the slowdown: nothing regressed.
  BenchCompareOptions loose;
  loose.threshold = 0.2;
  EXPECT_FALSE(CompareBenchmarks(old_json, new_json, loose).regressed());
}

// A slower median that noise explains (overlapping samples) is no regression.
TEST(BenchCompare, NoiseIsNotARegression) {
  const fs::path dir = testing::TestDir();
  const std::vector<double> a{10, 14, 9, 13, 10.5, 12, 9.5, 15, 11};
  const std::vector<double> b{11, 9, 14.5, 10, 13.5, 9.8, 12.5, 15.5, 11.6};
  const BenchComparison c = CompareBenchmarks(BenchJson(dir / "a.json", {{"BM_X", a}}),
                                              BenchJson(dir / "b.json", {{"BM_X", b}}), {});
  EXPECT_GT(c.changes[0].change, 0.05);
  EXPECT_GT(c.changes[0].p_value, 0.05);
  EXPECT_FALSE(c.regressed());
}

// Google Benchmark's own output holds bare NaN for a counter's coefficient of variation (seen in
// BM_Estimate's cv aggregate): read as Python's json reads it, strings left alone.
TEST(BenchCompare, ReadsGoogleBenchmarksNaNCounters) {
  const fs::path dir = testing::TestDir();
  std::string runs;
  for (int i = 0; i < 5; ++i) {
    runs += "{\"name\": \"BM_nan\", \"run_type\": \"iteration\", \"real_time\": " +
            std::to_string(10 + i) +
            ", \"cpu_time\": 1, \"time_unit\": \"ms\", "
            "\"crop_ms\": NaN, \"x\": -Infinity, \"label\": \"a \\\"NaN\\\" label\"},";
  }
  std::ofstream(dir / "a.json") << "{\"benchmarks\": [" << runs
                                << "{\"name\": \"BM_nan_cv\", \"run_name\": \"BM_nan\", "
                                   "\"run_type\": \"aggregate\", \"crop_ms\": nan}]}";
  const BenchComparison c = CompareBenchmarks(dir / "a.json", dir / "a.json", {});
  ASSERT_EQ(c.changes.size(), 1u);
  EXPECT_EQ(c.changes[0].name, "BM_nan");
  EXPECT_EQ(c.changes[0].old_median_ns, 12e6);
  EXPECT_FALSE(c.regressed());
}

TEST(BenchCompare, UnreadableInputOrTooFewRepetitionsNameTheFile) {
  const fs::path dir = testing::TestDir();
  const fs::path good = BenchJson(dir / "good.json", {{"BM_A", Around(10, 0.02)}});
  const fs::path one = BenchJson(dir / "one.json", {{"BM_A", {10.0}}});
  std::ofstream(dir / "not.json") << "{\"benchmarks\": 3}";
  std::ofstream(dir / "broken.json") << "{";
  const auto message = [&](const fs::path& a, const fs::path& b) {
    try {
      CompareBenchmarks(a, b, {});
    } catch (const InputError& e) {
      return std::string(e.what());
    }
    return std::string("no error");
  };
  EXPECT_EQ(message(good, dir / "not.json").find((dir / "not.json").string() + ": benchmarks"), 0u);
  EXPECT_EQ(message(dir / "broken.json", good).find((dir / "broken.json").string()), 0u);
  EXPECT_EQ(message(good, dir / "missing.json").find((dir / "missing.json").string()), 0u);
  EXPECT_NE(message(one, good).find("one.json: BM_A: 1 repetitions here, 9 in the other file: a U "
                                    "test cannot reach p < 0.05"),
            std::string::npos);
}

}  // namespace
}  // namespace cylpose::reports
