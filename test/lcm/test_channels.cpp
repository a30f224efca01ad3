// The channels and ports of the links (links/channels.hpp): the name of each link's channel and
// its inverse, the port of each link, and the channels each port carries.
#include <gtest/gtest.h>

#include <stdexcept>
#include <string>
#include <vector>

#include "swarm_teleop/links/channels.hpp"

using swarm_teleop::core::UavId;

namespace ll = swarm_teleop::links;

TEST(Channels, NamesRoundTripAndRejectNearMisses) {
  using ll::Link;
  EXPECT_EQ(ll::channelName(Link::kImu, UavId(1)), "UAV1_IMU");
  EXPECT_EQ(ll::channelName(Link::kRotorCommand, UavId(12)), "UAV12_ROTOR_CMD");
  EXPECT_EQ(ll::channelName(Link::kMocap, UavId(3)), "UAV3_MOCAP");
  EXPECT_EQ(ll::channelName(Link::kHapticState), "HAPTIC_STATE");
  EXPECT_EQ(ll::channelName(Link::kHapticForce), "HAPTIC_FORCE");
  EXPECT_THROW(ll::channelName(Link::kImu, UavId(0)), std::invalid_argument);
  EXPECT_THROW(ll::channelName(Link::kMocap, UavId(100000)), std::invalid_argument);
  for (Link l : {Link::kImu, Link::kRotorCommand, Link::kMocap}) {
    for (int id = 1; id <= 5000; ++id) ASSERT_EQ(ll::uavIdFromChannel(ll::channelName(l, UavId(id)), l).value(), id);
  }
  EXPECT_EQ(ll::uavIdFromChannel("UAV1_IMU", Link::kMocap).value(), 0);
  for (const char* bad : {"UAV0_IMU", "UAV01_IMU", "UAV_IMU", "UAV1_IMUX", "XUAV1_IMU", "UAV1a_IMU",
                          "UAV123456_IMU", "uav1_IMU"}) {
    EXPECT_EQ(ll::uavIdFromChannel(bad, Link::kImu).value(), 0) << bad;
  }
}

TEST(Channels, EachPortCarriesItsTableChannels) {
  EXPECT_EQ(ll::channelsOnPort(ll::Port::kUavImu, UavId(2)), (std::vector<std::string>{"UAV2_IMU", "LOCKSTEP_CLOCK"}));
  EXPECT_EQ(ll::channelsOnPort(ll::Port::kUavMocap, UavId(3)), (std::vector<std::string>{"UAV3_MOCAP", "LOCKSTEP_CLOCK"}));
  EXPECT_EQ(ll::channelsOnPort(ll::Port::kUavUp, UavId(1)), (std::vector<std::string>{"UAV1_ROTOR_CMD", "LOCKSTEP_ACK"}));
  EXPECT_EQ(ll::channelsOnPort(ll::Port::kDeviceDown),
            (std::vector<std::string>{"HAPTIC_STATE", "SIM_CLOCK", "LOCKSTEP_CLOCK"}));
  EXPECT_EQ(ll::channelsOnPort(ll::Port::kDeviceUp),
            (std::vector<std::string>{"HAPTIC_FORCE", "HAND_TARGET", "LOCKSTEP_ACK"}));
  EXPECT_THROW(ll::channelsOnPort(ll::Port::kUavImu, UavId(0)), std::invalid_argument);
  EXPECT_TRUE(ll::isLinkChannel("UAV17_ROTOR_CMD"));
  EXPECT_TRUE(ll::isLinkChannel("HAPTIC_FORCE"));
  EXPECT_FALSE(ll::isLinkChannel("UAV0_IMU"));
  EXPECT_FALSE(ll::isLinkChannel("UAV01_IMU"));
  EXPECT_FALSE(ll::isLinkChannel("uav1_imu"));
  EXPECT_FALSE(ll::isLinkChannel(""));
}

TEST(Channels, EachLinkIsOnItsPortAndTheLockstepLinksOnEveryPortOfTheirGroup) {
  using ll::Link;
  using ll::Port;
  EXPECT_EQ(ll::portOf(Link::kImu), Port::kUavImu);
  EXPECT_EQ(ll::portOf(Link::kMocap), Port::kUavMocap);
  EXPECT_EQ(ll::portOf(Link::kRotorCommand), Port::kUavUp);
  EXPECT_EQ(ll::portOf(Link::kHapticState), Port::kDeviceDown);
  EXPECT_EQ(ll::portOf(Link::kSimClock), Port::kDeviceDown);
  EXPECT_EQ(ll::portOf(Link::kHapticForce), Port::kDeviceUp);
  EXPECT_EQ(ll::portOf(Link::kHandTarget), Port::kDeviceUp);
  EXPECT_THROW(ll::portOf(Link::kLockstepClock), std::invalid_argument);
  EXPECT_THROW(ll::portOf(Link::kLockstepAck), std::invalid_argument);
  EXPECT_EQ(ll::uplinkOf(UavId(0)), Port::kDeviceUp);
  EXPECT_EQ(ll::uplinkOf(UavId(7)), Port::kUavUp);
  for (Link l : {Link::kImu, Link::kRotorCommand, Link::kMocap}) {
    EXPECT_TRUE(ll::isPerUav(l));
    EXPECT_TRUE(ll::isPerUav(ll::portOf(l)));
  }
  EXPECT_FALSE(ll::isPerUav(Link::kLockstepClock));
  EXPECT_FALSE(ll::isPerUav(Port::kDeviceDown));
  EXPECT_EQ(ll::channelRegex(Link::kImu), "UAV[1-9][0-9]*_IMU");
  EXPECT_EQ(ll::channelRegex(Link::kHandTarget), "HAND_TARGET");
  // The lockstep channels are the same on every port of a group: one name, no UAV id in it.
  EXPECT_EQ(ll::channelName(Link::kLockstepClock, UavId(3)), "LOCKSTEP_CLOCK");
  EXPECT_EQ(ll::channelName(Link::kLockstepAck), "LOCKSTEP_ACK");
}

TEST(Channels, PortOffsetsAreTheTablesAndTileThePortRange) {
  using ll::Port;
  EXPECT_EQ(ll::portOffset(Port::kDeviceDown), 0);
  EXPECT_EQ(ll::portOffset(Port::kDeviceUp), 1);
  std::vector<int> seen{0, 1};
  for (int id = 1; id <= 1000; ++id) {
    ASSERT_EQ(ll::portOffset(Port::kUavImu, UavId(id)), 3 * id - 1);
    ASSERT_EQ(ll::portOffset(Port::kUavMocap, UavId(id)), 3 * id);
    ASSERT_EQ(ll::portOffset(Port::kUavUp, UavId(id)), 3 * id + 1);
    for (Port p : {Port::kUavImu, Port::kUavMocap, Port::kUavUp}) seen.push_back(ll::portOffset(p, UavId(id)));
  }
  for (std::size_t k = 0; k < seen.size(); ++k) ASSERT_EQ(seen[k], static_cast<int>(k));  // no gap, no overlap
}
