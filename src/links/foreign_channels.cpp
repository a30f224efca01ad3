// Traffic on an LCM port that does not belong to it (foreign_channels.hpp).
#include "swarm_teleop/links/foreign_channels.hpp"

#include <lcm/lcm-cpp.hpp>

#include <algorithm>
#include <utility>

#include "swarm_teleop/links/preflight.hpp"

namespace swarm_teleop {
namespace links {

namespace {
// LCM's udpm provider sends one message on this channel when an instance opens its receive
// socket (its own self-test); every other reader of the port receives it too.
constexpr const char* kLcmSelfTest = "LCM_SELF_TEST";
}  // namespace

ForeignChannels::ForeignChannels(std::vector<std::string> expected, bool any_link_channel)
    : any_link_(any_link_channel), expected_(std::move(expected)) {}

bool ForeignChannels::check(const std::string& channel) {
  if (any_link_ ? isLinkChannel(channel)
                : std::find(expected_.begin(), expected_.end(), channel) != expected_.end())
    return false;
  if (channel.rfind(kPreflightChannelPrefix, 0) == 0 || channel == kLcmSelfTest) return false;
  count_.fetch_add(1, std::memory_order_relaxed);
  std::lock_guard<std::mutex> lk(last_mutex_);
  last_ = channel;
  return true;
}

std::string ForeignChannels::last() const {
  std::lock_guard<std::mutex> lk(last_mutex_);
  return last_;
}

lcm::Subscription* subscribeForeignChannels(lcm::LCM& lcm, ForeignChannels* counter) {
  return lcm.subscribeFunction(
      ".*", +[](const lcm::ReceiveBuffer*, const std::string& channel, ForeignChannels* c) { (void)c->check(channel); },
      counter);
}

}  // namespace links
}  // namespace swarm_teleop
