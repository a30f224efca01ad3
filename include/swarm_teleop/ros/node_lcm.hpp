// The LCM of a node: the ports it reads (openLcm: a reader, after the multicast preflight) and
// writes (openLcmTx), on the base URL of ~lcm_url, and the process-wide count of LCM traffic
// foreign to the ports it reads (foreignLcmTraffic).
#pragma once

#include <ros/ros.h>

#include <cstdint>
#include <functional>
#include <memory>
#include <string>

#include "swarm_teleop/core/uav_id.hpp"
#include "swarm_teleop/links/channels.hpp"
#include "swarm_teleop/links/lcm_reader.hpp"

namespace swarm_teleop {
namespace ros_util {

/// Opens LCM to READ `link` of UAV `uav_id` (ignored for the device links) on
/// links::linkUrl(base, link, uav_id), base = ~lcm_url (or the default): the port of that
/// link's direction (links/channels.hpp's table), so the node receives only what it reads (e.g. UAV
/// i's IMU and the lockstep clock, never the rotor commands). A links::LcmReader: on udpm:// the
/// loop thread reads the port's socket itself, with no receive thread of LCM's (lcm_reader.hpp).
/// Runs the multicast preflight; throws std::runtime_error with the preflight's advice on
/// failure, std::invalid_argument on a bad URL.
std::unique_ptr<links::LcmReader> openLcm(const ros::NodeHandle& pnh, links::Link link, core::UavId uav_id);
/// LCM traffic on channels foreign to their port (links/foreign_channels.hpp) that reached this
/// process: every instance that openLcm opened counts it (a ForeignChannels on the port's channels
/// of links/channels.hpp's table; on memq://, any link channel), and drops it. Each loop's diagnostics
/// show the count ("foreign LCM messages", loop_diagnostics.hpp's registerProcessCount), a ROS
/// warning names the channel when it grows, and runNode / runStack print it at exit.
struct ForeignLcmTraffic {
  std::uint64_t count = 0;
  std::string last_channel;  ///< of the last instance that saw any
  std::string last_url;
};
ForeignLcmTraffic foreignLcmTraffic();
/// Opens LCM to WRITE on `port` (of UAV `uav_id`, or the device's): publishing only, so no
/// receive socket is ever opened (never subscribe to, handle or getFileno it). No preflight (it
/// would subscribe); a publish error is the caller's to count. Throws as openLcm.
std::unique_ptr<lcm::LCM> openLcmTx(const ros::NodeHandle& pnh, links::Port port, core::UavId uav_id);
/// A raw LCM message handler (the node decodes with links/lcm_conversions.hpp).
using LcmHandler = std::function<void(const lcm::ReceiveBuffer*)>;
/// Subscribes `handler` (which must outlive the subscription) to `channel`.
void subscribeLcm(links::LcmReader& lcm, const std::string& channel, LcmHandler* handler);
/// Handles every LCM message already received, never waits. Returns how many (-1 on error).
int drainLcm(links::LcmReader& lcm);

}  // namespace ros_util
}  // namespace swarm_teleop
