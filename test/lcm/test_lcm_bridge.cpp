// LCM hardware links at run time: the pacer's never-early property, the SimBridge on memq:// with
// the real Plant (schedule counts, rejection of bad commands, watchdogs), and the SimBridge on
// LcmLinks (memq://, and udpm in a private network namespace as root: one direction of one link
// group per port). The preflight and LcmLinks alone: test_preflight, test_lcm_links_pool.
#include <gtest/gtest.h>

#include <lcm/lcm-cpp.hpp>

#include <sched.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <limits>
#include <map>
#include <stdexcept>
#include <random>
#include <string>
#include <vector>

#include "swarm_teleop/links/foreign_channels.hpp"
#include "swarm_teleop/links/lcm_conversions.hpp"
#include "swarm_teleop/links/lcm_link.hpp"
#include "swarm_teleop/sim/lcm/real_time_pacer.hpp"
#include "swarm_teleop/sim/lcm/sim_bridge.hpp"
#include "swarm_teleop/sim/stack_faults.hpp"
#include "swarm_teleop/sim/plant.hpp"
#include "lcm/netns_test_support.hpp"

using swarm_teleop::core::UavId;

namespace st = swarm_teleop;
namespace ll = swarm_teleop::links;
namespace msg = swarm_teleop_lcm;
using st::core::Rejection;
using st::core::Vec3;
using st::core::Vec4;

namespace {
constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
}  // namespace

// ---------------------------------------------------------------- pacer

TEST(RealTimePacer, NeverEarlyAndRebasesAfterAStall) {
  st::sim::RealTimePacerParams pp;
  pp.rtf = 4.0;
  pp.max_lag_s = 0.05;
  st::sim::RealTimePacer pacer(pp);
  // The reference is read before start(): the pacer's own origin is then at or after it, so a
  // preemption between the two can only make an event look late, never early.
  const std::int64_t t0 = st::sim::monotonicNow_ns();
  pacer.start(0.0);
  double worst_early_s = 0.0;
  for (int k = 1; k <= 200; ++k) {  // 200 events of 1 ms sim = 50 ms wall at rtf 4
    const double t = 1e-3 * k;
    while (!pacer.waitUntil(t)) {
    }
    const double wall = static_cast<double>(st::sim::monotonicNow_ns() - t0) * 1e-9;
    worst_early_s = std::max(worst_early_s, t / pp.rtf - wall);
  }
  EXPECT_LE(worst_early_s, 1e-6);  // absolute deadlines: never ahead of the schedule
  const std::uint64_t rebases_before = pacer.rebases();
  usleep(150000);  // a stall of 150 ms wall
  ASSERT_TRUE(pacer.waitUntil(0.201));
  EXPECT_EQ(pacer.rebases(), rebases_before + 1);
  // After the re-base the next event is due 1 ms sim / 4 = 0.25 ms later, not in the past.
  const std::int64_t before = st::sim::monotonicNow_ns();
  ASSERT_TRUE(pacer.waitUntil(0.202));
  const double waited_s = static_cast<double>(st::sim::monotonicNow_ns() - before) * 1e-9;
  EXPECT_GT(waited_s, 0.0);
  std::printf("pacer: worst early %.3g s, max late %.3f ms, late events %llu, rebases %llu, "
              "waited %.3f ms after re-base\n",
              worst_early_s, pacer.maxLate_s() * 1e3, static_cast<unsigned long long>(pacer.lateEvents()),
              static_cast<unsigned long long>(pacer.rebases()), waited_s * 1e3);
  EXPECT_THROW(st::sim::RealTimePacer(st::sim::RealTimePacerParams{0.0, 1e-3, 0.25}), st::core::ParamError);
}

// ---------------------------------------------------------------- SimBridge on memq://

