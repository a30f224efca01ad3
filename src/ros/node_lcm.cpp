// The LCM of a node (node_lcm.hpp).
#include "swarm_teleop/ros/node_lcm.hpp"

#include <lcm/lcm-cpp.hpp>

#include <deque>
#include <mutex>
#include <stdexcept>
#include <utility>
#include <vector>

#include "swarm_teleop/links/foreign_channels.hpp"
#include "swarm_teleop/links/lcm_urls.hpp"
#include "swarm_teleop/links/preflight.hpp"
#include "swarm_teleop/ros/loop_diagnostics.hpp"
#include "swarm_teleop/ros/params.hpp"

namespace swarm_teleop {
namespace ros_util {

namespace {

// ~lcm_url; absent or empty means $LCM_DEFAULT_URL, else the ttl=0 default.
std::string baseLcmUrl(const ros::NodeHandle& pnh) {
  std::string cli;
  if (pnh.hasParam("lcm_url") && !pnh.getParam("lcm_url", cli))
    throw ParamLoadError(pnh.resolveName("lcm_url") + ": expected a string (an LCM URL)");
  return links::resolveLcmUrl(cli);
}

// Every ForeignChannels that openLcm attached, for the process's lifetime: never destroyed, so
// that a handler never outlives its counter whatever the order in which instances close.
struct ForeignRegistry {
  std::mutex mutex;
  std::deque<std::pair<std::string, std::unique_ptr<links::ForeignChannels>>> entries;  // (url, counter)
};
ForeignRegistry& foreignRegistry() {
  static ForeignRegistry* r = new ForeignRegistry;
  return *r;
}

void countForeignTraffic(links::LcmReader& reader, const std::string& url, links::Link link, core::UavId uav_id) {
  if (link == links::Link::kLockstepClock || link == links::Link::kLockstepAck) return;  // on every port of a group
  std::unique_ptr<links::ForeignChannels> f =
      links::isMemqUrl(url) ? std::make_unique<links::ForeignChannels>(std::vector<std::string>{}, true)
                            : std::make_unique<links::ForeignChannels>(links::channelsOnPort(links::portOf(link), uav_id));
  reader.setForeignCounter(f.get());
  ForeignRegistry& r = foreignRegistry();
  {
    std::lock_guard<std::mutex> lk(r.mutex);
    r.entries.emplace_back(url, std::move(f));
  }
  registerProcessCount("foreign LCM messages", [] {
    const ForeignLcmTraffic t = foreignLcmTraffic();
    return ProcessCount{t.count, "'" + t.last_channel + "' on " + t.last_url + ", dropped"};
  });
}

}  // namespace

ForeignLcmTraffic foreignLcmTraffic() {
  ForeignRegistry& r = foreignRegistry();
  std::lock_guard<std::mutex> lk(r.mutex);
  ForeignLcmTraffic t;
  for (const auto& e : r.entries) {
    const std::uint64_t n = e.second->count();
    if (n == 0) continue;
    t.count += n;
    t.last_channel = e.second->last();
    t.last_url = e.first;
  }
  return t;
}

std::unique_ptr<links::LcmReader> openLcm(const ros::NodeHandle& pnh, links::Link link, core::UavId uav_id) {
  // The port of the link's direction: the node never sees the other UAVs', the device's or its
  // own outgoing traffic.
  const std::string url = links::linkUrl(baseLcmUrl(pnh), link, uav_id);
  auto reader = std::make_unique<links::LcmReader>(url, links::udpmModeFromEnvironment());  // throws naming the URL
  std::string err;
  const bool ok = reader->direct() ? links::lcmReaderPreflight(*reader, 1.0, &err)
                                   : links::lcmMulticastPreflight(*reader->lcmInstance(), url, 1.0, &err);
  if (!ok) throw std::runtime_error(err);
  countForeignTraffic(*reader, url, link, uav_id);
  registerProcessCount("malformed LCM datagrams", [] {
    return ProcessCount{links::lcmReaderDroppedInProcess(), "not LCM's format, or fragments of large messages: dropped"};
  });
  return reader;
}

std::unique_ptr<lcm::LCM> openLcmTx(const ros::NodeHandle& pnh, links::Port port, core::UavId uav_id) {
  const std::string url = links::portUrl(baseLcmUrl(pnh), port, uav_id);
  auto lcm = std::make_unique<lcm::LCM>(url);
  if (!lcm->good()) throw std::runtime_error("cannot open LCM on " + url);
  return lcm;
}

void subscribeLcm(links::LcmReader& lcm, const std::string& channel, LcmHandler* handler) { lcm.subscribe(channel, handler); }

int drainLcm(links::LcmReader& lcm) { return lcm.drain(); }

}  // namespace ros_util
}  // namespace swarm_teleop
