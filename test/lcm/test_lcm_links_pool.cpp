// The simulator's LCM instances, one per port (links/lcm_links_pool.hpp): on memq:// one shared
// instance that also reads; the non-owning constructor; bad URLs and counts refused before
// anything opens; and, in a private network namespace (root; skipped otherwise), one instance
// per udpm port of which only the uplinks read, each through its reader.
#include <gtest/gtest.h>

#include <lcm/lcm-cpp.hpp>

#include <chrono>
#include <cstdio>
#include <stdexcept>
#include <string>
#include <thread>
#include <vector>

#include "swarm_teleop/links/channels.hpp"
#include "swarm_teleop/links/lcm_links_pool.hpp"
#include "swarm_teleop/links/lcm_reader.hpp"
#include "swarm_teleop/links/lcm_urls.hpp"
#include "lcm/netns_test_support.hpp"

using swarm_teleop::core::UavId;

namespace ll = swarm_teleop::links;
namespace tst = swarm_teleop::test;

namespace {

// Counts the messages a reader dispatches on one channel.
struct Counter {
  int n = 0;
  ll::LcmReader::Handler handler = [this](const lcm::ReceiveBuffer*) { ++n; };
};

void publishRaw(lcm::LCM& lcm, const std::string& channel) {
  const char payload[3] = {1, 2, 3};
  lcm.publish(channel, payload, sizeof payload);
}

}  // namespace

TEST(LcmLinks, MemqIsOneSharedInstanceThatAlsoReads) {
  ll::LcmLinks links("memq://", 2);
  EXPECT_TRUE(links.shared());
  EXPECT_EQ(links.numUavs(), 2);
  ASSERT_EQ(links.urls().size(), 1u);
  lcm::LCM& bus = links.port(ll::Port::kDeviceDown);
  for (ll::Port p : {ll::Port::kUavImu, ll::Port::kUavMocap, ll::Port::kUavUp}) {
    EXPECT_EQ(&links.port(p, UavId(1)), &bus);
    EXPECT_EQ(&links.port(p, UavId(2)), &bus);
  }
  EXPECT_EQ(&links.port(ll::Port::kDeviceUp), &bus);
  EXPECT_EQ(&links.forLink(ll::Link::kMocap, UavId(2)), &bus);
  EXPECT_EQ(links.portUrl(ll::Port::kUavUp, UavId(2)), "memq://");
  EXPECT_EQ(links.receiveUrls().size(), 1u);  // the one bus reads too
  EXPECT_EQ(links.receiveFileDescriptors().size(), 1u);
  EXPECT_THROW(links.port(ll::Port::kUavImu, UavId(3)), std::out_of_range);
  EXPECT_THROW(links.portUrl(ll::Port::kUavImu, UavId(0)), std::out_of_range);
  std::string err;
  EXPECT_TRUE(links.preflight(0.1, &err)) << err;
  // Every port's reader is the bus's: what is published on it is dispatched by one drain.
  ll::LcmReader& reader = links.reader(ll::Port::kUavUp, UavId(1));
  EXPECT_EQ(&links.reader(ll::Port::kDeviceDown), &reader);
  Counter rotor;
  reader.subscribe(ll::channelName(ll::Link::kRotorCommand, UavId(1)), &rotor.handler);
  publishRaw(bus, "UAV1_ROTOR_CMD");
  publishRaw(bus, "UAV1_ROTOR_CMD");
  EXPECT_EQ(links.handleAllNonBlocking(), 2);
  EXPECT_EQ(rotor.n, 2);
  EXPECT_EQ(links.handleAllNonBlocking(), 0);
}

TEST(LcmLinks, NonOwningServesEveryUavOnTheSharedInstance) {
  lcm::LCM bus("memq://");
  ASSERT_TRUE(bus.good());
  ll::LcmLinks links(bus, "memq://test");
  EXPECT_TRUE(links.shared());
  EXPECT_EQ(links.numUavs(), 0);
  EXPECT_EQ(&links.port(ll::Port::kUavImu, UavId(12345)), &bus);
  EXPECT_EQ(&links.forLink(ll::Link::kHapticForce), &bus);
  EXPECT_EQ(links.portUrl(ll::Port::kUavMocap, UavId(7)), "memq://test");
  EXPECT_THROW(links.port(ll::Port::kUavUp, UavId(0)), std::out_of_range);
  EXPECT_EQ(links.urls(), std::vector<std::string>{"memq://test"});
}

