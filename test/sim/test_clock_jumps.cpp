// The clock_jump faults on the simulator's side (clock_jumps.hpp): a UAV's clock is behind
// simulated time by the sum of its jumps from each one's onset on [ns], on both sides of the
// onset; other UAVs and other kinds of fault leave the clocks alone; sensor stamps on the UAV's
// clock [s].
#include <gtest/gtest.h>

#include <cstdint>
#include <limits>
#include <vector>

#include "swarm_teleop/sim/clock_jumps.hpp"

using swarm_teleop::core::UavId;

namespace {

namespace sim = swarm_teleop::sim;

/// A fault from at_s to the end of the run.
sim::FaultSpec fault(sim::FaultKind kind, int uav, double at_s, double magnitude) {
  return sim::FaultSpec{kind, UavId(uav), at_s, std::numeric_limits<double>::infinity(), magnitude};
}

constexpr std::int64_t kSecond_ns = 1000000000;

}  // namespace

TEST(ClockJumps, NoneWithoutAClockJumpFault) {
  const sim::ClockJumps none({});
  EXPECT_FALSE(none.any());
  EXPECT_EQ(none.lag_ns(UavId(1), 5 * kSecond_ns), 0);
  const sim::ClockJumps other({fault(sim::FaultKind::kMocapFreeze, 1, 0.0, 0.0)});
  EXPECT_FALSE(other.any());
  EXPECT_EQ(other.lag_ns(UavId(1), 5 * kSecond_ns), 0);
}

TEST(ClockJumps, LagIsTheSumOfTheJumpsSinceTheirOnsets) {
  const sim::ClockJumps c({fault(sim::FaultKind::kClockJump, 2, 1.0, 0.25), fault(sim::FaultKind::kClockJump, 2, 2.0, 0.5),
                           fault(sim::FaultKind::kMocapDropout, 1, 0.0, 0.0)});
  EXPECT_TRUE(c.any());
  EXPECT_EQ(c.lag_ns(UavId(2), -1), 0);  // before the first event
  EXPECT_EQ(c.lag_ns(UavId(2), kSecond_ns - 1), 0);
  EXPECT_EQ(c.lag_ns(UavId(2), kSecond_ns), 250000000);
  EXPECT_EQ(c.lag_ns(UavId(2), 2 * kSecond_ns - 1), 250000000);
  EXPECT_EQ(c.lag_ns(UavId(2), 2 * kSecond_ns), 750000000);
  EXPECT_EQ(c.lag_ns(UavId(1), 3 * kSecond_ns), 0);  // UAV 1's clock is not UAV 2's
  EXPECT_DOUBLE_EQ(c.onUavClock_s(UavId(2), 1.5, 1500000000), 1.25);
  EXPECT_DOUBLE_EQ(c.onUavClock_s(UavId(1), 1.5, 1500000000), 1.5);
}
