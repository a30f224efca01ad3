// Tests of eq. (15) and its variants (haptic_feedback.hpp).
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <random>

#include "swarm_teleop/core/haptic_feedback.hpp"

#include "test_support.hpp"

using swarm_teleop::core::UavId;

using namespace swarm_teleop::core;

namespace {
using swarm_teleop::core::testing::expectParamError;
Vec3 rnd(std::mt19937& rng, double a) { return swarm_teleop::core::testing::randomVec3(rng, a); }
std::vector<int> randomSubset(std::mt19937& rng, int N, int min_size) {
  std::vector<int> ids;
  for (int i = 1; i <= N; ++i) ids.push_back(i);
  std::shuffle(ids.begin(), ids.end(), rng);
  const int n = min_size + static_cast<int>(rng() % static_cast<unsigned>(N - min_size + 1));
  ids.resize(static_cast<std::size_t>(n));
  return ids;
}
}  // namespace

TEST(HapticFeedback, ModeStringsRoundTripAndBadStringThrows) {
  for (FeedbackMode m : {FeedbackMode::kVelocityAndObstacle, FeedbackMode::kVelocity,
                         FeedbackMode::kObstacle, FeedbackMode::kLeader}) {
    EXPECT_EQ(parseFeedbackMode(toString(m)), m);
  }
  EXPECT_STREQ(toString(FeedbackMode::kVelocityAndObstacle), "velocity_and_obstacle");
  expectParamError([] { parseFeedbackMode("Velocity"); }, "feedback.mode");
  expectParamError([] { parseFeedbackMode(""); }, "feedback.mode");
}

// y(k) equals eq. (15) (and each variant's formula) for random N, N_s, samples, lambda, modes.
TEST(HapticFeedback, AggregateMatchesEq15AndVariantsForRandomSets) {
  std::mt19937 rng(31);
  double worst = 0.0;
  for (int n = 0; n < 2000; ++n) {
    const int N = 1 + static_cast<int>(rng() % 40);
    HapticFeedbackParams p;
    p.num_agents = N;
    p.lambda = 1.0 + (rng() % 400) / 10.0;
    p.obstacle_gain = (n % 4 == 0) ? 1.0 + (rng() % 50) : 1.0;
    p.mode = static_cast<FeedbackMode>(rng() % 4);
    p.leader_id = UavId(1 + static_cast<int>(rng() % static_cast<unsigned>(N)));
    p.stale_timeout_s = 0.0;
    HapticFeedbackAggregator agg(p);
    AgentSets sets(N);
    sets.setSensingSet(randomSubset(rng, N, 1));
    std::vector<Vec3> xd(static_cast<std::size_t>(N)), uo(static_cast<std::size_t>(N));
    for (int id = 1; id <= N; ++id) {
      xd[id - 1] = rnd(rng, 3.0);
      uo[id - 1] = rnd(rng, 2.0);
      HapticFeedbackSample s;
      s.id = UavId(id);
      s.seq = 7;
      s.vel_ned_mps = xd[id - 1];
      s.obstacle_ned_mps = uo[id - 1];
      ASSERT_EQ(agg.receive(0.1, s), ReceiveResult::kAccepted);
    }
    Vec3 y;
    ASSERT_TRUE(agg.hasNewData());
    ASSERT_TRUE(agg.compute(0.2, sets, &y));
    ASSERT_FALSE(agg.hasNewData());
    Vec3 expect = Vec3::Zero();
    Vec3 sum_o = Vec3::Zero();
    const double ns = sets.numSensing();
    for (int id : sets.sensing()) {
      expect += uavFeedbackSignal(p.mode, xd[id - 1], uo[id - 1], p.obstacle_gain);
      sum_o += uo[id - 1];
    }
    expect /= (p.lambda * ns);  // eq. (15): 1/(lambda N_s) sum y_i
    if (p.mode == FeedbackMode::kLeader) {
      expect = (xd[p.leader_id.index()] + p.obstacle_gain * sum_o / ns) / p.lambda;
    }
    const double err = (y - expect).norm() / (1.0 + expect.norm());
    worst = std::max(worst, err);
    ASSERT_LT(err, 1e-13) << toString(p.mode);
    ASSERT_EQ(agg.lastNumUsed(), sets.numSensing());
  }
  std::printf("[feedback] worst relative error vs eq. (15)/variants: %.3g\n", worst);
}

