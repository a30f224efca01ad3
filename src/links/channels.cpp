// The channels and ports of the hardware links (channels.hpp).
#include "swarm_teleop/links/channels.hpp"

#include <stdexcept>

namespace swarm_teleop {
namespace links {

bool isPerUav(Link link) {
  return link == Link::kImu || link == Link::kRotorCommand || link == Link::kMocap;
}

bool isPerUav(Port port) { return port == Port::kUavImu || port == Port::kUavMocap || port == Port::kUavUp; }

Port portOf(Link link) {
  switch (link) {
    case Link::kImu: return Port::kUavImu;
    case Link::kMocap: return Port::kUavMocap;
    case Link::kRotorCommand: return Port::kUavUp;
    case Link::kHapticState:
    case Link::kSimClock: return Port::kDeviceDown;
    case Link::kHapticForce:
    case Link::kHandTarget: return Port::kDeviceUp;
    case Link::kLockstepClock:
    case Link::kLockstepAck: break;
  }
  throw std::invalid_argument("links::portOf: " + channelName(link) +
                              " is on every downlink (LOCKSTEP_CLOCK) / uplink (LOCKSTEP_ACK) port of its "
                              "group: name the port (portUrl)");
}

int portOffset(Port port, core::UavId uav) {
  const int per_uav = 2 + 3 * uav.indexInt();  // after the two device ports, three per UAV
  switch (port) {
    case Port::kDeviceDown: return 0;
    case Port::kDeviceUp: return 1;
    case Port::kUavImu: return per_uav;
    case Port::kUavMocap: return per_uav + 1;
    case Port::kUavUp: return per_uav + 2;
  }
  return 0;
}

Port uplinkOf(core::UavId group) { return group.isUav() ? Port::kUavUp : Port::kDeviceUp; }

namespace {

const char* suffix(Link link) {
  switch (link) {
    case Link::kImu: return "_IMU";
    case Link::kRotorCommand: return "_ROTOR_CMD";
    case Link::kMocap: return "_MOCAP";
    case Link::kHapticState: return "HAPTIC_STATE";
    case Link::kHapticForce: return "HAPTIC_FORCE";
    case Link::kSimClock: return "SIM_CLOCK";
    case Link::kHandTarget: return "HAND_TARGET";
    case Link::kLockstepClock: return "LOCKSTEP_CLOCK";
    case Link::kLockstepAck: return "LOCKSTEP_ACK";
  }
  return "";
}

}  // namespace

std::string channelName(Link link, core::UavId uav) {
  if (!isPerUav(link)) return suffix(link);
  if (!uav.inTeam(kMaxUavId)) {
    throw std::invalid_argument("links::channelName: uav_id = " + core::to_string(uav) +
                                " is out of range [1, " + std::to_string(kMaxUavId) + "]");
  }
  return "UAV" + core::to_string(uav) + suffix(link);
}

std::string channelRegex(Link link) {
  if (!isPerUav(link)) return suffix(link);
  return std::string("UAV[1-9][0-9]*") + suffix(link);
}

core::UavId uavIdFromChannel(const std::string& channel, Link link) {
  if (!isPerUav(link)) return core::UavId();
  const std::string suf = suffix(link);
  if (channel.size() <= 3 + suf.size() || channel.compare(0, 3, "UAV") != 0 ||
      channel.compare(channel.size() - suf.size(), suf.size(), suf) != 0) {
    return core::UavId();
  }
  const std::string digits = channel.substr(3, channel.size() - 3 - suf.size());
  if (digits.empty() || digits.size() > 5 || digits[0] == '0') return core::UavId();
  int id = 0;
  for (char c : digits) {
    if (c < '0' || c > '9') return core::UavId();
    id = id * 10 + (c - '0');
  }
  return core::UavId(id);
}

std::vector<std::string> channelsOnPort(Port port, core::UavId uav_id) {
  const std::string clock = channelName(Link::kLockstepClock), ack = channelName(Link::kLockstepAck);
  switch (port) {
    case Port::kDeviceDown: return {channelName(Link::kHapticState), channelName(Link::kSimClock), clock};
    case Port::kDeviceUp: return {channelName(Link::kHapticForce), channelName(Link::kHandTarget), ack};
    case Port::kUavImu: return {channelName(Link::kImu, uav_id), clock};
    case Port::kUavMocap: return {channelName(Link::kMocap, uav_id), clock};
    case Port::kUavUp: return {channelName(Link::kRotorCommand, uav_id), ack};
  }
  throw std::invalid_argument("links::channelsOnPort: unknown port");
}

bool isLinkChannel(const std::string& channel) {
  for (const Link l : {Link::kImu, Link::kRotorCommand, Link::kMocap})
    if (uavIdFromChannel(channel, l).isUav()) return true;
  for (const Link l : {Link::kHapticState, Link::kHapticForce, Link::kSimClock, Link::kHandTarget,
                       Link::kLockstepClock, Link::kLockstepAck})
    if (channel == channelName(l)) return true;
  return false;
}

}  // namespace links
}  // namespace swarm_teleop
