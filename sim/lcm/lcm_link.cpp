// Channel names, URL resolution and the multicast preflight (lcm_link.hpp).
#include "swarm_teleop/sim/lcm/lcm_link.hpp"

#include <lcm/lcm-cpp.hpp>

#include <arpa/inet.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <cstdint>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <random>
#include <sstream>
#include <stdexcept>

namespace swarm_teleop {
namespace sim {
namespace lcm_link {

std::string resolveLcmUrl(const std::string& cli_url) {
  if (!cli_url.empty()) return cli_url;
  const char* env = std::getenv("LCM_DEFAULT_URL");
  if (env != nullptr && env[0] != '\0') return env;
  return kDefaultLcmUrl;
}

bool isPerUav(Link link) {
  return link == Link::kImu || link == Link::kRotorCommand || link == Link::kMocap;
}

namespace {

const char* suffix(Link link) {
  switch (link) {
    case Link::kImu: return "_IMU";
    case Link::kRotorCommand: return "_ROTOR_CMD";
    case Link::kMocap: return "_MOCAP";
    case Link::kHapticState: return "HAPTIC_STATE";
    case Link::kHapticForce: return "HAPTIC_FORCE";
  }
  return "";
}

constexpr int kMaxUavId = 99999;

}  // namespace

std::string channelName(Link link, int uav_id) {
  if (!isPerUav(link)) return suffix(link);
  if (uav_id < 1 || uav_id > kMaxUavId) {
    throw std::invalid_argument("lcm_link::channelName: uav_id = " + std::to_string(uav_id) +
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
  // A channel no one else uses: pid + a per-process counter + a random token.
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
  lcm::Subscription* sub = lcm.subscribe(channel, &Probe::onMessage, &probe);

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
      lcm.publish(channel, probe.token.data(), static_cast<unsigned>(probe.token.size()));
      next_publish = now + std::chrono::milliseconds(50);
    }
    const auto wait = std::min(end, next_publish) - Clock::now();
    const int wait_ms = static_cast<int>(std::max<long long>(
        0, std::chrono::duration_cast<std::chrono::milliseconds>(wait).count()));
    lcm.handleTimeout(std::max(1, wait_ms));
  }
  lcm.unsubscribe(sub);
  if (probe.received) return true;
  if (error) *error = failureMessage(url, timeout_s);
  return false;
}

bool lcmMulticastPreflight(const std::string& url, double timeout_s, std::string* error) {
  if (isMemqUrl(url)) return true;
  lcm::LCM lcm(url);
  return lcmMulticastPreflight(lcm, url, timeout_s, error);
}

}  // namespace lcm_link
}  // namespace sim
}  // namespace swarm_teleop
