// Lockstep simulated time, the simulator's side: LOCKSTEP_ACK validation, the coordinator's
// bookkeeping (registration, readiness per link group, restarts, leaving, dropping an overdue
// participant after its grace period and not before), and SimBridge in lockstep on memq:// with
// the real Plant: the world does not step before every participant has acked, and the rotor
// command computed from a tick's IMU sample is the one applied in that tick.
#include <gtest/gtest.h>

#include <lcm/lcm-cpp.hpp>

#include <cstdio>
#include <string>
#include <vector>

#include "swarm_teleop/links/lcm_conversions.hpp"
#include "swarm_teleop/links/lcm_link.hpp"
#include "swarm_teleop/sim/lcm/lockstep_coordinator.hpp"
#include "swarm_teleop/sim/lcm/sim_bridge.hpp"
#include "swarm_teleop/sim/plant.hpp"
#include "lcm/bridge_test_support.hpp"

using swarm_teleop::core::UavId;

namespace st = swarm_teleop;
namespace ll = swarm_teleop::links;
namespace msg = swarm_teleop_lcm;
using st::core::Rejection;
using st::core::Vec3;
using st::core::Vec4;

namespace {

ll::LockstepReport report(const std::string& name, ll::LockstepKind kind, std::uint64_t seq, std::int64_t clock_ns = -1,
                          std::int64_t next_due_ns = -1, std::int64_t instance = 7) {
  ll::LockstepReport r;
  r.name = name;
  r.instance = instance;
  r.kind = kind;
  r.seq = seq;
  r.clock_ns = clock_ns;
  r.next_due_ns = next_due_ns;
  return r;
}

msg::lockstep_ack_t wire(const ll::LockstepReport& r) { return ll::toLcm(r); }

}  // namespace

// ---------------------------------------------------------------- wire validation

TEST(LockstepAck, RoundTripAndEveryBadFieldIsRejected) {
  ll::LockstepReport out;
  const ll::LockstepReport good = report("/uav1/attitude_node:attitude", ll::LockstepKind::kAck, 3, 2000000, 4000000);
  ASSERT_EQ(ll::fromLcm(wire(good), &out), Rejection::kNone);
  EXPECT_EQ(out.name, good.name);
  EXPECT_EQ(out.kind, ll::LockstepKind::kAck);
  EXPECT_EQ(out.clock_ns, 2000000);
  EXPECT_EQ(out.next_due_ns, 4000000);
  EXPECT_EQ(out.seq, 3u);

  int cases = 0;
  auto bad = [&](msg::lockstep_ack_t m, Rejection want, const char* what) {
    ll::LockstepReport o;
    o.name = "untouched";
    EXPECT_EQ(ll::fromLcm(m, &o), want) << what;
    EXPECT_EQ(o.name, "untouched") << what << ": a rejected report must not be written";
    ++cases;
  };
  msg::lockstep_ack_t m = wire(good);
  m.name = "";
  bad(m, Rejection::kMalformed, "empty name");
  m = wire(good);
  m.name = std::string(129, 'a');
  bad(m, Rejection::kMalformed, "name too long");
  m = wire(good);
  m.name = "bad\nname";
  bad(m, Rejection::kMalformed, "control character");
  m = wire(good);
  m.kind = 0;
  bad(m, Rejection::kMalformed, "kind 0");
  m.kind = 4;
  bad(m, Rejection::kMalformed, "kind 4");
  m = wire(good);
  m.seq = 0;
  bad(m, Rejection::kMalformed, "seq 0");
  m = wire(good);
  m.clock_ns = -2;
  bad(m, Rejection::kMalformed, "clock < -1");
  m = wire(good);
  m.next_due_ns = -5;
  bad(m, Rejection::kOutOfRange, "next_due < -1");
  m = wire(good);
  m.next_due_ns = m.clock_ns;
  bad(m, Rejection::kMalformed, "an ack that vouches for nothing (next_due == clock)");
  std::printf("lockstep_ack_t: round trip ok, %d bad reports rejected\n", cases);
}

