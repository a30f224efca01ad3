// The ziggurat normal generator (ziggurat_normal.hpp): its tables have the equal layer areas
// the method needs, its output is N(0, 1) (moments, Kolmogorov-Smirnov, binned chi-square, the
// tail beyond r), it is reproducible from the seed, and it costs about one engine draw per
// variate. The speed against std::normal_distribution is printed, not asserted.
#include <gtest/gtest.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <random>
#include <vector>

#include "swarm_teleop/sim/ziggurat_normal.hpp"

using swarm_teleop::sim::ZigguratNormal;

namespace {

double f(double x) { return std::exp(-0.5 * x * x); }
double normalCdf(double x) { return 0.5 * std::erfc(-x / std::sqrt(2.0)); }

// Counts the engine's draws.
struct CountingEngine {
  using result_type = std::uint64_t;
  static constexpr result_type min() { return 0; }
  static constexpr result_type max() { return ~result_type{0}; }
  std::mt19937_64 e;
  std::uint64_t draws = 0;
  explicit CountingEngine(std::uint64_t seed) : e(seed) {}
  result_type operator()() {
    ++draws;
    return e();
  }
};

}  // namespace

TEST(ZigguratNormal, LayersHaveEqualArea) {
  const ZigguratNormal::Tables& t = ZigguratNormal::tables();
  const double r = ZigguratNormal::kR, v = ZigguratNormal::kV;
  // Base layer: the rectangle [0, r] x [0, f(r)] plus the tail beyond r.
  const double tail = std::sqrt(M_PI / 2.0) * std::erfc(r / std::sqrt(2.0));
  EXPECT_NEAR((r * f(r) + tail) / v, 1.0, 1e-9);
  EXPECT_NEAR(t.x[0] * f(r), v, 1e-15);
  for (int i = 1; i < 255; ++i) {
    ASSERT_GT(t.x[i], t.x[i + 1]) << i;
    EXPECT_NEAR(t.x[i] * (f(t.x[i + 1]) - f(t.x[i])) / v, 1.0, 1e-9) << "layer " << i;
  }
  // The top layer closes at f(0) = 1 only if r and v are the right pair: a check of the constants.
  EXPECT_NEAR(t.x[255] * (1.0 - f(t.x[255])) / v, 1.0, 1e-6);
  EXPECT_EQ(t.x[256], 0.0);
  for (int i = 0; i < 255; ++i) ASSERT_TRUE(t.ratio[i] > 0.0 && t.ratio[i] < 1.0) << i;
  EXPECT_EQ(t.ratio[255], 0.0);  // the top layer has no core: every draw there takes the wedge
}

