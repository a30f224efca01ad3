// SpatialHash finds every pair closer than its cell, visits each point at most once per query,
// and refuses what it cannot hash.
#include "swarm_teleop/core/spatial_hash.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <limits>
#include <random>
#include <set>
#include <utility>
#include <vector>

namespace {

using swarm_teleop::core::SpatialHash;
using swarm_teleop::core::Vec3;

TEST(SpatialHash, EveryPairCloserThanTheCellIsVisited) {
  std::mt19937 rng(4);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  long close_pairs = 0;
  for (int trial = 0; trial < 50; ++trial) {
    const double extent = 1.0 + 20.0 * std::abs(u(rng)), cell = 0.2 + 2.0 * std::abs(u(rng));
    std::vector<Vec3> x;
    for (int i = 0; i < 150; ++i) x.emplace_back(extent * u(rng), extent * u(rng), extent * u(rng));
    SpatialHash h;
    ASSERT_TRUE(h.build(x, cell));
    std::set<std::pair<std::size_t, std::size_t>> visited;
    for (std::size_t i = 0; i < x.size(); ++i) {
      bool self = false;
      h.forEachNear(i, [&](std::size_t j) {
        self = self || j == i;
        EXPECT_TRUE(visited.insert({i, j}).second) << "point " << j << " visited twice from " << i;
      });
      EXPECT_TRUE(self);
    }
    for (std::size_t i = 0; i < x.size(); ++i) {
      for (std::size_t j = 0; j < x.size(); ++j) {
        if ((x[i] - x[j]).cwiseAbs().maxCoeff() < cell) {
          ++close_pairs;
          ASSERT_TRUE(visited.count({i, j})) << "trial " << trial << ": " << i << ", " << j;
        }
      }
    }
  }
  EXPECT_GT(close_pairs, 1000);
}

TEST(SpatialHash, RefusesWhatItCannotHash) {
  SpatialHash h;
  EXPECT_FALSE(h.build({Vec3(0, 0, 0), Vec3(std::numeric_limits<double>::quiet_NaN(), 0, 0)}, 1.0));
  EXPECT_FALSE(h.build({Vec3(0, 0, 0), Vec3(1e300, 0, 0)}, 1.0));
  EXPECT_FALSE(h.build({Vec3(0, 0, 0)}, 0.0));
  EXPECT_TRUE(h.build({}, 1.0));
}

}  // namespace
