// links::LcmReader (lcm_reader.hpp): the URL parser; the memq:// path through lcm::LCM; and, in
// a private network namespace of the test's own (root; skipped otherwise), the direct udpm
// socket against LCM's real publisher and subscriber: exact payloads, channels matched exactly,
// foreign channels counted, malformed datagrams and fragments of large messages counted and never
// dispatched, two readers and an lcm::LCM on one port all served. Also: every type of the links
// fits one LCM datagram, so that no message of ours is ever fragmented. The reader's preflight,
// and a reader where multicast has no route: test_preflight.
#include <gtest/gtest.h>

#include <lcm/lcm-cpp.hpp>

#include <arpa/inet.h>
#include <netinet/in.h>
#include <sys/socket.h>
#include <unistd.h>

#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <map>
#include <string>
#include <thread>
#include <vector>

#include "swarm_teleop/links/channels.hpp"
#include "swarm_teleop/links/foreign_channels.hpp"
#include "swarm_teleop/links/lcm_reader.hpp"
#include "swarm_teleop/links/lcm_urls.hpp"
#include "swarm_teleop/links/preflight.hpp"
#include "swarm_teleop_lcm/hand_target_t.hpp"
#include "swarm_teleop_lcm/haptic_force_t.hpp"
#include "swarm_teleop_lcm/haptic_state_t.hpp"
#include "swarm_teleop_lcm/imu_t.hpp"
#include "swarm_teleop_lcm/lockstep_ack_t.hpp"
#include "swarm_teleop_lcm/mocap_t.hpp"
#include "swarm_teleop_lcm/rotor_command_t.hpp"
#include "swarm_teleop_lcm/sim_clock_t.hpp"
#include "lcm/netns_test_support.hpp"

using swarm_teleop::core::UavId;

namespace ll = swarm_teleop::links;
namespace msg = swarm_teleop_lcm;

namespace {

// Counts and keeps the payloads received per channel.
struct Sink {
  std::map<std::string, std::vector<std::string>> got;
  std::map<std::string, ll::LcmReader::Handler> handlers;
  void on(ll::LcmReader& r, const std::string& ch) {
    handlers[ch] = [this, ch](const lcm::ReceiveBuffer* rb) {
      got[ch].emplace_back(static_cast<const char*>(rb->data), rb->data_size);
    };
    r.subscribe(ch, &handlers[ch]);
  }
  std::size_t count(const std::string& ch) const {
    const auto it = got.find(ch);
    return it == got.end() ? 0 : it->second.size();
  }
};

// Drains `r` for up to `ms` of wall time or until `done()`.
template <class Done>
void drainFor(ll::LcmReader& r, int ms, Done done) {
  const auto end = std::chrono::steady_clock::now() + std::chrono::milliseconds(ms);
  while (!done() && std::chrono::steady_clock::now() < end) r.handleTimeout(5);
}

}  // namespace

TEST(LcmReader, ParsesUdpmUrlsAndNamesWhatIsWrong) {
  ll::UdpmAddress a;
  std::string err;
  ASSERT_TRUE(ll::parseUdpmUrl("udpm://239.255.76.67:7669?ttl=0&recv_buf_size=262144", &a, &err)) << err;
  EXPECT_EQ(a.group, "239.255.76.67");
  EXPECT_EQ(a.port, 7669);
  EXPECT_EQ(a.recv_buf_size, 262144);
  ASSERT_TRUE(ll::parseUdpmUrl("udpm://239.1.2.3", &a, &err)) << err;
  EXPECT_EQ(a.port, 7667);  // LCM's default
  EXPECT_EQ(a.recv_buf_size, 0);
  for (const char* bad : {"memq://", "udpm://10.0.0.1:7667", "udpm://239.1.2.3:0", "udpm://239.1.2.3:70000",
                          "udpm://239.1.2.3:76x", "udpm://nohost:7667", "udpm://239.1.2.3:7667?recv_buf_size=-5"}) {
    EXPECT_FALSE(ll::parseUdpmUrl(bad, &a, &err)) << bad;
    EXPECT_NE(err.find(bad), std::string::npos) << err;
  }
}

