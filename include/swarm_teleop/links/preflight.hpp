// The multicast preflight of the LCM links: does LCM on a URL deliver a process's own messages?
//
// Multicast pitfall: on a host whose loopback has no multicast route, LCM's udpm provider opens
// fine and then silently receives nothing. lcmMulticastPreflight() detects that at start-up and
// says how to fix it (scripts/netns_run.sh, or a route on lo): it publishes a probe (a random
// token) on a channel of its own (kPreflightChannelPrefix<pid>_<n>) and waits to receive it.
// memq:// URLs pass at once (in-process, no network).
#pragma once

#include <string>

#include "swarm_teleop/links/lcm_reader.hpp"  // LcmReader, and lcm::LCM declared

namespace swarm_teleop {
namespace links {

/// The prefix of the preflight's probe channels ("SWARM_TELEOP_PREFLIGHT_<pid>_<n>").
constexpr const char* kPreflightChannelPrefix = "SWARM_TELEOP_PREFLIGHT_";

/// What to do when multicast does not work on this host (scripts/netns_run.sh, a route on lo,
/// or memq://): the advice that the preflight's messages end with.
std::string lcmMulticastFixAdvice();

/// The multicast route the kernel would use for the group of a udpm:// URL, read from
/// /proc/net/route: the interface name ("lo", "eth0", ...) or "" when there is no route (or the
/// URL is not udpm). Used to word the preflight's error message.
std::string multicastRouteInterface(const std::string& url);

/// True when `url` is udpm:// on an IPv4 multicast group (224.0.0.0/4) to which this host has
/// no route at all (multicastRouteInterface is ""): LCM's udpm provider then refuses to open.
bool lacksMulticastRoute(const std::string& url);

/// Checks that LCM on `url` delivers a process's own messages: opens an LCM instance on `url`,
/// publishes a probe (a random token) on a unique channel every 50 ms and waits up to
/// `timeout_s` [s] (> 0) to receive it on the same instance. memq:// URLs pass immediately.
/// On failure returns false and, when `error` is not null, sets it to a message that names the
/// URL and says what to do, e.g.
///   "LCM multicast on udpm://239.255.76.67:7667?ttl=0 is not routable: no route to 224.0.0.0/4
///    via lo; run inside scripts/netns_run.sh or `ip route add 224.0.0.0/4 dev lo` (as root) ..."
bool lcmMulticastPreflight(const std::string& url, double timeout_s, std::string* error);

/// As above on an existing, good instance `lcm` opened on `url` (the probe uses a private
/// subscription that is removed before returning; messages of other channels that arrive
/// meanwhile are dispatched to their handlers as usual).
bool lcmMulticastPreflight(lcm::LCM& lcm, const std::string& url, double timeout_s,
                           std::string* error);

/// lcmMulticastPreflight for a reader (lcm_reader.hpp): publishes a probe on the reader's URL
/// (an lcm::LCM that only sends) and waits up to timeout_s for the reader to receive it. Always
/// true for a non-udpm reader whose URL is memq://. On failure, *error explains (the URL, the
/// route, the fix).
bool lcmReaderPreflight(LcmReader& reader, double timeout_s, std::string* error);

}  // namespace links
}  // namespace swarm_teleop
