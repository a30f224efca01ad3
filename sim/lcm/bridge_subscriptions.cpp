// Subscriptions and foreign-channel counters kept for the bridge's life (bridge_subscriptions.hpp).
#include "swarm_teleop/sim/lcm/bridge_subscriptions.hpp"

#include <lcm/lcm-cpp.hpp>

namespace swarm_teleop {
namespace sim {

namespace {

void onRegexMessage(const lcm::ReceiveBuffer* rbuf, const std::string& channel,
                    BridgeSubscriptions::ChannelHandler* handler) {
  (*handler)(rbuf, channel);
}

}  // namespace

BridgeSubscriptions::~BridgeSubscriptions() {
  if (regex_sub_ != nullptr) regex_lcm_->unsubscribe(regex_sub_);
  for (const auto& s : exact_) s.first->unsubscribe(s.second);
  // The readers belong to the links, which outlive this: they must not count into foreign_ after it.
  for (const auto& f : foreign_) f.first->setForeignCounter(nullptr);
}

void BridgeSubscriptions::subscribe(links::LcmReader* reader, const std::string& channel,
                                    links::LcmReader::Handler handler) {
  handlers_.push_back(std::move(handler));
  reader->subscribe(channel, &handlers_.back());
  exact_.emplace_back(reader, channel);
}

void BridgeSubscriptions::subscribeRegex(lcm::LCM* shared, const std::string& regex, ChannelHandler handler) {
  regex_handler_ = std::move(handler);
  regex_lcm_ = shared;
  regex_sub_ = shared->subscribeFunction(regex, &onRegexMessage, &regex_handler_);
}

void BridgeSubscriptions::countForeign(links::LcmReader* reader, std::unique_ptr<links::ForeignChannels> counter) {
  reader->setForeignCounter(counter.get());
  foreign_.emplace_back(reader, std::move(counter));
}

std::uint64_t BridgeSubscriptions::foreignMessages() const {
  std::uint64_t n = 0;
  for (const auto& f : foreign_) n += f.second->count();
  return n;
}

std::string BridgeSubscriptions::lastForeignChannel() const {
  for (const auto& f : foreign_)
    if (f.second->count() > 0) return f.second->last();
  return "";
}

}  // namespace sim
}  // namespace swarm_teleop