namespace {

struct Sink {
  int imu = 0, mocap = 0, haptic = 0;
  std::vector<double> imu_utime_s, haptic_q0;
  msg::imu_t last_imu{};
  msg::haptic_state_t last_haptic{};
  void onImu(const lcm::ReceiveBuffer*, const std::string&, const msg::imu_t* m) {
    ++imu;
    last_imu = *m;
    imu_utime_s.push_back(ll::fromUtime(m->utime));
  }
  void onMocap(const lcm::ReceiveBuffer*, const std::string&, const msg::mocap_t*) { ++mocap; }
  void onHaptic(const lcm::ReceiveBuffer*, const std::string&, const msg::haptic_state_t* m) {
    ++haptic;
    last_haptic = *m;
  }
};

st::sim::PlantParams twoUavPlant() {
  st::sim::PlantParams p;
  st::core::RigidBodyState s;
  s.pos_ned_m = Vec3(0, 0, -2);
  p.initial_states.push_back(s);
  s.pos_ned_m = Vec3(3, 0, -2);
  p.initial_states.push_back(s);
  return p;
}

// Runs the bridge until simulation time t_end_s, servicing LCM before every event (as sim_node).
void runUntil(st::sim::SimBridge& b, double t_end_s) {
  while (b.nextEventTime_s() <= t_end_s + 1e-12) {
    b.service();
    b.runNextEvents();
  }
}

}  // namespace

TEST(SimBridge, ScheduleCountsOnMemq) {
  lcm::LCM lcm("memq://");
  ASSERT_TRUE(lcm.good());
  st::sim::Plant plant(twoUavPlant());
  ll::LcmLinks links(lcm);  // memq: every link on the one bus
  st::sim::SimBridge bridge(plant, links, st::sim::SimBridgeParams{});
  EXPECT_EQ(bridge.baseHz(), 5000);
  EXPECT_EQ(bridge.imuDivider(), 2);
  Sink sink;
  lcm.subscribe("UAV[0-9]+_IMU", &Sink::onImu, &sink);
  lcm.subscribe("UAV[0-9]+_MOCAP", &Sink::onMocap, &sink);
  lcm.subscribe("HAPTIC_STATE", &Sink::onHaptic, &sink);
  runUntil(bridge, 1.0 - 1e-9);  // events at t in [0, 1)
  while (lcm.handleTimeout(0) > 0) {
  }
  const auto& s = bridge.stats();
  std::printf("1 s simulated, 2 UAVs: physics %llu, device %llu, imu %llu, mocap %llu, haptic %llu; "
              "plant t = %.4f s\n",
              static_cast<unsigned long long>(s.physics_steps), static_cast<unsigned long long>(s.device_steps),
              static_cast<unsigned long long>(s.imu_out), static_cast<unsigned long long>(s.mocap_out),
              static_cast<unsigned long long>(s.haptic_state_out), plant.time_s());
  EXPECT_EQ(s.physics_steps, 1000u);
  EXPECT_EQ(s.device_steps, 2500u);
  EXPECT_EQ(s.imu_out, 2u * 500u);
  EXPECT_EQ(s.haptic_state_out, 2500u);
  EXPECT_NEAR(static_cast<double>(s.mocap_out), 2.0 * 120.0, 2.0 * 2.0);
  EXPECT_EQ(sink.imu, 1000);
  EXPECT_EQ(sink.haptic, 2500);
  EXPECT_EQ(static_cast<std::uint64_t>(sink.mocap), s.mocap_out);
  EXPECT_NEAR(plant.time_s(), 1.0, 1e-9);
  EXPECT_NEAR(plant.device().time_s(), 1.0, 1e-9);
  // IMU stamps on the 2 ms grid; hover specific force ~ -g on z.
  for (std::size_t k = 0; k + 2 < sink.imu_utime_s.size(); k += 2) {
    EXPECT_NEAR(sink.imu_utime_s[k + 2] - sink.imu_utime_s[k], 2e-3, 1e-9);
  }
  EXPECT_NEAR(sink.last_imu.accel_body_mps2[2], -st::core::kGravity_mps2, 0.5);
  EXPECT_EQ(s.startup_hold_steps, 2u * 1000u);  // no commands: handed over hovering
}

