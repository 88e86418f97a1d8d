// The machine's memory bandwidth, the roofline's other bound (reports/performance.md): STREAM's
// copy and triad (McCalpin) on arrays far beyond the last-level cache, on 1 and 2 threads, and
// the copy on 1 MiB, which stays in L2. Bytes counted as STREAM counts them (read + written, no
// write-allocate traffic).
//   build/cylpose_bench --benchmark_filter=BM_Memory
#include <benchmark/benchmark.h>

#include <algorithm>
#include <thread>
#include <vector>

namespace cylpose {
namespace {

// args: doubles per array, threads, kernel (0 copy: c = a; 1 triad: a = b + s c).
void BM_Memory(benchmark::State& state) {
  const size_t n = static_cast<size_t>(state.range(0));
  const int threads = static_cast<int>(state.range(1));
  const bool triad = state.range(2) == 1;
  std::vector<double> a(n, 1.0), b(n, 2.0), c(n, 0.5);
  const auto kernel = [&](size_t begin, size_t end) {
    if (triad) {
      for (size_t i = begin; i < end; ++i) a[i] = b[i] + 3.0 * c[i];
    } else {
      std::copy(a.begin() + begin, a.begin() + end, c.begin() + begin);
    }
  };
  for (auto _ : state) {
    std::vector<std::thread> others;
    const size_t chunk = n / threads;
    for (int t = 1; t < threads; ++t) {
      others.emplace_back(kernel, t * chunk, t + 1 == threads ? n : (t + 1) * chunk);
    }
    kernel(0, threads == 1 ? n : chunk);
    for (std::thread& t : others) t.join();
    benchmark::DoNotOptimize(a.data());
    benchmark::DoNotOptimize(c.data());
    benchmark::ClobberMemory();
  }
  const double bytes = static_cast<double>(n) * sizeof(double) * (triad ? 3 : 2);
  state.counters["bytes_per_s"] =
      benchmark::Counter(bytes, benchmark::Counter::kIsIterationInvariantRate);
}
BENCHMARK(BM_Memory)
    ->Name("BM_Memory")
    ->ArgNames({"doubles", "threads", "triad"})
    ->Args({1 << 24, 1, 0})
    ->Args({1 << 24, 2, 0})
    ->Args({1 << 24, 1, 1})
    ->Args({1 << 24, 2, 1})
    ->Args({1 << 17, 1, 0})
    ->UseRealTime()
    ->Unit(benchmark::kMillisecond);

}  // namespace
}  // namespace cylpose
