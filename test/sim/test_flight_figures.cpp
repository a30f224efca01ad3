// FlightFigures' minimum inter-UAV distance, swept along North from kSweepFromUavs UAVs on,
// equals the all-pairs minimum bit for bit.
#include "swarm_teleop/sim/flight_figures.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <limits>
#include <random>
#include <vector>

namespace {

using swarm_teleop::core::Formation;
using swarm_teleop::core::Vec3;
using swarm_teleop::sim::FlightFigures;

// The all-pairs minimum of one sample, as FlightFigures computed it before the hash.
double bruteForceMinSq(const std::vector<Vec3>& x) {
  double min_sq = std::numeric_limits<double>::infinity();
  for (std::size_t i = 0; i < x.size(); ++i) {
    for (std::size_t j = i + 1; j < x.size(); ++j) min_sq = std::min(min_sq, (x[i] - x[j]).squaredNorm());
  }
  return min_sq;
}

TEST(FlightFigures, MinInterdistanceIsExactWithTheSweep) {
  // 200 UAVs on a jittered grid taking a random walk in which pairs close in now and then;
  // the figure must equal the all-pairs minimum exactly after every sample.
  std::mt19937 rng(9);
  std::normal_distribution<double> step(0.0, 0.05);
  const int n = 200;
  Formation f;
  f.num_agents = n;
  std::vector<Vec3> x;
  for (int i = 0; i < n; ++i) x.emplace_back(1.5 * (i % 20), 1.5 * (i / 20), -2.0 + 0.1 * step(rng));
  FlightFigures figures(f, {}, 3.0, std::numeric_limits<double>::quiet_NaN());
  double min_sq = std::numeric_limits<double>::infinity();
  for (int k = 0; k < 300; ++k) {
    for (auto& xi : x) xi += Vec3(step(rng), step(rng), step(rng));
    if (k == 150) x[7] = Vec3(std::numeric_limits<double>::quiet_NaN(), 0, 0);  // a broken sample
    min_sq = std::min(min_sq, bruteForceMinSq(x));
    figures.observe(x);
    if (k == 150) x[7] = x[8] + Vec3(0.3, 0, 0);
    ASSERT_EQ(figures.minInterdistance_m(), std::sqrt(min_sq)) << "sample " << k;
  }
  std::printf("[ figures  ] 200 UAVs, 300 samples: minimum distance %.4f m\n",
              figures.minInterdistance_m());
  EXPECT_LT(figures.minInterdistance_m(), 0.5);  // the walk did bring pairs close
}

}  // namespace