// Lost / duplicated / reordered packets: only the newest seq per source is kept; drops are
// counted exactly; the result equals eq. (15) on the newest sample of each source.
TEST(HapticFeedback, LostDuplicateAndOutOfOrderPacketsHandledAsDocumented) {
  std::mt19937 rng(32);
  std::uniform_real_distribution<double> u01(0.0, 1.0);
  for (int n = 0; n < 100; ++n) {
    const int N = 1 + static_cast<int>(rng() % 10);
    HapticFeedbackParams p;
    p.num_agents = N;
    p.stale_timeout_s = 0.0;
    HapticFeedbackAggregator agg(p);
    AgentSets sets(N);
    // Each source emits seq 1..M; the network loses, duplicates and reorders them.
    struct Pkt { double t; HapticFeedbackSample s; };
    std::vector<Pkt> net;
    const int M = 50;
    for (int id = 1; id <= N; ++id) {
      for (int k = 1; k <= M; ++k) {
        HapticFeedbackSample s;
        s.id = UavId(id);
        s.seq = static_cast<std::uint64_t>(k);
        s.vel_ned_mps = rnd(rng, 2.0);
        s.obstacle_ned_mps = rnd(rng, 1.0);
        const double t_send = 0.01 * k;
        if (u01(rng) < 0.2) continue;  // lost
        const int copies = u01(rng) < 0.15 ? 2 : 1;
        for (int c = 0; c < copies; ++c) net.push_back({t_send + 0.05 * u01(rng), s});
      }
    }
    std::sort(net.begin(), net.end(), [](const Pkt& a, const Pkt& b) { return a.t < b.t; });
    std::vector<std::uint64_t> latest(static_cast<std::size_t>(N), 0);
    std::vector<HapticFeedbackSample> kept(static_cast<std::size_t>(N));
    std::uint64_t dup = 0, ooo = 0;
    for (const Pkt& pk : net) {
      auto& l = latest[static_cast<std::size_t>(pk.s.id.index())];
      ReceiveResult expect = ReceiveResult::kAccepted;
      if (l != 0 && pk.s.seq == l) { expect = ReceiveResult::kDuplicate; ++dup; }
      else if (l != 0 && pk.s.seq < l) { expect = ReceiveResult::kOutOfOrder; ++ooo; }
      else { l = pk.s.seq; kept[static_cast<std::size_t>(pk.s.id.index())] = pk.s; }
      ASSERT_EQ(agg.receive(pk.t, pk.s), expect);
    }
    EXPECT_EQ(agg.duplicates(), dup);
    EXPECT_EQ(agg.outOfOrder(), ooo);
    Vec3 y;
    int heard = 0;
    Vec3 expect = Vec3::Zero();
    for (int id = 1; id <= N; ++id) {
      if (latest[static_cast<std::size_t>(id - 1)] == 0) continue;
      ++heard;
      ASSERT_EQ(agg.latest(UavId(id)).seq, latest[static_cast<std::size_t>(id - 1)]);
      expect += kept[static_cast<std::size_t>(id - 1)].vel_ned_mps +
                kept[static_cast<std::size_t>(id - 1)].obstacle_ned_mps;
    }
    const bool ok = agg.compute(1.0, sets, &y);
    ASSERT_EQ(ok, heard > 0);
    if (ok) {
      ASSERT_LT((y - expect / (p.lambda * heard)).norm(), 1e-12);
    }
    // A restarted source is re-admitted after resetSource.
    HapticFeedbackSample s;
    s.id = UavId(1);
    s.seq = 0;
    ASSERT_NE(agg.receive(2.0, s), ReceiveResult::kAccepted);
    agg.resetSource(UavId(1));
    ASSERT_EQ(agg.receive(2.0, s), ReceiveResult::kAccepted);
  }
}

