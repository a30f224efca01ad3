// SimBridge's simulator-side extras on memq:// with the real Plant: the SIM_CLOCK cadence
// (count, times and seq exact for a number of physics steps and a clock rate; validation of
// --clock-hz) and the live operator's HAND_TARGET (script -> live -> hold centre -> script,
// rejections counted and never applied), plus the conversions of both types.
#include <gtest/gtest.h>

#include <lcm/lcm-cpp.hpp>

#include <cmath>
#include <cstdio>
#include <cstdint>
#include <limits>
#include <string>
#include <vector>

#include "swarm_teleop/links/lcm_conversions.hpp"
#include "swarm_teleop/links/lcm_link.hpp"
#include "swarm_teleop/sim/lcm/sim_bridge.hpp"
#include "swarm_teleop/sim/plant.hpp"
#include "lcm/bridge_test_support.hpp"

namespace st = swarm_teleop;
namespace ll = swarm_teleop::links;
namespace msg = swarm_teleop_lcm;
using st::core::Rejection;
using st::core::Vec3;

namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

using swarm_teleop::test::onePlant;

void runUntil(st::sim::SimBridge& b, double t_end_s) {
  while (b.nextEventTime_s() <= t_end_s + 1e-12) {
    b.service();
    b.runNextEvents();
  }
}

struct ClockSink {
  std::vector<msg::sim_clock_t> m;
  void onClock(const lcm::ReceiveBuffer*, const std::string&, const msg::sim_clock_t* c) { m.push_back(*c); }
};

}  // namespace

TEST(SimClock, TickTimeIsExactIntegerNanoseconds) {
  EXPECT_EQ(ll::tickTime_ns(0, 5000), 0);
  EXPECT_EQ(ll::tickTime_ns(1, 5000), 200000);
  EXPECT_EQ(ll::tickTime_ns(5000, 5000), 1000000000);
  EXPECT_EQ(ll::tickTime_ns(1, 3000), 333333);   // rounded to nearest
  EXPECT_EQ(ll::tickTime_ns(2, 3000), 666667);
  // 30 days at 5 kHz: tick * 1e9 would overflow int64, the split does not.
  const std::int64_t tick = 5000LL * 86400 * 30;
  EXPECT_EQ(ll::tickTime_ns(tick, 5000), 86400LL * 30 * 1000000000LL);
  EXPECT_EQ(ll::tickTime_ns(-3, 5000), 0);
}

TEST(SimClock, ConversionsValidate) {
  ll::SimClockSample c{12345, 7}, out;
  const msg::sim_clock_t m = ll::toLcm(c);
  EXPECT_EQ(ll::fromLcm(m, &out), Rejection::kNone);
  EXPECT_EQ(out.sim_time_ns, 12345);
  EXPECT_EQ(out.seq, 7u);
  msg::sim_clock_t bad = m;
  bad.seq = 0;
  EXPECT_EQ(ll::fromLcm(bad, &out), Rejection::kMalformed);
  bad = m;
  bad.sim_time_ns = -1;
  EXPECT_EQ(ll::fromLcm(bad, &out), Rejection::kOutOfRange);
  EXPECT_EQ(ll::channelName(ll::Link::kSimClock), "SIM_CLOCK");
  EXPECT_EQ(ll::channelName(ll::Link::kHandTarget), "HAND_TARGET");
  EXPECT_FALSE(ll::isPerUav(ll::Link::kSimClock));
  // SIM_CLOCK on the device downlink (the base port), HAND_TARGET on the device uplink (+ 1).
  EXPECT_EQ(ll::linkUrl("udpm://239.255.76.67:7667?ttl=0", ll::Link::kSimClock), "udpm://239.255.76.67:7667?ttl=0");
  EXPECT_EQ(ll::linkUrl("udpm://239.255.76.67:7667?ttl=0", ll::Link::kHandTarget), "udpm://239.255.76.67:7668?ttl=0");
}

