// Traffic on a port's channels that are not the port's (links/foreign_channels.hpp): counted,
// the last one named, and never delivered to the port's own handlers. On memq://, where one
// instance carries every channel, as if it were one port.
#include <gtest/gtest.h>

#include <lcm/lcm-cpp.hpp>

#include <string>
#include <vector>

#include "swarm_teleop/links/foreign_channels.hpp"

using swarm_teleop::core::UavId;

namespace ll = swarm_teleop::links;

namespace {
void publishRaw(lcm::LCM& lcm, const std::string& channel) {
  const char payload[4] = {1, 2, 3, 4};
  ASSERT_EQ(lcm.publish(channel, payload, sizeof payload), 0);
}
void drain(lcm::LCM& lcm) {
  while (lcm.handleTimeout(0) > 0) {
  }
}
}  // namespace

TEST(ForeignChannels, CountedNamedAndNeverDeliveredToThePortsHandlers) {
  lcm::LCM lcm("memq://");
  ASSERT_TRUE(lcm.good());
  ll::ForeignChannels foreign(ll::channelsOnPort(ll::Port::kUavImu, UavId(2)));
  ASSERT_NE(ll::subscribeForeignChannels(lcm, &foreign), nullptr);
  int imu = 0;
  lcm.subscribeFunction(
      "UAV2_IMU", +[](const lcm::ReceiveBuffer*, const std::string&, int* n) { ++*n; }, &imu);

  publishRaw(lcm, "UAV2_IMU");
  publishRaw(lcm, "LOCKSTEP_CLOCK");
  publishRaw(lcm, "SWARM_TELEOP_PREFLIGHT_123_0");  // a preflight probe
  publishRaw(lcm, "LCM_SELF_TEST");                 // LCM's own, when an instance opens
  drain(lcm);
  EXPECT_EQ(foreign.count(), 0u);
  EXPECT_EQ(foreign.last(), "");

  publishRaw(lcm, "UAV1_IMU");        // another UAV's link on this port
  publishRaw(lcm, "UAV2_ROTOR_CMD");  // this UAV's uplink channel on its downlink
  publishRaw(lcm, "EVIL");
  publishRaw(lcm, "UAV2_IMU");
  drain(lcm);
  EXPECT_EQ(foreign.count(), 3u);
  EXPECT_EQ(foreign.last(), "EVIL");
  EXPECT_EQ(imu, 2);  // the port's own handler saw its two messages, and only them
}

TEST(ForeignChannels, OneInstanceForEveryPortExpectsEveryLinkChannel) {
  lcm::LCM lcm("memq://");
  ll::ForeignChannels foreign({}, true);
  ASSERT_NE(ll::subscribeForeignChannels(lcm, &foreign), nullptr);
  for (const char* c : {"UAV1_IMU", "UAV4_MOCAP", "UAV9_ROTOR_CMD", "HAPTIC_STATE", "LOCKSTEP_ACK"}) publishRaw(lcm, c);
  drain(lcm);
  EXPECT_EQ(foreign.count(), 0u);
  publishRaw(lcm, "UAV1_IMU_EXTRA");
  publishRaw(lcm, "HAPTIC");
  drain(lcm);
  EXPECT_EQ(foreign.count(), 2u);
  EXPECT_EQ(foreign.last(), "HAPTIC");
}