TEST(HapticFeedback, StaleSourcesAreExcludedAndCounted) {
  HapticFeedbackParams p;
  p.num_agents = 3;
  p.stale_timeout_s = 0.2;
  HapticFeedbackAggregator agg(p);
  AgentSets sets(3);
  auto send = [&](int id, std::uint64_t seq, double t, const Vec3& v) {
    HapticFeedbackSample s;
    s.id = UavId(id);
    s.seq = seq;
    s.vel_ned_mps = v;
    return agg.receive(t, s);
  };
  Vec3 y;
  ASSERT_FALSE(agg.compute(0.0, sets, &y));  // nobody heard: no y(k)
  send(1, 1, 0.0, Vec3(1, 0, 0));
  send(2, 1, 0.0, Vec3(0, 2, 0));
  send(3, 1, 0.0, Vec3(0, 0, 3));
  ASSERT_TRUE(agg.compute(0.1, sets, &y));
  EXPECT_LT((y - Vec3(1, 2, 3) / (3.0 * p.lambda)).norm(), 1e-15);
  send(1, 2, 0.25, Vec3(1, 0, 0));  // only 1 refreshed
  ASSERT_TRUE(agg.compute(0.3, sets, &y));
  EXPECT_EQ(agg.lastNumUsed(), 1);
  EXPECT_LT((y - Vec3(1, 0, 0) / p.lambda).norm(), 1e-15);
  EXPECT_EQ(agg.health().stale, 2u);
  ASSERT_TRUE(agg.compute(0.35, sets, &y));
  EXPECT_EQ(agg.health().stale, 2u);  // counted once per stale episode
  ASSERT_FALSE(agg.compute(1.0, sets, &y));  // all stale
  EXPECT_EQ(agg.health().stale, 3u);
  // Leader mode with a stale leader gives no y(k).
  agg.setMode(FeedbackMode::kLeader);
  agg.setLeader(UavId(2));
  send(1, 3, 1.0, Vec3(1, 0, 0));
  ASSERT_FALSE(agg.compute(1.05, sets, &y));
  send(2, 2, 1.05, Vec3(0, 4, 0));
  ASSERT_TRUE(agg.compute(1.1, sets, &y));
  EXPECT_LT((y - Vec3(0, 4, 0) / p.lambda).norm(), 1e-15);
}

// Switching N_s, N_t and the feedback mode at runtime: every compute uses the current ones.
TEST(HapticFeedback, RuntimeSwitchingOfSetsAndMode) {
  std::mt19937 rng(33);
  const int N = 8;
  HapticFeedbackParams p;
  p.num_agents = N;
  p.stale_timeout_s = 0.0;
  HapticFeedbackAggregator agg(p);
  AgentSets sets(N);
  std::vector<Vec3> xd(N), uo(N);
  std::uint64_t seq = 0;
  for (int step = 0; step < 3000; ++step) {
    ++seq;
    for (int id = 1; id <= N; ++id) {
      xd[id - 1] = rnd(rng, 2.0);
      uo[id - 1] = rnd(rng, 1.0);
      HapticFeedbackSample s{UavId(id), seq, xd[id - 1], uo[id - 1]};
      ASSERT_EQ(agg.receive(0.01 * step, s), ReceiveResult::kAccepted);
    }
    if (step % 7 == 0) sets.setSensingSet(randomSubset(rng, N, 1));
    if (step % 5 == 0) sets.setControlSet(randomSubset(rng, N, 0));
    if (step % 11 == 0) agg.setMode(static_cast<FeedbackMode>(rng() % 4));
    if (step % 13 == 0) agg.setLeader(UavId(1 + static_cast<int>(rng() % N)));
    Vec3 y;
    ASSERT_TRUE(agg.compute(0.01 * step, sets, &y));
    Vec3 sv = Vec3::Zero(), so = Vec3::Zero();
    for (int id : sets.sensing()) {
      sv += xd[id - 1];
      so += uo[id - 1];
    }
    const double c = 1.0 / (p.lambda * sets.numSensing());
    Vec3 e = Vec3::Zero();
    switch (agg.mode()) {
      case FeedbackMode::kVelocityAndObstacle: e = c * (sv + so); break;
      case FeedbackMode::kVelocity: e = c * sv; break;
      case FeedbackMode::kObstacle: e = c * so; break;
      case FeedbackMode::kLeader:
        e = (xd[agg.params().leader_id.index()] + so / sets.numSensing()) / p.lambda;
        break;
    }
    ASSERT_LT((y - e).norm(), 1e-13) << toString(agg.mode());
  }
}

