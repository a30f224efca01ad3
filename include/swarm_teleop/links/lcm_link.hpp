// The LCM side of the hardware links in one include (docs/architecture.md), for the nodes and
// the simulator's side that use all of it; each part is a unit of its own:
//   channels.hpp        the channel of each link, the channels of each multicast port
//   lcm_urls.hpp        the base LCM URL and the URL of each port
//   preflight.hpp       the multicast preflight (does LCM deliver our own messages here?)
//   lcm_links_pool.hpp  LcmLinks: the simulator's instances, one per port
#pragma once

#include "swarm_teleop/links/channels.hpp"
#include "swarm_teleop/links/lcm_links_pool.hpp"
#include "swarm_teleop/links/lcm_urls.hpp"
#include "swarm_teleop/links/preflight.hpp"