TEST(LcmReader, MemqGoesThroughLcmWithExactChannelsAndForeignCounted) {
  lcm::LCM bus("memq://");
  ASSERT_TRUE(bus.good());
  ll::LcmReader r(bus);
  EXPECT_FALSE(r.direct());
  Sink sink;
  sink.on(r, "UAV1_IMU");
  ll::ForeignChannels foreign(ll::channelsOnPort(ll::Port::kUavImu, UavId(1)));
  r.setForeignCounter(&foreign);
  bus.publish("UAV1_IMU", "abc", 3);
  bus.publish("UAV1_IMUX", "x", 1);    // not the channel: no prefix match
  bus.publish("UAV2_IMU", "y", 1);     // foreign on UAV 1's port
  EXPECT_EQ(r.drain(), 3);
  ASSERT_EQ(sink.count("UAV1_IMU"), 1u);
  EXPECT_EQ(sink.got["UAV1_IMU"][0], "abc");
  EXPECT_EQ(foreign.count(), 2u);
  EXPECT_EQ(r.drain(), 0);
  r.unsubscribe("UAV1_IMU");
  bus.publish("UAV1_IMU", "d", 1);
  EXPECT_EQ(r.drain(), 1);
  EXPECT_EQ(sink.count("UAV1_IMU"), 1u);  // no longer delivered
}

TEST(LcmReader, EveryLinkTypeFitsOneDatagram) {
  // lcm_reader.hpp drops fragments: each type of the links must encode below LCM's short-message
  // limit, with its channel (at most 63 characters) and the 8-byte header. Checked against a far
  // smaller bound, one Ethernet frame (1400 bytes, LCM's limit of old), so that no message of the
  // links is ever split, by LCM or by IP, on a real network either.
  constexpr std::size_t kEthernetFrame_B = 1400;
  static_assert(kEthernetFrame_B < ll::kLcmShortMessageMax_B, "the bound checked is the stricter one");
  const std::size_t room = kEthernetFrame_B - 8 - 64;
  msg::lockstep_ack_t ack{};
  ack.name = std::string(200, 'n');  // "<namespace>:<loop>", far longer than any launch file gives
  const std::vector<std::pair<const char*, int>> sizes = {
      {"imu_t", msg::imu_t{}.getEncodedSize()},
      {"mocap_t", msg::mocap_t{}.getEncodedSize()},
      {"rotor_command_t", msg::rotor_command_t{}.getEncodedSize()},
      {"haptic_state_t", msg::haptic_state_t{}.getEncodedSize()},
      {"haptic_force_t", msg::haptic_force_t{}.getEncodedSize()},
      {"hand_target_t", msg::hand_target_t{}.getEncodedSize()},
      {"sim_clock_t", msg::sim_clock_t{}.getEncodedSize()},
      {"lockstep_ack_t (200-character name)", ack.getEncodedSize()},
  };
  for (const auto& s : sizes) {
    EXPECT_LT(static_cast<std::size_t>(s.second), room) << s.first;
    std::printf("%-36s %4d bytes (room %zu)\n", s.first, s.second, room);
  }
}

TEST(LcmReader, DoublesSurviveEncodeAndDecodeInOneFunction) {
  // LCM 1.3's generated code puns double* to int64_t*; under -O2 with strict aliasing the store
  // below was reordered after the encoding, which sent 0 (the build passes -fno-strict-aliasing).
  for (int k = 1; k <= 3; ++k) {
    msg::imu_t m{};
    m.seq = k;
    m.gyro_body_rps[0] = 0.01 * k;
    m.accel_body_mps2[2] = -9.81 * k;
    std::vector<char> b(static_cast<std::size_t>(m.getEncodedSize()));
    ASSERT_EQ(m.encode(b.data(), 0, static_cast<int>(b.size())), static_cast<int>(b.size()));
    msg::imu_t d{};
    ASSERT_EQ(d.decode(b.data(), 0, static_cast<int>(b.size())), static_cast<int>(b.size()));
    EXPECT_EQ(d.seq, k);
    EXPECT_EQ(d.gyro_body_rps[0], 0.01 * k);
    EXPECT_EQ(d.accel_body_mps2[2], -9.81 * k);
  }
}

