// The simulator bridge's LCM subscriptions (sim_bridge.hpp, "Links"), kept for the bridge's life
// and undone with it: exact channels on the readers of the ports it reads (each handler at a
// stable address), at most one regular expression on one shared lcm::LCM (memq://: one
// subscription for every UAV's rotor commands instead of N exact ones, as LCM matches every
// message against every subscription of an instance), and a ForeignChannels counter on each
// reader (what arrives on a port that is not one of its channels: counted, dropped). The
// readers belong to the links, which outlive this: on destruction every subscription is undone
// and no reader counts into a counter of this any more.
#pragma once

#include <cstdint>
#include <deque>
#include <functional>
#include <memory>
#include <string>
#include <utility>
#include <vector>

#include "swarm_teleop/links/foreign_channels.hpp"
#include "swarm_teleop/links/lcm_reader.hpp"

namespace swarm_teleop {
namespace sim {

class BridgeSubscriptions {
 public:
  /// A handler of a regular expression: the buffer and the channel it came on.
  using ChannelHandler = std::function<void(const lcm::ReceiveBuffer*, const std::string&)>;

  BridgeSubscriptions() = default;
  ~BridgeSubscriptions();
  BridgeSubscriptions(const BridgeSubscriptions&) = delete;
  BridgeSubscriptions& operator=(const BridgeSubscriptions&) = delete;

  /// `handler` for every message on `channel` (exact) on `reader`.
  void subscribe(links::LcmReader* reader, const std::string& channel, links::LcmReader::Handler handler);
  /// `handler` for every message on a channel matching `regex` on `shared` (at most one).
  void subscribeRegex(lcm::LCM* shared, const std::string& regex, ChannelHandler handler);
  /// `reader`'s messages on channels without a handler counted in `counter`.
  void countForeign(links::LcmReader* reader, std::unique_ptr<links::ForeignChannels> counter);

  /// Foreign messages counted on every reader, and the last such channel ("" before the first).
  std::uint64_t foreignMessages() const;
  std::string lastForeignChannel() const;

 private:
  std::deque<links::LcmReader::Handler> handlers_;  // stable addresses for the readers
  std::vector<std::pair<links::LcmReader*, std::string>> exact_;
  lcm::LCM* regex_lcm_ = nullptr;
  lcm::Subscription* regex_sub_ = nullptr;
  ChannelHandler regex_handler_;
  std::vector<std::pair<links::LcmReader*, std::unique_ptr<links::ForeignChannels>>> foreign_;
};

}  // namespace sim
}  // namespace swarm_teleop
