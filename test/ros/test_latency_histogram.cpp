// ros_util::LatencyHistogram (hop latencies of docs/benchmarks.md): percentiles against the exact
// order statistics of seeded samples, exact max, bad samples counted and not recorded.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <random>
#include <vector>

#include "swarm_teleop/ros/loop_diagnostics.hpp"

using swarm_teleop::ros_util::LatencyHistogram;

namespace {
double exactQuantile(std::vector<double> v, double p) {
  std::sort(v.begin(), v.end());
  return v[static_cast<std::size_t>(std::ceil(p * static_cast<double>(v.size()))) - 1];
}
}  // namespace

TEST(LatencyHistogram, PercentilesWithinOneBinOfExact) {
  for (const std::uint64_t seed : {1u, 2u, 3u}) {
    std::mt19937_64 rng(seed);
    std::lognormal_distribution<double> d(std::log(60e-6), 0.9);  // ~60 us median, tail to ms
    LatencyHistogram h;
    std::vector<double> v;
    for (int i = 0; i < 100000; ++i) {
      const double x = std::min(d(rng), 0.09);
      v.push_back(x);
      h.record(x);
    }
    const auto s = h.summary();
    const double p50 = exactQuantile(v, 0.5), p99 = exactQuantile(v, 0.99);
    const double mx = *std::max_element(v.begin(), v.end());
    std::printf("  seed %llu: p50 %.1f us (exact %.1f), p99 %.1f us (exact %.1f), max %.1f us (exact %.1f)\n",
                static_cast<unsigned long long>(seed), 1e6 * s.p50_s, 1e6 * p50, 1e6 * s.p99_s, 1e6 * p99,
                1e6 * s.max_s, 1e6 * mx);
    EXPECT_EQ(s.count, v.size());
    // Bin widths: 1 us below 1 ms, 100 us from 1 ms to 100 ms (reported: the bin's upper edge).
    EXPECT_NEAR(s.p50_s, p50, p50 < 1e-3 ? 1.5e-6 : 1.5e-4);
    EXPECT_NEAR(s.p99_s, p99, p99 < 1e-3 ? 1.5e-6 : 1.5e-4);
    EXPECT_DOUBLE_EQ(s.max_s, mx);
  }
}

TEST(LatencyHistogram, BadSamplesAreCountedAndNeverCorruptTheSummary) {
  LatencyHistogram h;
  h.record(-1e-3);  // a stamp from the future (clock step): counted, recorded as 0
  h.record(std::nan(""));
  h.record(INFINITY);
  h.record(200e-6);
  const auto s = h.summary();
  EXPECT_EQ(h.negative(), 1u);
  EXPECT_EQ(h.invalid(), 2u);
  EXPECT_EQ(s.count, 2u);
  EXPECT_DOUBLE_EQ(s.max_s, 200e-6);
  EXPECT_NEAR(s.p99_s, 200e-6, 1e-6);
  EXPECT_LE(s.p50_s, 1e-6);
  LatencyHistogram empty;
  EXPECT_EQ(empty.summary().count, 0u);
  EXPECT_EQ(empty.summary().p99_s, 0.0);
}