TEST(SimClock, CadenceOnMemqIsExactForEachRate) {
  // physics 1 kHz, device 2.5 kHz (base 5 kHz). For n physics steps and divider k = 1000 / hz,
  // ceil(n / k) messages at t = j k ms, seq j + 1.
  const int n_steps = 1000;
  for (int hz : {1000, 500, 250, 100, 1, 0}) {
    lcm::LCM lcm("memq://");
    ASSERT_TRUE(lcm.good());
    st::sim::Plant plant(onePlant());
    ll::LcmLinks links(lcm);
    st::sim::SimBridgeParams p;
    p.clock_hz = hz;
    st::sim::SimBridge bridge(plant, links, p);
    ClockSink sink;
    lcm.subscribe("SIM_CLOCK", &ClockSink::onClock, &sink);
    runUntil(bridge, (n_steps - 0.5) * 1e-3);  // physics ticks at 0, 1, ..., 999 ms
    while (lcm.handleTimeout(0) > 0) {
    }
    ASSERT_EQ(bridge.stats().physics_steps, static_cast<std::uint64_t>(n_steps));
    const int k = hz > 0 ? 1000 / hz : 0;
    const std::size_t expected = hz > 0 ? static_cast<std::size_t>((n_steps + k - 1) / k) : 0u;
    int bad_time = 0, bad_seq = 0;
    for (std::size_t j = 0; j < sink.m.size(); ++j) {
      if (sink.m[j].sim_time_ns != static_cast<std::int64_t>(j) * k * 1000000LL) ++bad_time;
      if (sink.m[j].seq != static_cast<std::int64_t>(j + 1)) ++bad_seq;
    }
    std::printf("clock_hz %4d: divider %d, %zu SIM_CLOCK msgs over %d physics steps (expected %zu), last %.3f s, "
                "%d wrong times, %d wrong seq\n",
                hz, bridge.clockDivider(), sink.m.size(), n_steps, expected,
                sink.m.empty() ? 0.0 : 1e-9 * static_cast<double>(sink.m.back().sim_time_ns), bad_time, bad_seq);
    EXPECT_EQ(bridge.clockDivider(), k);
    EXPECT_EQ(sink.m.size(), expected);
    EXPECT_EQ(bridge.stats().clock_out, expected);
    EXPECT_EQ(bad_time, 0);
    EXPECT_EQ(bad_seq, 0);
  }
}

TEST(SimClock, ClockTimeNeverAheadOfTheBridgeAndFollowsTheTicksImu) {
  // Each message is published in the begin half of its tick, after the tick's IMU samples: its
  // time equals their stamp, so a receiver that sees the clock has the samples of that time.
  lcm::LCM lcm("memq://");
  st::sim::Plant plant(onePlant());
  ll::LcmLinks links(lcm);
  st::sim::SimBridge bridge(plant, links, st::sim::SimBridgeParams{});  // 1 kHz clock, 500 Hz IMU
  std::vector<std::int64_t> order;  // +ns for a clock message, -(us + 1) for an IMU message
  struct S {
    std::vector<std::int64_t>* o;
    void clock(const lcm::ReceiveBuffer*, const std::string&, const msg::sim_clock_t* c) { o->push_back(c->sim_time_ns); }
    void imu(const lcm::ReceiveBuffer*, const std::string&, const msg::imu_t* m) { o->push_back(-(m->utime + 1)); }
  } s{&order};
  lcm.subscribe("SIM_CLOCK", &S::clock, &s);
  lcm.subscribe("UAV1_IMU", &S::imu, &s);
  int mismatched = 0, checked = 0;
  while (bridge.nextEventTime_s() <= 0.1) {
    bridge.runNextEvents();
    while (lcm.handleTimeout(0) > 0) {
    }
  }
  for (std::size_t i = 0; i < order.size(); ++i) {
    if (order[i] >= 0) continue;
    const std::int64_t imu_us = -order[i] - 1;
    ++checked;
    // the next message must be the clock of the same tick
    if (i + 1 >= order.size() || order[i + 1] < 0 || order[i + 1] != imu_us * 1000) ++mismatched;
  }
  std::printf("first 0.1 s: %d IMU samples each right before a SIM_CLOCK of the same time: %d mismatched\n", checked,
              mismatched);
  EXPECT_EQ(checked, 51);
  EXPECT_EQ(mismatched, 0);
}

TEST(SimClock, BadClockRateIsRefusedNamingTheKey) {
  lcm::LCM lcm("memq://");
  st::sim::Plant plant(onePlant());
  ll::LcmLinks links(lcm);
  for (int hz : {300, 2000, -1, 7}) {
    st::sim::SimBridgeParams p;
    p.clock_hz = hz;
    try {
      st::sim::SimBridge b(plant, links, p);
      ADD_FAILURE() << "clock_hz " << hz << " accepted";
    } catch (const st::core::ParamError& e) {
      std::printf("clock_hz %d: %s\n", hz, e.what());
      EXPECT_NE(std::string(e.what()).find("sim_node.clock_hz"), std::string::npos) << e.what();
    }
  }
  st::sim::SimBridgeParams p;
  p.hand_timeout_s = 0.0;
  EXPECT_THROW(st::sim::SimBridge(plant, links, p), st::core::ParamError);
}

