// The LCM side of the hardware links (docs/architecture.md): channel names, the LCM URL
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
//   SIM_CLOCK         sim_clock_t      sim_node -> sim_clock_node (/clock)
//   HAND_TARGET       hand_target_t    operator_node -> sim_node (the simulated hand's target)
//   LOCKSTEP_CLOCK    sim_clock_t      sim_node -> every lockstep participant (every downlink port)
//   LOCKSTEP_ACK      lockstep_ack_t   every lockstep participant -> sim_node (its group's uplink port)
//
// URL: kDefaultLcmUrl (UDP multicast, ttl=0: never leaves the host). resolveLcmUrl() gives the
// precedence command line > environment LCM_DEFAULT_URL > kDefaultLcmUrl.
//
// One multicast port per direction of each wire (portUrl, LcmLinks). The real system has a
// separate wire per UAV and one USB link for the device, so no process ever sees another link's
// traffic. On one udpm port every LCM process receives every message of that port, its own
// included (multicast loopback), each a socket read and a pipe round trip in LCM's receive
// thread, only to drop most of them by channel name in user space. So the kernel does the
// filtering: each port carries one direction of one group, and a process opens a receiving
// instance only on the ports it reads (publishing alone opens no receive socket):
//   port            offset        channels                                   read by
//   kDeviceDown     base          HAPTIC_STATE, SIM_CLOCK, LOCKSTEP_CLOCK    master, sim_clock_node
//   kDeviceUp       base + 1      HAPTIC_FORCE, HAND_TARGET, LOCKSTEP_ACK    sim_node
//   kUavImu(i)      base + 3i - 1 UAV{i}_IMU, LOCKSTEP_CLOCK                 UAV i's attitude loop
//   kUavMocap(i)    base + 3i     UAV{i}_MOCAP, LOCKSTEP_CLOCK               UAV i's position loop,
//                                                                            Safe Module, VP, link
//   kUavUp(i)       base + 3i + 1 UAV{i}_ROTOR_CMD, LOCKSTEP_ACK             sim_node
// (7667 and 7668 for the device, 7669-7671 for UAV 1, 7672-7674 for UAV 2, ... by default.)
// LOCKSTEP_CLOCK goes out on each downlink port of its group, LOCKSTEP_ACK back on the group's
// uplink port. Query options (?ttl=0, ...) are kept. memq:// (in-process) and other providers are
// not network-addressed: their URL is unchanged and LcmLinks shares ONE instance among all ports.
//
// Multicast pitfall: on a host whose loopback has no multicast route, LCM's
// udpm provider opens fine and then silently receives nothing. lcmMulticastPreflight() detects
// that at start-up and says how to fix it (scripts/netns_run.sh, or a route on lo).
#pragma once

#include <memory>
#include <string>
#include <vector>

namespace lcm {
class LCM;
}

