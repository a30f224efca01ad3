// RealtimeBuffer (triple buffer): a writer thread at full speed and an RT reader must never
// observe a torn value, sequence numbers never go backwards, and the reader never waits.
// Plain gtest, no ROS master (ros::Time values are passed explicitly).
#include <gtest/gtest.h>

#include <algorithm>
#include <array>
#include <atomic>
#include <chrono>
#include <cstdio>
#include <thread>
#include <vector>

#include "swarm_teleop/ros/realtime_buffer.hpp"

using swarm_teleop::ros_util::RealtimeBuffer;

namespace {
struct Big {
  std::array<std::uint64_t, 64> words{};  // 512 bytes: far larger than any atomic store
};
}  // namespace

TEST(RealtimeBuffer, EmptyUntilFirstWriteThenNewest) {
  RealtimeBuffer<int> buf;
  EXPECT_EQ(buf.readNewest(), nullptr);
  EXPECT_FALSE(buf.hasNewData());
  buf.write(1, ros::Time(1.0));
  buf.write(2, ros::Time(2.0));
  EXPECT_TRUE(buf.hasNewData());
  const auto* s = buf.readNewest();
  ASSERT_NE(s, nullptr);
  EXPECT_EQ(s->value, 2);  // newest, not oldest
  EXPECT_EQ(s->seq, 2u);
  EXPECT_EQ(s->receive_time, ros::Time(2.0));
  EXPECT_FALSE(buf.hasNewData());
  EXPECT_EQ(buf.readNewest()->seq, 2u);  // re-read without a write: same sample
}

TEST(RealtimeBuffer, NoTornValuesUnderFastWriter) {
  RealtimeBuffer<Big> buf;
  std::atomic<bool> stop{false};
  std::thread writer([&] {
    Big b;
    std::uint64_t n = 0;
    while (!stop.load(std::memory_order_relaxed)) {
      ++n;
      b.words.fill(n);
      buf.write(b, ros::Time().fromNSec(n));
    }
  });
  std::uint64_t reads = 0, torn = 0, backwards = 0, stamp_mismatch = 0, distinct = 0, last_seq = 0;
  std::vector<double> read_ns;
  read_ns.reserve(2000000);
  const auto t_end = std::chrono::steady_clock::now() + std::chrono::milliseconds(1500);
  while (std::chrono::steady_clock::now() < t_end) {
    const auto t0 = std::chrono::steady_clock::now();
    const auto* s = buf.readNewest();
    const auto t1 = std::chrono::steady_clock::now();
    if (read_ns.size() < read_ns.capacity())
      read_ns.push_back(std::chrono::duration<double, std::nano>(t1 - t0).count());
    ++reads;
    if (s == nullptr) continue;
    const std::uint64_t v = s->value.words[0];
    for (std::uint64_t w : s->value.words) torn += (w != v);
    if (s->seq < last_seq) ++backwards;
    if (s->seq != last_seq) ++distinct;
    last_seq = s->seq;
    stamp_mismatch += (s->receive_time.toNSec() != v) || (s->seq != v);
  }
  stop.store(true);
  writer.join();
  std::sort(read_ns.begin(), read_ns.end());
  const double p50 = read_ns[read_ns.size() / 2];
  const double p999 = read_ns[static_cast<std::size_t>(0.999 * static_cast<double>(read_ns.size()))];
  std::printf("[triple buffer, 512 B] writes %llu, reads %llu, distinct values seen %llu, "
              "torn words %llu, seq backwards %llu, stamp mismatch %llu\n"
              "  readNewest() p50 %.0f ns p99.9 %.0f ns max %.0f ns\n",
              static_cast<unsigned long long>(buf.writes()), static_cast<unsigned long long>(reads),
              static_cast<unsigned long long>(distinct), static_cast<unsigned long long>(torn),
              static_cast<unsigned long long>(backwards),
              static_cast<unsigned long long>(stamp_mismatch), p50, p999, read_ns.back());
  EXPECT_EQ(torn, 0u);
  EXPECT_EQ(backwards, 0u);
  EXPECT_EQ(stamp_mismatch, 0u);
  EXPECT_GT(buf.writes(), 10000u);
  EXPECT_GT(distinct, 1000u);  // the reader really saw the writer progress
  EXPECT_LT(p50, 2000.0);      // a read is a couple of atomics, never a wait
}

// Non-trivially-copyable payload (like a ROS message with a std::vector) and two writers.
TEST(RealtimeBuffer, VectorPayloadTwoWriters) {
  RealtimeBuffer<std::vector<std::uint64_t>> buf;
  std::atomic<bool> stop{false};
  auto writer = [&](std::uint64_t tag) {
    std::uint64_t n = 0;
    while (!stop.load(std::memory_order_relaxed)) {
      ++n;
      // size varies so a torn copy would also show as a size/content mismatch
      std::vector<std::uint64_t> v(1 + (n % 50), tag * 1000000000ULL + n);
      buf.write(std::move(v), ros::Time().fromNSec(n));
    }
  };
  std::thread w1(writer, 1), w2(writer, 2);
  std::uint64_t torn = 0, reads = 0, last_seq = 0, backwards = 0;
  const auto t_end = std::chrono::steady_clock::now() + std::chrono::milliseconds(1000);
  while (std::chrono::steady_clock::now() < t_end) {
    const auto* s = buf.readNewest();
    ++reads;
    if (!s) continue;
    const auto& v = s->value;
    if (v.empty()) ++torn;
    const std::uint64_t n = v.empty() ? 0 : v[0] % 1000000000ULL;
    if (!v.empty() && v.size() != 1 + (n % 50)) ++torn;
    for (std::uint64_t x : v) torn += (x != v[0]);
    backwards += (s->seq < last_seq);
    last_seq = s->seq;
  }
  stop.store(true);
  w1.join();
  w2.join();
  std::printf("[triple buffer, vector, 2 writers] writes %llu, reads %llu, torn %llu, seq backwards %llu\n",
              static_cast<unsigned long long>(buf.writes()), static_cast<unsigned long long>(reads),
              static_cast<unsigned long long>(torn), static_cast<unsigned long long>(backwards));
  EXPECT_EQ(torn, 0u);
  EXPECT_EQ(backwards, 0u);
}
