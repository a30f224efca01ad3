// LoopStats: achieved rate, latency percentiles and overruns on synthetic wake sequences.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <random>
#include <vector>

#include "swarm_teleop/core/common.hpp"
#include "swarm_teleop/core/loop_stats.hpp"

using namespace swarm_teleop::core;

TEST(LoopStats, PerfectLoopHasNominalRateAndZeroLatency) {
  LoopStats s(2500.0);
  for (int k = 0; k < 10000; ++k) {
    const double t = 1.0 + k / 2500.0;
    s.recordWake(t, t);
    s.recordEnd(t + 1e-5);
  }
  const auto snap = s.snapshot();
  EXPECT_NEAR(snap.achieved_rate_hz, 2500.0, 1e-6);
  EXPECT_EQ(snap.latency_max_s, 0.0);
  EXPECT_EQ(snap.overruns, 0u);
  EXPECT_EQ(snap.iterations, 10000u);
}

TEST(LoopStats, PercentilesMatchKnownLatencyDistribution) {
  std::mt19937 rng(42);
  std::uniform_real_distribution<double> u(0.0, 1e-3);
  LoopStats s(500.0, 100000);
  std::vector<double> lat;
  for (int k = 0; k < 20000; ++k) {
    const double d = k / 500.0;
    const double l = u(rng);
    lat.push_back(l);
    s.recordWake(d, d + l);
  }
  std::sort(lat.begin(), lat.end());
  const auto snap = s.snapshot();
  EXPECT_NEAR(snap.latency_p50_s, lat[9999], 1e-12);
  EXPECT_NEAR(snap.latency_p99_s, lat[19799], 1e-12);
  EXPECT_NEAR(snap.latency_max_s, lat.back(), 1e-12);
  // Uniform(0, 1 ms): median ~0.5 ms, p99 ~0.99 ms.
  EXPECT_NEAR(snap.latency_p50_s, 0.5e-3, 0.02e-3);
  EXPECT_NEAR(snap.latency_p99_s, 0.99e-3, 0.02e-3);
}

TEST(LoopStats, OverrunsAndSlowRateAreDetected) {
  LoopStats s(100.0);
  double t = 0.0;
  for (int k = 0; k < 1000; ++k) {
    const double deadline = k * 0.01;
    t = std::max(t, deadline);
    s.recordWake(deadline, t);
    // Every 10th iteration takes 25 ms: it overruns the next deadline.
    t += (k % 10 == 0) ? 0.025 : 0.001;
    s.recordEnd(t);
  }
  const auto snap = s.snapshot();
  EXPECT_GE(snap.overruns, 100u);
  EXPECT_LE(snap.overruns, 300u);
  EXPECT_GT(snap.latency_max_s, 0.01);
  EXPECT_NEAR(snap.exec_max_s, 0.025, 1e-9);
}

TEST(LoopStats, BadParametersAndTimesAreRejected) {
  EXPECT_THROW(LoopStats(0.0), ParamError);
  EXPECT_THROW(LoopStats(-5.0), ParamError);
  EXPECT_THROW(LoopStats(100.0, 3), ParamError);
  LoopStats s(100.0);
  s.recordWake(std::nan(""), 1.0);
  s.recordWake(0.0, std::numeric_limits<double>::infinity());
  EXPECT_EQ(s.snapshot().iterations, 0u);
}

TEST(LoopStats, CheapRateMatchesSnapshotBeforeAndAfterTheRingWraps) {
  LoopStats s(400.0, 64);
  EXPECT_EQ(s.achievedRate_hz(), 0.0);
  s.recordWake(0.0, 0.0);
  EXPECT_EQ(s.achievedRate_hz(), 0.0);  // one wake: no span yet
  for (int k = 1; k < 200; ++k) {
    // 400 Hz for the first 100 wakes, 200 Hz after: the rate follows the newest window.
    const double t = k < 100 ? k / 400.0 : 99 / 400.0 + (k - 99) / 200.0;
    s.recordWake(t, t);
    EXPECT_DOUBLE_EQ(s.achievedRate_hz(), s.snapshot().achieved_rate_hz) << "k = " << k;
  }
  EXPECT_NEAR(s.achievedRate_hz(), 200.0, 1e-6);
}