TEST(HapticFeedback, BadInputCountedAndBadParamsThrow) {
  HapticFeedbackParams p;
  p.num_agents = 4;
  HapticFeedbackAggregator agg(p);
  const double nan = std::nan("");
  HapticFeedbackSample s{UavId(2), 1, Vec3(nan, 0, 0), Vec3::Zero()};
  EXPECT_EQ(agg.receive(0.0, s), ReceiveResult::kRejected);
  s = HapticFeedbackSample{UavId(2), 1, Vec3::Zero(), Vec3(0, INFINITY, 0)};
  EXPECT_EQ(agg.receive(0.0, s), ReceiveResult::kRejected);
  s = HapticFeedbackSample{UavId(5), 1, Vec3::Zero(), Vec3::Zero()};
  EXPECT_EQ(agg.receive(0.0, s), ReceiveResult::kRejected);
  s = HapticFeedbackSample{UavId(0), 1, Vec3::Zero(), Vec3::Zero()};
  EXPECT_EQ(agg.receive(0.0, s), ReceiveResult::kRejected);
  s = HapticFeedbackSample{UavId(1), 1, Vec3(1e5, 0, 0), Vec3::Zero()};
  EXPECT_EQ(agg.receive(0.0, s), ReceiveResult::kRejected);
  s = HapticFeedbackSample{UavId(1), 1, Vec3::Zero(), Vec3::Zero()};
  EXPECT_EQ(agg.receive(nan, s), ReceiveResult::kRejected);
  EXPECT_EQ(agg.health().non_finite, 2u);
  EXPECT_EQ(agg.health().malformed, 3u);
  EXPECT_EQ(agg.health().out_of_range, 1u);
  EXPECT_FALSE(agg.hasNewData());
  Vec3 y(7, 7, 7);
  AgentSets wrong(3);
  EXPECT_FALSE(agg.compute(0.0, wrong, &y));
  EXPECT_EQ(y, Vec3(7, 7, 7));
  expectParamError([&] { agg.setLeader(UavId(9)); }, "feedback.leader_id");
  EXPECT_EQ(agg.params().leader_id, UavId(1));

  const double bad[] = {0.0, -1.0, nan, INFINITY};
  for (double b : bad) {
    HapticFeedbackParams q;
    q.lambda = b;
    expectParamError([&] { HapticFeedbackAggregator a(q); }, "feedback.lambda");
    q = HapticFeedbackParams{};
    q.max_abs_component_mps = b;
    expectParamError([&] { HapticFeedbackAggregator a(q); }, "feedback.max_abs_component_mps");
    if (b != 0.0) {
      q = HapticFeedbackParams{};
      q.obstacle_gain = b;
      expectParamError([&] { HapticFeedbackAggregator a(q); }, "feedback.obstacle_gain");
      q = HapticFeedbackParams{};
      q.stale_timeout_s = b;
      expectParamError([&] { HapticFeedbackAggregator a(q); }, "feedback.stale_timeout_s");
    }
  }
  HapticFeedbackParams q;
  q.num_agents = 0;
  expectParamError([&] { HapticFeedbackAggregator a(q); }, "feedback.num_agents");
  q = HapticFeedbackParams{};
  q.num_agents = 3;
  q.leader_id = UavId(4);
  expectParamError([&] { HapticFeedbackAggregator a(q); }, "feedback.leader_id");
}
