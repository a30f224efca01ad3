// The team exchange as a node holds it (stack::PeerTable): starts before the first message, the
// newest message kept, late and repeated ones dropped, a restarted sender accepted, a silent peer
// held where last heard and counted stale, bad entries counted, the peers within reach found.
#include "swarm_teleop/stack/peer_table.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>

namespace st = swarm_teleop;
using st::core::Rejection;
using st::core::Vec3;

namespace {

std::vector<Vec3> line(int n, double spacing) {
  std::vector<Vec3> v;
  for (int i = 0; i < n; ++i) v.emplace_back(spacing * i, 0.0, -2.0);
  return v;
}

}  // namespace

TEST(PeerTable, StartsThenNewestAndDropsLateOnes) {
  st::stack::PeerTable t(st::stack::PeerTableParams{}, 0, line(4, 2.0));
  EXPECT_EQ(t.unheard(), 3);
  EXPECT_EQ(t.position(2), Vec3(4.0, 0.0, -2.0)) << "where it starts, before any message";
  EXPECT_EQ(t.observe(0.0, 2, 5, Vec3(4.1, 0, -2)), Rejection::kNone);
  EXPECT_EQ(t.observe(0.01, 2, 5, Vec3(9, 9, 9)), Rejection::kStale) << "a repeat";
  EXPECT_EQ(t.observe(0.02, 2, 3, Vec3(9, 9, 9)), Rejection::kStale) << "a late one";
  EXPECT_EQ(t.position(2), Vec3(4.1, 0.0, -2.0));
  EXPECT_EQ(t.observe(0.03, 2, 6, Vec3(4.2, 0, -2)), Rejection::kNone);
  EXPECT_EQ(t.observe(0.04, 2, 1, Vec3(4.3, 0, -2)), Rejection::kStale) << "within the reorder window";
  // A restarted sender: its sequence starts again far below.
  EXPECT_EQ(t.observe(0.05, 3, 5000, Vec3(6, 0, -2)), Rejection::kNone);
  EXPECT_EQ(t.observe(0.06, 3, 1, Vec3(6.1, 0, -2)), Rejection::kNone);
  EXPECT_EQ(t.position(3), Vec3(6.1, 0.0, -2.0));
  EXPECT_EQ(t.unheard(), 1);
}

TEST(PeerTable, BadEntriesAreCountedAndNeverStored) {
  st::stack::PeerTable t(st::stack::PeerTableParams{}, 1, line(3, 2.0));
  const double nan = std::numeric_limits<double>::quiet_NaN();
  EXPECT_EQ(t.observe(0.0, 1, 1, Vec3(0, 0, 0)), Rejection::kMalformed) << "its own index";
  EXPECT_EQ(t.observe(0.0, 7, 1, Vec3(0, 0, 0)), Rejection::kMalformed);
  EXPECT_EQ(t.observe(0.0, -1, 1, Vec3(0, 0, 0)), Rejection::kMalformed);
  EXPECT_EQ(t.observe(0.0, 0, 1, Vec3(nan, 0, 0)), Rejection::kNonFinite);
  EXPECT_EQ(t.observe(0.0, 0, 1, Vec3(2e6, 0, 0)), Rejection::kOutOfRange);
  EXPECT_EQ(t.health().rejected(), 5u);
  EXPECT_EQ(t.position(0), Vec3(0.0, 0.0, -2.0));
  EXPECT_THROW(st::stack::PeerTable(st::stack::PeerTableParams{}, 3, line(3, 2.0)), st::core::ParamError);
  st::stack::PeerTableParams bad;
  bad.stale_s = 0.0;
  EXPECT_THROW(st::stack::PeerTable(bad, 0, line(3, 2.0)), st::core::ParamError);
}

TEST(PeerTable, NearFindsThePeersWithinReachAndHoldsSilentOnes) {
  st::stack::PeerTableParams p;
  st::stack::PeerTable t(p, 0, line(5, 1.0));
  for (int i = 1; i < 5; ++i) t.observe(0.0, i, 1, Vec3(1.0 * i, 0, -2));
  const auto& near = t.near(0.1, Vec3(0, 0, -2), 2.5);  // agents 1 and 2 (1 m, 2 m), not 3 (3 m)
  ASSERT_EQ(near.size(), 2u);
  EXPECT_EQ(near[0].id, 1);
  EXPECT_EQ(near[1].id, 2);
  EXPECT_EQ(t.staleSteps(), 0u);
  // Agent 1 falls silent: past stale_s it is still there (its UAV holds its last VP), counted.
  for (int k = 1; k <= 60; ++k) {
    const double now = k / 150.0;
    for (int i = 2; i < 5; ++i) t.observe(now, i, 1 + static_cast<std::uint64_t>(k), Vec3(1.0 * i, 0, -2));
    const auto& n2 = t.near(now, Vec3(0, 0, -2), 2.5);
    ASSERT_EQ(n2.size(), 2u);
    ASSERT_EQ(n2[0].p_ned_m, Vec3(1.0, 0, -2));
  }
  EXPECT_FALSE(t.fresh(60 / 150.0, 1));
  EXPECT_TRUE(t.fresh(60 / 150.0, 2));
  EXPECT_GT(t.staleSteps(), 0u);
  EXPECT_LT(t.staleSteps(), 60u) << "stale only after stale_s";
}