TEST(LcmLinks, ABadBaseUrlOrUavCountIsRefusedBeforeOpening) {
  try {
    ll::LcmLinks links("udpm://239.255.76.67:x?ttl=0", 2);
    ADD_FAILURE() << "no error";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("udpm://239.255.76.67:x?ttl=0"), std::string::npos) << e.what();
  }
  EXPECT_THROW(ll::LcmLinks("memq://", -1), std::invalid_argument);
  EXPECT_THROW(ll::LcmLinks("memq://", ll::kMaxUavId + 1), std::invalid_argument);
}

TEST(LcmLinks, AnUnopenableUrlIsARuntimeErrorNamingIt) {
  const std::string bad = "udpm://300.1.2.3:7667?ttl=0";
  try {
    ll::LcmLinks links(bad, 2);
    FAIL() << "no error";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find(bad), std::string::npos) << e.what();
    std::printf("open error: %s\n", e.what());
  }
}

TEST(LcmLinks, UdpmOneInstancePerPortAndOnlyTheUplinksRead) {
  const int rc = tst::inPrivateNetns(tst::kMulticastOnLo, [] {
    const std::string base = ll::kDefaultLcmUrl;
    ll::LcmLinks links(base, 2);
    CHILD_EXPECT(!links.shared());
    CHILD_EXPECT(links.urls().size() == 2u + 3u * 2u);  // device down / up + 3 per UAV
    CHILD_EXPECT(links.urls().front() == ll::portUrl(base, ll::Port::kDeviceDown));
    CHILD_EXPECT(links.receiveUrls().size() == 3u);   // the device's and each UAV's uplink
    CHILD_EXPECT(links.receiveFileDescriptors().size() == 3u);
    CHILD_EXPECT(links.portUrl(ll::Port::kUavUp, UavId(2)) == "udpm://239.255.76.67:7674?ttl=0");
    CHILD_EXPECT(&links.port(ll::Port::kUavImu, UavId(1)) != &links.port(ll::Port::kUavImu, UavId(2)));
    bool refused = false;
    try {
      (void)links.reader(ll::Port::kUavImu, UavId(1));  // a downlink: the simulator only writes it
    } catch (const std::logic_error& e) {
      refused = std::string(e.what()).find(ll::portUrl(base, ll::Port::kUavImu, UavId(1))) != std::string::npos;
    }
    CHILD_EXPECT(refused);
    std::string err;
    const bool ok = links.preflight(0.5, &err);
    if (!ok) std::fprintf(stderr, "preflight: %s\n", err.c_str());
    CHILD_EXPECT(ok);
    Counter up2, up1;
    links.reader(ll::Port::kUavUp, UavId(2)).subscribe("UAV2_ROTOR_CMD", &up2.handler);
    links.reader(ll::Port::kUavUp, UavId(1)).subscribe("UAV1_ROTOR_CMD", &up1.handler);
    lcm::LCM tx2(ll::portUrl(base, ll::Port::kUavUp, UavId(2)));  // UAV 2's attitude loop, say
    for (int k = 0; k < 3; ++k) publishRaw(tx2, "UAV2_ROTOR_CMD");
    const auto end = std::chrono::steady_clock::now() + std::chrono::seconds(2);
    while (up2.n < 3 && std::chrono::steady_clock::now() < end) {
      CHILD_EXPECT(links.handleAllNonBlocking() >= 0);
      std::this_thread::sleep_for(std::chrono::milliseconds(1));
    }
    std::printf("udpm LcmLinks: %zu instances, %zu reading; UAV2 uplink got %d of 3, UAV1 uplink %d\n",
                links.urls().size(), links.receiveUrls().size(), up2.n, up1.n);
    CHILD_EXPECT(up2.n == 3);
    CHILD_EXPECT(up1.n == 0);  // another port: never heard there
    return 0;
  });
  if (rc == 77) GTEST_SKIP() << "cannot create a network namespace (not root?)";
  EXPECT_EQ(rc, 0);
}
