// The bridge's lockstep side (lockstep_publisher.hpp) on memq:// (one shared instance): the
// clock -1 before the first event, then each begun event's time [ns] with seq 1, 2, ...; ready()
// on both sides of a participant's next deadline; a join while running sends the clock again
// at once; bad acks counted; and a UAV group under a clock_jump has its ack's times mapped back
// to simulated time.
#include <gtest/gtest.h>

#include <lcm/lcm-cpp.hpp>

#include <cstdint>
#include <string>
#include <utility>
#include <vector>

#include "swarm_teleop/links/lcm_conversions.hpp"
#include "swarm_teleop/links/lcm_link.hpp"
#include "swarm_teleop/sim/clock_jumps.hpp"
#include "swarm_teleop/sim/lcm/lockstep_publisher.hpp"
#include "swarm_teleop/sim/lcm/multi_rate_scheduler.hpp"
#include "lcm/lcm_payload.hpp"

namespace {

namespace ll = swarm_teleop::links;
namespace msg = swarm_teleop_lcm;
namespace sim = swarm_teleop::sim;
using swarm_teleop::test::LcmPayload;

struct ClockSink {
  std::vector<msg::sim_clock_t> m;
  void onClock(const lcm::ReceiveBuffer*, const std::string&, const msg::sim_clock_t* c) { m.push_back(*c); }
};

LcmPayload ack(const std::string& name, ll::LockstepKind kind, std::uint64_t seq, std::int64_t clock_ns,
               std::int64_t next_due_ns) {
  ll::LockstepReport r;
  r.name = name;
  r.instance = 7;
  r.kind = kind;
  r.seq = seq;
  r.clock_ns = clock_ns;
  r.next_due_ns = next_due_ns;
  return LcmPayload::of(ll::toLcm(r));
}

/// A one-UAV bridge's schedule at the defaults (5 kHz base tick) and a publisher on memq://.
struct Rig {
  lcm::LCM lcm{"memq://"};
  ll::LcmLinks links{lcm};
  sim::MultiRateScheduler sched{1000, 2500, 1000, 1e-3, 4e-4, 500.0};
  sim::ClockJumps clocks;
  sim::LockstepPublisher pub;
  ClockSink sink;
  explicit Rig(std::vector<sim::FaultSpec> faults = {})
      : clocks(std::move(faults)), pub(links, 1, sched, clocks, sim::LockstepParams{}) {
    lcm.subscribe(ll::channelName(ll::Link::kLockstepClock), &ClockSink::onClock, &sink);
  }
  void drain() {
    while (lcm.handleTimeout(0) > 0) {
    }
  }
  void next() {
    sched.begin();
    pub.beginEvent();
  }
};

}  // namespace

TEST(LockstepPublisher, ClockBeforeAndAtEachEventWithIncreasingSeq) {
  Rig rig;
  rig.pub.republish();  // before the first event: -1, "the simulator is here"
  rig.next();           // t = 0
  rig.sched.finish();
  rig.next();           // t = 400 us (device only)
  rig.drain();
  ASSERT_EQ(rig.sink.m.size(), 3u);  // one shared instance: one message per event
  EXPECT_EQ(rig.sink.m[0].sim_time_ns, -1);
  EXPECT_EQ(rig.sink.m[1].sim_time_ns, 0);
  EXPECT_EQ(rig.sink.m[2].sim_time_ns, 400000);
  for (std::size_t k = 0; k < 3; ++k) EXPECT_EQ(rig.sink.m[k].seq, static_cast<std::int64_t>(k + 1));
  EXPECT_EQ(rig.pub.counts().clock_out, 3u);
  EXPECT_EQ(rig.pub.counts().publish_errors, 0u);
}

TEST(LockstepPublisher, ReadyOnlyPastTheParticipantsDeadline) {
  Rig rig;
  const int g = sim::LockstepCoordinator::kSharedGroup;
  rig.pub.receiveAck(ack("/uav1/attitude_node:attitude", ll::LockstepKind::kHello, 1, -1, -1).get(), g);
  EXPECT_EQ(rig.pub.takeLog(), std::vector<std::string>{"/uav1/attitude_node:attitude: joined"});
  EXPECT_TRUE(rig.pub.takeLog().empty());
  rig.next();  // t = 0
  EXPECT_FALSE(rig.pub.ready());  // registered, no ack yet: due now
  rig.pub.receiveAck(ack("/uav1/attitude_node:attitude", ll::LockstepKind::kAck, 2, 0, 2000000).get(), g);
  EXPECT_TRUE(rig.pub.ready());
  while (rig.sched.eventTime_ns() < 2000000) {
    rig.sched.finish();
    rig.next();
    EXPECT_EQ(rig.pub.ready(), rig.sched.eventTime_ns() < 2000000) << rig.sched.eventTime_ns();
  }
  EXPECT_EQ(rig.pub.counts().reports, 2u);
  EXPECT_EQ(rig.pub.coordinator().active(), 1);
}

TEST(LockstepPublisher, AJoinWhileRunningGetsTheClockAtOnce) {
  Rig rig;
  rig.next();
  rig.drain();
  const std::size_t before = rig.sink.m.size();
  rig.pub.receiveAck(ack("/late:loop", ll::LockstepKind::kHello, 1, -1, -1).get(), sim::LockstepCoordinator::kSharedGroup);
  rig.drain();
  ASSERT_EQ(rig.sink.m.size(), before + 1);
  EXPECT_EQ(rig.sink.m.back().sim_time_ns, 0);
}

TEST(LockstepPublisher, BadAcksAreCountedAndIgnored) {
  Rig rig;
  rig.pub.receiveAck(LcmPayload({9, 9, 9}).get(), 0);                          // not an encoding
  rig.pub.receiveAck(ack("", ll::LockstepKind::kHello, 1, -1, -1).get(), 0);   // no name
  EXPECT_EQ(rig.pub.counts().rejected, 2u);
  EXPECT_EQ(rig.pub.counts().reports, 0u);
  EXPECT_EQ(rig.pub.coordinator().active(), 0);
}

TEST(LockstepPublisher, AUavGroupsAckUnderAClockJumpIsMappedToSimulatedTime) {
  sim::FaultSpec jump;
  jump.kind = sim::FaultKind::kClockJump;
  jump.uav = swarm_teleop::core::UavId(1);
  jump.at_s = 0.0;
  jump.magnitude = 0.25;  // UAV 1's clock 250 ms behind from the start
  Rig rig({jump});
  rig.pub.receiveAck(ack("/uav1/attitude_node:attitude", ll::LockstepKind::kHello, 1, -1, -1).get(), 1);
  while (rig.sched.nextEventTime_s() < 1.0 - 1e-12) {  // every event before t = 1 s
    rig.next();
    rig.sched.finish();
  }
  rig.next();  // t = 1 s
  ASSERT_EQ(rig.sched.eventTime_ns(), 1000000000);
  // On its clock: t = 0.75 s, next deadline 0.752 s -> 1.0 s and 1.002 s of simulated time.
  rig.pub.receiveAck(ack("/uav1/attitude_node:attitude", ll::LockstepKind::kAck, 2, 750000000, 752000000).get(), 1);
  ASSERT_EQ(rig.pub.coordinator().participants().size(), 1u);
  EXPECT_EQ(rig.pub.coordinator().participants()[0].clock_ns, 1000000000);
  EXPECT_EQ(rig.pub.coordinator().participants()[0].next_due_ns, 1002000000);
  EXPECT_TRUE(rig.pub.ready());
}
