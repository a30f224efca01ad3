// Lockstep simulated time, the participant's side (ros_util::LockstepClock, node_support.hpp) on
// memq://, with the test playing sim_node: HELLO until the first clock, the clock sets ROS time,
// an ack only for real progress, a repeated clock re-acked (a lost ack healed), a reordered clock
// rejected, a step back of simulated time followed, a stop request honoured while waiting, and BYE at the end. PeriodicLoop on this clock
// is exercised by every lockstep flight (test_ros_flight_*).
#include <gtest/gtest.h>

#include <lcm/lcm-cpp.hpp>
#include <ros/time.h>

#include <chrono>
#include <cstdio>
#include <string>
#include <vector>

#include "swarm_teleop/ros/node_support.hpp"
#include "swarm_teleop/links/lcm_conversions.hpp"
#include "swarm_teleop_lcm/lockstep_ack_t.hpp"
#include "swarm_teleop_lcm/sim_clock_t.hpp"

namespace ru = swarm_teleop::ros_util;
namespace ll = swarm_teleop::links;
namespace msg = swarm_teleop_lcm;

namespace {

struct SimSide {
  lcm::LCM* lcm = nullptr;
  std::int64_t seq = 0;
  std::vector<ll::LockstepReport> got;
  void onAck(const lcm::ReceiveBuffer*, const std::string&, const msg::lockstep_ack_t* m) {
    ll::LockstepReport r;
    ASSERT_EQ(ll::fromLcm(*m, &r), swarm_teleop::core::Rejection::kNone) << "the participant sent an invalid report";
    got.push_back(r);
  }
  void clock(std::int64_t t_ns) {
    msg::sim_clock_t c{};
    c.sim_time_ns = t_ns;
    c.seq = ++seq;
    lcm->publish("LOCKSTEP_CLOCK", &c);
  }
  int count(ll::LockstepKind k) const {
    int n = 0;
    for (const auto& r : got) n += r.kind == k;
    return n;
  }
  void drain() {
    while (lcm->handleTimeout(0) > 0) {
    }
  }
};

}  // namespace

