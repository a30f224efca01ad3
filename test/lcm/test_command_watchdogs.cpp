// The command watchdogs (command_watchdogs.hpp) on simulation time [s]: no command yet, fresh up
// to and including the timeout, stale just past it (one trip per fresh -> stale, every stale
// step counted), fresh again on a new command, and the streams independent of each other.
#include <gtest/gtest.h>

#include "swarm_teleop/links/lcm_conversions.hpp"
#include "swarm_teleop/sim/lcm/command_watchdogs.hpp"

namespace {

namespace ll = swarm_teleop::links;
using swarm_teleop::core::Rejection;
using swarm_teleop::sim::CommandWatchdogs;
using swarm_teleop::sim::WatchdogVerdict;

void accept(ll::Inbox<ll::RotorCommand>* inbox, std::uint64_t seq, double now_s) {
  ASSERT_EQ(inbox->offer(Rejection::kNone, seq, ll::RotorCommand{}, now_s), Rejection::kNone);
}

}  // namespace

TEST(CommandWatchdogs, TripsJustPastTheTimeoutNotAtIt) {
  CommandWatchdogs w(1, 0.1);
  ll::Inbox<ll::RotorCommand> inbox;
  EXPECT_EQ(w.check(0, inbox, 0.0), WatchdogVerdict::kNoCommand);
  EXPECT_EQ(w.counts().no_command_steps, 1u);
  accept(&inbox, 1, 0.25);
  EXPECT_EQ(w.check(0, inbox, 0.25), WatchdogVerdict::kFresh);
  EXPECT_EQ(w.check(0, inbox, 0.35), WatchdogVerdict::kFresh);  // age = timeout: still fresh
  EXPECT_FALSE(w.timedOut(0));
  EXPECT_EQ(w.counts().trips, 0u);
  EXPECT_EQ(w.check(0, inbox, 0.35 + 1e-9), WatchdogVerdict::kStale);  // just past it
  EXPECT_TRUE(w.timedOut(0));
  EXPECT_EQ(w.counts().trips, 1u);
  EXPECT_EQ(w.check(0, inbox, 0.5), WatchdogVerdict::kStale);
  EXPECT_EQ(w.counts().trips, 1u);  // one trip, two stale steps
  EXPECT_EQ(w.counts().stale_steps, 2u);
  EXPECT_EQ(w.counts().no_command_steps, 1u);
}

TEST(CommandWatchdogs, ANewCommandEndsTheTripAndTheNextOneCounts) {
  CommandWatchdogs w(1, 0.05);
  ll::Inbox<ll::RotorCommand> inbox;
  accept(&inbox, 1, 0.0);
  EXPECT_EQ(w.check(0, inbox, 0.06), WatchdogVerdict::kStale);
  accept(&inbox, 2, 0.07);
  EXPECT_EQ(w.check(0, inbox, 0.07), WatchdogVerdict::kFresh);
  EXPECT_FALSE(w.timedOut(0));
  EXPECT_EQ(w.check(0, inbox, 0.13), WatchdogVerdict::kStale);
  EXPECT_EQ(w.counts().trips, 2u);
  EXPECT_EQ(w.counts().stale_steps, 2u);
  EXPECT_EQ(w.timeout_s(), 0.05);
}

TEST(CommandWatchdogs, StreamsAreIndependentAndCountsSummed) {
  CommandWatchdogs w(3, 0.1);
  EXPECT_EQ(w.check(0, true, true), WatchdogVerdict::kFresh);
  EXPECT_EQ(w.check(1, true, false), WatchdogVerdict::kStale);
  EXPECT_EQ(w.check(2, false, false), WatchdogVerdict::kNoCommand);
  EXPECT_FALSE(w.timedOut(0));
  EXPECT_TRUE(w.timedOut(1));
  EXPECT_FALSE(w.timedOut(2));
  EXPECT_EQ(w.check(2, true, false), WatchdogVerdict::kStale);
  EXPECT_EQ(w.check(1, true, false), WatchdogVerdict::kStale);
  EXPECT_EQ(w.counts().trips, 2u);        // streams 1 and 2, once each
  EXPECT_EQ(w.counts().stale_steps, 3u);
  EXPECT_EQ(w.counts().no_command_steps, 1u);
}
