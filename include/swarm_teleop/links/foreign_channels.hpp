// Traffic on an LCM port that does not belong to it: counted and dropped (docs/reliability.md,
// "Security posture").
//
// Each multicast port carries a fixed set of channels (channels.hpp's table, channelsOnPort):
// UAV 2's IMU downlink carries UAV2_IMU and LOCKSTEP_CLOCK, and nothing else. A datagram on any
// other channel there comes from a misconfigured or unexpected sender: another flight on the
// same port range, a tool publishing on the wrong port, or an attacker on the network. LCM
// itself drops a message that no handler subscribes to, silently; a ForeignChannels counts it
// first (given every message without a handler by LcmReader::setForeignCounter, or subscribed
// to every channel of an lcm::LCM by subscribeForeignChannels), and remembers the last such
// channel, so that a diagnostic can name it. Nothing else happens to the message: it
// never reaches a decoder, a controller or the motors. Not counted: the multicast preflight's
// probe channels (SWARM_TELEOP_PREFLIGHT_*) and LCM_SELF_TEST, which LCM's udpm provider sends
// when an instance opens its receive socket (so every reader of a port hears each newcomer's).
//
// Threads: check() runs in the thread that handles the instance (the node's loop); count() and
// last() may be read from any thread (the diagnostics thread).
#pragma once

#include <atomic>
#include <cstdint>
#include <mutex>
#include <string>
#include <vector>

#include "swarm_teleop/links/channels.hpp"

namespace lcm {
class LCM;
class Subscription;
}

namespace swarm_teleop {
namespace links {

class ForeignChannels {
 public:
  /// Expected: exactly the channels `expected`; with any_link_channel, every link channel
  /// instead (isLinkChannel), for an instance that serves every port (memq://).
  explicit ForeignChannels(std::vector<std::string> expected, bool any_link_channel = false);
  ForeignChannels(const ForeignChannels&) = delete;
  ForeignChannels& operator=(const ForeignChannels&) = delete;

  /// False for an expected channel (or a preflight probe); true for a foreign one, which is
  /// counted and remembered.
  bool check(const std::string& channel);
  std::uint64_t count() const { return count_.load(std::memory_order_relaxed); }
  /// The last foreign channel seen ("" before the first).
  std::string last() const;

 private:
  bool any_link_ = false;
  std::vector<std::string> expected_;
  std::atomic<std::uint64_t> count_{0};
  mutable std::mutex last_mutex_;  // taken on the foreign path only
  std::string last_;
};

/// Subscribes `counter` (which must outlive the subscription) to every channel of `lcm`
/// (regex ".*"). Returns LCM's subscription (for unsubscribe), nullptr on failure.
lcm::Subscription* subscribeForeignChannels(lcm::LCM& lcm, ForeignChannels* counter);

}  // namespace links
}  // namespace swarm_teleop
