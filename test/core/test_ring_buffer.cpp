// core::RingBuffer: order, overwrite of the oldest when full, popOldest, clear.
#include <gtest/gtest.h>

#include "swarm_teleop/core/ring_buffer.hpp"

using swarm_teleop::core::RingBuffer;

TEST(RingBuffer, KeepsTheNewestInOrderAndDropsTheOldestWhenFull) {
  RingBuffer<int, 4> r;
  EXPECT_TRUE(r.empty());
  for (int v = 1; v <= 3; ++v) r.push(v);
  ASSERT_EQ(r.size(), 3u);
  EXPECT_EQ(r.newest(0), 3);
  EXPECT_EQ(r.oldest(0), 1);
  for (int v = 4; v <= 10; ++v) r.push(v);  // wraps around twice
  ASSERT_TRUE(r.full());
  for (std::size_t k = 0; k < 4; ++k) {
    EXPECT_EQ(r.newest(k), 10 - static_cast<int>(k));
    EXPECT_EQ(r.oldest(k), 7 + static_cast<int>(k));
  }
  r.popOldest();
  EXPECT_EQ(r.size(), 3u);
  EXPECT_EQ(r.oldest(0), 8);
  EXPECT_EQ(r.newest(0), 10);
  r.push(11);  // not full: nothing dropped
  EXPECT_EQ(r.oldest(0), 8);
  EXPECT_EQ(r.newest(0), 11);
  r.clear();
  EXPECT_TRUE(r.empty());
  r.popOldest();  // no-op on empty
  EXPECT_EQ(r.size(), 0u);
  r.push(5);
  EXPECT_EQ(r.newest(0), 5);
  EXPECT_EQ(r.oldest(0), 5);
}
