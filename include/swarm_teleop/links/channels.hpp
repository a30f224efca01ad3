// The channels and ports of the hardware links (docs/architecture.md): which channel carries
// which link, and which multicast port carries which channels.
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
//   SIM_CLOCK         sim_clock_t      sim_node -> sim_clock_node (/clock)
//   HAND_TARGET       hand_target_t    operator_node -> sim_node (the simulated hand's target)
//   LOCKSTEP_CLOCK    sim_clock_t      sim_node -> every lockstep participant (every downlink port)
//   LOCKSTEP_ACK      lockstep_ack_t   every lockstep participant -> sim_node (its group's uplink port)
//
// One multicast port per direction of each wire (the URLs: lcm_urls.hpp; the instances:
// lcm_links_pool.hpp). The real system has a separate wire per UAV and one USB link for the
// device, so no process ever sees another link's traffic. On one udpm port every LCM process
// receives every message of that port, its own included (multicast loopback), each a socket
// read and a pipe round trip in LCM's receive thread, only to drop most of them by channel name
// in user space. So the kernel does the filtering: each port carries one direction of one
// group, and a process opens a receiving instance only on the ports it reads (publishing alone
// opens no receive socket):
//   port            offset        channels                                   read by
//   kDeviceDown     base          HAPTIC_STATE, SIM_CLOCK, LOCKSTEP_CLOCK    master, sim_clock_node
//   kDeviceUp       base + 1      HAPTIC_FORCE, HAND_TARGET, LOCKSTEP_ACK    sim_node
//   kUavImu(i)      base + 3i - 1 UAV{i}_IMU, LOCKSTEP_CLOCK                 UAV i's attitude loop
//   kUavMocap(i)    base + 3i     UAV{i}_MOCAP, LOCKSTEP_CLOCK               UAV i's position loop,
//                                                                            Safe Module, VP, link
//   kUavUp(i)       base + 3i + 1 UAV{i}_ROTOR_CMD, LOCKSTEP_ACK             sim_node
// (7667 and 7668 for the device, 7669-7671 for UAV 1, 7672-7674 for UAV 2, ... by default.)
// LOCKSTEP_CLOCK goes out on each downlink port of its group, LOCKSTEP_ACK back on the group's
// uplink port.
#pragma once

#include <string>
#include <vector>

#include "swarm_teleop/core/uav_id.hpp"

namespace swarm_teleop {
namespace links {

/// The largest UAV id of a per-UAV link or port (ids: core::UavId).
constexpr int kMaxUavId = 99999;

/// The five hardware links, plus the simulator's own device-group links: its clock (device
/// downlink) and the live operator's hand target (device uplink), and the lockstep links of
/// simulated time (docs/realtime.md, "Lockstep"): the clock that drives the participants of a
/// group (on each of its downlink ports) and their acknowledgements (on its uplink port).
enum class Link { kImu, kRotorCommand, kMocap, kHapticState, kHapticForce, kSimClock, kHandTarget,
                  kLockstepClock, kLockstepAck };

/// True for the per-UAV links (kImu, kRotorCommand, kMocap).
bool isPerUav(Link link);

/// One direction of one link group, on a multicast port of its own (see the table above).
enum class Port { kDeviceDown, kDeviceUp, kUavImu, kUavMocap, kUavUp };

/// True for the per-UAV ports (kUavImu, kUavMocap, kUavUp).
bool isPerUav(Port port);

/// The port a link's channel is on. kLockstepClock and kLockstepAck are on every downlink /
/// uplink port of their group: for them (ambiguous) std::invalid_argument; use portUrl.
Port portOf(Link link);

/// The offset of `port` of UAV `uav` (ignored for a device port) from the base port, as in the
/// table above: the two device ports, then three per UAV (0, 1, then 3 id - 1, 3 id, 3 id + 1).
/// Also the port's slot among the simulator's instances (LcmLinks).
int portOffset(Port port, core::UavId uav = core::UavId());

/// The uplink port of a group: kUavUp for a UAV (an id >= 1), kDeviceUp for the device (no UAV).
Port uplinkOf(core::UavId group);

/// The channel name of a link: "UAV{uav_id}_IMU", "UAV{uav_id}_ROTOR_CMD", "UAV{uav_id}_MOCAP",
/// "HAPTIC_STATE", "HAPTIC_FORCE", "SIM_CLOCK", "HAND_TARGET", "LOCKSTEP_CLOCK", "LOCKSTEP_ACK".
/// For a per-UAV link uav must be in [1, kMaxUavId] (else std::invalid_argument); for a device
/// link it is ignored.
std::string channelName(Link link, core::UavId uav = core::UavId());

/// An LCM subscription regex matching the channel of `link` for every UAV
/// ("UAV[1-9][0-9]*_IMU", ...), or the exact channel name for a device link.
std::string channelRegex(Link link);

/// The UAV id encoded in `channel` when it is a channel of the per-UAV `link` (the inverse of
/// channelName: canonical decimal, no leading zeros), else no UAV (id 0).
core::UavId uavIdFromChannel(const std::string& channel, Link link);

/// The channels that port `port` of UAV uav (ignored for a device port) carries:
///   kDeviceDown  HAPTIC_STATE, SIM_CLOCK, LOCKSTEP_CLOCK
///   kDeviceUp    HAPTIC_FORCE, HAND_TARGET, LOCKSTEP_ACK
///   kUavImu      UAV{i}_IMU, LOCKSTEP_CLOCK
///   kUavMocap    UAV{i}_MOCAP, LOCKSTEP_CLOCK
///   kUavUp       UAV{i}_ROTOR_CMD, LOCKSTEP_ACK
/// Throws std::invalid_argument for a per-UAV port with uav outside [1, kMaxUavId].
std::vector<std::string> channelsOnPort(Port port, core::UavId uav = core::UavId());

/// True when `channel` is a channel of any link (any UAV id): what one shared instance
/// (memq://) carries.
bool isLinkChannel(const std::string& channel);

}  // namespace links
}  // namespace swarm_teleop
