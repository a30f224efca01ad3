// The LCM side of the hardware links (DESIGN.md sections 1 and 6): channel names, the LCM URL
// and a multicast preflight check.
//
// LCM stands where the real system has hardware links (Lee et al. 2013, Section III-A): the
// MK-Quadro microcontroller's IMU and rotor commands (serial / I2C), the motion-capture feed,
// and the Omega.3 over USB. The types are in msg/*.lcm (package swarm_teleop_lcm); msg/README.md
// lists them with their channels. Channel names are made in exactly one function,
// channelName(), so that publishers and subscribers cannot disagree:
//
//   UAV{i}_IMU        imu_t            sim_node -> attitude loop      (i = 1-based UAV id)
//   UAV{i}_ROTOR_CMD  rotor_command_t  attitude loop -> sim_node
//   UAV{i}_MOCAP      mocap_t          sim_node -> position loop
//   HAPTIC_STATE      haptic_state_t   sim_node -> master (PSPM) loop
//   HAPTIC_FORCE      haptic_force_t   master (PSPM) loop -> sim_node
//
// URL: kDefaultLcmUrl (UDP multicast, ttl=0: never leaves the host). resolveLcmUrl() gives the
// precedence command line > environment LCM_DEFAULT_URL > kDefaultLcmUrl.
//
// Multicast pitfall (DESIGN.md section 6): on a host whose loopback has no multicast route, LCM's
// udpm provider opens fine and then silently receives nothing. lcmMulticastPreflight() detects
// that at start-up and says how to fix it (scripts/netns_run.sh, or a route on lo).
#pragma once

#include <string>

namespace lcm {
class LCM;
}

namespace swarm_teleop {
namespace sim {
namespace lcm_link {

/// The default LCM URL: UDP multicast group 239.255.76.67 port 7667 (LCM's default), ttl=0 so
/// that no packet leaves the host (or the network namespace).
constexpr const char* kDefaultLcmUrl = "udpm://239.255.76.67:7667?ttl=0";

/// The URL to use: `cli_url` when non-empty, else the environment variable LCM_DEFAULT_URL when
/// set and non-empty, else kDefaultLcmUrl.
std::string resolveLcmUrl(const std::string& cli_url);

/// The five hardware links.
enum class Link { kImu, kRotorCommand, kMocap, kHapticState, kHapticForce };

/// True for the per-UAV links (kImu, kRotorCommand, kMocap).
bool isPerUav(Link link);

/// The channel name of a link: "UAV{uav_id}_IMU", "UAV{uav_id}_ROTOR_CMD", "UAV{uav_id}_MOCAP",
/// "HAPTIC_STATE", "HAPTIC_FORCE". uav_id is 1-based; for a per-UAV link it must be in
/// [1, 99999] (else std::invalid_argument); for a device link it is ignored.
std::string channelName(Link link, int uav_id = 0);

/// An LCM subscription regex matching the channel of `link` for every UAV
/// ("UAV[1-9][0-9]*_IMU", ...), or the exact channel name for a device link.
std::string channelRegex(Link link);

/// The UAV id encoded in `channel` when it is a channel of the per-UAV `link` (the inverse of
/// channelName: canonical decimal, no leading zeros), else 0.
int uavIdFromChannel(const std::string& channel, Link link);

/// True for LCM's in-process provider ("memq://..."), which needs no network.
bool isMemqUrl(const std::string& url);

/// Checks that LCM on `url` delivers a process's own messages: opens an LCM instance on `url`,
/// publishes a probe (a random token) on a unique channel every 50 ms and waits up to
/// `timeout_s` [s] (> 0) to receive it on the same instance. memq:// URLs pass immediately.
/// On failure returns false and, when `error` is not null, sets it to a message that names the
/// URL and says what to do, e.g.
///   "LCM multicast on udpm://239.255.76.67:7667?ttl=0 is not routable: no route to 224.0.0.0/4
///    via lo; run inside scripts/netns_run.sh or `ip route add 224.0.0.0/4 dev lo` (as root) ..."
bool lcmMulticastPreflight(const std::string& url, double timeout_s, std::string* error);

/// As above on an existing, good instance `lcm` opened on `url` (the probe uses a private
/// subscription that is removed before returning; messages of other channels that arrive
/// meanwhile are dispatched to their handlers as usual).
bool lcmMulticastPreflight(lcm::LCM& lcm, const std::string& url, double timeout_s,
                           std::string* error);

/// The multicast route the kernel would use for the group of a udpm:// URL, read from
/// /proc/net/route: the interface name ("lo", "eth0", ...) or "" when there is no route (or the
/// URL is not udpm). Used to word the preflight's error message.
std::string multicastRouteInterface(const std::string& url);

}  // namespace lcm_link
}  // namespace sim
}  // namespace swarm_teleop
