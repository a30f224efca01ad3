// The multicast preflight of the LCM links (preflight.hpp).
#include "swarm_teleop/links/preflight.hpp"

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
#include <functional>
#include <random>
#include <sstream>

#include "swarm_teleop/links/lcm_reader.hpp"
#include "swarm_teleop/links/lcm_urls.hpp"

namespace swarm_teleop {
namespace links {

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

bool lacksMulticastRoute(const std::string& url) {
  // udpm://A.B.C.D... with A.B.C.D a valid IPv4 multicast group (224.0.0.0/4).
  if (url.rfind("udpm://", 0) != 0) return false;
  std::string host = url.substr(7);
  host = host.substr(0, host.find_first_of(":?/"));
  in_addr a{};
  const bool multicast = inet_pton(AF_INET, host.c_str(), &a) == 1 && (ntohl(a.s_addr) >> 28) == 0xE;
  return multicast && multicastRouteInterface(url).empty();
}

std::string lcmMulticastFixAdvice() {
  return "run inside scripts/netns_run.sh (a private network namespace with multicast on lo), "
         "or as root `ip link set lo multicast on && ip route add 224.0.0.0/4 dev lo`, "
         "or use --lcm-url memq:// when everything runs in one process";
}

namespace {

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
  os << "; " << lcmMulticastFixAdvice();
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
  ch << kPreflightChannelPrefix << ::getpid() << "_" << counter++;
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
      if (lacksMulticastRoute(url)) {
        *error = "LCM multicast on " + url +
                 " is not routable: no route to 224.0.0.0/4 via lo (LCM could not open the "
                 "URL); " + lcmMulticastFixAdvice();
      } else {
        *error = "LCM could not be opened on " + url +
                 " (malformed URL or socket error; see LCM's message above); " + lcmMulticastFixAdvice();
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
    if (error) *error = "LCM could not be opened on " + url + " to send the preflight probe; " + lcmMulticastFixAdvice();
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

bool lcmMulticastPreflight(const std::string& url, double timeout_s, std::string* error) {
  if (isMemqUrl(url)) return true;
  lcm::LCM lcm(url);
  return lcmMulticastPreflight(lcm, url, timeout_s, error);
}

}  // namespace links
}  // namespace swarm_teleop
