// The LCM URLs of the links (links/lcm_urls.hpp): the base URL's precedence, and the URL of each
// port derived from it (port arithmetic, options kept, other providers unchanged, errors naming
// the URL).
#include <gtest/gtest.h>

#include <cstdio>
#include <cstdlib>
#include <set>
#include <stdexcept>
#include <string>

#include "swarm_teleop/links/lcm_urls.hpp"

using swarm_teleop::core::UavId;

namespace ll = swarm_teleop::links;

TEST(LcmUrls, PrecedenceCliThenEnvironmentThenDefault) {
  unsetenv("LCM_DEFAULT_URL");
  EXPECT_EQ(ll::resolveLcmUrl(""), ll::kDefaultLcmUrl);
  EXPECT_EQ(std::string(ll::kDefaultLcmUrl), "udpm://239.255.76.67:7667?ttl=0");
  setenv("LCM_DEFAULT_URL", "memq://", 1);
  EXPECT_EQ(ll::resolveLcmUrl(""), "memq://");
  EXPECT_EQ(ll::resolveLcmUrl("udpm://239.255.76.68:7668?ttl=0"), "udpm://239.255.76.68:7668?ttl=0");
  setenv("LCM_DEFAULT_URL", "", 1);
  EXPECT_EQ(ll::resolveLcmUrl(""), ll::kDefaultLcmUrl);
  unsetenv("LCM_DEFAULT_URL");
}

TEST(LcmUrls, MemqIsTheInProcessProvider) {
  EXPECT_TRUE(ll::isMemqUrl("memq://"));
  EXPECT_TRUE(ll::isMemqUrl("memq://?x=1"));
  EXPECT_FALSE(ll::isMemqUrl(ll::kDefaultLcmUrl));
  EXPECT_FALSE(ll::isMemqUrl("file:///tmp/memq://"));
  EXPECT_FALSE(ll::isMemqUrl(""));
}

// ---------------------------------------------------------------- per-port URLs (one port per direction of each link group)

TEST(LcmUrls, PortUrlPortArithmeticKeepsHostAndQuery) {
  using ll::Link;
  using ll::Port;
  const std::string base = ll::kDefaultLcmUrl;  // udpm://239.255.76.67:7667?ttl=0
  EXPECT_EQ(ll::linkUrl(base, Link::kHapticState), base);
  EXPECT_EQ(ll::linkUrl(base, Link::kSimClock), base);
  EXPECT_EQ(ll::linkUrl(base, Link::kHapticForce, UavId(3)), "udpm://239.255.76.67:7668?ttl=0");  // device links ignore the id
  EXPECT_EQ(ll::linkUrl(base, Link::kHandTarget), "udpm://239.255.76.67:7668?ttl=0");
  EXPECT_EQ(ll::linkUrl(base, Link::kImu, UavId(1)), "udpm://239.255.76.67:7669?ttl=0");
  EXPECT_EQ(ll::linkUrl(base, Link::kMocap, UavId(1)), "udpm://239.255.76.67:7670?ttl=0");
  EXPECT_EQ(ll::linkUrl(base, Link::kRotorCommand, UavId(1)), "udpm://239.255.76.67:7671?ttl=0");
  EXPECT_EQ(ll::linkUrl(base, Link::kRotorCommand, UavId(2)), "udpm://239.255.76.67:7674?ttl=0");
  EXPECT_EQ(ll::linkUrl(base, Link::kMocap, UavId(4)), "udpm://239.255.76.67:7679?ttl=0");
  EXPECT_EQ(ll::portUrl(base, Port::kUavUp, UavId(2)), ll::linkUrl(base, Link::kRotorCommand, UavId(2)));
  EXPECT_EQ(ll::portUrl(base, ll::uplinkOf(UavId(0))), ll::linkUrl(base, Link::kHapticForce));
  EXPECT_EQ(ll::portUrl(base, ll::uplinkOf(UavId(3)), UavId(3)), ll::linkUrl(base, Link::kRotorCommand, UavId(3)));
  // The lockstep links are on every port of their group: naming one by link is an error.
  EXPECT_THROW(ll::linkUrl(base, Link::kLockstepClock, UavId(1)), std::invalid_argument);
  EXPECT_THROW(ll::linkUrl(base, Link::kLockstepAck), std::invalid_argument);
  // Every port of UAVs 1..N and of the device is distinct.
  std::set<std::string> urls{ll::portUrl(base, Port::kDeviceDown), ll::portUrl(base, Port::kDeviceUp)};
  for (int id = 1; id <= 4096; ++id) {
    for (Port p : {Port::kUavImu, Port::kUavMocap, Port::kUavUp}) urls.insert(ll::portUrl(base, p, UavId(id)));
  }
  EXPECT_EQ(urls.size(), 2u + 3u * 4096u);
  // Every option and another group/port are kept verbatim.
  const std::string opts = "udpm://239.255.1.2:9000?ttl=0&recv_buf_size=2097152";
  EXPECT_EQ(ll::linkUrl(opts, Link::kImu, UavId(7)), "udpm://239.255.1.2:9020?ttl=0&recv_buf_size=2097152");
  EXPECT_EQ(ll::linkUrl("udpm://239.255.1.2:9000", Link::kImu, UavId(2)), "udpm://239.255.1.2:9005");
  // LCM's defaults when the URL omits the port or the group.
  EXPECT_EQ(ll::linkUrl("udpm://239.255.76.67?ttl=0", Link::kMocap, UavId(2)), "udpm://239.255.76.67:7673?ttl=0");
  EXPECT_EQ(ll::linkUrl("udpm://?ttl=0", Link::kImu, UavId(1)), "udpm://239.255.76.67:7669?ttl=0");
  EXPECT_EQ(ll::linkUrl("udpm://239.255.1.2:65531?ttl=0", Link::kRotorCommand, UavId(1)), "udpm://239.255.1.2:65535?ttl=0");
  std::printf("UAV2 ports: IMU %s, mocap %s, up %s; device: down %s, up %s; 4096 UAVs -> %zu distinct URLs\n",
              ll::portUrl(base, Port::kUavImu, UavId(2)).c_str(), ll::portUrl(base, Port::kUavMocap, UavId(2)).c_str(),
              ll::portUrl(base, Port::kUavUp, UavId(2)).c_str(), ll::portUrl(base, Port::kDeviceDown).c_str(),
              ll::portUrl(base, Port::kDeviceUp).c_str(), urls.size());
}