// ---------------------------------------------------------------- HAND_TARGET

TEST(HandTarget, ConversionsValidate) {
  ll::HandTargetLimits lim;  // 0.06 m
  ll::HandTarget t;
  t.stamp_s = 1.5;
  t.target_m = Vec3(0.03, -0.02, 0.01);
  t.seq = 4;
  const msg::hand_target_t m = ll::toLcm(t);
  EXPECT_EQ(m.utime, 1500000);
  EXPECT_EQ(m.active, 1);
  ll::HandTarget out;
  ASSERT_EQ(ll::fromLcm(m, lim, &out), Rejection::kNone);
  EXPECT_EQ(out.target_m, t.target_m);
  EXPECT_TRUE(out.active);
  auto verdict = [&](auto edit) {
    msg::hand_target_t b = m;
    edit(b);
    ll::HandTarget o;
    o.seq = 99;
    const Rejection r = ll::fromLcm(b, lim, &o);
    EXPECT_EQ(o.seq, 99u) << "rejected message must not be written";
    return r;
  };
  EXPECT_EQ(verdict([](msg::hand_target_t& b) { b.target_m[1] = kNaN; }), Rejection::kNonFinite);
  EXPECT_EQ(verdict([](msg::hand_target_t& b) { b.target_m[2] = INFINITY; }), Rejection::kNonFinite);
  EXPECT_EQ(verdict([](msg::hand_target_t& b) { b.seq = 0; }), Rejection::kMalformed);
  EXPECT_EQ(verdict([](msg::hand_target_t& b) { b.active = 2; }), Rejection::kMalformed);
  EXPECT_EQ(verdict([](msg::hand_target_t& b) { b.target_m[0] = 0.0601; }), Rejection::kOutOfRange);
  EXPECT_EQ(verdict([](msg::hand_target_t& b) { b.utime = -1; }), Rejection::kOutOfRange);
}

namespace {

struct HandRig {
  lcm::LCM lcm{"memq://"};
  st::sim::Plant plant;
  ll::LcmLinks links{lcm};
  st::sim::SimBridge bridge;
  std::int64_t seq = 0;
  explicit HandRig(const st::sim::PlantParams& p) : plant(p), bridge(plant, links, st::sim::SimBridgeParams{}) {}
  void send(const Vec3& target, int active = 1, std::int64_t s = -1) {
    msg::hand_target_t m{};
    m.utime = 0;
    m.seq = s >= 0 ? s : ++seq;
    for (int i = 0; i < 3; ++i) m.target_m[i] = target(i);
    m.active = static_cast<std::int8_t>(active);
    lcm.publish("HAND_TARGET", &m);
  }
  // Sends `target` at 50 Hz of simulation time for `dur_s`.
  void sendFor(const Vec3& target, double dur_s, int active = 1) {
    const double t_end = bridge.time_s() + dur_s;
    while (bridge.time_s() < t_end - 1e-9) {
      send(target, active);
      runUntil(bridge, bridge.time_s() + 0.02);
    }
  }
  double qx() const { return plant.device().q_m().x(); }
};

}  // namespace

