// The LCM instances of the simulator's side of the links (lcm_links_pool.hpp).
#include "swarm_teleop/links/lcm_links_pool.hpp"

#include <lcm/lcm-cpp.hpp>

#include <poll.h>

#include <cerrno>
#include <stdexcept>
#include <utility>

#include "swarm_teleop/links/lcm_reader.hpp"
#include "swarm_teleop/links/lcm_urls.hpp"
#include "swarm_teleop/links/preflight.hpp"

namespace swarm_teleop {
namespace links {

int LcmLinks::indexFor(const std::string& url) {
  for (std::size_t k = 0; k < instances_.size(); ++k) {
    if (instances_[k].url == url) return static_cast<int>(k);
  }
  auto inst = std::make_unique<lcm::LCM>(url);
  if (!inst->good()) {
    std::string why;
    if (lacksMulticastRoute(url)) {
      why = " (no multicast route: " + lcmMulticastFixAdvice() + ")";
    }
    throw std::runtime_error("LCM could not be opened on " + url + why);
  }
  instances_.push_back({url, inst.get(), false, nullptr});
  owned_.push_back(std::move(inst));
  return static_cast<int>(instances_.size()) - 1;
}

LcmLinks::LcmLinks(const std::string& base_url, int num_uavs) : num_uavs_(num_uavs) {
  if (num_uavs < 0 || num_uavs > kMaxUavId) {
    throw std::invalid_argument("LcmLinks(" + base_url + "): num_uavs = " + std::to_string(num_uavs) +
                                " is out of range [0, " + std::to_string(kMaxUavId) + "]");
  }
  // All URLs first (a bad URL throws before anything is opened), then the instances.
  std::vector<std::pair<std::string, bool>> urls;  // per slot: URL, read by the simulator
  urls.emplace_back(links::portUrl(base_url, Port::kDeviceDown), false);
  urls.emplace_back(links::portUrl(base_url, Port::kDeviceUp), true);
  for (int i = 0; i < num_uavs; ++i) {
    const core::UavId uav = core::UavId::ofIndex(i);
    urls.emplace_back(links::portUrl(base_url, Port::kUavImu, uav), false);
    urls.emplace_back(links::portUrl(base_url, Port::kUavMocap, uav), false);
    urls.emplace_back(links::portUrl(base_url, Port::kUavUp, uav), true);
  }
  for (const auto& u : urls) {
    const int k = indexFor(u.first);
    port_instance_.push_back(k);
    instances_[static_cast<std::size_t>(k)].receives |= u.second;
  }
  if (instances_.size() == 1) instances_[0].receives = true;
  // The receiving side: a reader of the port's socket (lcm_reader.hpp) on a udpm port of its
  // own, so that the lcm::LCM, which only publishes, never starts a receive thread; the port's
  // own instance when all ports share one (memq://) or LCM's receive thread is asked for.
  const bool through_lcm = instances_.size() == 1 || udpmModeFromEnvironment() == LcmReader::Udpm::kThroughLcm;
  for (Instance& inst : instances_) {
    if (!inst.receives) continue;
    inst.reader = through_lcm ? std::make_unique<LcmReader>(*inst.lcm, inst.url) : std::make_unique<LcmReader>(inst.url);
  }
}

LcmLinks::LcmLinks(lcm::LCM& shared, const std::string& label) : num_uavs_(0), any_uav_(true) {
  instances_.push_back({label, &shared, true, std::make_unique<LcmReader>(shared, label)});
}

LcmLinks::~LcmLinks() = default;

std::size_t LcmLinks::instanceOf(Port port, core::UavId uav_id, const char* who) const {
  if (any_uav_ && (!isPerUav(port) || uav_id.isUav())) return 0;
  if (isPerUav(port) && !uav_id.inTeam(num_uavs_)) {
    throw std::out_of_range(std::string("LcmLinks::") + who + ": uav id = " + core::to_string(uav_id) +
                            " is out of range [1, " + std::to_string(num_uavs_) + "]");
  }
  return static_cast<std::size_t>(port_instance_[static_cast<std::size_t>(portOffset(port, uav_id))]);
}

lcm::LCM& LcmLinks::port(Port port, core::UavId uav_id) { return *instances_[instanceOf(port, uav_id, "port")].lcm; }

lcm::LCM& LcmLinks::forLink(Link link, core::UavId uav_id) { return port(portOf(link), uav_id); }

LcmReader& LcmLinks::reader(Port port, core::UavId uav_id) {
  const lcm::LCM& l = this->port(port, uav_id);  // checks the id
  for (Instance& i : instances_) {
    if (i.lcm == &l && i.reader) return *i.reader;
  }
  throw std::logic_error("LcmLinks::reader: " + portUrl(port, uav_id) + " is a port the simulator writes, not reads");
}

const std::string& LcmLinks::portUrl(Port port, core::UavId uav_id) const {
  return instances_[instanceOf(port, uav_id, "portUrl")].url;
}

std::vector<std::string> LcmLinks::urls() const {
  std::vector<std::string> out;
  for (const Instance& i : instances_) out.push_back(i.url);
  return out;
}

std::vector<std::string> LcmLinks::receiveUrls() const {
  std::vector<std::string> out;
  for (const Instance& i : instances_) {
    if (i.receives) out.push_back(i.url);
  }
  return out;
}

std::vector<int> LcmLinks::receiveFileDescriptors() const {
  std::vector<int> out;
  for (const Instance& i : instances_) {
    if (i.reader) out.push_back(i.reader->fileno());
  }
  return out;
}

int LcmLinks::handleAllNonBlocking(int max_messages) {
  int n = 0;
  if (instances_.size() == 1) return instances_[0].reader->drain(max_messages);
  // Several receiving ports: one poll() tells which have data, so that an idle link costs
  // nothing (a read of each would be one system call per port per call, i.e. per event at
  // 3 kHz in sim_node). A fixed small array: no allocation per call (beyond 64 the remaining
  // ports are polled in the next batch).
  constexpr std::size_t kBatch = 64;
  pollfd pfd[kBatch];
  LcmReader* rd[kBatch];
  std::size_t k = 0;
  bool interrupted = false;
  const auto flush = [&]() -> bool {
    if (k == 0) return true;
    const int r = ::poll(pfd, static_cast<nfds_t>(k), 0);
    const std::size_t count = k;
    k = 0;
    if (r < 0) {
      interrupted = errno == EINTR;
      return interrupted;
    }
    for (std::size_t j = 0; j < count && r > 0 && n < max_messages; ++j) {
      if ((pfd[j].revents & (POLLIN | POLLERR | POLLHUP)) == 0) continue;
      const int got = rd[j]->drain(max_messages - n);
      if (got < 0) return false;
      n += got;
    }
    return true;
  };
  for (Instance& i : instances_) {
    if (!i.reader || interrupted || n >= max_messages) continue;
    pfd[k] = pollfd{i.reader->fileno(), POLLIN, 0};
    rd[k++] = i.reader.get();
    if (k == kBatch && !flush()) return -1;
  }
  if (!flush()) return -1;
  return n;
}

bool LcmLinks::preflight(double timeout_s, std::string* error) {
  for (Instance& inst : instances_) {
    if (!inst.receives) continue;  // a preflight subscribes: it would open the receive side
    std::string err;
    const bool ok = inst.reader && inst.reader->direct() ? lcmReaderPreflight(*inst.reader, timeout_s, &err)
                                                         : lcmMulticastPreflight(*inst.lcm, inst.url, timeout_s, &err);
    if (!ok) {
      if (error) {
        // The preflight's messages name the URL already; make sure a caller's wording does too.
        *error = err.find(inst.url) == std::string::npos ? "LCM link " + inst.url + ": " + err : err;
      }
      return false;
    }
  }
  return true;
}

}  // namespace links
}  // namespace swarm_teleop
