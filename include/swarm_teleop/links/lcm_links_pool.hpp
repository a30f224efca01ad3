// The LCM instances of the simulator's side of the links, one per port (lcm_urls.hpp's portUrl
// of channels.hpp's table): LcmLinks, below.
#pragma once

#include <memory>
#include <string>
#include <vector>

#include "swarm_teleop/core/uav_id.hpp"
#include "swarm_teleop/links/channels.hpp"
#include "swarm_teleop/links/lcm_reader.hpp"  // LcmReader, and lcm::LCM declared

namespace swarm_teleop {
namespace links {

/// The LCM instances of a process, one per port (portUrl), for the simulator's side of every
/// link: it publishes on the downlink ports and reads the uplink ports. Only the uplink ports
/// receive, each through a LcmReader (reader(); lcm_reader.hpp), so that sim_node never reads
/// back its own sensor traffic and no LCM receive thread runs. Ports whose URLs coincide
/// (memq://, other non-udpm providers) share one instance, which then also receives (its reader
/// reads through it). Not thread-safe (like lcm::LCM).
class LcmLinks {
 public:
  /// Opens the device ports and UAV 1..num_uavs's ports (num_uavs in [0, kMaxUavId]), each on
  /// its portUrl(base_url, ...), one instance per distinct URL (so a single one for memq://).
  /// Throws std::invalid_argument (bad URL / num_uavs, see portUrl) or std::runtime_error naming
  /// the URL when an instance is not good().
  LcmLinks(const std::string& base_url, int num_uavs);
  /// Non-owning: every port on `shared` (which must outlive this), any uav id >= 1 accepted.
  /// For in-process tests on memq://. `label` is the URL used in messages.
  explicit LcmLinks(lcm::LCM& shared, const std::string& label = "memq://");
  ~LcmLinks();
  LcmLinks(const LcmLinks&) = delete;
  LcmLinks& operator=(const LcmLinks&) = delete;

  /// The instance of `port` (uav_id: for a per-UAV port; ignored for a device port);
  /// std::out_of_range for a UAV outside [1, numUavs()] (owning mode).
  lcm::LCM& port(Port port, core::UavId uav_id = core::UavId());
  /// port(portOf(link), uav_id).
  lcm::LCM& forLink(Link link, core::UavId uav_id = core::UavId());
  /// The reader of a port the simulator reads (an uplink, or the one shared instance): the
  /// port's socket read directly on udpm:// (lcm_reader.hpp). std::logic_error for a port it
  /// only writes; std::out_of_range as port().
  LcmReader& reader(Port port, core::UavId uav_id = core::UavId());
  /// The URL of port(port, uav_id).
  const std::string& portUrl(Port port, core::UavId uav_id = core::UavId()) const;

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
  int indexFor(const std::string& url);
  // The index into instances_ of port(port, uav_id); `who` names the caller in its error.
  std::size_t instanceOf(Port port, core::UavId uav_id, const char* who) const;
  std::vector<std::unique_ptr<lcm::LCM>> owned_;
  std::vector<Instance> instances_;  // distinct; [0] is the device's downlink
  std::vector<int> port_instance_;   // by portOffset(port, uav): index into instances_
  int num_uavs_ = 0;
  bool any_uav_ = false;             // non-owning constructor: every id on the one instance
};

}  // namespace links
}  // namespace swarm_teleop
