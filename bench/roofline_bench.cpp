// The roofline's two bounds for this build on this machine (reports/performance.md): memory
// bandwidth, STREAM's copy and triad (McCalpin) on arrays far beyond the last-level cache, on 1
// and 2 threads, and the copy on 1 MiB, which stays in L2 (bytes counted as STREAM counts them:
// read + written, no write-allocate traffic); and the arithmetic peak as the compiler emits it
// for our flags (no -march: SSE2, no FMA), independent multiply-adds in float and double.
//   build/cylpose_bench --benchmark_filter='BM_Memory|BM_Peak'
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

// 32 independent accumulators x = x * a + b, vectorized by the compiler: two flops each.
template <typename T>
void BM_Peak(benchmark::State& state) {
  constexpr int kLanes = 32;
  alignas(64) T x[kLanes];
  for (int i = 0; i < kLanes; ++i) x[i] = static_cast<T>(1 + i * 1e-3);
  const T a = static_cast<T>(0.999999), b = static_cast<T>(1e-7);
  constexpr int kSteps = 4096;
  for (auto _ : state) {
    for (int step = 0; step < kSteps; ++step) {
      for (int i = 0; i < kLanes; ++i) x[i] = x[i] * a + b;
    }
    benchmark::DoNotOptimize(x);
  }
  state.counters["flops_per_s"] =
      benchmark::Counter(2.0 * kLanes * kSteps, benchmark::Counter::kIsIterationInvariantRate);
}
BENCHMARK_TEMPLATE(BM_Peak, float)->Name("BM_Peak/float")->Unit(benchmark::kMicrosecond);
BENCHMARK_TEMPLATE(BM_Peak, double)->Name("BM_Peak/double")->Unit(benchmark::kMicrosecond);

}  // namespace
}  // namespace cylpose
