#include "reports/bench_compare.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <map>

#include <nlohmann/json.hpp>

#include "core/error.h"
#include "core/files.h"

namespace cylpose::reports {
namespace {

struct Sample {
  std::vector<double> times_ns;
};

struct BenchFile {
  std::vector<std::string> order;  // run names as they first appear
  std::map<std::string, Sample> runs;
};

double UnitToNs(const std::string& unit, const std::string& where) {
  if (unit == "ns") return 1;
  if (unit == "us") return 1e3;
  if (unit == "ms") return 1e6;
  if (unit == "s") return 1e9;
  throw InputError(where, "time_unit", "'" + unit + "' is not ns, us, ms or s");
}

// Google Benchmark writes a NaN or infinite counter as a bare NaN, nan, inf or Infinity (its
// coefficient-of-variation aggregate of a zero counter is one), which Python's json reads and
// strict JSON does not: outside strings, those words (and a '-' before them) become null.
std::string WithoutNonFiniteLiterals(const std::string& text) {
  std::string out;
  out.reserve(text.size());
  bool in_string = false;
  for (size_t i = 0; i < text.size(); ++i) {
    const char c = text[i];
    if (in_string) {
      out += c;
      if (c == '\\' && i + 1 < text.size()) {
        out += text[++i];
      } else if (c == '"') {
        in_string = false;
      }
      continue;
    }
    if (c == '"') in_string = true;
    const size_t start = c == '-' ? i + 1 : i;
    bool replaced = false;
    for (const char* word : {"NaN", "nan", "Infinity", "inf"}) {
      const size_t n = std::char_traits<char>::length(word);
      if (text.compare(start, n, word) == 0) {
        out += "null";
        i = start + n - 1;
        replaced = true;
        break;
      }
    }
    if (!replaced) out += c;
  }
  return out;
}

// The iterations (not the aggregates) of every benchmark, grouped by run name.
BenchFile Read(const std::filesystem::path& path, bool cpu_time) {
  const std::string where = path.string();
  const std::string text = ReadFileBytes(path);
  if (text.empty()) throw InputError(where, "", "missing, empty or unreadable");
  nlohmann::json j;
  try {
    j = nlohmann::json::parse(WithoutNonFiniteLiterals(text));
  } catch (const nlohmann::json::exception& e) {
    throw InputError(where, "", std::string("not JSON: ") + e.what());
  }
  if (!j.is_object() || !j.contains("benchmarks") || !j["benchmarks"].is_array()) {
    throw InputError(where, "benchmarks", "missing: not Google Benchmark JSON output");
  }
  BenchFile out;
  const char* key = cpu_time ? "cpu_time" : "real_time";
  for (size_t i = 0; i < j["benchmarks"].size(); ++i) {
    const nlohmann::json& b = j["benchmarks"][i];
    const std::string field = "benchmarks[" + std::to_string(i) + "]";
    if (!b.is_object() || !b.contains("name") || !b["name"].is_string()) {
      throw InputError(where, field + ".name", "missing");
    }
    if (b.value("run_type", std::string("iteration")) != "iteration") continue;  // aggregates
    if (b.contains("error_occurred") && b["error_occurred"] == true) {
      throw InputError(where, field,
                       "benchmark " + b["name"].get<std::string>() +
                           " failed: " + b.value("error_message", std::string()));
    }
    if (!b.contains(key) || !b[key].is_number())
      throw InputError(where, field + "." + key, "missing");
    const double t = b[key].get<double>();
    if (!std::isfinite(t) || t < 0) throw InputError(where, field + "." + key, "not a time >= 0");
    const std::string unit = b.value("time_unit", std::string("ns"));
    const std::string name = b.contains("run_name") && b["run_name"].is_string()
                                 ? b["run_name"].get<std::string>()
                                 : b["name"].get<std::string>();
    if (!out.runs.count(name)) out.order.push_back(name);
    out.runs[name].times_ns.push_back(t * UnitToNs(unit, where + ": " + field));
  }
  return out;
}

double Median(std::vector<double> v) {
  std::sort(v.begin(), v.end());
  const size_t n = v.size();
  return n % 2 ? v[n / 2] : 0.5 * (v[n / 2 - 1] + v[n / 2]);
}

// Number of orderings of n x's and m y's with U = u (x above y counted), for u = 0 .. n m.
std::vector<double> ExactUCounts(int n, int m) {
  // c[a][b][u]: a x's and b y's. c(a, b, u) = c(a - 1, b, u - b) + c(a, b - 1, u).
  std::vector<std::vector<std::vector<double>>> c(
      n + 1, std::vector<std::vector<double>>(m + 1, std::vector<double>(n * m + 1, 0.0)));
  for (int a = 0; a <= n; ++a) {
    for (int b = 0; b <= m; ++b) {
      if (a == 0 || b == 0) {
        c[a][b][0] = 1;
        continue;
      }
      for (int u = 0; u <= a * b; ++u) {
        c[a][b][u] = (u >= b ? c[a - 1][b][u - b] : 0.0) + c[a][b - 1][u];
      }
    }
  }
  return c[n][m];
}

}  // namespace

bool BenchComparison::regressed() const {
  return std::any_of(changes.begin(), changes.end(),
                     [](const BenchChange& c) { return c.regression; });
}

double MinimumPValue(int n, int m) {
  if (n < 1 || m < 1) return 1;
  double ways = 1;  // C(n + m, n)
  for (int k = 1; k <= n; ++k) ways = ways * (m + k) / k;
  return std::min(1.0, 2.0 / ways);
}

double MannWhitneyPValue(const std::vector<double>& x, const std::vector<double>& y) {
  const int n = static_cast<int>(x.size()), m = static_cast<int>(y.size());
  if (n == 0 || m == 0) return 1;
  double u = 0;
  for (const double a : x) {
    for (const double b : y) u += a > b ? 1.0 : a == b ? 0.5 : 0.0;
  }
  // Tie groups of the pooled sample.
  std::vector<double> all(x);
  all.insert(all.end(), y.begin(), y.end());
  std::sort(all.begin(), all.end());
  double tie_term = 0;
  bool ties = false;
  for (size_t i = 0; i < all.size();) {
    size_t k = i;
    while (k < all.size() && all[k] == all[i]) ++k;
    const double t = static_cast<double>(k - i);
    tie_term += t * t * t - t;
    ties = ties || t > 1;
    i = k;
  }
  if (!ties && n <= 8 && m <= 8) {
    const std::vector<double> counts = ExactUCounts(n, m);
    double total = 0, below = 0, above = 0;
    const int ui = static_cast<int>(u);
    for (int k = 0; k <= n * m; ++k) {
      total += counts[k];
      if (k <= ui) below += counts[k];
      if (k >= ui) above += counts[k];
    }
    return std::min(1.0, 2.0 * std::min(below, above) / total);
  }
  const double N = n + m, mu = 0.5 * n * m;
  const double var = n * m / 12.0 * ((N + 1) - tie_term / (N * (N - 1)));
  if (var <= 0) return 1;  // every value the same
  const double z = std::max(0.0, std::abs(u - mu) - 0.5) / std::sqrt(var);
  return std::min(1.0, std::erfc(z / std::sqrt(2.0)));
}

BenchComparison CompareBenchmarks(const std::filesystem::path& old_json,
                                  const std::filesystem::path& new_json,
                                  const BenchCompareOptions& options) {
  if (!(options.threshold >= 0) || !std::isfinite(options.threshold)) {
    throw InputError("--threshold", "", "must be a fraction >= 0");
  }
  if (!(options.alpha > 0 && options.alpha < 1)) {
    throw InputError("--alpha", "", "must be in (0, 1)");
  }
  const BenchFile a = Read(old_json, options.cpu_time), b = Read(new_json, options.cpu_time);
  BenchComparison out;
  for (const std::string& name : a.order) {
    const auto it = b.runs.find(name);
    if (it == b.runs.end()) {
      out.only_old.push_back(name);
      continue;
    }
    const std::vector<double>&x = a.runs.at(name).times_ns, &y = it->second.times_ns;
    BenchChange c;
    c.name = name;
    c.old_n = static_cast<int>(x.size());
    c.new_n = static_cast<int>(y.size());
    if (MinimumPValue(c.old_n, c.new_n) >= options.alpha) {
      const std::filesystem::path& file = c.old_n <= c.new_n ? old_json : new_json;
      char alpha[32];
      std::snprintf(alpha, sizeof alpha, "%g", options.alpha);
      throw InputError(file.string(), name,
                       std::to_string(std::min(c.old_n, c.new_n)) + " repetitions here, " +
                           std::to_string(std::max(c.old_n, c.new_n)) +
                           " in the other file: a U test cannot reach p < " + alpha +
                           " (run with --benchmark_repetitions=9, as compare.py advises)");
    }
    c.old_median_ns = Median(x);
    c.new_median_ns = Median(y);
    c.change = c.old_median_ns > 0 ? c.new_median_ns / c.old_median_ns - 1 : 0;
    c.p_value = MannWhitneyPValue(x, y);
    c.regression = c.change > options.threshold && c.p_value < options.alpha;
    out.changes.push_back(c);
  }
  for (const std::string& name : b.order) {
    if (!a.runs.count(name)) out.only_new.push_back(name);
  }
  return out;
}

std::string BenchComparisonTable(const BenchComparison& comparison,
                                 const BenchCompareOptions& options) {
  size_t width = 9;
  for (const BenchChange& c : comparison.changes) width = std::max(width, c.name.size());
  char line[512];
  std::snprintf(line, sizeof line, "%-*s %14s %14s %9s %8s  %s\n", static_cast<int>(width),
                "benchmark", "old median", "new median", "change", "p", "verdict");
  std::string out = line;
  const auto time = [](double ns) {
    char text[32];
    if (ns >= 1e9) {
      std::snprintf(text, sizeof text, "%.4g s", ns / 1e9);
    } else if (ns >= 1e6) {
      std::snprintf(text, sizeof text, "%.4g ms", ns / 1e6);
    } else if (ns >= 1e3) {
      std::snprintf(text, sizeof text, "%.4g us", ns / 1e3);
    } else {
      std::snprintf(text, sizeof text, "%.4g ns", ns);
    }
    return std::string(text);
  };
  for (const BenchChange& c : comparison.changes) {
    const bool significant = c.p_value < options.alpha;
    const char* verdict = c.regression                  ? "REGRESSION"
                          : significant && c.change < 0 ? "faster"
                          : significant && c.change > 0 ? "slower, within the threshold"
                                                        : "no significant change";
    std::snprintf(line, sizeof line, "%-*s %14s %14s %+8.2f%% %8.4f  %s (n %d/%d)\n",
                  static_cast<int>(width), c.name.c_str(), time(c.old_median_ns).c_str(),
                  time(c.new_median_ns).c_str(), 100 * c.change, c.p_value, verdict, c.old_n,
                  c.new_n);
    out += line;
  }
  for (const std::string& name : comparison.only_old) out += name + ": only in OLD\n";
  for (const std::string& name : comparison.only_new) out += name + ": only in NEW\n";
  return out;
}

}  // namespace cylpose::reports
