// LCM hardware links at run time: the multicast preflight (memq:// and, as root, private network
// namespaces with and without a multicast route), the pacer's never-early property, and the
// SimBridge on memq:// with the real Plant (schedule counts, rejection of bad commands, watchdogs).
#include <gtest/gtest.h>

#include <lcm/lcm-cpp.hpp>

#include <sched.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <limits>
#include <random>
#include <string>
#include <vector>

#include "swarm_teleop/sim/lcm/lcm_conversions.hpp"
#include "swarm_teleop/sim/lcm/lcm_link.hpp"
#include "swarm_teleop/sim/lcm/real_time_pacer.hpp"
#include "swarm_teleop/sim/lcm/sim_bridge.hpp"
#include "swarm_teleop/sim/plant.hpp"

namespace st = swarm_teleop;
namespace ll = swarm_teleop::sim::lcm_link;
namespace msg = swarm_teleop_lcm;
using st::core::Rejection;
using st::core::Vec3;
using st::core::Vec4;

namespace {
constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
}  // namespace

// ---------------------------------------------------------------- preflight

TEST(LcmPreflight, MemqPassesAndAnUnusableUrlFailsNamingIt) {
  std::string err;
  EXPECT_TRUE(ll::lcmMulticastPreflight("memq://", 0.1, &err)) << err;
  const std::string bad = "udpm://300.1.2.3:7667?ttl=0";
  EXPECT_FALSE(ll::lcmMulticastPreflight(bad, 0.2, &err));
  EXPECT_NE(err.find(bad), std::string::npos) << err;
  EXPECT_NE(err.find("netns_run.sh"), std::string::npos) << err;
  std::printf("bad url message: %s\n", err.c_str());
}

namespace {

// Runs the preflight in a child process inside a fresh network namespace (unshare), after
// `setup` shell commands; returns 0 pass, 1 fail (message in *err), 77 when the namespace
// cannot be created (not root).
int preflightInPrivateNetns(const std::string& setup, std::string* err) {
  int fds[2];
  if (pipe(fds) != 0) return 77;
  const pid_t pid = fork();
  if (pid == 0) {
    close(fds[0]);
    if (unshare(CLONE_NEWNET) != 0) _exit(77);
    if (!setup.empty() && std::system(setup.c_str()) != 0) _exit(78);
    std::string e;
    const bool ok = ll::lcmMulticastPreflight(ll::kDefaultLcmUrl, 0.5, &e);
    if (write(fds[1], e.data(), e.size()) < 0) _exit(79);
    _exit(ok ? 0 : 1);
  }
  close(fds[1]);
  char buf[2048];
  ssize_t n;
  err->clear();
  while ((n = read(fds[0], buf, sizeof buf)) > 0) err->append(buf, static_cast<std::size_t>(n));
  close(fds[0]);
  int status = 0;
  waitpid(pid, &status, 0);
  return WIFEXITED(status) ? WEXITSTATUS(status) : 99;
}

}  // namespace

TEST(LcmPreflight, PrivateNamespaceWithoutMulticastRouteFailsWithAdvice) {
  std::string err;
  const int rc = preflightInPrivateNetns("ip link set lo up", &err);
  if (rc == 77) GTEST_SKIP() << "cannot create a network namespace (not root?)";
  ASSERT_EQ(rc, 1) << err;
  EXPECT_NE(err.find("is not routable"), std::string::npos) << err;
  EXPECT_NE(err.find("no route to 224.0.0.0/4 via lo"), std::string::npos) << err;
  EXPECT_NE(err.find("scripts/netns_run.sh"), std::string::npos) << err;
  EXPECT_NE(err.find("ip route add 224.0.0.0/4 dev lo"), std::string::npos) << err;
  std::printf("no-route message: %s\n", err.c_str());
}

TEST(LcmPreflight, PrivateNamespaceWithMulticastRoutePasses) {
  std::string err;
  const int rc = preflightInPrivateNetns(
      "ip link set lo up && ip link set lo multicast on && ip route add 224.0.0.0/4 dev lo", &err);
  if (rc == 77) GTEST_SKIP() << "cannot create a network namespace (not root?)";
  EXPECT_EQ(rc, 0) << err;
}

// ---------------------------------------------------------------- pacer

TEST(RealTimePacer, NeverEarlyAndRebasesAfterAStall) {
  ll::RealTimePacerParams pp;
  pp.rtf = 4.0;
  pp.max_lag_s = 0.05;
  ll::RealTimePacer pacer(pp);
  pacer.start(0.0);
  const std::int64_t t0 = ll::monotonicNow_ns();
  double worst_early_s = 0.0;
  for (int k = 1; k <= 200; ++k) {  // 200 events of 1 ms sim = 50 ms wall at rtf 4
    const double t = 1e-3 * k;
    while (!pacer.waitUntil(t)) {
    }
    const double wall = static_cast<double>(ll::monotonicNow_ns() - t0) * 1e-9;
    worst_early_s = std::max(worst_early_s, t / pp.rtf - wall);
  }
  EXPECT_LE(worst_early_s, 1e-6);  // absolute deadlines: never ahead of the schedule
  const std::uint64_t rebases_before = pacer.rebases();
  usleep(150000);  // a stall of 150 ms wall
  ASSERT_TRUE(pacer.waitUntil(0.201));
  EXPECT_EQ(pacer.rebases(), rebases_before + 1);
  // After the re-base the next event is due 1 ms sim / 4 = 0.25 ms later, not in the past.
  const std::int64_t before = ll::monotonicNow_ns();
  ASSERT_TRUE(pacer.waitUntil(0.202));
  const double waited_s = static_cast<double>(ll::monotonicNow_ns() - before) * 1e-9;
  EXPECT_GT(waited_s, 0.0);
  std::printf("pacer: worst early %.3g s, max late %.3f ms, late events %llu, rebases %llu, "
              "waited %.3f ms after re-base\n",
              worst_early_s, pacer.maxLate_s() * 1e3, static_cast<unsigned long long>(pacer.lateEvents()),
              static_cast<unsigned long long>(pacer.rebases()), waited_s * 1e3);
  EXPECT_THROW(ll::RealTimePacer(ll::RealTimePacerParams{0.0, 1e-3, 0.25}), st::core::ParamError);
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
void runUntil(ll::SimBridge& b, double t_end_s) {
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
  ll::SimBridge bridge(plant, lcm, ll::SimBridgeParams{});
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
  ll::SimBridge bridge(plant, lcm, ll::SimBridgeParams{});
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
  ll::SimBridge bridge(plant, lcm, ll::SimBridgeParams{});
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
  ll::SimBridgeParams p;
  p.master_hz = 2000;  // device.dt_s is 1/2500
  try {
    ll::SimBridge b(plant, lcm, p);
    FAIL() << "no ParamError";
  } catch (const st::core::ParamError& e) {
    EXPECT_NE(std::string(e.what()).find("device.dt_s"), std::string::npos) << e.what();
  }
  p = ll::SimBridgeParams{};
  p.rotor_timeout_s = 0.0;
  EXPECT_THROW(ll::SimBridge(plant, lcm, p), st::core::ParamError);
}