TEST(ZigguratNormal, IsStandardNormal) {
  const int n = 4000000;
  std::mt19937_64 rng(20261222);
  ZigguratNormal g;
  std::vector<double> xs(n);
  double s1 = 0, s2 = 0, s3 = 0, s4 = 0;
  for (double& x : xs) {
    x = g(rng);
    ASSERT_TRUE(std::isfinite(x));
    s1 += x;
    s2 += x * x;
    s3 += x * x * x;
    s4 += x * x * x * x;
  }
  const double mean = s1 / n, var = s2 / n - mean * mean;
  // Standard errors: mean 1/sqrt(n), variance sqrt(2/n), skewness sqrt(6/n), kurtosis sqrt(24/n).
  EXPECT_LT(std::abs(mean), 5.0 / std::sqrt(n));
  EXPECT_LT(std::abs(var - 1.0), 5.0 * std::sqrt(2.0 / n));
  EXPECT_LT(std::abs(s3 / n), 5.0 * std::sqrt(6.0 / n));
  EXPECT_LT(std::abs(s4 / n - 3.0), 5.0 * std::sqrt(24.0 / n));

  // Kolmogorov-Smirnov against the normal CDF (critical value at the 0.1 % level: 1.95 / sqrt(n)).
  std::sort(xs.begin(), xs.end());
  double d = 0.0;
  for (int k = 0; k < n; ++k) {
    const double F = normalCdf(xs[k]);
    d = std::max({d, F - static_cast<double>(k) / n, static_cast<double>(k + 1) / n - F});
  }
  std::printf("KS distance %.2e (0.1 %% critical value %.2e)\n", d, 1.95 / std::sqrt(n));
  EXPECT_LT(d, 1.95 / std::sqrt(n));

  // Chi-square over 400 bins on [-5, 5] plus the two tails: a wrong wedge or layer would show
  // here even where KS is blind. 401 degrees of freedom: mean 401, sd 28.3; bound at +6 sd.
  const int bins = 400;
  const double lo = -5.0, hi = 5.0, w = (hi - lo) / bins;
  std::vector<double> count(bins + 2, 0.0);
  for (double x : xs) {
    if (x < lo) ++count[0];
    else if (x >= hi) ++count[bins + 1];
    else ++count[1 + std::min(bins - 1, static_cast<int>((x - lo) / w))];
  }
  double chi2 = 0.0;
  for (int b = 0; b < bins + 2; ++b) {
    const double a = (b == 0) ? -INFINITY : lo + (b - 1) * w;
    const double c = (b == bins + 1) ? INFINITY : lo + b * w;
    const double expected = n * (normalCdf(c) - normalCdf(a));
    chi2 += (count[b] - expected) * (count[b] - expected) / expected;
  }
  std::printf("chi-square %.1f over %d bins (bound %.1f)\n", chi2, bins + 2, 401 + 6 * 28.3);
  EXPECT_LT(chi2, 401 + 6 * 28.3);

  // The tail beyond r (drawn by the tail method): expected n P(|x| > r) = 1032 here.
  const double r = ZigguratNormal::kR;
  const double beyond = static_cast<double>(
      std::count_if(xs.begin(), xs.end(), [&](double x) { return std::abs(x) > r; }));
  const double expect_beyond = n * 2.0 * normalCdf(-r);
  EXPECT_LT(std::abs(beyond - expect_beyond), 5.0 * std::sqrt(expect_beyond));
  EXPECT_GT(xs.back(), r);
  EXPECT_LT(xs.front(), -r);
}

TEST(ZigguratNormal, ReproducibleFromTheSeed) {
  std::mt19937_64 a(7), b(7), c(8);
  ZigguratNormal ga, gb, gc;
  int same_as_other_seed = 0;
  for (int k = 0; k < 100000; ++k) {
    const double x = ga(a);
    ASSERT_EQ(x, gb(b));
    same_as_other_seed += (x == gc(c));
  }
  EXPECT_LT(same_as_other_seed, 10);
}

TEST(ZigguratNormal, AboutOneEngineDrawPerVariate) {
  CountingEngine e(3);
  ZigguratNormal g;
  const int n = 1000000;
  for (int k = 0; k < n; ++k) g(e);
  const double per = static_cast<double>(e.draws) / n;
  std::printf("engine draws per variate: %.4f (std::normal_distribution's polar method: 1.27)\n", per);
  EXPECT_LT(per, 1.03);
  EXPECT_GE(per, 1.0);
}

// Figures only (the standard's speed rules: benchmarks print, they do not fail on time).
TEST(ZigguratNormal, PrintsSpeedAgainstStdNormal) {
  const int n = 5000000;
  std::mt19937_64 rng(1);
  ZigguratNormal g;
  std::normal_distribution<double> polar(0.0, 1.0);
  double sink = 0.0;
  const auto t0 = std::chrono::steady_clock::now();
  for (int k = 0; k < n; ++k) sink += g(rng);
  const auto t1 = std::chrono::steady_clock::now();
  for (int k = 0; k < n; ++k) sink += polar(rng);
  const auto t2 = std::chrono::steady_clock::now();
  const double zig_ns = std::chrono::duration<double, std::nano>(t1 - t0).count() / n;
  const double std_ns = std::chrono::duration<double, std::nano>(t2 - t1).count() / n;
  std::printf("ns per variate: ziggurat %.1f, std::normal_distribution %.1f (%.2fx) [sink %.3f]\n",
              zig_ns, std_ns, std_ns / zig_ns, sink / n);
  EXPECT_TRUE(std::isfinite(sink));
}