TEST(LcmReader, DirectUdpmAgainstLcmsOwnPublisherAndSubscriber) {
  const int rc = swarm_teleop::test::inPrivateNetns(swarm_teleop::test::kMulticastOnLo, [] {
    const std::string url = ll::portUrl(ll::kDefaultLcmUrl, ll::Port::kUavImu, UavId(1));
    ll::LcmReader r1(url), r2(url);
    CHILD_EXPECT(r1.direct() && r2.direct());
    std::string err;
    if (!ll::lcmReaderPreflight(r1, 1.0, &err)) {
      std::fprintf(stderr, "preflight: %s\n", err.c_str());
      return 1;
    }
    Sink s1, s2;
    s1.on(r1, "UAV1_IMU");
    s2.on(r2, "UAV1_IMU");
    ll::ForeignChannels foreign(ll::channelsOnPort(ll::Port::kUavImu, UavId(1)));
    r1.setForeignCounter(&foreign);
    lcm::LCM lcm_sub(url);  // LCM's own reader on the same port, beside ours
    int lcm_got = 0;
    struct Count {
      int* n;
      void on(const lcm::ReceiveBuffer*, const std::string&) { ++*n; }
    } counter{&lcm_got};
    lcm_sub.subscribe("UAV1_IMU", &Count::on, &counter);
    CHILD_EXPECT(ll::lcmMulticastPreflight(lcm_sub, url, 1.0, &err));

    lcm::LCM pub(url);
    msg::imu_t m{};
    for (int k = 1; k <= 25; ++k) {  // LCM queues at most 30 per subscription: fewer than that
      m.seq = k;
      m.gyro_body_rps[0] = 0.01 * k;
      pub.publish("UAV1_IMU", &m);
    }
    const auto end = std::chrono::steady_clock::now() + std::chrono::seconds(2);
    while (lcm_got < 25 && std::chrono::steady_clock::now() < end) lcm_sub.handleTimeout(10);
    pub.publish("UAV2_IMU", &m);           // foreign: another UAV's channel
    pub.publish("UAV1_IMU_EXTRA", &m);     // foreign: not an exact match
    std::vector<char> big(100000, 'b');    // above LCM's short-message limit: fragmented ("LC03")
    pub.publish("UAV1_IMU", big.data(), static_cast<unsigned>(big.size()));
    // Not LCM at all, straight to the port.
    ll::UdpmAddress a;
    CHILD_EXPECT(ll::parseUdpmUrl(url, &a, &err));
    const int fd = socket(AF_INET, SOCK_DGRAM, 0);
    sockaddr_in to{};
    to.sin_family = AF_INET;
    to.sin_port = htons(static_cast<std::uint16_t>(a.port));
    inet_pton(AF_INET, a.group.c_str(), &to.sin_addr);
    const char junk[] = "not an LCM datagram";
    const char no_nul[] = {'L', 'C', '0', '2', 0, 0, 0, 1, 'A', 'B'};  // channel without its NUL
    sendto(fd, junk, sizeof junk, 0, reinterpret_cast<const sockaddr*>(&to), sizeof to);
    sendto(fd, no_nul, sizeof no_nul, 0, reinterpret_cast<const sockaddr*>(&to), sizeof to);
    sendto(fd, "LC", 2, 0, reinterpret_cast<const sockaddr*>(&to), sizeof to);
    close(fd);

    drainFor(r1, 2000, [&] { return r1.malformed() >= 3 && r1.fragments() >= 2 && foreign.count() >= 2; });
    drainFor(r2, 2000, [&] { return s2.count("UAV1_IMU") >= 25 && r2.fragments() >= 2 && r2.malformed() >= 3; });
    std::printf("reader 1: %zu UAV1_IMU, foreign %llu, malformed %llu, fragments %llu; reader 2: %zu; lcm::LCM: %d\n",
                s1.count("UAV1_IMU"), static_cast<unsigned long long>(foreign.count()),
                static_cast<unsigned long long>(r1.malformed()), static_cast<unsigned long long>(r1.fragments()),
                s2.count("UAV1_IMU"), lcm_got);
    CHILD_EXPECT(s1.count("UAV1_IMU") == 25);  // the fragmented message is never dispatched
    CHILD_EXPECT(s2.count("UAV1_IMU") == 25);
    CHILD_EXPECT(lcm_got == 25);                // LCM's own reader on the port gets the same
    for (int k = 1; k <= 25; ++k) {
      msg::imu_t d{};
      const std::string& raw = s1.got["UAV1_IMU"][static_cast<std::size_t>(k - 1)];
      const int used = d.decode(raw.data(), 0, static_cast<int>(raw.size()));
      CHILD_EXPECT(used == static_cast<int>(raw.size()));
      CHILD_EXPECT(d.seq == k && d.gyro_body_rps[0] == 0.01 * k);
    }
    CHILD_EXPECT(foreign.count() == 2);
    CHILD_EXPECT(foreign.last() == "UAV1_IMU_EXTRA");
    CHILD_EXPECT(r1.malformed() == 3);
    CHILD_EXPECT(r1.fragments() >= 2 && r1.fragments() == r2.fragments());
    CHILD_EXPECT(r2.malformed() == 3);
    CHILD_EXPECT(ll::lcmReaderDroppedInProcess() == 6 + r1.fragments() + r2.fragments());  // both readers' drops
    CHILD_EXPECT(r1.drain() == 0);  // nothing left, never blocks
    return 0;
  });
  if (rc == 77) GTEST_SKIP() << "cannot create a network namespace (not root?)";
  EXPECT_EQ(rc, 0);
}
