// Lockstep simulated time, the participant's side without ROS (links/lockstep_participant.hpp),
// on memq:// with the test as sim_node: HELLO until the first clock, the clock gives the time
// (on_time), an ack only for progress, a repeated clock re-acked, older or malformed clocks
// rejected, a step back of simulated time taken, warned of and voiding the last ack, silence
// warned of, and BYE at the end with every report of one instance in order.
#include <gtest/gtest.h>

#include <lcm/lcm-cpp.hpp>

#include <chrono>
#include <cstdint>
#include <functional>
#include <memory>
#include <string>
#include <vector>

#include "swarm_teleop/links/lcm_conversions.hpp"
#include "swarm_teleop/links/lcm_reader.hpp"
#include "swarm_teleop/links/lockstep_participant.hpp"
#include "swarm_teleop_lcm/lockstep_ack_t.hpp"
#include "swarm_teleop_lcm/sim_clock_t.hpp"

namespace ll = swarm_teleop::links;
using ll::LockstepKind;

namespace {

constexpr std::int64_t kMs = 1000000;  // [ns]

// One memq bus both ways; the fixture plays sim_node and records what the participant tells.
class Participant : public ::testing::Test {
 protected:
  Participant() : bus_("memq://"), rx_(bus_) {
    bus_.subscribe("LOCKSTEP_ACK", &Participant::onReport, this);
  }

  std::unique_ptr<ll::LockstepParticipant> start(double warn_after_s = 10.0) {
    ll::LockstepHooks hooks;
    hooks.on_time = [this](std::int64_t t) { times_.push_back(t); };
    hooks.warn = [this](const std::string& line) { warnings_.push_back(line); };
    return std::make_unique<ll::LockstepParticipant>(rx_, bus_, "/uav1/attitude:attitude", warn_after_s, hooks);
  }
  // A LOCKSTEP_CLOCK of simulated time t_ns, numbered as sim_node does (seq <= 0: the next one).
  void clock(std::int64_t t_ns, std::int64_t seq = 0) {
    swarm_teleop_lcm::sim_clock_t c{};
    c.sim_time_ns = t_ns;
    c.seq = seq > 0 ? seq : ++seq_;
    bus_.publish("LOCKSTEP_CLOCK", &c);
  }
  // The reports received so far of one kind.
  std::vector<ll::LockstepReport> reports(LockstepKind kind) {
    while (bus_.handleTimeout(0) > 0) {
    }
    std::vector<ll::LockstepReport> out;
    for (const ll::LockstepReport& r : got_) {
      if (r.kind == kind) out.push_back(r);
    }
    return out;
  }
  static std::function<bool()> after(std::chrono::milliseconds ms) {
    const auto end = std::chrono::steady_clock::now() + ms;
    return [end] { return std::chrono::steady_clock::now() > end; };
  }
  static bool never() { return false; }

  lcm::LCM bus_;
  ll::LcmReader rx_;
  std::int64_t seq_ = 0;
  std::vector<ll::LockstepReport> got_;
  std::vector<std::int64_t> times_;
  std::vector<std::string> warnings_;

 private:
  void onReport(const lcm::ReceiveBuffer*, const std::string&, const swarm_teleop_lcm::lockstep_ack_t* m) {
    ll::LockstepReport r;
    ASSERT_EQ(ll::fromLcm(*m, &r), swarm_teleop::core::Rejection::kNone) << "an invalid report";
    got_.push_back(r);
  }
};

}  // namespace

TEST_F(Participant, HelloEveryFifthOfASecondUntilTheFirstClockOfAStartedSimulation) {
  auto p = start();
  EXPECT_EQ(p->now_ns(), -1);
  EXPECT_FALSE(p->waitUntil(0, after(std::chrono::milliseconds(450))));  // no sim_node: stopped
  const std::size_t hellos = reports(LockstepKind::kHello).size();
  EXPECT_GE(hellos, 2u);
  EXPECT_LE(hellos, 4u);
  for (const auto& r : reports(LockstepKind::kHello)) {
    EXPECT_EQ(r.name, "/uav1/attitude:attitude");
    EXPECT_EQ(r.clock_ns, -1);
  }
  clock(-1);  // sim_node is there, the simulation has not begun: still no time
  EXPECT_FALSE(p->waitUntil(0, after(std::chrono::milliseconds(250))));
  EXPECT_EQ(p->now_ns(), -1);
  EXPECT_TRUE(times_.empty());
  EXPECT_GT(reports(LockstepKind::kHello).size(), hellos);
  clock(0);
  EXPECT_TRUE(p->waitUntil(0, never));
  EXPECT_EQ(p->now_ns(), 0);
  EXPECT_EQ(times_, std::vector<std::int64_t>{0});
  EXPECT_EQ(p->clocks(), 1u);
  // Counted in: waiting for a later time sends no HELLO.
  const std::size_t before = reports(LockstepKind::kHello).size();
  EXPECT_FALSE(p->waitUntil(kMs, after(std::chrono::milliseconds(300))));
  EXPECT_EQ(reports(LockstepKind::kHello).size(), before);
  p->keepAlive();  // on purpose: one HELLO
  EXPECT_EQ(reports(LockstepKind::kHello).size(), before + 1);
}