TEST(HandTarget, LiveTargetOverridesScriptThenStaleHoldsCentreThenInactiveReturnsToScript) {
  // A script that holds the tip at y = +20 mm, so that the script, the live target (x) and the
  // centre hold are told apart.
  st::sim::PlantParams pp = onePlant();
  st::sim::OperatorKeyframe k;
  k.target_m = Vec3(0.0, 0.02, 0.0);
  pp.hand.script = {k};
  HandRig rig(pp);
  runUntil(rig.bridge, 1.0);
  const Vec3 q_script = rig.plant.device().q_m();
  EXPECT_EQ(rig.bridge.handMode(), st::sim::HandMode::kScript);

  // Live target 30 mm along x for 1 s: the spring-damper (K_h 150 N/m, B_h 4 N s/m, ~0.22 kg)
  // settles in ~0.5 s; no HAPTIC_FORCE, so q -> target.
  const double step = 0.03;
  const double t_live = rig.bridge.time_s();
  double t_half = -1.0;
  while (rig.bridge.time_s() < t_live + 1.0 - 1e-9) {
    rig.send(Vec3(step, 0, 0));
    runUntil(rig.bridge, rig.bridge.time_s() + 0.02);
    if (t_half < 0 && rig.qx() > 0.5 * step) t_half = rig.bridge.time_s() - t_live;
  }
  const Vec3 q_live = rig.plant.device().q_m();
  EXPECT_EQ(rig.bridge.handMode(), st::sim::HandMode::kLive);
  EXPECT_EQ(rig.bridge.stats().hand_overrides, 1u);

  // Bad targets while live: none applied (the tip stays at the live target).
  rig.send(Vec3(kNaN, 0, 0));
  rig.send(Vec3(0.1, 0, 0));        // outside the 0.06 m workspace
  rig.send(Vec3(0.0, 0, 0), 2);     // active = 2
  rig.send(Vec3(0.0, 0, 0), 1, 1);  // old seq
  const char junk[3] = {1, 2, 3};
  rig.lcm.publish("HAND_TARGET", junk, sizeof junk);
  runUntil(rig.bridge, rig.bridge.time_s() + 0.3);  // within the 0.5 s timeout: still live
  const Vec3 q_after_bad = rig.plant.device().q_m();
  EXPECT_EQ(rig.bridge.handMode(), st::sim::HandMode::kLive);

  // Silence: stale 0.5 s after the last accepted target's receipt -> hold centre.
  const double t_silent = rig.bridge.handInbox().receivedAt_s();
  double t_hold = -1.0;
  while (rig.bridge.time_s() < t_silent + 2.0) {
    runUntil(rig.bridge, rig.bridge.time_s() + 0.01);
    if (t_hold < 0 && rig.bridge.handMode() == st::sim::HandMode::kHold) t_hold = rig.bridge.time_s() - t_silent;
  }
  const Vec3 q_hold = rig.plant.device().q_m();

  // Back live, then active = 0: the script again.
  rig.sendFor(Vec3(-0.02, 0, 0.01), 0.6);
  const Vec3 q_live2 = rig.plant.device().q_m();
  rig.sendFor(Vec3::Zero(), 1.0, 0);
  const Vec3 q_released = rig.plant.device().q_m();

  const auto& s = rig.bridge.stats();
  const auto& h = rig.bridge.handInbox().health();
  std::printf("script q = (%.2f, %.2f, %.2f) mm; live 30 mm x: half way after %.3f s, q after 1 s = (%.2f, %.2f, %.2f) mm; "
              "after bad targets (%.2f, %.2f, %.2f) mm\n",
              1e3 * q_script.x(), 1e3 * q_script.y(), 1e3 * q_script.z(), t_half, 1e3 * q_live.x(), 1e3 * q_live.y(),
              1e3 * q_live.z(), 1e3 * q_after_bad.x(), 1e3 * q_after_bad.y(), 1e3 * q_after_bad.z());
  std::printf("silent: hold after %.3f s, q after 2 s = (%.2f, %.2f, %.2f) mm; live again (-20, 0, 10) mm -> (%.2f, %.2f, %.2f); "
              "released -> (%.2f, %.2f, %.2f) mm\n",
              t_hold, 1e3 * q_hold.x(), 1e3 * q_hold.y(), 1e3 * q_hold.z(), 1e3 * q_live2.x(), 1e3 * q_live2.y(),
              1e3 * q_live2.z(), 1e3 * q_released.x(), 1e3 * q_released.y(), 1e3 * q_released.z());
  std::printf("hand stats: accepted %llu, rejected %llu (nonfinite %llu, range %llu, stale %llu, malformed %llu); "
              "overrides %llu, timeouts %llu, releases %llu, live %llu / hold %llu device steps\n",
              static_cast<unsigned long long>(h.accepted), static_cast<unsigned long long>(s.hand_rejected),
              static_cast<unsigned long long>(h.non_finite), static_cast<unsigned long long>(h.out_of_range),
              static_cast<unsigned long long>(h.stale), static_cast<unsigned long long>(h.malformed),
              static_cast<unsigned long long>(s.hand_overrides), static_cast<unsigned long long>(s.hand_timeouts),
              static_cast<unsigned long long>(s.hand_releases), static_cast<unsigned long long>(s.hand_live_steps),
              static_cast<unsigned long long>(s.hand_hold_steps));

  EXPECT_NEAR(q_script.y(), 0.02, 2e-3);
  EXPECT_GT(t_half, 0.0);
  EXPECT_LT(t_half, 0.5);
  EXPECT_NEAR(q_live.x(), step, 2e-3);
  EXPECT_NEAR(q_live.y(), 0.0, 2e-3);  // the script's y no longer applies
  EXPECT_NEAR(q_after_bad.x(), step, 2e-3);
  EXPECT_EQ(h.non_finite, 1u);
  EXPECT_EQ(h.out_of_range, 1u);
  EXPECT_EQ(h.malformed, 2u);
  EXPECT_EQ(h.stale, 1u);
  EXPECT_EQ(s.hand_rejected, 5u);
  EXPECT_EQ(s.last_hand_rejection, Rejection::kMalformed);
  // Stale exactly once the 0.5 s timeout has passed (to the 10 ms polling of this test).
  EXPECT_GE(t_hold, 0.5);
  EXPECT_LE(t_hold, 0.52);
  EXPECT_LT(q_hold.norm(), 2e-3);
  EXPECT_NEAR(q_live2.x(), -0.02, 3e-3);
  EXPECT_NEAR(q_live2.z(), 0.01, 3e-3);
  EXPECT_NEAR(q_released.y(), 0.02, 3e-3);
  EXPECT_NEAR(q_released.x(), 0.0, 3e-3);
  EXPECT_EQ(rig.bridge.handMode(), st::sim::HandMode::kScript);
  EXPECT_EQ(s.hand_overrides, 2u);
  EXPECT_EQ(s.hand_timeouts, 1u);
  EXPECT_EQ(s.hand_releases, 1u);
}

