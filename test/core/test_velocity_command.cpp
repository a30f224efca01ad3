// Tests of eq. (14) (velocity_command.hpp) and of the sets N_t, N_s (agent_sets.hpp).
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <random>
#include <set>

#include "swarm_teleop/core/agent_sets.hpp"
#include "swarm_teleop/core/velocity_command.hpp"

#include "test_support.hpp"

using swarm_teleop::core::UavId;

using namespace swarm_teleop::core;

namespace {
using swarm_teleop::core::testing::expectParamError;
}  // namespace

// u^t = lambda H[q(k)] with q(k) held between irregular receptions: compare with a reference
// LowPassFilter3 fed the held q by hand.
TEST(VelocityCommand, EqualsLambdaTimesFilteredHeldQ) {
  std::mt19937 rng(21);
  std::uniform_real_distribution<double> uq(-0.06, 0.06);
  std::uniform_real_distribution<double> u01(0.0, 1.0);
  for (int n = 0; n < 50; ++n) {
    VelocityCommandParams p;
    p.lambda = 5.0 + 30.0 * u01(rng);
    p.stale_timeout_s = 0.0;
    VelocityCommand vc(p);
    LowPassFilter3 ref(p.filter);
    Vec3 held = Vec3::Zero();
    double t = 0.0;
    for (int k = 0; k < 3000; ++k) {
      t += p.filter.dt_s;
      if (u01(rng) < 0.4) {  // irregular reception
        const Vec3 q(uq(rng), uq(rng), uq(rng));
        ASSERT_TRUE(vc.receive(t - 0.3 * p.filter.dt_s * u01(rng), q));
        held = q;
      }
      vc.step(t, true);
      ref.step(held);
      ASSERT_LT((vc.command_mps() - p.lambda * ref.output()).norm(), 1e-12);
      ASSERT_LT((vc.commandRate_mps2() - p.lambda * ref.derivative()).norm(), 1e-9);
    }
    // With a constant q, u^t -> lambda q (unity DC gain of H).
    const Vec3 q(uq(rng), uq(rng), uq(rng));
    vc.receive(t, q);
    for (int k = 0; k < 3000; ++k) vc.step(t += p.filter.dt_s, true);
    ASSERT_LT((vc.command_mps() - p.lambda * q).norm(), 1e-9);
  }
}

// Outside N_t: zero for an agent never in N_t; smooth decay (C^1: bounded rate) after leaving.
TEST(VelocityCommand, ZeroOutsideControlSetAndSmoothSwitching) {
  std::mt19937 rng(22);
  std::uniform_real_distribution<double> uq(-0.06, 0.06);
  VelocityCommandParams p;
  p.stale_timeout_s = 0.0;
  for (int n = 0; n < 50; ++n) {
    VelocityCommand never(p);
    VelocityCommand sw(p);
    const Vec3 q(uq(rng), uq(rng), uq(rng));
    never.receive(0.0, q);
    sw.receive(0.0, q);
    double t = 0.0;
    Vec3 prev = Vec3::Zero();
    double max_jump = 0.0;
    for (int k = 0; k < 2000; ++k) {
      t += p.filter.dt_s;
      const bool member = (k / 200) % 2 == 0;  // toggles every 200 steps
      never.step(t, false);
      sw.step(t, member);
      ASSERT_EQ(never.command_mps(), Vec3::Zero());
      ASSERT_EQ(never.commandRate_mps2(), Vec3::Zero());
      max_jump = std::max(max_jump, (sw.command_mps() - prev).norm());
      prev = sw.command_mps();
      if (k % 200 == 199 && !member) {  // long outside N_t: decayed to ~0
        ASSERT_LT(sw.command_mps().norm(), 1e-6 * p.lambda * 0.1);
      }
    }
    // one step of a C^1 signal changes it by at most ~ max rate * dt: bounded by lambda |q|
    // times the largest one-step response of H (gamma(0)) -- no jumps to lambda q at once.
    const double bound = p.lambda * q.norm() * 0.06;
    ASSERT_LT(max_jump, bound);
  }
}

