// The bridge's subscriptions (bridge_subscriptions.hpp) on memq://: exact channels reach their
// handlers, a regular expression hands its handler the channel, what no handler takes is counted
// as foreign (with the last such channel), and after destruction nothing reaches a handler or a
// counter of it while the reader and the bus live on.
#include <gtest/gtest.h>

#include <lcm/lcm-cpp.hpp>

#include <memory>
#include <string>
#include <vector>

#include "swarm_teleop/links/foreign_channels.hpp"
#include "swarm_teleop/links/lcm_reader.hpp"
#include "swarm_teleop/sim/lcm/bridge_subscriptions.hpp"

namespace {

namespace ll = swarm_teleop::links;
using swarm_teleop::sim::BridgeSubscriptions;

void send(lcm::LCM* l, const std::string& channel) {
  const char payload[] = {1, 2, 3};
  ASSERT_EQ(l->publish(channel, payload, sizeof payload), 0);
}

/// A rotor command, a force command and a stranger's message, then everything handled.
void sendEach(lcm::LCM* l, ll::LcmReader* r, const std::string& rotor_channel) {
  for (const std::string& ch : {std::string("HAPTIC_FORCE"), rotor_channel, std::string("SOMEONE_ELSES")}) send(l, ch);
  while (r->drain() > 0) {
  }
}

}  // namespace

TEST(BridgeSubscriptions, ExactRegexAndForeignChannels) {
  lcm::LCM bus("memq://");
  ll::LcmReader reader(bus);
  int force = 0;
  std::vector<std::string> rotor_channels;
  {
    BridgeSubscriptions subs;
    subs.subscribe(&reader, "HAPTIC_FORCE", [&](const lcm::ReceiveBuffer* rb) { force += rb->data_size == 3; });
    subs.subscribeRegex(&bus, "UAV[0-9]+_ROTOR_CMD",
                        [&](const lcm::ReceiveBuffer*, const std::string& ch) { rotor_channels.push_back(ch); });
    subs.countForeign(&reader, std::make_unique<ll::ForeignChannels>(std::vector<std::string>{}, true));
    EXPECT_EQ(subs.foreignMessages(), 0u);
    EXPECT_EQ(subs.lastForeignChannel(), "");
    sendEach(&bus, &reader, "UAV3_ROTOR_CMD");
    EXPECT_EQ(force, 1);
    EXPECT_EQ(rotor_channels, std::vector<std::string>{"UAV3_ROTOR_CMD"});
    EXPECT_EQ(subs.foreignMessages(), 1u);
    EXPECT_EQ(subs.lastForeignChannel(), "SOMEONE_ELSES");
  }
  // Gone: the reader and the bus are still there, nothing reaches the old handlers.
  sendEach(&bus, &reader, "UAV1_ROTOR_CMD");
  EXPECT_EQ(force, 1);
  EXPECT_EQ(rotor_channels.size(), 1u);
}

TEST(BridgeSubscriptions, ForeignCountsAddUpOverReaders) {
  lcm::LCM bus_a("memq://"), bus_b("memq://");
  ll::LcmReader a(bus_a), b(bus_b);
  BridgeSubscriptions subs;
  subs.subscribe(&a, "HAPTIC_FORCE", [](const lcm::ReceiveBuffer*) {});
  subs.countForeign(&a, std::make_unique<ll::ForeignChannels>(std::vector<std::string>{"HAPTIC_FORCE"}));
  subs.countForeign(&b, std::make_unique<ll::ForeignChannels>(std::vector<std::string>{"UAV1_ROTOR_CMD"}));
  send(&bus_a, "HAPTIC_FORCE");
  send(&bus_a, "NOT_HERE");
  send(&bus_b, "ALSO_NOT_HERE");
  while (a.drain() > 0 || b.drain() > 0) {
  }
  EXPECT_EQ(subs.foreignMessages(), 2u);
  EXPECT_EQ(subs.lastForeignChannel(), "NOT_HERE");  // the first reader's with any
}