TEST_F(Participant, AnAckVouchesForTheNextDeadlineOnlyAfterTheClock) {
  auto p = start();
  clock(0);
  ASSERT_TRUE(p->waitUntil(0, never));
  p->reportDone(2 * kMs);
  p->reportDone(0);  // vouches for nothing: not sent
  const auto acks = reports(LockstepKind::kAck);
  ASSERT_EQ(acks.size(), 1u);
  EXPECT_EQ(acks[0].clock_ns, 0);
  EXPECT_EQ(acks[0].next_due_ns, 2 * kMs);
  EXPECT_EQ(p->acks(), 1u);
  clock(kMs);
  clock(2 * kMs);
  EXPECT_TRUE(p->waitUntil(2 * kMs, never));
  EXPECT_EQ(times_, (std::vector<std::int64_t>{0, kMs, 2 * kMs}));
  EXPECT_EQ(p->clocks(), 3u);
}

TEST_F(Participant, ARepeatedClockIsAnsweredWithTheLastAckOnlyWhenDone) {
  auto p = start();
  clock(0);
  ASSERT_TRUE(p->waitUntil(0, never));
  clock(0);  // sim_node repeats before the participant is done: nothing to answer
  (void)rx_.drain();
  EXPECT_EQ(p->repeats(), 1u);
  EXPECT_TRUE(reports(LockstepKind::kAck).empty());
  p->reportDone(4 * kMs);
  clock(0);  // the ack was lost: answered again
  (void)rx_.drain();
  const auto acks = reports(LockstepKind::kAck);
  ASSERT_EQ(acks.size(), 2u);
  EXPECT_EQ(acks[1].next_due_ns, 4 * kMs);
  EXPECT_EQ(acks[1].clock_ns, 0);
  EXPECT_EQ(p->repeats(), 2u);
  EXPECT_EQ(times_.size(), 1u);  // a repeat moves no time
}

TEST_F(Participant, AnOlderSeqOrAMalformedClockIsRejectedAndMovesNoTime) {
  auto p = start();
  clock(3 * kMs, 10);
  ASSERT_TRUE(p->waitUntil(3 * kMs, never));
  seq_ = 10;
  clock(5 * kMs, 9);   // reordered: an older seq
  clock(5 * kMs, 10);  // duplicated
  clock(-2);           // time below -1
  bus_.publish("LOCKSTEP_CLOCK", "junk", 4);
  (void)rx_.drain();
  EXPECT_EQ(p->rejected(), 4u);
  EXPECT_EQ(p->now_ns(), 3 * kMs);
  EXPECT_EQ(times_.size(), 1u);
}

TEST_F(Participant, SteppingBackIsTakenWarnedOfAndEndsTheWaitAndVoidsTheAck) {
  auto p = start();
  clock(3 * kMs);
  ASSERT_TRUE(p->waitUntil(3 * kMs, never));
  p->reportDone(4 * kMs);
  clock(2 * kMs);  // a newer seq, an older time: sim_node's clock_jump
  EXPECT_TRUE(p->waitUntil(4 * kMs, never));  // returns at once: the caller re-anchors
  EXPECT_EQ(p->jumpsBack(), 1u);
  EXPECT_EQ(p->now_ns(), 2 * kMs);
  EXPECT_EQ(times_.back(), 2 * kMs);
  ASSERT_EQ(warnings_.size(), 1u);
  EXPECT_EQ(warnings_[0],
            "lockstep /uav1/attitude:attitude: simulated time stepped back by 1.000 ms (0.003000 s -> 0.002000 s)");
  const std::size_t acks = reports(LockstepKind::kAck).size();
  clock(2 * kMs);  // a repeat of the new time: the old timeline's ack is not sent again
  (void)rx_.drain();
  EXPECT_EQ(reports(LockstepKind::kAck).size(), acks);
  p->reportDone(3 * kMs);
  clock(3 * kMs);
  EXPECT_TRUE(p->waitUntil(3 * kMs, never));
  EXPECT_EQ(p->now_ns(), 3 * kMs);
}

TEST_F(Participant, SilenceOfTheClockIsWarnedOfNamingTheLikelyCause) {
  auto p = start(0.15);
  EXPECT_FALSE(p->waitUntil(0, after(std::chrono::milliseconds(500))));
  ASSERT_FALSE(warnings_.empty());
  EXPECT_NE(warnings_[0].find("lockstep /uav1/attitude:attitude: no LOCKSTEP_CLOCK for"), std::string::npos);
  EXPECT_NE(warnings_[0].find(": is sim_node running?"), std::string::npos) << warnings_[0];
  EXPECT_LE(warnings_.size(), 3u);  // one per warn_after_s at the most
}

TEST_F(Participant, ByeAtTheEndAndEveryReportOfOneInstanceInOrder) {
  {
    auto p = start();
    clock(0);
    ASSERT_TRUE(p->waitUntil(0, never));
    p->reportDone(kMs);
  }
  (void)reports(LockstepKind::kBye);
  ASSERT_GE(got_.size(), 3u);  // HELLO, ACK, BYE
  EXPECT_EQ(got_.front().kind, LockstepKind::kHello);
  EXPECT_EQ(got_.back().kind, LockstepKind::kBye);
  EXPECT_EQ(got_.back().clock_ns, 0);
  EXPECT_EQ(got_.back().next_due_ns, -1);
  for (std::size_t k = 1; k < got_.size(); ++k) {
    EXPECT_EQ(got_[k].instance, got_[0].instance);
    EXPECT_GT(got_[k].seq, got_[k - 1].seq);
  }
}