TEST(VelocityCommand, StaleTimeoutDecaysToZeroAndResumes) {
  VelocityCommandParams p;
  p.stale_timeout_s = 0.3;
  std::mt19937 rng(23);
  std::uniform_real_distribution<double> uq(-0.06, 0.06);
  for (int n = 0; n < 30; ++n) {
    VelocityCommand vc(p);
    double t = 0.0;
    // Never received: stale, zero command.
    for (int k = 0; k < 10; ++k) vc.step(t += p.filter.dt_s, true);
    ASSERT_TRUE(vc.stale());
    ASSERT_EQ(vc.command_mps(), Vec3::Zero());
    const Vec3 q(0.02 + uq(rng) * 0.5, uq(rng), uq(rng));
    vc.receive(t, q);
    for (int k = 0; k < 40; ++k) vc.step(t += p.filter.dt_s, true);  // 0.27 s < timeout
    ASSERT_FALSE(vc.stale());
    ASSERT_GT(vc.command_mps().norm(), 0.5 * p.lambda * q.norm());
    for (int k = 0; k < 600; ++k) vc.step(t += p.filter.dt_s, true);  // 4 s without data
    ASSERT_TRUE(vc.stale());
    ASSERT_LT(vc.command_mps().norm(), 1e-6);
    ASSERT_EQ(vc.health().stale, 1u);
    vc.receive(t, q);
    for (int k = 0; k < 20; ++k) {
      if (k % 5 == 0) vc.receive(t, q);
      vc.step(t += p.filter.dt_s, true);
    }
    ASSERT_FALSE(vc.stale());
    ASSERT_GT(vc.command_mps().norm(), 0.3 * p.lambda * q.norm());
  }
}

TEST(VelocityCommand, BadInputIsCountedAndHeld) {
  VelocityCommandParams p;
  p.stale_timeout_s = 0.0;
  VelocityCommand vc(p);
  std::mt19937 rng(24);
  std::uniform_real_distribution<double> uq(-0.06, 0.06);
  const double nan = std::nan("");
  double t = 1.0;
  Vec3 good(0.01, 0.02, -0.03);
  ASSERT_TRUE(vc.receive(t, good));
  std::uint64_t nonfinite = 0, range = 0, malformed = 0;
  for (int k = 0; k < 3000; ++k) {
    t += p.filter.dt_s;
    const int kind = k % 6;
    Vec3 q(uq(rng), uq(rng), uq(rng));
    bool ok = true;
    if (kind == 1) { q(k % 3) = nan; ok = false; ++nonfinite; }
    if (kind == 2) { q(k % 3) = -INFINITY; ok = false; ++nonfinite; }
    if (kind == 3) { q(k % 3) = 5.0; ok = false; ++range; }
    if (kind == 4) {
      ASSERT_FALSE(vc.receive(nan, q));
      ++malformed;
      ok = false;
    } else if (kind == 5) {
      ASSERT_FALSE(vc.receive(t - 10.0, q));  // reception time going backwards
      ++range;
      ok = false;
    } else {
      ASSERT_EQ(vc.receive(t, q), ok);
    }
    if (ok) good = q;
    ASSERT_EQ(vc.heldQ_m(), good);
    vc.step(t, true);
    ASSERT_TRUE(vc.command_mps().allFinite());
    ASSERT_TRUE(vc.commandRate_mps2().allFinite());
  }
  EXPECT_EQ(vc.health().non_finite, nonfinite);
  EXPECT_EQ(vc.health().out_of_range, range);
  EXPECT_EQ(vc.health().malformed, malformed);
  EXPECT_LT(vc.command_mps().cwiseAbs().maxCoeff(), p.lambda * 0.06 * (1 + 1e-9));
}

TEST(VelocityCommand, BadParametersThrowNamingTheKey) {
  const double bad[] = {0.0, -2.0, std::nan(""), INFINITY};
  for (double b : bad) {
    VelocityCommandParams p;
    p.lambda = b;
    expectParamError([&] { VelocityCommand v(p); }, "teleop.lambda");
    p = VelocityCommandParams{};
    p.filter.time_constant_s = b;
    expectParamError([&] { VelocityCommand v(p); }, "teleop.filter.time_constant_s");
    p = VelocityCommandParams{};
    p.max_abs_q_m = b;
    expectParamError([&] { VelocityCommand v(p); }, "teleop.max_abs_q_m");
    if (b != 0.0) {
      p = VelocityCommandParams{};
      p.stale_timeout_s = b;
      expectParamError([&] { VelocityCommand v(p); }, "teleop.stale_timeout_s");
    }
  }
}