TEST(SimBridge, BadCommandsAreRejectedCountedAndNeverApplied) {
  lcm::LCM lcm("memq://");
  st::sim::Plant plant(twoUavPlant());
  ll::LcmLinks links(lcm);  // memq: every link on the one bus
  st::sim::SimBridge bridge(plant, links, st::sim::SimBridgeParams{});
  const double hover = plant.params().quadrotor.vehicle.hoverThrust_N() / 4.0;
  std::int64_t seq = 0;
  auto sendRotor = [&](int id, const std::string& channel, double f, std::int64_t s) {
    msg::rotor_command_t m{};
    m.uav_id = id;
    m.seq = s;
    for (double& x : m.rotor_force_N) x = f;
    lcm.publish(channel, &m);
  };
  // UAV 1: valid hover commands every 2 ms for 0.2 s, then a burst of bad ones only.
  for (int k = 0; k < 100; ++k) {
    sendRotor(1, "UAV1_ROTOR_CMD", hover, ++seq);
    runUntil(bridge, bridge.time_s() + 2e-3);
  }
  const Vec3 x_ok = plant.truth(0).pos_ned_m;
  sendRotor(1, "UAV1_ROTOR_CMD", kNaN, ++seq);             // non-finite
  sendRotor(1, "UAV1_ROTOR_CMD", 50.0, ++seq);             // out of range
  sendRotor(2, "UAV1_ROTOR_CMD", 9.0, ++seq);              // wrong uav_id for the channel
  sendRotor(1, "UAV1_ROTOR_CMD", 9.0, seq - 10);           // stale seq
  sendRotor(1, "UAV7_ROTOR_CMD", 9.0, ++seq);              // no such UAV
  const char junk[5] = {1, 2, 3, 4, 5};
  lcm.publish("UAV1_ROTOR_CMD", junk, sizeof junk);         // malformed payload
  runUntil(bridge, bridge.time_s() + 0.05);                // still within the 0.1 s watchdog
  const st::core::InputHealth& h = bridge.rotorInbox(0).health();
  std::printf("UAV1 rotor inbox: %llu accepted, nonfinite %llu, range %llu, stale %llu, malformed %llu; "
              "unknown channel %llu; applied rotor forces %.4f N (hover %.4f)\n",
              static_cast<unsigned long long>(h.accepted), static_cast<unsigned long long>(h.non_finite),
              static_cast<unsigned long long>(h.out_of_range), static_cast<unsigned long long>(h.stale),
              static_cast<unsigned long long>(h.malformed),
              static_cast<unsigned long long>(bridge.stats().unknown_channel),
              plant.quadrotor(0).rotorForces_N()(0), hover);
  EXPECT_EQ(h.accepted, 100u);
  EXPECT_EQ(h.non_finite, 1u);
  EXPECT_EQ(h.out_of_range, 1u);
  EXPECT_EQ(h.stale, 1u);
  EXPECT_EQ(h.malformed, 2u);
  EXPECT_EQ(bridge.stats().unknown_channel, 1u);
  EXPECT_EQ(bridge.stats().rotor_rejected, 5u);
  // None of the bad commands reached the rotors: still at hover, the UAV has not climbed.
  EXPECT_NEAR(plant.quadrotor(0).rotorForces_N()(0), hover, 1e-9);
  EXPECT_NEAR(plant.truth(0).pos_ned_m.z(), x_ok.z(), 0.01);
  EXPECT_EQ(bridge.stats().rotor_timeouts, 0u);

  // Watchdog: no valid command for > 0.1 s -> motors to zero (UAV 1 only; UAV 2 never had a
  // command and keeps hovering).
  runUntil(bridge, bridge.time_s() + 0.3);
  EXPECT_EQ(bridge.stats().rotor_timeouts, 1u);
  EXPECT_GT(bridge.stats().rotor_timeout_steps, 200u);
  EXPECT_LT(plant.quadrotor(0).rotorForces_N()(0), 0.1 * hover);  // motor lag 0.047 s
  EXPECT_NEAR(plant.quadrotor(1).rotorForces_N()(0), hover, 1e-9);
  EXPECT_GT(plant.truth(0).vel_ned_mps.z(), 0.5);  // falling (NED z down)
  // Commands resume the rotors.
  for (int k = 0; k < 50; ++k) {
    sendRotor(1, "UAV1_ROTOR_CMD", hover, ++seq);
    runUntil(bridge, bridge.time_s() + 2e-3);
  }
  EXPECT_GT(plant.quadrotor(0).rotorForces_N()(0), 0.8 * hover);
  EXPECT_EQ(bridge.stats().rotor_timeouts, 1u);
}

