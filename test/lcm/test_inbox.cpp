// The receiving end of one stream (links/inbox.hpp): the sequence-number filter (duplicates,
// reordering, a restarted sender) and the inbox that keeps the newest accepted value, counts
// every verdict and answers freshness.
#include <gtest/gtest.h>

#include <cstdint>
#include <cstdio>
#include <random>

#include "swarm_teleop/links/inbox.hpp"

namespace ll = swarm_teleop::links;
using swarm_teleop::core::Rejection;

TEST(LcmStreams, SeqFilterDuplicatesReorderAndRestart) {
  ll::SeqFilter f;
  EXPECT_EQ(f.check(10), Rejection::kNone);
  EXPECT_EQ(f.check(10), Rejection::kStale);   // duplicate
  EXPECT_EQ(f.check(12), Rejection::kNone);    // a gap (loss) is fine
  EXPECT_EQ(f.check(11), Rejection::kStale);   // late datagram
  EXPECT_EQ(f.check(5000), Rejection::kNone);
  EXPECT_EQ(f.check(5000 - ll::SeqFilter::kReorderWindow), Rejection::kStale);
  EXPECT_EQ(f.check(1), Rejection::kNone);     // far behind: restarted sender
  EXPECT_EQ(f.restarts(), 1u);
  EXPECT_EQ(f.check(2), Rejection::kNone);

  // Random streams: accepted seqs are strictly increasing between restarts.
  std::mt19937_64 rng(5);
  ll::SeqFilter g;
  std::uint64_t last = 0, accepted = 0, stale = 0;
  for (int k = 0; k < 20000; ++k) {
    const std::uint64_t seq = static_cast<std::uint64_t>(k) + 1 + rng() % 5;  // jittered order
    const Rejection r = g.check(seq);
    if (r == Rejection::kNone) {
      EXPECT_GT(seq, last);
      last = seq;
      ++accepted;
    } else {
      EXPECT_EQ(r, Rejection::kStale);
      EXPECT_LE(seq, last);
      ++stale;
    }
  }
  std::printf("jittered seq stream: %llu accepted, %llu stale\n", static_cast<unsigned long long>(accepted),
              static_cast<unsigned long long>(stale));
}

TEST(LcmStreams, InboxKeepsNewestAcceptedAndAnswersFreshness) {
  ll::Inbox<int> in;
  EXPECT_FALSE(in.has());
  EXPECT_FALSE(in.fresh(0.0, 1.0));
  EXPECT_EQ(in.offer(Rejection::kNone, 1, 10, 0.5), Rejection::kNone);
  EXPECT_EQ(in.offer(Rejection::kOutOfRange, 2, 20, 0.6), Rejection::kOutOfRange);
  EXPECT_EQ(in.value(), 10);  // the rejected value was not applied
  EXPECT_EQ(in.offer(Rejection::kNone, 1, 30, 0.7), Rejection::kStale);
  EXPECT_EQ(in.value(), 10);
  in.countMalformed();
  EXPECT_EQ(in.offer(Rejection::kNone, 3, 40, 0.8), Rejection::kNone);
  EXPECT_EQ(in.value(), 40);
  EXPECT_TRUE(in.fresh(0.9, 0.1 + 1e-12));
  EXPECT_FALSE(in.fresh(0.9 + 1e-9 + 0.1, 0.1));
  EXPECT_EQ(in.health().accepted, 2u);
  EXPECT_EQ(in.health().out_of_range, 1u);
  EXPECT_EQ(in.health().stale, 1u);
  EXPECT_EQ(in.health().malformed, 1u);
}

// ---------------------------------------------------------------- channels and URL
