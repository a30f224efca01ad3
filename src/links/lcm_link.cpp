// Channel names, URL resolution and the multicast preflight (lcm_link.hpp).
#include "swarm_teleop/links/lcm_link.hpp"

#include "swarm_teleop/links/lcm_reader.hpp"

#include <lcm/lcm-cpp.hpp>

#include <arpa/inet.h>
#include <poll.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <cerrno>
#include <climits>
#include <chrono>
#include <cmath>
#include <cstdint>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <functional>
#include <random>
#include <sstream>
#include <stdexcept>

namespace swarm_teleop {
namespace links {

std::string resolveLcmUrl(const std::string& cli_url) {
  if (!cli_url.empty()) return cli_url;
  const char* env = std::getenv("LCM_DEFAULT_URL");
  if (env != nullptr && env[0] != '\0') return env;
  return kDefaultLcmUrl;
}

bool isPerUav(Link link) {
  return link == Link::kImu || link == Link::kRotorCommand || link == Link::kMocap;
}

bool isPerUav(Port port) { return port == Port::kUavImu || port == Port::kUavMocap || port == Port::kUavUp; }

Port portOf(Link link) {
  switch (link) {
    case Link::kImu: return Port::kUavImu;
    case Link::kMocap: return Port::kUavMocap;
    case Link::kRotorCommand: return Port::kUavUp;
    case Link::kHapticState:
    case Link::kSimClock: return Port::kDeviceDown;
    case Link::kHapticForce:
    case Link::kHandTarget: return Port::kDeviceUp;
    case Link::kLockstepClock:
    case Link::kLockstepAck: break;
  }
  throw std::invalid_argument("links::portOf: " + channelName(link) +
                              " is on every downlink (LOCKSTEP_CLOCK) / uplink (LOCKSTEP_ACK) port of its "
                              "group: name the port (portUrl)");
}

Port uplinkOf(int uav_id) { return uav_id >= 1 ? Port::kUavUp : Port::kDeviceUp; }

namespace {

const char* suffix(Link link) {
  switch (link) {
    case Link::kImu: return "_IMU";
    case Link::kRotorCommand: return "_ROTOR_CMD";
    case Link::kMocap: return "_MOCAP";
    case Link::kHapticState: return "HAPTIC_STATE";
    case Link::kHapticForce: return "HAPTIC_FORCE";
    case Link::kSimClock: return "SIM_CLOCK";
    case Link::kHandTarget: return "HAND_TARGET";
    case Link::kLockstepClock: return "LOCKSTEP_CLOCK";
    case Link::kLockstepAck: return "LOCKSTEP_ACK";
  }
  return "";
}

constexpr int kMaxUavId = 99999;

}  // namespace

std::string channelName(Link link, int uav_id) {
  if (!isPerUav(link)) return suffix(link);
  if (uav_id < 1 || uav_id > kMaxUavId) {
    throw std::invalid_argument("links::channelName: uav_id = " + std::to_string(uav_id) +
                                " is out of range [1, " + std::to_string(kMaxUavId) + "]");
  }
  return "UAV" + std::to_string(uav_id) + suffix(link);
}

std::string channelRegex(Link link) {
  if (!isPerUav(link)) return suffix(link);
  return std::string("UAV[1-9][0-9]*") + suffix(link);
}

int uavIdFromChannel(const std::string& channel, Link link) {
  if (!isPerUav(link)) return 0;
  const std::string suf = suffix(link);
  if (channel.size() <= 3 + suf.size() || channel.compare(0, 3, "UAV") != 0 ||
      channel.compare(channel.size() - suf.size(), suf.size(), suf) != 0) {
    return 0;
  }
  const std::string digits = channel.substr(3, channel.size() - 3 - suf.size());
  if (digits.empty() || digits.size() > 5 || digits[0] == '0') return 0;
  int id = 0;
  for (char c : digits) {
    if (c < '0' || c > '9') return 0;
    id = id * 10 + (c - '0');
  }
  return id;
}

bool isMemqUrl(const std::string& url) { return url.rfind("memq://", 0) == 0; }

std::string multicastRouteInterface(const std::string& url) {
  // udpm://A.B.C.D:PORT?opts -> A.B.C.D
  if (url.rfind("udpm://", 0) != 0) return "";
  std::string host = url.substr(7);
  host = host.substr(0, host.find_first_of(":?/"));
  in_addr group{};
  if (inet_pton(AF_INET, host.c_str(), &group) != 1) return "";
  // /proc/net/route: Iface Destination Gateway Flags RefCnt Use Metric Mask ...; Destination
  // and Mask are the in-memory (network order) words printed in hex, so compare them with
  // group.s_addr as it is. Longest-prefix match among up routes (flag RTF_UP = 1).
  std::ifstream in("/proc/net/route");
  std::string line, best_iface;
  int best_len = -1;
  std::getline(in, line);  // header
  while (std::getline(in, line)) {
    std::istringstream ls(line);
    std::string iface, dest_hex, gw_hex, flags_hex, refcnt, use, metric, mask_hex;
    if (!(ls >> iface >> dest_hex >> gw_hex >> flags_hex >> refcnt >> use >> metric >> mask_hex)) {
      continue;
    }
    const std::uint32_t dest = static_cast<std::uint32_t>(std::strtoul(dest_hex.c_str(), nullptr, 16));
    const std::uint32_t mask = static_cast<std::uint32_t>(std::strtoul(mask_hex.c_str(), nullptr, 16));
    const unsigned flags = static_cast<unsigned>(std::strtoul(flags_hex.c_str(), nullptr, 16));
    if ((flags & 1u) == 0u || (group.s_addr & mask) != dest) continue;
    const int len = __builtin_popcount(mask);
    if (len > best_len) {
      best_len = len;
      best_iface = iface;
    }
  }
  return best_iface;
}

namespace {

// udpm://A.B.C.D... with A.B.C.D a valid IPv4 multicast group (224.0.0.0/4).
bool isMulticastUdpmUrl(const std::string& url) {
  if (url.rfind("udpm://", 0) != 0) return false;
  std::string host = url.substr(7);
  host = host.substr(0, host.find_first_of(":?/"));
  in_addr a{};
  return inet_pton(AF_INET, host.c_str(), &a) == 1 && (ntohl(a.s_addr) >> 28) == 0xE;
}

struct Probe {
  std::string token;
  bool received = false;
  void onMessage(const lcm::ReceiveBuffer* rbuf, const std::string& /*channel*/) {
    if (rbuf->data_size == token.size() &&
        std::memcmp(rbuf->data, token.data(), token.size()) == 0) {
      received = true;
    }
  }
};

std::string fixAdvice() {
  return "run inside scripts/netns_run.sh (a private network namespace with multicast on lo), "
         "or as root `ip link set lo multicast on && ip route add 224.0.0.0/4 dev lo`, "
         "or use --lcm-url memq:// when everything runs in one process";
}

std::string failureMessage(const std::string& url, double timeout_s) {
  std::ostringstream os;
  if (url.rfind("udpm://", 0) != 0) {
    os << "LCM on " << url << " did not deliver its own probe message within " << timeout_s
       << " s; check the provider URL";
    return os.str();
  }
  const std::string iface = multicastRouteInterface(url);
  os << "LCM multicast on " << url << " is not routable: ";
  if (iface.empty()) {
    os << "no route to 224.0.0.0/4 via lo (no route at all for the group)";
  } else if (iface == "lo") {
    os << "a route to the group via lo exists but the probe was not received within "
       << timeout_s << " s (is `ip link set lo multicast on` set? a firewall dropping UDP?)";
  } else {
    os << "no route to 224.0.0.0/4 via lo (the group is routed via " << iface
       << ", where multicast loopback does not work here)";
  }
  os << "; " << fixAdvice();
  return os.str();
}

// The probe's transport: subscribe (returns a handle), publish, handle for up to ms, unsubscribe.
struct ProbeOps {
  std::function<void*(const std::string&, Probe*)> subscribe;
  std::function<void(const std::string&, const std::string&)> publish;
  std::function<void(int)> handle;
  std::function<void(const std::string&, void*)> unsubscribe;
};

// Publishes a random token every 50 ms on a channel no one else uses (pid + a per-process
// counter) and handles until it comes back or timeout_s passes.
bool runProbe(const ProbeOps& ops, double timeout_s) {
  static std::atomic<unsigned> counter{0};
  std::random_device rd;
  std::mt19937_64 rng((static_cast<std::uint64_t>(rd()) << 32) ^ rd() ^
                      static_cast<std::uint64_t>(
                          std::chrono::steady_clock::now().time_since_epoch().count()));
  std::ostringstream ch, tok;
  ch << "SWARM_TELEOP_PREFLIGHT_" << ::getpid() << "_" << counter++;
  tok << std::hex << rng() << rng();
  Probe probe;
  probe.token = tok.str();
  const std::string channel = ch.str();
  void* sub = ops.subscribe(channel, &probe);

  using Clock = std::chrono::steady_clock;
  const auto start = Clock::now();
  const auto end = start + std::chrono::duration_cast<Clock::duration>(
                               std::chrono::duration<double>(timeout_s));
  auto next_publish = start;
  while (!probe.received) {
    const auto now = Clock::now();
    if (now >= end) break;
    if (now >= next_publish) {
      // A failing publish (ENETUNREACH without a route) is not fatal: keep probing until the
      // timeout, the message is worded from the route table afterwards.
      ops.publish(channel, probe.token);
      next_publish = now + std::chrono::milliseconds(50);
    }
    const auto wait = std::min(end, next_publish) - Clock::now();
    const int wait_ms = static_cast<int>(std::max<long long>(
        0, std::chrono::duration_cast<std::chrono::milliseconds>(wait).count()));
    ops.handle(std::max(1, wait_ms));
  }
  ops.unsubscribe(channel, sub);
  return probe.received;
}

}  // namespace

bool lcmMulticastPreflight(lcm::LCM& lcm, const std::string& url, double timeout_s,
                           std::string* error) {
  if (isMemqUrl(url)) return true;
  if (!(timeout_s > 0.0) || !std::isfinite(timeout_s)) {
    if (error) *error = "lcmMulticastPreflight: timeout_s must be finite and > 0";
    return false;
  }
  if (!lcm.good()) {
    if (error) {
      // LCM's udpm provider refuses to open without a multicast route (and prints its own
      // advice); say so in this project's terms.
      if (isMulticastUdpmUrl(url) && multicastRouteInterface(url).empty()) {
        *error = "LCM multicast on " + url +
                 " is not routable: no route to 224.0.0.0/4 via lo (LCM could not open the "
                 "URL); " + fixAdvice();
      } else {
        *error = "LCM could not be opened on " + url +
                 " (malformed URL or socket error; see LCM's message above); " + fixAdvice();
      }
    }
    return false;
  }
  const ProbeOps ops{
      [&lcm](const std::string& ch, Probe* p) { return static_cast<void*>(lcm.subscribe(ch, &Probe::onMessage, p)); },
      [&lcm](const std::string& ch, const std::string& token) {
        lcm.publish(ch, token.data(), static_cast<unsigned>(token.size()));
      },
      [&lcm](int ms) { lcm.handleTimeout(ms); },
      [&lcm](const std::string&, void* sub) { lcm.unsubscribe(static_cast<lcm::Subscription*>(sub)); }};
  if (runProbe(ops, timeout_s)) return true;
  if (error) *error = failureMessage(url, timeout_s);
  return false;
}

bool lcmReaderPreflight(LcmReader& reader, double timeout_s, std::string* error) {
  const std::string& url = reader.url();
  if (!reader.direct()) {
    if (isMemqUrl(url)) return true;
    if (error) *error = "lcmReaderPreflight: " + url + " is not a udpm:// URL: nothing to check";
    return false;
  }
  if (!(timeout_s > 0.0) || !std::isfinite(timeout_s)) {
    if (error) *error = "lcmReaderPreflight: timeout_s must be finite and > 0";
    return false;
  }
  lcm::LCM tx(url);  // sends only: no receive socket, no receive thread
  if (!tx.good()) {
    if (error) *error = "LCM could not be opened on " + url + " to send the preflight probe; " + fixAdvice();
    return false;
  }
  LcmReader::Handler handler;
  const ProbeOps ops{
      [&reader, &handler](const std::string& ch, Probe* p) {
        handler = [p](const lcm::ReceiveBuffer* rb) { p->onMessage(rb, std::string()); };
        reader.subscribe(ch, &handler);
        return static_cast<void*>(&handler);
      },
      [&tx](const std::string& ch, const std::string& token) {
        tx.publish(ch, token.data(), static_cast<unsigned>(token.size()));
      },
      [&reader](int ms) { reader.handleTimeout(ms); },
      [&reader](const std::string& ch, void*) { reader.unsubscribe(ch); }};
  if (runProbe(ops, timeout_s)) return true;
  if (error) *error = failureMessage(url, timeout_s);
  return false;
}

std::string lcmMulticastFixAdvice() { return fixAdvice(); }

bool lcmMulticastPreflight(const std::string& url, double timeout_s, std::string* error) {
  if (isMemqUrl(url)) return true;
  lcm::LCM lcm(url);
  return lcmMulticastPreflight(lcm, url, timeout_s, error);
}

// ---------------------------------------------------------------- per-link URLs

namespace {

// The port's offset from the base port (lcm_link.hpp's table).
int portOffset(Port port, int uav_id) {
  switch (port) {
    case Port::kDeviceDown: return 0;
    case Port::kDeviceUp: return 1;
    case Port::kUavImu: return 3 * uav_id - 1;
    case Port::kUavMocap: return 3 * uav_id;
    case Port::kUavUp: return 3 * uav_id + 1;
  }
  return 0;
}

const char* portName(Port port) {
  switch (port) {
    case Port::kDeviceDown: return "device downlink";
    case Port::kDeviceUp: return "device uplink";
    case Port::kUavImu: return "IMU downlink";
    case Port::kUavMocap: return "mocap downlink";
    case Port::kUavUp: return "uplink";
  }
  return "";
}

}  // namespace

std::string linkUrl(const std::string& base_url, Link link, int uav_id) {
  return portUrl(base_url, portOf(link), uav_id);
}

std::string portUrl(const std::string& base_url, Port port, int uav_id) {
  if (isPerUav(port) && (uav_id < 1 || uav_id > kMaxUavId)) {
    throw std::invalid_argument("portUrl(" + base_url + "): uav_id = " + std::to_string(uav_id) +
                                " is out of range [1, " + std::to_string(kMaxUavId) + "]");
  }
  const int offset = portOffset(port, uav_id);
  // Only udpm is addressed by a port; every other provider keeps its URL (memq: one in-process
  // bus, which the links must share to talk at all).
  if (base_url.rfind("udpm://", 0) != 0) return base_url;
  const std::string rest = base_url.substr(7);
  const std::size_t q = rest.find('?');
  const std::string addr = rest.substr(0, q);                      // HOST[:PORT]
  const std::string query = q == std::string::npos ? "" : rest.substr(q);  // "?ttl=0..." or ""
  const std::size_t colon = addr.rfind(':');
  std::string host = colon == std::string::npos ? addr : addr.substr(0, colon);
  long base_port = 7667;  // LCM's default when the URL gives none
  if (colon != std::string::npos) {
    const std::string digits = addr.substr(colon + 1);
    bool ok = !digits.empty() && digits.size() <= 5;
    for (char c : digits) ok = ok && c >= '0' && c <= '9';
    base_port = ok ? std::strtol(digits.c_str(), nullptr, 10) : -1;
    if (!ok || base_port < 1 || base_port > 65535) {
      throw std::invalid_argument("links::portUrl: bad port '" + digits + "' in LCM URL " +
                                  base_url + " (expected udpm://GROUP:PORT[?options], PORT in [1, 65535])");
    }
  }
  if (host.find('/') != std::string::npos) {
    throw std::invalid_argument("links::portUrl: malformed LCM URL " + base_url +
                                " (expected udpm://GROUP:PORT[?options])");
  }
  if (host.empty()) host = "239.255.76.67";  // LCM's default group
  const long out = base_port + offset;
  if (out > 65535) {
    throw std::invalid_argument("links::portUrl: LCM URL " + base_url + ": port " +
                                std::to_string(base_port) + " + " + std::to_string(offset) + " (" +
                                (isPerUav(port) ? "UAV " + std::to_string(uav_id) + "'s " : std::string()) +
                                portName(port) + ") exceeds 65535");
  }
  return "udpm://" + host + ":" + std::to_string(out) + query;
}

// ---------------------------------------------------------------- LcmLinks

int LcmLinks::indexFor(const std::string& url) {
  for (std::size_t k = 0; k < instances_.size(); ++k) {
    if (instances_[k].url == url) return static_cast<int>(k);
  }
  auto inst = std::make_unique<lcm::LCM>(url);
  if (!inst->good()) {
    std::string why;
    if (isMulticastUdpmUrl(url) && multicastRouteInterface(url).empty()) {
      why = " (no multicast route: " + fixAdvice() + ")";
    }
    throw std::runtime_error("LCM could not be opened on " + url + why);
  }
  instances_.push_back({url, inst.get(), false, nullptr});
  owned_.push_back(std::move(inst));
  return static_cast<int>(instances_.size()) - 1;
}

int LcmLinks::slot(Port port, int uav_id) const {
  switch (port) {
    case Port::kDeviceDown: return 0;
    case Port::kDeviceUp: return 1;
    case Port::kUavImu: return kDevicePorts + kPortsPerUav * (uav_id - 1);
    case Port::kUavMocap: return kDevicePorts + kPortsPerUav * (uav_id - 1) + 1;
    case Port::kUavUp: return kDevicePorts + kPortsPerUav * (uav_id - 1) + 2;
  }
  return 0;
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
  for (int i = 1; i <= num_uavs; ++i) {
    urls.emplace_back(links::portUrl(base_url, Port::kUavImu, i), false);
    urls.emplace_back(links::portUrl(base_url, Port::kUavMocap, i), false);
    urls.emplace_back(links::portUrl(base_url, Port::kUavUp, i), true);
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

lcm::LCM& LcmLinks::port(Port port, int uav_id) {
  if (any_uav_ && (!isPerUav(port) || uav_id >= 1)) return *instances_[0].lcm;
  if (isPerUav(port) && (uav_id < 1 || uav_id > num_uavs_)) {
    throw std::out_of_range("LcmLinks::port: uav id = " + std::to_string(uav_id) + " is out of range [1, " +
                            std::to_string(num_uavs_) + "]");
  }
  return *instances_[static_cast<std::size_t>(port_instance_[static_cast<std::size_t>(slot(port, uav_id))])].lcm;
}

lcm::LCM& LcmLinks::forLink(Link link, int uav_id) { return port(portOf(link), uav_id); }

LcmReader& LcmLinks::reader(Port port, int uav_id) {
  const lcm::LCM& l = this->port(port, uav_id);  // checks the id
  for (Instance& i : instances_) {
    if (i.lcm == &l && i.reader) return *i.reader;
  }
  throw std::logic_error("LcmLinks::reader: " + portUrl(port, uav_id) + " is a port the simulator writes, not reads");
}

const std::string& LcmLinks::portUrl(Port port, int uav_id) const {
  if (any_uav_ && (!isPerUav(port) || uav_id >= 1)) return instances_[0].url;
  if (isPerUav(port) && (uav_id < 1 || uav_id > num_uavs_)) {
    throw std::out_of_range("LcmLinks::portUrl: uav id = " + std::to_string(uav_id) + " is out of range [1, " +
                            std::to_string(num_uavs_) + "]");
  }
  return instances_[static_cast<std::size_t>(port_instance_[static_cast<std::size_t>(slot(port, uav_id))])].url;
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