TEST(SimBridge, HapticForceAppliedThenStaleGivesZero) {
  lcm::LCM lcm("memq://");
  st::sim::Plant plant(twoUavPlant());
  ll::LcmLinks links(lcm);  // memq: every link on the one bus
  st::sim::SimBridge bridge(plant, links, st::sim::SimBridgeParams{});
  Sink sink;
  lcm.subscribe("HAPTIC_STATE", &Sink::onHaptic, &sink);
  std::int64_t seq = 0;
  const double q0 = plant.device().q_m().x();
  for (int k = 0; k < 500; ++k) {  // 2 N along x for 0.5 s, one command per device step
    msg::haptic_force_t f{};
    f.seq = ++seq;
    f.force_N[0] = 2.0;
    lcm.publish("HAPTIC_FORCE", &f);
    runUntil(bridge, bridge.time_s() + 1e-3);
  }
  while (lcm.handleTimeout(0) > 0) {
  }
  EXPECT_DOUBLE_EQ(sink.last_haptic.applied_force_N[0], 2.0);
  const double q1 = plant.device().q_m().x();
  EXPECT_GT(q1 - q0, 2e-3);  // pushed along +x against the hand's spring
  msg::haptic_force_t nan{};
  nan.seq = ++seq;
  nan.force_N[1] = kNaN;
  lcm.publish("HAPTIC_FORCE", &nan);
  runUntil(bridge, bridge.time_s() + 0.2);  // > 0.05 s without a valid command
  while (lcm.handleTimeout(0) > 0) {
  }
  std::printf("haptic: q_x moved %.2f mm under 2 N; stale steps %llu, trips %llu, nonfinite %llu\n",
              (q1 - q0) * 1e3, static_cast<unsigned long long>(bridge.stats().haptic_stale_steps),
              static_cast<unsigned long long>(bridge.stats().haptic_timeouts),
              static_cast<unsigned long long>(bridge.hapticInbox().health().non_finite));
  EXPECT_EQ(bridge.hapticInbox().health().non_finite, 1u);
  EXPECT_EQ(bridge.stats().haptic_timeouts, 1u);
  EXPECT_GT(bridge.stats().haptic_stale_steps, 300u);
  EXPECT_EQ(sink.last_haptic.applied_force_N[0], 0.0);
  EXPECT_EQ(sink.last_haptic.applied_force_N[1], 0.0);
}

TEST(SimBridge, InconsistentScheduleIsRefusedNamingTheKey) {
  lcm::LCM lcm("memq://");
  st::sim::Plant plant(twoUavPlant());
  ll::LcmLinks links(lcm);
  st::sim::SimBridgeParams p;
  p.master_hz = 2000;  // device.dt_s is 1/2500
  try {
    st::sim::SimBridge b(plant, links, p);
    FAIL() << "no ParamError";
  } catch (const st::core::ParamError& e) {
    EXPECT_NE(std::string(e.what()).find("device.dt_s"), std::string::npos) << e.what();
  }
  p = st::sim::SimBridgeParams{};
  p.rotor_timeout_s = 0.0;
  EXPECT_THROW(st::sim::SimBridge(plant, links, p), st::core::ParamError);
  // A clock jump is the lockstep clock of one UAV's group stepping back: refused without
  // lockstep, and on one shared instance (memq://), where every group hears the same clock.
  p = st::sim::SimBridgeParams{};
  st::sim::FaultSpec jump;
  jump.kind = st::sim::FaultKind::kClockJump;
  jump.uav = UavId(1);
  jump.at_s = 1.0;
  jump.magnitude = 0.03;
  p.faults.push_back(jump);
  const auto refusal = [&](const st::sim::SimBridgeParams& q) {
    try {
      st::sim::SimBridge b(plant, links, q);
    } catch (const st::core::ParamError& e) {
      return std::string(e.what());
    }
    return std::string("no ParamError");
  };
  EXPECT_NE(refusal(p).find("clock_jump needs lockstep"), std::string::npos) << refusal(p);
  p.lockstep = true;
  EXPECT_NE(refusal(p).find("clock_jump needs one LCM port per UAV"), std::string::npos) << refusal(p);
  EXPECT_DOUBLE_EQ(st::sim::clockLag_s(p.faults, UavId(1), 0.999), 0.0);
  EXPECT_DOUBLE_EQ(st::sim::clockLag_s(p.faults, UavId(1), 1.0), 0.03);
  EXPECT_DOUBLE_EQ(st::sim::clockLag_s(p.faults, UavId(2), 5.0), 0.0);
}