TEST(LockstepAck, ChannelsAreTheSameOnEveryLinkGroup) {
  EXPECT_EQ(ll::channelName(ll::Link::kLockstepClock), "LOCKSTEP_CLOCK");
  EXPECT_EQ(ll::channelName(ll::Link::kLockstepAck), "LOCKSTEP_ACK");
  EXPECT_FALSE(ll::isPerUav(ll::Link::kLockstepAck));
}

// ---------------------------------------------------------------- coordinator

TEST(LockstepCoordinator, RegistrationReadinessPerGroupAndMonotoneAcks) {
  st::sim::LockstepParams p;
  p.expected = 3;
  st::sim::LockstepCoordinator c(p);
  EXPECT_FALSE(c.joined());
  EXPECT_EQ(c.onReport(report("master", ll::LockstepKind::kHello, 1), 0, 0.0), st::sim::LockstepChange::kJoined);
  EXPECT_EQ(c.onReport(report("uav1/att", ll::LockstepKind::kHello, 1), 1, 0.0), st::sim::LockstepChange::kJoined);
  EXPECT_EQ(c.onReport(report("uav1/att", ll::LockstepKind::kHello, 2), 1, 0.1), st::sim::LockstepChange::kNone);  // repeat
  EXPECT_FALSE(c.joined());
  EXPECT_EQ(c.onReport(report("uav2/pos", ll::LockstepKind::kHello, 1), 2, 0.2), st::sim::LockstepChange::kJoined);
  EXPECT_TRUE(c.joined());
  EXPECT_EQ(c.active(), 3);

  // t = 0: nobody has acked, everybody is due.
  EXPECT_FALSE(c.ready(0, true, true));
  EXPECT_EQ(c.blockers(0, true, true).size(), 3u);
  c.onReport(report("master", ll::LockstepKind::kAck, 2, 0, 400000), 0, 0.3);
  c.onReport(report("uav1/att", ll::LockstepKind::kAck, 3, 0, 2000000), 1, 0.3);
  EXPECT_FALSE(c.ready(0, true, true));
  EXPECT_EQ(c.blockers(0, true, true), std::vector<std::string>{"uav2/pos"});
  c.onReport(report("uav2/pos", ll::LockstepKind::kAck, 2, 0, 8333333), 2, 0.3);
  EXPECT_TRUE(c.ready(0, true, true));
  // A device-only event at 0.4 ms waits for the master only; a physics event at 1 ms for the UAVs.
  EXPECT_FALSE(c.ready(400000, true, false));
  EXPECT_TRUE(c.ready(1000000, false, true));
  EXPECT_FALSE(c.ready(2000000, false, true));
  // An older ack arriving late cannot move a participant back.
  c.onReport(report("uav1/att", ll::LockstepKind::kAck, 4, 0, 1000000), 1, 0.4);
  EXPECT_EQ(c.participants()[1].next_due_ns, 2000000);
  // A stale seq is ignored.
  c.onReport(report("uav1/att", ll::LockstepKind::kAck, 2, 2000000, 9000000), 1, 0.4);
  EXPECT_EQ(c.participants()[1].next_due_ns, 2000000);
  EXPECT_EQ(c.ignored(), 1u);
}

