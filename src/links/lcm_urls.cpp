// The LCM URLs of the hardware links (lcm_urls.hpp).
#include "swarm_teleop/links/lcm_urls.hpp"

#include <cstdlib>
#include <stdexcept>

namespace swarm_teleop {
namespace links {

std::string resolveLcmUrl(const std::string& cli_url) {
  if (!cli_url.empty()) return cli_url;
  const char* env = std::getenv("LCM_DEFAULT_URL");
  if (env != nullptr && env[0] != '\0') return env;
  return kDefaultLcmUrl;
}

bool isMemqUrl(const std::string& url) { return url.rfind("memq://", 0) == 0; }

namespace {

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

std::string linkUrl(const std::string& base_url, Link link, core::UavId uav_id) {
  return portUrl(base_url, portOf(link), uav_id);
}

std::string portUrl(const std::string& base_url, Port port, core::UavId uav_id) {
  if (isPerUav(port) && !uav_id.inTeam(kMaxUavId)) {
    throw std::invalid_argument("portUrl(" + base_url + "): uav_id = " + core::to_string(uav_id) +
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
                                (isPerUav(port) ? "UAV " + core::to_string(uav_id) + "'s " : std::string()) +
                                portName(port) + ") exceeds 65535");
  }
  return "udpm://" + host + ":" + std::to_string(out) + query;
}

}  // namespace links
}  // namespace swarm_teleop