// ---------------------------------------------------------------- LcmLinks: one port per direction of each link group

TEST(LcmLinks, TheBridgeRunsOnTheOneMemqInstance) {
  ll::LcmLinks links("memq://", 2);
  lcm::LCM& bus = links.port(ll::Port::kDeviceDown);
  st::sim::Plant plant(twoUavPlant());
  st::sim::SimBridge bridge(plant, links, st::sim::SimBridgeParams{});
  Sink sink;
  bus.subscribe("UAV[0-9]+_IMU", &Sink::onImu, &sink);
  bus.subscribe("HAPTIC_STATE", &Sink::onHaptic, &sink);
  runUntil(bridge, 0.1 - 1e-9);
  links.handleAllNonBlocking();
  std::printf("memq LcmLinks: %d IMU, %d HAPTIC_STATE received in 0.1 s simulated\n", sink.imu, sink.haptic);
  EXPECT_EQ(sink.imu, 2 * 50);
  EXPECT_EQ(sink.haptic, 250);
}

namespace {

// Counts every message of every channel an instance receives (the preflight probes aside).
struct ChannelCounter {
  std::map<std::string, int> n;
  void on(const lcm::ReceiveBuffer*, const std::string& channel) {
    if (channel.rfind("SWARM_TELEOP_PREFLIGHT_", 0) != 0) ++n[channel];
  }
  int get(const std::string& c) const {
    const auto it = n.find(c);
    return it == n.end() ? 0 : it->second;
  }
  int total() const {
    int t = 0;
    for (const auto& kv : n) t += kv.second;
    return t;
  }
};

struct SplitResult {
  int rc = 99;  // 0 ran, 1 LCM failure (err), 77 no namespace
  int imu2_imu = 0, imu2_total = 0;        // a listener on UAV 2's IMU downlink
  int mocap2_mocap = 0, mocap2_total = 0;  // on UAV 2's mocap downlink
  int dev_haptic = 0, dev_clock = 0, dev_total = 0;  // on the device downlink
  int imu_sent_per_uav = 0, mocap_sent_per_uav = 0, haptic_sent = 0, clock_sent = 0;
  int rotor2_accepted = 0, rotor1_accepted = 0, bridge_messages_in = 0;
  int bridge_foreign = 0, imu2_foreign = 0;  // counted as foreign to their port
  char bridge_last_foreign[32] = {0};
  int num_urls = 0, num_receive_urls = 0;
  char err[1024] = {0};
};

// The flight of runSplitLinksInPrivateNetns, in the child: 0 when it ran (counts in r), 1 on an
// LCM failure (r.err); throws when the bridge fails.
int flySplitLinks(SplitResult& r) {
  const std::string base = ll::kDefaultLcmUrl;
  ll::LcmLinks links(base, 2);
  r.num_urls = static_cast<int>(links.urls().size());
  r.num_receive_urls = static_cast<int>(links.receiveUrls().size());
  std::string e;
  if (!links.preflight(0.5, &e)) {
    std::snprintf(r.err, sizeof r.err, "%s", e.c_str());
    return 1;
  }
  st::sim::Plant plant(twoUavPlant());
  st::sim::SimBridge bridge(plant, links, st::sim::SimBridgeParams{});
  lcm::LCM imu2(ll::portUrl(base, ll::Port::kUavImu, UavId(2)));
  lcm::LCM mocap2(ll::portUrl(base, ll::Port::kUavMocap, UavId(2)));
  lcm::LCM dev(ll::portUrl(base, ll::Port::kDeviceDown));
  lcm::LCM up1(ll::portUrl(base, ll::Port::kUavUp, UavId(1)));  // write only
  lcm::LCM up2(ll::portUrl(base, ll::Port::kUavUp, UavId(2)));  // write only
  ChannelCounter ci, cm, cd;
  imu2.subscribe(".*", &ChannelCounter::on, &ci);
  ll::ForeignChannels imu2_foreign(ll::channelsOnPort(ll::Port::kUavImu, UavId(2)));
  ll::subscribeForeignChannels(imu2, &imu2_foreign);
  mocap2.subscribe(".*", &ChannelCounter::on, &cm);
  dev.subscribe(".*", &ChannelCounter::on, &cd);
  // Wait until the listeners' sockets are up (LCM opens them on the first subscription).
  if (!ll::lcmMulticastPreflight(imu2, ll::portUrl(base, ll::Port::kUavImu, UavId(2)), 0.5, &e) ||
      !ll::lcmMulticastPreflight(mocap2, ll::portUrl(base, ll::Port::kUavMocap, UavId(2)), 0.5, &e) ||
      !ll::lcmMulticastPreflight(dev, ll::portUrl(base, ll::Port::kDeviceDown), 0.5, &e)) {
    std::snprintf(r.err, sizeof r.err, "%s", e.c_str());
    return 1;
  }
  const double hover = plant.params().quadrotor.vehicle.hoverThrust_N() / 4.0;
  auto rotor = [&](lcm::LCM& l, std::int64_t seq) {
    msg::rotor_command_t m{};
    m.uav_id = 2;
    m.seq = seq;
    for (double& x : m.rotor_force_N) x = hover;
    l.publish(ll::channelName(ll::Link::kRotorCommand, UavId(2)), &m);
  };
  for (int k = 1; k <= 5; ++k) rotor(up1, 100 + k);  // UAV 1's uplink: not UAV 2's wire
  for (int k = 1; k <= 4; ++k) rotor(imu2, 200 + k);  // a downlink: the simulator does not read it
  for (int k = 1; k <= 3; ++k) rotor(up2, k);         // UAV 2's uplink
  st::sim::RealTimePacer pacer(st::sim::RealTimePacerParams{});
  pacer.start(0.0);
  while (bridge.nextEventTime_s() < 0.2 - 1e-9) {
    while (!pacer.waitUntil(bridge.nextEventTime_s())) {
    }
    if (bridge.service() < 0) throw std::runtime_error("bridge service failed");
    bridge.runNextEvents();
    for (lcm::LCM* l : {&imu2, &mocap2, &dev}) {
      while (l->handleTimeout(0) > 0) {
      }
    }
  }
  for (int k = 0; k < 20; ++k) {  // 200 ms for the last datagrams
    bridge.service();
    for (lcm::LCM* l : {&imu2, &mocap2, &dev}) l->handleTimeout(3);
  }
  r.imu2_imu = ci.get("UAV2_IMU");
  r.imu2_total = ci.total();
  r.mocap2_mocap = cm.get("UAV2_MOCAP");
  r.mocap2_total = cm.total();
  r.mocap_sent_per_uav = static_cast<int>(bridge.stats().mocap_out / 2);
  r.dev_haptic = cd.get("HAPTIC_STATE");
  r.dev_clock = cd.get("SIM_CLOCK");
  r.dev_total = cd.total();
  r.clock_sent = static_cast<int>(bridge.stats().clock_out);
  r.imu_sent_per_uav = static_cast<int>(bridge.stats().imu_out / 2);
  r.haptic_sent = static_cast<int>(bridge.stats().haptic_state_out);
  r.rotor2_accepted = static_cast<int>(bridge.rotorInbox(1).health().accepted);
  r.rotor1_accepted = static_cast<int>(bridge.rotorInbox(0).health().accepted);
  r.bridge_messages_in = static_cast<int>(bridge.stats().messages_in);
  r.bridge_foreign = static_cast<int>(bridge.foreignMessages());
  std::snprintf(r.bridge_last_foreign, sizeof r.bridge_last_foreign, "%s", bridge.lastForeignChannel().c_str());
  r.imu2_foreign = static_cast<int>(imu2_foreign.count());
  return 0;
}

// In a fresh network namespace with a multicast route on lo: a SimBridge on LcmLinks over udpm
// (2 UAVs), paced in real time for 0.2 s simulated, with listeners subscribed to EVERY channel on
// UAV 2's IMU downlink (the attitude loop's), on its mocap downlink (the position loop's) and on
// the device downlink (the master's); UAV 2 rotor commands sent on UAV 2's uplink and, wrongly, on
// UAV 1's uplink and on UAV 2's IMU downlink.
SplitResult runSplitLinksInPrivateNetns() {
  SplitResult res;
  int fds[2];
  if (pipe(fds) != 0) return res;
  const pid_t pid = fork();
  if (pid == 0) {
    close(fds[0]);
    SplitResult r;
    auto finish = [&](int rc) {
      r.rc = rc;
      if (write(fds[1], &r, sizeof r) < 0) _exit(79);
      _exit(0);
    };
    if (unshare(CLONE_NEWNET) != 0) finish(77);
    if (std::system(swarm_teleop::test::kMulticastOnLo) != 0) finish(77);
    try {
      finish(flySplitLinks(r));
    } catch (const std::exception& ex) {
      std::snprintf(r.err, sizeof r.err, "%s", ex.what());
      finish(1);
    }
  }
  close(fds[1]);
  SplitResult got;
  const ssize_t n = read(fds[0], &got, sizeof got);
  close(fds[0]);
  int status = 0;
  waitpid(pid, &status, 0);
  if (n == static_cast<ssize_t>(sizeof got)) return got;
  return res;
}

}  // namespace