TEST(LockstepCoordinator, RestartLeaveStrayAndOverdueDropAfterTheGraceNotBefore) {
  st::sim::LockstepParams p;
  p.expected = 2;
  p.grace_s = 2.0;
  st::sim::LockstepCoordinator c(p);
  c.onReport(report("a", ll::LockstepKind::kHello, 1), 1, 0.0);
  c.onReport(report("b", ll::LockstepKind::kHello, 1), 1, 0.0);
  c.onReport(report("a", ll::LockstepKind::kAck, 2, 0, 1000000), 1, 0.0);
  c.onReport(report("b", ll::LockstepKind::kAck, 2, 0, 1000000), 1, 0.0);
  ASSERT_TRUE(c.ready(0, true, true));

  // b restarts (a new instance): it replaces the old entry and is due at once.
  EXPECT_EQ(c.onReport(report("b", ll::LockstepKind::kHello, 1, -1, -1, 99), 1, 1.0), st::sim::LockstepChange::kRestarted);
  EXPECT_EQ(c.active(), 2);
  EXPECT_FALSE(c.ready(1000000, false, true));
  // The old instance's reports are ignored.
  c.onReport(report("b", ll::LockstepKind::kAck, 9, 1000000, 2000000, 7), 1, 1.0);
  EXPECT_FALSE(c.ready(1000000, false, true));
  // a acks t = 1 ms; b (new) still silent. The wait for t = 1 ms begins at wall 10 s.
  c.onReport(report("a", ll::LockstepKind::kAck, 3, 1000000, 2000000), 1, 10.0);
  c.beginWait(1000000, 10.0);
  EXPECT_TRUE(c.dropOverdue(1000000, false, true, 11.9).empty()) << "dropped before the grace period";
  EXPECT_EQ(c.blockers(1000000, false, true), std::vector<std::string>{"b"});
  const std::vector<std::string> dropped = c.dropOverdue(1000000, false, true, 12.1);
  EXPECT_EQ(dropped, std::vector<std::string>{"b"});
  EXPECT_EQ(c.dropped(), 1u);
  EXPECT_TRUE(c.ready(1000000, false, true));
  // a dropped participant that comes back must HELLO again: its ack alone is a stray.
  c.onReport(report("b", ll::LockstepKind::kAck, 2, 1000000, 3000000, 99), 1, 12.2);
  EXPECT_EQ(c.strays(), 1u);
  EXPECT_EQ(c.active(), 1);
  // BYE leaves at once.
  EXPECT_EQ(c.onReport(report("a", ll::LockstepKind::kBye, 4, 1000000), 1, 12.3), st::sim::LockstepChange::kLeft);
  EXPECT_EQ(c.active(), 0);
  EXPECT_TRUE(c.ready(5000000, true, true));
}

TEST(LockstepCoordinator, SharedGroupIsClockedAtEveryEventAndParamsAreValidated) {
  st::sim::LockstepParams p;
  st::sim::LockstepCoordinator c(p);
  c.onReport(report("x", ll::LockstepKind::kHello, 1), st::sim::LockstepCoordinator::kSharedGroup, 0.0);
  EXPECT_FALSE(c.ready(0, false, false));
  p.expected = 0;
  EXPECT_THROW(st::sim::LockstepCoordinator{p}, st::core::ParamError);
  p.expected = 1;
  p.grace_s = 0.1;
  try {
    st::sim::LockstepCoordinator bad(p);
    FAIL() << "grace 0.1 s accepted";
  } catch (const st::core::ParamError& e) {
    EXPECT_NE(std::string(e.what()).find("lockstep.grace_s"), std::string::npos) << e.what();
  }
}

// ---------------------------------------------------------------- SimBridge in lockstep

namespace {

using swarm_teleop::test::onePlant;

// A participant on the shared memq bus: the attitude loop of UAV 1 at 500 Hz. It records each
// clock; answer() then does what a due loop does: a rotor command whose forces encode the clock
// time [ms], then its ack with the next deadline.
struct FakeAttitude {
  lcm::LCM* lcm = nullptr;
  std::int64_t next_due = 0, clock = -1;
  std::uint64_t seq = 1, cmd_seq = 0;
  std::size_t clocks = 0;
  void hello() { send(ll::LockstepKind::kHello); }
  void send(ll::LockstepKind k) {
    ll::LockstepReport r = report("uav1/attitude", k, seq++, clock, k == ll::LockstepKind::kAck ? next_due : -1);
    const msg::lockstep_ack_t m = ll::toLcm(r);
    lcm->publish("LOCKSTEP_ACK", &m);
  }
  void onClock(const lcm::ReceiveBuffer*, const std::string&, const msg::sim_clock_t* c) {
    if (c->sim_time_ns < 0 || c->sim_time_ns <= clock) return;
    clock = c->sim_time_ns;
    ++clocks;
  }
  bool due() const { return clock >= next_due; }
  void answer() {
    ll::RotorCommand cmd;
    cmd.stamp_s = static_cast<double>(clock) * 1e-9;
    cmd.seq = ++cmd_seq;
    cmd.rotor_force_N = Vec4::Constant(1.0 + 1e-6 * static_cast<double>(clock / 1000000));
    const msg::rotor_command_t m = ll::toLcm(cmd, UavId(1));
    lcm->publish("UAV1_ROTOR_CMD", &m);
    while (next_due <= clock) next_due += 2000000;
    send(ll::LockstepKind::kAck);
  }
};

}  // namespace