// ------------------------------------------------------------------ AgentSets (N_t, N_s)

TEST(AgentSets, RandomSubsetsMembershipAndCardinalities) {
  std::mt19937 rng(25);
  for (int n = 0; n < 500; ++n) {
    const int N = 1 + static_cast<int>(rng() % 64);
    AgentSets s(N);
    ASSERT_EQ(s.numControl(), N);
    ASSERT_EQ(s.numSensing(), N);
    for (int rep = 0; rep < 5; ++rep) {
      std::vector<int> ids;
      for (int i = 1; i <= N; ++i) ids.push_back(i);
      std::shuffle(ids.begin(), ids.end(), rng);
      const int nt = static_cast<int>(rng() % (N + 1));
      const int ns = 1 + static_cast<int>(rng() % N);
      std::vector<int> t(ids.begin(), ids.begin() + nt);
      std::shuffle(ids.begin(), ids.end(), rng);
      std::vector<int> sn(ids.begin(), ids.begin() + ns);
      s.setControlSet(t);
      s.setSensingSet(sn);
      ASSERT_EQ(s.numControl(), nt);
      ASSERT_EQ(s.numSensing(), ns);
      const std::set<int> ts(t.begin(), t.end()), ss(sn.begin(), sn.end());
      for (int id = -2; id <= N + 2; ++id) {
        ASSERT_EQ(s.inControl(UavId(id)), ts.count(id) == 1) << id;
        ASSERT_EQ(s.inSensing(UavId(id)), ss.count(id) == 1) << id;
      }
      ASSERT_TRUE(std::is_sorted(s.control().begin(), s.control().end()));
      ASSERT_TRUE(std::is_sorted(s.sensing().begin(), s.sensing().end()));
    }
  }
}

TEST(AgentSets, InvalidSetsThrowNamingTheKeyAndKeepPreviousSets) {
  AgentSets s(5);
  s.setControlSet({2, 4});
  s.setSensingSet({1, 3});
  expectParamError([&] { s.setControlSet({0}); }, "sets.control");
  expectParamError([&] { s.setControlSet({6}); }, "sets.control");
  expectParamError([&] { s.setControlSet({2, 3, 2}); }, "sets.control");
  expectParamError([&] { s.setSensingSet({}); }, "sets.sensing");
  expectParamError([&] { s.setSensingSet({-1, 2}); }, "sets.sensing");
  expectParamError([&] { s.setSensingSet({5, 5}); }, "sets.sensing");
  expectParamError([&] { AgentSets bad(0); }, "uavs.count");
  EXPECT_EQ(s.control(), (std::vector<int>{2, 4}));
  EXPECT_EQ(s.sensing(), (std::vector<int>{1, 3}));
  s.setControlSet({});  // empty N_t is allowed (documented)
  EXPECT_EQ(s.numControl(), 0);
  EXPECT_FALSE(s.inControl(UavId(2)));
}

// N_t as runtime data driving N VelocityCommand objects: exactly the members move.
TEST(AgentSets, ControlSetDrivesVelocityCommandsOfNAgents) {
  std::mt19937 rng(26);
  const int N = 12;
  AgentSets sets(N);
  VelocityCommandParams p;
  p.stale_timeout_s = 0.0;
  std::vector<VelocityCommand> vcs(N, VelocityCommand(p));
  const Vec3 q(0.03, -0.01, 0.02);
  double t = 0.0;
  for (int epoch = 0; epoch < 20; ++epoch) {
    std::vector<int> ctrl;
    for (int id = 1; id <= N; ++id) {
      if (rng() % 2) ctrl.push_back(id);
    }
    sets.setControlSet(ctrl);
    for (int k = 0; k < 1500; ++k) {
      t += p.filter.dt_s;
      for (int id = 1; id <= N; ++id) {
        auto& vc = vcs[static_cast<std::size_t>(id - 1)];
        vc.receive(t, q);
        vc.step(t, sets.inControl(UavId(id)));
      }
    }
    for (int id = 1; id <= N; ++id) {
      const Vec3 u = vcs[static_cast<std::size_t>(id - 1)].command_mps();
      if (sets.inControl(UavId(id))) {
        ASSERT_LT((u - p.lambda * q).norm(), 1e-8);
      } else {
        ASSERT_LT(u.norm(), 1e-8);
      }
    }
  }
}