TEST(LockstepClock, HelloAckRepeatBackwardsStopAndBye) {
  ros::Time::init();  // a process without ros::init: the clock's setNow() switches it to sim time
  lcm::LCM lcm("memq://");
  ASSERT_TRUE(lcm.good());
  SimSide sim;
  sim.lcm = &lcm;
  lcm.subscribe("LOCKSTEP_ACK", &SimSide::onAck, &sim);
  {
    ll::LcmReader rx(lcm);                           // memq: the one bus both ways
    ru::LockstepClock clock(rx, lcm, "/test:loop");
    EXPECT_EQ(clock.now_ns(), -1);

    // No sim_node yet: HELLO every 0.2 s, and the wait ends on a stop request.
    const auto t0 = std::chrono::steady_clock::now();
    const bool reached = clock.waitUntil(0, [&] { return std::chrono::steady_clock::now() - t0 > std::chrono::milliseconds(500); });
    EXPECT_FALSE(reached);
    const int hellos = sim.count(ll::LockstepKind::kHello);
    EXPECT_GE(hellos, 2);
    EXPECT_LE(hellos, 4);
    for (const auto& r : sim.got) EXPECT_EQ(r.name, "/test:loop");

    // sim_node is there (clock -1) but has not started: still waiting.
    sim.clock(-1);
    EXPECT_FALSE(clock.waitUntil(0, [&] { return std::chrono::steady_clock::now() - t0 > std::chrono::milliseconds(700); }));
    EXPECT_EQ(clock.now_ns(), -1);

    // t = 0: the wait returns, ROS time follows the clock.
    sim.clock(0);
    EXPECT_TRUE(clock.waitUntil(0, [] { return false; }));
    EXPECT_EQ(clock.now_ns(), 0);
    EXPECT_TRUE(ros::Time::isSimTime());
    EXPECT_EQ(ros::Time::now().toNSec(), 0u);

    // Done with t = 0, next deadline 2 ms: one ack vouching for it.
    clock.reportDone(2000000);
    sim.drain();
    ASSERT_EQ(sim.count(ll::LockstepKind::kAck), 1);
    EXPECT_EQ(sim.got.back().clock_ns, 0);
    EXPECT_EQ(sim.got.back().next_due_ns, 2000000);
    // A report that vouches for nothing (not after the clock) is not sent.
    clock.reportDone(0);
    sim.drain();
    EXPECT_EQ(sim.count(ll::LockstepKind::kAck), 1);

    // sim_node repeats t = 0 (it did not get the ack): answered with the same ack.
    sim.clock(0);
    sim.clock(1000000);  // 1 ms: not our deadline yet
    sim.clock(2000000);
    EXPECT_TRUE(clock.waitUntil(2000000, [] { return false; }));
    sim.drain();  // the re-ack was queued behind the clocks that followed
    EXPECT_EQ(clock.repeats(), 1u);
    EXPECT_EQ(sim.count(ll::LockstepKind::kAck), 2);
    EXPECT_EQ(sim.got.back().next_due_ns, 2000000);
    EXPECT_EQ(ros::Time::now().toNSec(), 2000000u);

    // A reordered (or duplicated) datagram, an older seq: rejected, time does not move.
    sim.clock(3000000);
    {
      msg::sim_clock_t old{};
      old.sim_time_ns = 2500000;
      old.seq = sim.seq - 1;
      lcm.publish("LOCKSTEP_CLOCK", &old);
    }
    EXPECT_TRUE(clock.waitUntil(3000000, [] { return false; }));
    sim.drain();  // one bus: this also hands the queued old datagram to the clock
    EXPECT_EQ(clock.rejected(), 1u);
    clock.reportDone(4000000);
    EXPECT_EQ(clock.now_ns(), 3000000);
    EXPECT_EQ(clock.jumpsBack(), 0u);

    // Simulated time steps back (a newer seq, an older time: sim_node's clock_jump): taken, counted,
    // ROS time follows, and a wait in progress for the old timeline's deadline returns at once.
    sim.clock(2000000);
    EXPECT_TRUE(clock.waitUntil(4000000, [] { return false; }));
    EXPECT_EQ(clock.jumpsBack(), 1u);
    EXPECT_EQ(clock.now_ns(), 2000000);
    EXPECT_EQ(ros::Time::now().toNSec(), 2000000u);
    // The ack of the old timeline is void: a repeat of the new time is not answered with it.
    const int acks_before = sim.count(ll::LockstepKind::kAck);
    sim.clock(2000000);
    (void)lcm.handleTimeout(50);
    sim.drain();
    EXPECT_EQ(sim.count(ll::LockstepKind::kAck), acks_before);
    // From there on, time goes forward as before.
    clock.reportDone(3000000);
    sim.clock(3000000);
    EXPECT_TRUE(clock.waitUntil(3000000, [] { return false; }));
    EXPECT_EQ(clock.now_ns(), 3000000);
    std::printf("LockstepClock: %d HELLOs before the clock, %llu clock advances, %llu repeated, %llu rejected, %llu acks, %llu steps back\n",
                hellos, static_cast<unsigned long long>(clock.clocks()), static_cast<unsigned long long>(clock.repeats()),
                static_cast<unsigned long long>(clock.rejected()), static_cast<unsigned long long>(clock.acks()),
                static_cast<unsigned long long>(clock.jumpsBack()));
  }
  sim.drain();
  ASSERT_FALSE(sim.got.empty());
  EXPECT_EQ(sim.got.back().kind, ll::LockstepKind::kBye);
  // Every report of one instance carries the same instance id and an increasing seq.
  for (std::size_t k = 1; k < sim.got.size(); ++k) {
    EXPECT_EQ(sim.got[k].instance, sim.got[0].instance);
    EXPECT_GT(sim.got[k].seq, sim.got[k - 1].seq);
  }
}