TEST(HandTarget, WithoutHandTargetsTheScriptedHandIsUnchanged) {
  // Two plants with the same script, one behind a bridge that never gets a HAND_TARGET: the
  // device trajectories are bit-identical to stepping the plant directly.
  st::sim::PlantParams pp = onePlant();
  st::sim::OperatorKeyframe a, b;
  a.t_s = 0.0;
  b.t_s = 0.5;
  b.target_m = Vec3(0.04, -0.01, 0.02);
  pp.hand.script = {a, b};
  HandRig rig(pp);
  st::sim::Plant direct(pp);
  runUntil(rig.bridge, 1.0);
  for (int k = 0; k < 2500; ++k) direct.stepDevice(Vec3::Zero());  // 1 s of device steps (ticks 0 .. 1 s)
  direct.stepDevice(Vec3::Zero());                                   // the bridge's tick at t = 1.0 too
  const Vec3 d = rig.plant.device().q_m() - direct.device().q_m();
  std::printf("script-only bridge vs direct plant after %llu device steps: |dq| = %.3g m\n",
              static_cast<unsigned long long>(rig.bridge.stats().device_steps), d.norm());
  EXPECT_EQ(rig.bridge.stats().device_steps, 2501u);
  EXPECT_EQ(d.norm(), 0.0);
  EXPECT_EQ(rig.bridge.stats().hand_live_steps + rig.bridge.stats().hand_hold_steps, 0u);
}

TEST(HumanHandOverride, RefusesBadTargetsAndIgnoresReleaseWhileSet) {
  st::sim::HumanHandParams p;
  st::sim::OperatorKeyframe k;
  k.released = true;
  p.script = {k};
  st::sim::HumanHand hand(p);
  const Vec3 q = Vec3::Zero(), qd = Vec3::Zero();
  EXPECT_EQ(hand.force_N(1.0, q, qd), Vec3::Zero());  // released by the script
  EXPECT_TRUE(hand.setTargetOverride(Vec3(0.01, 0, 0)));
  EXPECT_FALSE(hand.released(1.0));
  EXPECT_NEAR(hand.force_N(1.0, q, qd).x(), 150.0 * 0.01, 1e-12);
  EXPECT_FALSE(hand.setTargetOverride(Vec3(kNaN, 0, 0)));
  EXPECT_FALSE(hand.setTargetOverride(Vec3(0, 0.3, 0)));
  EXPECT_EQ(hand.target_m(1.0), Vec3(0.01, 0, 0));  // the previous override stays
  EXPECT_EQ(hand.health().non_finite, 1u);
  EXPECT_EQ(hand.health().out_of_range, 1u);
  hand.clearTargetOverride();
  EXPECT_TRUE(hand.released(1.0));
}