TEST(SimBridgeLockstep, TheWorldWaitsForTheAckAndAppliesTheCommandOfTheSameTick) {
  lcm::LCM lcm("memq://");
  ASSERT_TRUE(lcm.good());
  st::sim::Plant plant(onePlant());
  ll::LcmLinks links(lcm);
  st::sim::SimBridgeParams bp;
  bp.lockstep = true;
  bp.lockstep_params.expected = 1;
  st::sim::SimBridge bridge(plant, links, bp);
  FakeAttitude att;
  att.lcm = &lcm;
  lcm.subscribe("LOCKSTEP_CLOCK", &FakeAttitude::onClock, &att);

  // Registration.
  att.hello();
  bridge.service();
  ASSERT_TRUE(bridge.lockstep().joined());
  int steps = 0, waited_events = 0;
  while (bridge.nextEventTime_s() <= 0.05) {
    bridge.beginEvents();
    bridge.service();  // the clock reaches the participant, which has not answered yet
    if (att.due()) {
      ++waited_events;
      const double t_before = plant.time_s();
      EXPECT_FALSE(bridge.lockstepReady()) << "ready before the due participant acked";
      EXPECT_FALSE(bridge.lockstep().blockers(bridge.eventTime_ns(), bridge.deviceClocked(), bridge.uavsClocked()).empty());
      att.answer();
      bridge.service();  // the command, then the ack (same bus, in order)
      EXPECT_TRUE(bridge.lockstepReady());
      EXPECT_EQ(plant.time_s(), t_before) << "the world stepped while waiting";
    } else {
      EXPECT_TRUE(bridge.lockstepReady()) << "waited for a participant that was not due";
    }
    if (bridge.uavsClocked()) {
      // The rotor command in the inbox is the one computed at this very tick when the participant
      // was due at it (even ms), else the previous one.
      const std::int64_t t_ms = bridge.eventTime_ns() / 1000000;
      const std::int64_t want_ms = t_ms - (t_ms % 2);
      ASSERT_TRUE(bridge.rotorInbox(0).has());
      EXPECT_NEAR(bridge.rotorInbox(0).value().rotor_force_N.x(), 1.0 + 1e-6 * static_cast<double>(want_ms), 1e-12)
          << "at t = " << t_ms << " ms";
      ++steps;
    }
    bridge.finishEvents();
  }
  std::printf("lockstep on memq: %d physics events checked, %d events waited for the participant, %zu clocks seen\n",
              steps, waited_events, att.clocks);
  EXPECT_EQ(steps, 51);
  EXPECT_EQ(waited_events, 26) << "one wait per 2 ms deadline in [0, 50] ms";
  EXPECT_EQ(bridge.stats().rotor_timeouts, 0u);
}

TEST(SimBridgeLockstep, OffByDefaultAndAlwaysReady) {
  lcm::LCM lcm("memq://");
  st::sim::Plant plant(onePlant());
  ll::LcmLinks links(lcm);
  st::sim::SimBridge bridge(plant, links, st::sim::SimBridgeParams{});
  bridge.beginEvents();
  EXPECT_TRUE(bridge.lockstepReady());
  EXPECT_THROW(bridge.lockstep(), std::logic_error);
  bridge.finishEvents();
  EXPECT_EQ(bridge.stats().lockstep_clock_out, 0u);
}