namespace swarm_teleop {
namespace links {

class LcmReader;

/// The default LCM URL: UDP multicast group 239.255.76.67 port 7667 (LCM's default), ttl=0 so
/// that no packet leaves the host (or the network namespace).
constexpr const char* kDefaultLcmUrl = "udpm://239.255.76.67:7667?ttl=0";

/// The URL to use: `cli_url` when non-empty, else the environment variable LCM_DEFAULT_URL when
/// set and non-empty, else kDefaultLcmUrl.
std::string resolveLcmUrl(const std::string& cli_url);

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

/// The uplink port of a group: kUavUp for a UAV (uav_id >= 1), kDeviceUp for the device (0).
Port uplinkOf(int uav_id);

/// The channel name of a link: "UAV{uav_id}_IMU", "UAV{uav_id}_ROTOR_CMD", "UAV{uav_id}_MOCAP",
/// "HAPTIC_STATE", "HAPTIC_FORCE", "SIM_CLOCK", "HAND_TARGET", "LOCKSTEP_CLOCK", "LOCKSTEP_ACK". uav_id is 1-based; for a per-UAV link it must be in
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

/// What to do when multicast does not work on this host (scripts/netns_run.sh, a route on lo,
/// or memq://): the advice that the preflight's messages end with.
std::string lcmMulticastFixAdvice();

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

/// The URL of a port derived from `base_url` (see the table above). For a udpm:// URL
/// "udpm://HOST[:PORT][?QUERY]" (PORT defaults to LCM's 7667, HOST to LCM's 239.255.76.67): the
/// port is PORT plus the port's offset, HOST and QUERY are kept verbatim
/// ("udpm://239.255.76.67:7667?ttl=0", kUavImu, 2 -> "udpm://239.255.76.67:7672?ttl=0").
/// Any other provider (memq://, file://, tcpq://, ...): `base_url` unchanged.
/// uav_id: 1-based, [1, 99999] for a per-UAV port (ignored for a device port).
/// Throws std::invalid_argument naming the URL for a PORT that is not a decimal in [1, 65535],
/// a resulting port above 65535, or a bad uav_id.
std::string portUrl(const std::string& base_url, Port port, int uav_id = 0);

/// portUrl(base_url, portOf(link), uav_id): the URL to read or write `link` on.
std::string linkUrl(const std::string& base_url, Link link, int uav_id = 0);

/// The LCM instances of a process, one per port (portUrl), for the simulator's side of every
/// link: it publishes on the downlink ports and reads the uplink ports. Only the uplink ports
/// receive, each through a LcmReader (reader(); lcm_reader.hpp), so that sim_node never reads
/// back its own sensor traffic and no LCM receive thread runs. Ports whose URLs coincide
/// (memq://, other non-udpm providers) share one instance, which then also receives (its reader
/// reads through it). Not thread-safe (like lcm::LCM).
class LcmLinks {
 public:
  /// Opens the device ports and UAV 1..num_uavs's ports (num_uavs in [0, 99999]), each on its
  /// portUrl(base_url, ...), one instance per distinct URL (so a single one for memq://).
  /// Throws std::invalid_argument (bad URL / num_uavs, see portUrl) or std::runtime_error naming
  /// the URL when an instance is not good().
  LcmLinks(const std::string& base_url, int num_uavs);
  /// Non-owning: every port on `shared` (which must outlive this), any uav id >= 1 accepted.
  /// For in-process tests on memq://. `label` is the URL used in messages.
  explicit LcmLinks(lcm::LCM& shared, const std::string& label = "memq://");
  ~LcmLinks();
  LcmLinks(const LcmLinks&) = delete;
  LcmLinks& operator=(const LcmLinks&) = delete;

  /// The instance of `port` (uav_id: 1-based for a per-UAV port, ignored for a device port);
  /// std::out_of_range for a UAV outside [1, numUavs()] (owning mode).
  lcm::LCM& port(Port port, int uav_id = 0);
  /// port(portOf(link), uav_id).
  lcm::LCM& forLink(Link link, int uav_id = 0);
  /// The reader of a port the simulator reads (an uplink, or the one shared instance): the
  /// port's socket read directly on udpm:// (lcm_reader.hpp). std::logic_error for a port it
  /// only writes; std::out_of_range as port().
  LcmReader& reader(Port port, int uav_id = 0);
  /// The URL of port(port, uav_id).
  const std::string& portUrl(Port port, int uav_id = 0) const;

  /// UAVs served (0 for the non-owning constructor: any id).
  int numUavs() const { return num_uavs_; }
  /// True when one instance serves every port (memq://, the non-owning constructor).
  bool shared() const { return instances_.size() == 1; }
  /// The distinct instances' URLs, the device's downlink first.
  std::vector<std::string> urls() const;
  /// The URLs of the receiving instances (the uplinks; the one instance when shared()).
  std::vector<std::string> receiveUrls() const;
  /// The receiving ports' descriptors (for poll()).
  std::vector<int> receiveFileDescriptors() const;

  /// Dispatches every message already received on any receiving port, never blocking (at most
  /// max_messages): drains each reader with data. Stops early (returning the count so far) when
  /// interrupted by a signal (EINTR). Returns the number of messages handled, or -1 on an error.
  int handleAllNonBlocking(int max_messages = 1 << 30);

  /// lcmMulticastPreflight on each receiving instance; on the first failure returns false with
  /// *error (when not null) naming that instance's URL.
  bool preflight(double timeout_s, std::string* error);

 private:
  struct Instance {
    std::string url;
    lcm::LCM* lcm = nullptr;
    bool receives = false;
    std::unique_ptr<LcmReader> reader;  // a receiving instance's reader (nullptr: publishes only)
  };
  static constexpr int kPortsPerUav = 3;
  static constexpr int kDevicePorts = 2;
  int indexFor(const std::string& url);
  int slot(Port port, int uav_id) const;  // index into port_instance_
  std::vector<std::unique_ptr<lcm::LCM>> owned_;
  std::vector<Instance> instances_;  // distinct; [0] is the device's downlink
  std::vector<int> port_instance_;   // per port slot (device ports, then 3 per UAV): index into instances_
  int num_uavs_ = 0;
  bool any_uav_ = false;             // non-owning constructor: every id on the one instance
};

}  // namespace links
}  // namespace swarm_teleop
