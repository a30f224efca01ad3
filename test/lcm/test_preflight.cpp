// The multicast preflight (links/preflight.hpp): memq:// passes at once; an unusable URL, and a
// private network namespace without a multicast route, fail with a message naming the URL and
// the fix; with a route on lo, LCM's own instance and a direct reader (lcm_reader.hpp) pass.
// The namespaces need root (skipped otherwise).
#include <gtest/gtest.h>

#include <lcm/lcm-cpp.hpp>

#include <cstdio>
#include <stdexcept>
#include <string>

#include "swarm_teleop/links/lcm_reader.hpp"
#include "swarm_teleop/links/lcm_urls.hpp"
#include "swarm_teleop/links/preflight.hpp"
#include "lcm/netns_test_support.hpp"

using swarm_teleop::core::UavId;

namespace ll = swarm_teleop::links;
namespace tst = swarm_teleop::test;

TEST(LcmPreflight, MemqPassesAndAnUnusableUrlFailsNamingIt) {
  std::string err;
  EXPECT_TRUE(ll::lcmMulticastPreflight("memq://", 0.1, &err)) << err;
  const std::string bad = "udpm://300.1.2.3:7667?ttl=0";
  EXPECT_FALSE(ll::lcmMulticastPreflight(bad, 0.2, &err));
  EXPECT_NE(err.find(bad), std::string::npos) << err;
  EXPECT_NE(err.find("netns_run.sh"), std::string::npos) << err;
  std::printf("bad url message: %s\n", err.c_str());
}

TEST(LcmPreflight, AReaderOnMemqPassesAndABadTimeoutIsRefused) {
  lcm::LCM bus("memq://");
  ASSERT_TRUE(bus.good());
  ll::LcmReader r(bus);
  std::string err;
  EXPECT_TRUE(ll::lcmReaderPreflight(r, 0.1, &err)) << err;
  const std::string url = ll::portUrl(ll::kDefaultLcmUrl, ll::Port::kUavUp, UavId(1));
  for (double t : {0.0, -1.0}) {
    EXPECT_FALSE(ll::lcmMulticastPreflight(url, t, &err));
    EXPECT_NE(err.find("timeout_s"), std::string::npos) << err;
  }
}

TEST(LcmPreflight, OnlyAUdpmMulticastGroupCanLackARoute) {
  for (const char* u : {"memq://", "file:///tmp/x.lcm", "udpm://10.0.0.1:7667?ttl=0", "udpm://nohost:7667"}) {
    EXPECT_FALSE(ll::lacksMulticastRoute(u)) << u;
    if (std::string(u).rfind("udpm://", 0) != 0) {
      EXPECT_EQ(ll::multicastRouteInterface(u), "") << u;
    }
  }
  EXPECT_NE(ll::lcmMulticastFixAdvice().find("scripts/netns_run.sh"), std::string::npos);
  EXPECT_NE(ll::lcmMulticastFixAdvice().find("memq://"), std::string::npos);
}

TEST(LcmPreflight, PrivateNamespaceWithoutMulticastRouteFailsWithAdvice) {
  const int rc = tst::inPrivateNetns(tst::kNoMulticastRoute, [] {
    CHILD_EXPECT(ll::multicastRouteInterface(ll::kDefaultLcmUrl).empty());
    CHILD_EXPECT(ll::lacksMulticastRoute(ll::kDefaultLcmUrl));
    std::string err;
    CHILD_EXPECT(!ll::lcmMulticastPreflight(ll::kDefaultLcmUrl, 0.5, &err));
    std::printf("no-route message: %s\n", err.c_str());
    CHILD_EXPECT(err.find("is not routable") != std::string::npos);
    CHILD_EXPECT(err.find("no route to 224.0.0.0/4 via lo") != std::string::npos);
    CHILD_EXPECT(err.find("scripts/netns_run.sh") != std::string::npos);
    CHILD_EXPECT(err.find("ip route add 224.0.0.0/4 dev lo") != std::string::npos);
    return 0;
  });
  if (rc == 77) GTEST_SKIP() << "cannot create a network namespace (not root?)";
  EXPECT_EQ(rc, 0);
}

TEST(LcmPreflight, PrivateNamespaceWithMulticastRoutePasses) {
  const int rc = tst::inPrivateNetns(tst::kMulticastOnLo, [] {
    CHILD_EXPECT(ll::multicastRouteInterface(ll::kDefaultLcmUrl) == "lo");
    CHILD_EXPECT(!ll::lacksMulticastRoute(ll::kDefaultLcmUrl));
    std::string err;
    const bool lcm_ok = ll::lcmMulticastPreflight(ll::kDefaultLcmUrl, 0.5, &err);
    if (!lcm_ok) std::fprintf(stderr, "preflight: %s\n", err.c_str());
    CHILD_EXPECT(lcm_ok);
    ll::LcmReader reader(ll::portUrl(ll::kDefaultLcmUrl, ll::Port::kUavImu, UavId(1)));
    CHILD_EXPECT(reader.direct());
    const bool reader_ok = ll::lcmReaderPreflight(reader, 0.5, &err);
    if (!reader_ok) std::fprintf(stderr, "reader preflight: %s\n", err.c_str());
    CHILD_EXPECT(reader_ok);
    return 0;
  });
  if (rc == 77) GTEST_SKIP() << "cannot create a network namespace (not root?)";
  EXPECT_EQ(rc, 0);
}

TEST(LcmPreflight, AReaderWithoutAMulticastRouteFailsNamingTheUrlAndTheFix) {
  const int rc = tst::inPrivateNetns(tst::kNoMulticastRoute, [] {
    const std::string url = ll::kDefaultLcmUrl;
    try {
      ll::LcmReader r(url);
      std::string err;
      // Some kernels let the join succeed without a route: then the preflight must fail.
      if (ll::lcmReaderPreflight(r, 0.3, &err)) return 1;
      std::printf("preflight: %s\n", err.c_str());
      CHILD_EXPECT(err.find(url) != std::string::npos);
      CHILD_EXPECT(err.find("netns_run.sh") != std::string::npos);
      return 0;
    } catch (const std::runtime_error& e) {
      const std::string what = e.what();
      std::printf("open: %s\n", what.c_str());
      CHILD_EXPECT(what.find(url) != std::string::npos);
      CHILD_EXPECT(what.find("is not routable") != std::string::npos);
      CHILD_EXPECT(what.find("netns_run.sh") != std::string::npos);
      return 0;
    }
  });
  if (rc == 77) GTEST_SKIP() << "cannot create a network namespace (not root?)";
  EXPECT_EQ(rc, 0);
}
