// The LCM URLs of the hardware links: the base URL a process is given, and the URL of each port
// derived from it (channels.hpp's table of ports).
//
// URL: kDefaultLcmUrl (UDP multicast, ttl=0: never leaves the host). resolveLcmUrl() gives the
// precedence command line > environment LCM_DEFAULT_URL > kDefaultLcmUrl.
//
// Each port is the base URL's port plus the port's offset; query options (?ttl=0, ...) are kept.
// memq:// (in-process) and other providers are not network-addressed: their URL is unchanged,
// and the links of one process then share ONE instance among all ports (lcm_links_pool.hpp).
#pragma once

#include <string>

#include "swarm_teleop/core/uav_id.hpp"
#include "swarm_teleop/links/channels.hpp"

namespace swarm_teleop {
namespace links {

/// The default LCM URL: UDP multicast group 239.255.76.67 port 7667 (LCM's default), ttl=0 so
/// that no packet leaves the host (or the network namespace).
constexpr const char* kDefaultLcmUrl = "udpm://239.255.76.67:7667?ttl=0";

/// The URL to use: `cli_url` when non-empty, else the environment variable LCM_DEFAULT_URL when
/// set and non-empty, else kDefaultLcmUrl.
std::string resolveLcmUrl(const std::string& cli_url);

/// True for LCM's in-process provider ("memq://..."), which needs no network.
bool isMemqUrl(const std::string& url);

/// The URL of a port derived from `base_url` (channels.hpp's table). For a udpm:// URL
/// "udpm://HOST[:PORT][?QUERY]" (PORT defaults to LCM's 7667, HOST to LCM's 239.255.76.67): the
/// port is PORT plus the port's offset, HOST and QUERY are kept verbatim
/// ("udpm://239.255.76.67:7667?ttl=0", kUavImu, 2 -> "udpm://239.255.76.67:7672?ttl=0").
/// Any other provider (memq://, file://, tcpq://, ...): `base_url` unchanged.
/// uav_id: in [1, kMaxUavId] for a per-UAV port (ignored for a device port).
/// Throws std::invalid_argument naming the URL for a PORT that is not a decimal in [1, 65535],
/// a resulting port above 65535, or a bad uav_id.
std::string portUrl(const std::string& base_url, Port port, core::UavId uav_id = core::UavId());

/// portUrl(base_url, portOf(link), uav_id): the URL to read or write `link` on.
std::string linkUrl(const std::string& base_url, Link link, core::UavId uav_id = core::UavId());

}  // namespace links
}  // namespace swarm_teleop
