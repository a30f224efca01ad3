// The hand arbiter (hand_arbiter.hpp) on simulation time [s], targets in the device frame [m]:
// script -> live -> hold (centre) -> live -> script, each transition counted once and each
// step in its mode; the timeout on both sides; the workspace limit min(half edge, 0.2 m); and
// every rejected target (out of the workspace, non-finite, old seq, malformed payload) counted
// and never applied.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdint>
#include <limits>
#include <vector>

#include "swarm_teleop/links/lcm_conversions.hpp"
#include "swarm_teleop/sim/human_hand.hpp"
#include "swarm_teleop/sim/lcm/hand_arbiter.hpp"
#include "lcm/lcm_payload.hpp"

namespace {

namespace ll = swarm_teleop::links;
namespace sim = swarm_teleop::sim;
using swarm_teleop::core::Rejection;
using swarm_teleop::core::Vec3;
using swarm_teleop::test::LcmPayload;
using sim::HandMode;

LcmPayload target(std::int64_t seq, const Vec3& target_m, bool active = true) {
  ll::HandTarget t;
  t.stamp_s = 1.0;
  t.target_m = target_m;
  t.active = active;
  t.seq = static_cast<std::uint64_t>(seq);
  return LcmPayload::of(ll::toLcm(t));
}

/// The hand's target once settled (the script's is the origin).
Vec3 handTarget(const sim::HumanHand& hand) { return hand.target_m(0.0); }

}  // namespace

TEST(HandArbiter, ScriptLiveHoldLiveScript) {
  sim::HandArbiter arb(0.5, 0.06);
  sim::HumanHand hand{sim::HumanHandParams{}};
  EXPECT_EQ(arb.update(0.0, hand), HandMode::kScript);  // nothing received: the script
  EXPECT_FALSE(hand.targetOverridden());

  const Vec3 live(0.03, -0.01, 0.02);
  EXPECT_EQ(arb.receive(target(1, live).get(), 0.1), Rejection::kNone);
  EXPECT_EQ(arb.update(0.1, hand), HandMode::kLive);
  EXPECT_EQ(handTarget(hand), live);
  EXPECT_EQ(arb.update(0.6, hand), HandMode::kLive);  // age 0.5 s = the timeout: still live
  EXPECT_EQ(arb.update(0.6 + 1e-9, hand), HandMode::kHold);  // just past it: the centre
  EXPECT_EQ(handTarget(hand), Vec3::Zero());
  EXPECT_TRUE(hand.targetOverridden());
  EXPECT_EQ(arb.update(0.7, hand), HandMode::kHold);

  EXPECT_EQ(arb.receive(target(2, -live).get(), 0.8), Rejection::kNone);
  EXPECT_EQ(arb.update(0.8, hand), HandMode::kLive);
  EXPECT_EQ(handTarget(hand), -live);
  EXPECT_EQ(arb.receive(target(3, live, false).get(), 0.9), Rejection::kNone);  // active = 0
  EXPECT_EQ(arb.update(0.9, hand), HandMode::kScript);
  EXPECT_FALSE(hand.targetOverridden());
  EXPECT_EQ(arb.mode(), HandMode::kScript);

  const sim::HandArbiterCounts& c = arb.counts();
  EXPECT_EQ(c.overrides, 2u);
  EXPECT_EQ(c.timeouts, 1u);
  EXPECT_EQ(c.releases, 1u);
  EXPECT_EQ(c.live_steps, 3u);
  EXPECT_EQ(c.hold_steps, 2u);
  EXPECT_EQ(c.rejected, 0u);
  EXPECT_EQ(arb.inbox().health().accepted, 3u);
}

TEST(HandArbiter, HoldIsLeftForTheScriptByActiveZero) {
  sim::HandArbiter arb(0.2, 0.06);
  sim::HumanHand hand{sim::HumanHandParams{}};
  arb.receive(target(1, Vec3(0.01, 0, 0)).get(), 0.0);
  EXPECT_EQ(arb.update(0.0, hand), HandMode::kLive);
  EXPECT_EQ(arb.update(0.3, hand), HandMode::kHold);
  arb.receive(target(2, Vec3(0.01, 0, 0), false).get(), 1.0);
  EXPECT_EQ(arb.update(5.0, hand), HandMode::kScript);  // inactive: the script, however old
  EXPECT_EQ(arb.counts().releases, 1u);
  EXPECT_EQ(arb.counts().timeouts, 1u);
}

TEST(HandArbiter, RejectedTargetsAreCountedAndNeverApplied) {
  sim::HandArbiter arb(0.5, 0.06);
  EXPECT_EQ(arb.limits().max_abs_m, 0.06);
  EXPECT_EQ(sim::HandArbiter(0.5, 0.5).limits().max_abs_m, 0.2);  // the hand model's own range
  sim::HumanHand hand{sim::HumanHandParams{}};
  const Vec3 good(0.02, 0.0, 0.0);
  ASSERT_EQ(arb.receive(target(5, good).get(), 0.0), Rejection::kNone);
  EXPECT_EQ(arb.receive(target(6, Vec3(0.0601, 0, 0)).get(), 0.1), Rejection::kOutOfRange);
  EXPECT_EQ(arb.receive(target(7, Vec3(std::numeric_limits<double>::quiet_NaN(), 0, 0)).get(), 0.1),
            Rejection::kNonFinite);
  EXPECT_EQ(arb.receive(target(5, -good).get(), 0.1), Rejection::kStale);  // not after seq 5
  EXPECT_EQ(arb.receive(LcmPayload({1, 2, 3}).get(), 0.1), Rejection::kMalformed);
  EXPECT_EQ(arb.update(0.2, hand), HandMode::kLive);
  EXPECT_EQ(handTarget(hand), good);  // none of them applied
  EXPECT_EQ(arb.counts().rejected, 4u);
  EXPECT_EQ(arb.counts().last_rejection, Rejection::kMalformed);
  EXPECT_EQ(arb.inbox().health().malformed, 1u);
  EXPECT_EQ(arb.inbox().health().accepted, 1u);
  EXPECT_STREQ(sim::toString(HandMode::kHold), "hold");
}