TEST(LcmLinks, UdpmEachPortCarriesOneDirectionOfOneLinkGroup) {
  const SplitResult r = runSplitLinksInPrivateNetns();
  if (r.rc == 77) GTEST_SKIP() << "cannot create a network namespace with a multicast route (not root?)";
  ASSERT_EQ(r.rc, 0) << r.err;
  std::printf("udpm, %d instances (%d reading): UAV2 IMU downlink got UAV2_IMU %d/%d (total %d); UAV2 mocap downlink "
              "got UAV2_MOCAP %d/%d (total %d); device downlink got HAPTIC_STATE %d/%d, SIM_CLOCK %d/%d (total %d); "
              "bridge: UAV2 rotor accepted %d/3, UAV1 rotor accepted %d, messages in %d\n",
              r.num_urls, r.num_receive_urls, r.imu2_imu, r.imu_sent_per_uav, r.imu2_total, r.mocap2_mocap,
              r.mocap_sent_per_uav, r.mocap2_total, r.dev_haptic, r.haptic_sent, r.dev_clock, r.clock_sent, r.dev_total,
              r.rotor2_accepted, r.rotor1_accepted, r.bridge_messages_in);
  EXPECT_EQ(r.num_urls, 2 + 3 * 2);   // device down / up + 3 per UAV
  EXPECT_EQ(r.num_receive_urls, 3);   // the simulator reads the uplinks only
  ASSERT_EQ(r.imu_sent_per_uav, 100);
  // UAV 2's IMU downlink carries UAV 2's IMU and nothing else (but the 4 misdirected commands).
  EXPECT_GE(r.imu2_imu, 95);  // loopback multicast; a handful of drops would not be this test's point
  EXPECT_LE(r.imu2_imu, r.imu_sent_per_uav);
  EXPECT_EQ(r.imu2_total, r.imu2_imu + 4);
  // Its mocap downlink: the mocap only (120 Hz x 0.2 s = 24).
  EXPECT_GT(r.mocap2_mocap, 15);
  EXPECT_LE(r.mocap2_mocap, r.mocap_sent_per_uav);
  EXPECT_EQ(r.mocap2_total, r.mocap2_mocap);
  // The device's downlink: HAPTIC_STATE and the simulator's clock.
  EXPECT_GE(r.dev_haptic, r.haptic_sent * 95 / 100);
  EXPECT_EQ(r.clock_sent, 200);  // 1 kHz x 0.2 s
  EXPECT_GE(r.dev_clock, r.clock_sent * 95 / 100);
  EXPECT_EQ(r.dev_total, r.dev_haptic + r.dev_clock);
  // The bridge hears UAV 2's commands on UAV 2's uplink only, and never its own sensor traffic.
  EXPECT_EQ(r.rotor2_accepted, 3);
  EXPECT_EQ(r.rotor1_accepted, 0);
  EXPECT_EQ(r.bridge_messages_in, 3);
  // What did arrive on a port not its own was counted as foreign there and dropped: UAV 2's
  // commands on UAV 1's uplink (the simulator), and on UAV 2's IMU downlink (a reader of it).
  EXPECT_EQ(r.bridge_foreign, 5);
  EXPECT_STREQ(r.bridge_last_foreign, "UAV2_ROTOR_CMD");
  EXPECT_EQ(r.imu2_foreign, 4);
}
