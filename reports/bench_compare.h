#pragma once
// `cylpose bench-compare OLD.json NEW.json`: two Google Benchmark JSON files (run with
// --benchmark_repetitions=N --benchmark_out=F --benchmark_out_format=json) compared benchmark by
// benchmark as Google Benchmark's tools/compare.py does: the change of the median time, and a
// two-sided Mann-Whitney U test of the repetitions (exact without ties when both sides have at
// most 8, as scipy does; else the normal approximation with the tie and continuity corrections).
// A regression is a benchmark slower by more than the threshold whose U test is significant.

#include <filesystem>
#include <string>
#include <vector>

namespace cylpose::reports {

struct BenchCompareOptions {
  double threshold{0.05};  // a slowdown of the median beyond this fraction ...
  double alpha{0.05};      // ... with a U test p-value below this is a regression
  bool cpu_time{false};    // compare cpu_time instead of real_time
};

struct BenchChange {
  std::string name;  // run_name (the name without /repeats:N)
  int old_n{0}, new_n{0};
  double old_median_ns{0}, new_median_ns{0};
  double change{0};   // new / old - 1 of the medians
  double p_value{1};  // two-sided U test
  bool regression{false};
};

struct BenchComparison {
  std::vector<BenchChange> changes;  // benchmarks in both files, in the old file's order
  std::vector<std::string> only_old, only_new;
  bool regressed() const;
};

// Smallest two-sided exact U-test p-value n and m repetitions can give: 2 / C(n + m, n).
double MinimumPValue(int n, int m);

// Two-sided Mann-Whitney U test of the samples' distributions being equal.
double MannWhitneyPValue(const std::vector<double>& x, const std::vector<double>& y);

// InputError naming the file and the field for a file that is not Google Benchmark JSON, for a
// benchmark in both whose repetitions cannot reach a p-value below alpha (too few:
// MinimumPValue), or for options out of range.
BenchComparison CompareBenchmarks(const std::filesystem::path& old_json,
                                  const std::filesystem::path& new_json,
                                  const BenchCompareOptions& options);

// The table a person reads: one line per benchmark, then the ones in one file only.
std::string BenchComparisonTable(const BenchComparison& comparison,
                                 const BenchCompareOptions& options);

}  // namespace cylpose::reports