TEST(LcmUrls, LinkUrlLeavesOtherProvidersUnchanged) {
  using ll::Link;
  for (const char* u : {"memq://", "memq://?x=1", "file:///tmp/log.lcm?mode=w", "tcpq://127.0.0.1:7700"}) {
    for (Link l : {Link::kImu, Link::kRotorCommand, Link::kMocap, Link::kHapticState, Link::kHapticForce}) {
      EXPECT_EQ(ll::linkUrl(u, l, UavId(3)), u) << u;
    }
  }
}

TEST(LcmUrls, LinkUrlBadPortOrOverflowIsAnErrorNamingTheUrl) {
  using ll::Link;
  for (const char* bad : {"udpm://239.255.76.67:notaport?ttl=0", "udpm://239.255.76.67:?ttl=0",
                          "udpm://239.255.76.67:0?ttl=0", "udpm://239.255.76.67:70000?ttl=0",
                          "udpm://239.255.76.67:-5?ttl=0", "udpm://239.255.76.67:7667/x?ttl=0"}) {
    try {
      (void)ll::linkUrl(bad, Link::kHapticState);
      ADD_FAILURE() << "no error for " << bad;
    } catch (const std::invalid_argument& e) {
      EXPECT_NE(std::string(e.what()).find(bad), std::string::npos) << e.what();
    }
  }
  const std::string top = "udpm://239.255.76.67:65535?ttl=0";
  EXPECT_EQ(ll::linkUrl(top, Link::kHapticState), top);  // the device downlink stays on the base port
  try {
    (void)ll::linkUrl(top, Link::kImu, UavId(1));
    ADD_FAILURE() << "no overflow error";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find(top), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("65535"), std::string::npos) << e.what();
    std::printf("overflow message: %s\n", e.what());
  }
  EXPECT_THROW(ll::linkUrl(ll::kDefaultLcmUrl, Link::kImu, UavId(0)), std::invalid_argument);
  EXPECT_THROW(ll::linkUrl("memq://", Link::kImu, UavId(0)), std::invalid_argument);
}
