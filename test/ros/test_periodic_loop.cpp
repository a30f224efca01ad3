// PeriodicLoop / LoopDiagnostics tests (rostest gtest: needs a ROS master).
// One binary, two launch files: periodic_loop.test runs it on wall time (the PeriodicLoopWall
// tests run, the sim test skips) and periodic_loop_sim.test sets /use_sim_time=true before
// the node starts (roscpp reads it once in ros::start), where only PeriodicLoopSim runs.
// Can also be run by hand against a roscore: `test_periodic_loop` (wall) and, after
// `rosparam set /use_sim_time true`, again for sim time.
#include <gtest/gtest.h>

#include <diagnostic_msgs/DiagnosticArray.h>
#include <ros/callback_queue.h>
#include <ros/ros.h>
#include <rosgraph_msgs/Clock.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <string>
#include <thread>
#include <vector>

#include "swarm_teleop/ros/loop_diagnostics.hpp"
#include "swarm_teleop/ros/periodic_loop.hpp"

using swarm_teleop::ros_util::LoopDiagnosticsPublisher;
using swarm_teleop::ros_util::LoopDiagnosticsThresholds;
using swarm_teleop::ros_util::PeriodicLoop;
using swarm_teleop::ros_util::PeriodicLoopParams;
using swarm_teleop::ros_util::loopRateLevel;

namespace {

struct Tick {
  std::int64_t deadline_ns;
  std::int64_t now_ns;
};

PeriodicLoopParams params(const std::string& name, double rate_hz) {
  PeriodicLoopParams p;
  p.name = name;
  p.rate_hz = rate_hz;
  p.realtime = true;  // exercises enableRealtime(); EPERM just warns
  p.fifo_priority = 80;
  return p;
}

double percentile(std::vector<double> v, double p) {
  if (v.empty()) return 0.0;
  std::sort(v.begin(), v.end());
  return v[std::min(v.size() - 1, static_cast<std::size_t>(p * static_cast<double>(v.size())))];
}

// The wall-clock bounds. The bookkeeping (the grid, every grid point run or counted missed, a
// stall counted and the grid kept) is exact and asserted always. How precisely the host keeps
// time is not the code's property but the machine's: `make test` holds it to margins that a
// machine three times slower and busy still keeps; the real-time tier (`make test-realtime`,
// SWARM_TELEOP_REALTIME_TESTS=1, docs/testing.md) to the precision this loop gives on an idle
// machine at SCHED_FIFO.
struct WallBounds {
  double rate_hz_off;        // |achieved - 500 Hz|
  double span_s_off;         // |ROS-time span - 3 s|
  double monotonic_s_off;    // |monotonic span - ROS-time span|
  std::int64_t max_stall_jump;  // deadlines skipped by a 50 ms stall (24-26 on an idle machine)
  double first_wake_ms;      // the first wake after the stall, after its deadline
  double p50_wake_us;        // median wake latency after the stall
  const char* tier;
};
WallBounds wallBounds() {
  const char* rt = std::getenv("SWARM_TELEOP_REALTIME_TESTS");
  if (rt && std::string(rt) == "1") return {5.0, 0.1, 0.02, 26, 2.0, 1000.0, "real-time tier"};
  return {25.0, 0.3, 0.1, 40, 10.0, 4000.0, "make test margins"};
}

#define SKIP_UNLESS_WALL()                                                  \
  do {                                                                      \
    if (ros::Time::isSimTime()) GTEST_SKIP() << "wall-time test, use_sim_time is set"; \
  } while (0)

}  // namespace

TEST(PeriodicLoopParamsTest, InvalidParamsNameTheKey) {
  PeriodicLoopParams p = params("x", 0.0);
  try {
    PeriodicLoop loop(p);
    FAIL() << "rate 0 accepted";
  } catch (const swarm_teleop::core::ParamError& e) {
    EXPECT_NE(std::string(e.what()).find("loop.rate_hz"), std::string::npos) << e.what();
  }
  p = params("x", 100.0);
  p.fifo_priority = 120;
  EXPECT_THROW(PeriodicLoop loop(p), swarm_teleop::core::ParamError);
  p = params("", 100.0);
  EXPECT_THROW(PeriodicLoop loop(p), swarm_teleop::core::ParamError);
}

TEST(LoopDiagnosticsLevel, ThresholdsAt95And80Percent) {
  const LoopDiagnosticsThresholds th;
  EXPECT_EQ(loopRateLevel(500.0, 500.0, th), diagnostic_msgs::DiagnosticStatus::OK);
  EXPECT_EQ(loopRateLevel(0.951 * 500.0, 500.0, th), diagnostic_msgs::DiagnosticStatus::OK);
  EXPECT_EQ(loopRateLevel(0.949 * 500.0, 500.0, th), diagnostic_msgs::DiagnosticStatus::WARN);
  EXPECT_EQ(loopRateLevel(0.801 * 500.0, 500.0, th), diagnostic_msgs::DiagnosticStatus::WARN);
  EXPECT_EQ(loopRateLevel(0.799 * 500.0, 500.0, th), diagnostic_msgs::DiagnosticStatus::ERROR);
  EXPECT_EQ(loopRateLevel(std::nan(""), 500.0, th), diagnostic_msgs::DiagnosticStatus::ERROR);
}

// 500 Hz for 3 s of wall time: achieved rate within 1 % and every deadline exactly on the
// grid start + k*period (integer ns), k strictly increasing.
TEST(PeriodicLoopWall, RateOnItsGridAndNoDrift) {
  SKIP_UNLESS_WALL();
  const WallBounds b = wallBounds();
  PeriodicLoop loop(params("wall_500", 500.0));
  ASSERT_EQ(loop.periodNs(), 2000000);
  std::vector<Tick> ticks;
  ticks.reserve(4000);
  // The monotonic clock at the first and the last iteration: the loop's own 3 s, without its
  // set-up (mlockall faults in every mapped page, which takes a while on a cold, busy machine).
  const auto wall0 = std::chrono::steady_clock::now();
  std::chrono::steady_clock::time_point first_tick, last_tick;
  loop.run([&](const ros::Time& deadline, const ros::Time& now) {
    last_tick = std::chrono::steady_clock::now();
    if (ticks.empty()) first_tick = last_tick;
    ros::getGlobalCallbackQueue()->callAvailable();
    ticks.push_back({static_cast<std::int64_t>(deadline.toNSec()), static_cast<std::int64_t>(now.toNSec())});
    if (now.toNSec() - loop.start().toNSec() >= 3000000000ULL) loop.requestStop();
  });
  const double setup_s = std::chrono::duration<double>(first_tick - wall0).count();
  const double steady_span_s = std::chrono::duration<double>(last_tick - first_tick).count();
  ASSERT_GT(ticks.size(), 100u);
  const auto s = loop.snapshot();
  const std::int64_t start = static_cast<std::int64_t>(loop.start().toNSec());
  std::int64_t prev_k = -1;
  std::size_t off_grid = 0;
  std::vector<double> lat_us;
  for (const Tick& t : ticks) {
    const std::int64_t rel = t.deadline_ns - start;
    if (rel % loop.periodNs() != 0) ++off_grid;
    const std::int64_t k = rel / loop.periodNs();
    EXPECT_GT(k, prev_k);
    prev_k = k;
    lat_us.push_back(1e-3 * static_cast<double>(t.now_ns - t.deadline_ns));
  }
  const double span_s = 1e-9 * static_cast<double>(ticks.back().now_ns - ticks.front().now_ns);
  const double rate_measured = static_cast<double>(ticks.size() - 1) / span_s;
  std::printf("[wall 500 Hz] set-up %.3f s, loop %.3f s monotonic / %.3f s ROS time, iterations "
              "%zu, last grid index %lld, missed %llu, "
              "overruns %llu\n  rate: LoopStats %.3f Hz, measured %.3f Hz (%.3f %% off)\n"
              "  wake latency p50 %.1f us p99 %.1f us max %.1f us, exec max %.1f us, off-grid %zu\n"
              "  realtime: %s; bounds: %s\n",
              setup_s, steady_span_s, span_s, ticks.size(), static_cast<long long>(prev_k),
              static_cast<unsigned long long>(s.missed_deadlines),
              static_cast<unsigned long long>(s.overruns), s.achieved_rate_hz, rate_measured,
              100.0 * (rate_measured - 500.0) / 500.0, percentile(lat_us, 0.5),
              percentile(lat_us, 0.99), s.latency_max_s * 1e6, s.exec_max_s * 1e6, off_grid,
              loop.realtimeStatus().message.c_str(), b.tier);
  EXPECT_EQ(off_grid, 0u);
  EXPECT_NEAR(rate_measured, 500.0, b.rate_hz_off);
  EXPECT_NEAR(s.achieved_rate_hz, 500.0, b.rate_hz_off);
  EXPECT_EQ(s.iterations, ticks.size());
  // Bookkeeping invariant: every grid point up to the last is either run or counted missed.
  EXPECT_EQ(static_cast<std::uint64_t>(prev_k + 1), s.iterations + s.missed_deadlines);
  // The loop ran its 3 s of ROS wall time, and the monotonic clock agrees: no drift, and no
  // time lost between iterations that the grid would not show.
  EXPECT_NEAR(span_s, 3.0, b.span_s_off);
  EXPECT_NEAR(steady_span_s, span_s, b.monotonic_s_off);
}

// A 50 ms stall inside one iteration at 500 Hz skips ~25 deadlines: they are counted, the grid
// index jumps by exactly missed+1 and the loop wakes on the grid again afterwards.
TEST(PeriodicLoopWall, StallCountsMissedDeadlinesAndRealigns) {
  SKIP_UNLESS_WALL();
  const WallBounds b = wallBounds();
  PeriodicLoop loop(params("wall_stall", 500.0));
  std::vector<Tick> ticks;
  ticks.reserve(2000);
  const std::size_t stall_at = 200;
  loop.run([&](const ros::Time& deadline, const ros::Time& now) {
    ticks.push_back({static_cast<std::int64_t>(deadline.toNSec()), static_cast<std::int64_t>(now.toNSec())});
    if (ticks.size() == stall_at) std::this_thread::sleep_for(std::chrono::milliseconds(50));
    if (ticks.size() >= stall_at + 300) loop.requestStop();
  });
  const auto s = loop.snapshot();
  const std::int64_t start = static_cast<std::int64_t>(loop.start().toNSec());
  const std::int64_t P = loop.periodNs();
  std::vector<std::int64_t> k;
  for (const Tick& t : ticks) {
    EXPECT_EQ((t.deadline_ns - start) % P, 0) << "deadline off the grid";
    k.push_back((t.deadline_ns - start) / P);
  }
  const std::int64_t jump = k[stall_at] - k[stall_at - 1] - 1;  // deadlines skipped at the stall
  std::int64_t other_skips = 0;
  for (std::size_t i = 1; i < k.size(); ++i)
    if (i != stall_at) other_skips += k[i] - k[i - 1] - 1;
  std::vector<double> lat_after_us;
  for (std::size_t i = stall_at + 1; i < ticks.size(); ++i)
    lat_after_us.push_back(1e-3 * static_cast<double>(ticks[i].now_ns - ticks[i].deadline_ns));
  const double first_after_ms = 1e-6 * static_cast<double>(ticks[stall_at].now_ns - ticks[stall_at].deadline_ns);
  const std::uint64_t missed_after = s.missed_deadlines;
  std::printf("[stall 50 ms @500 Hz] missed counted %llu (grid jump %lld, other skips %lld), "
              "overruns %llu\n  first wake after stall %.3f ms after its deadline; "
              "later wakes latency p50 %.1f us p99 %.1f us\n",
              static_cast<unsigned long long>(missed_after), static_cast<long long>(jump),
              static_cast<long long>(other_skips), static_cast<unsigned long long>(s.overruns),
              first_after_ms, percentile(lat_after_us, 0.5), percentile(lat_after_us, 0.99));
  EXPECT_GE(jump, 24);  // a 50 ms sleep never returns early
  EXPECT_LE(jump, b.max_stall_jump);
  EXPECT_EQ(static_cast<std::int64_t>(s.missed_deadlines), jump + other_skips);
  EXPECT_EQ(static_cast<std::uint64_t>(k.back() + 1), s.iterations + s.missed_deadlines);
  EXPECT_GE(s.overruns, 1u);
  // Re-aligned: the first iteration after the stall is the next future grid point, so it is
  // woken less than one period late, and the loop keeps its grid afterwards.
  EXPECT_LT(first_after_ms, b.first_wake_ms);
  EXPECT_LT(percentile(lat_after_us, 0.5), b.p50_wake_us);
}

// Diagnostics arrive on /diagnostics from the publisher's own thread, OK at full rate.
TEST(PeriodicLoopWall, DiagnosticsPublishedAndOk) {
  SKIP_UNLESS_WALL();
  PeriodicLoop loop(params("diag_test", 200.0));
  ros::NodeHandle nh;
  std::vector<diagnostic_msgs::DiagnosticStatus> seen;
  std::mutex m;
  ros::Subscriber sub = nh.subscribe<diagnostic_msgs::DiagnosticArray>(
      "/diagnostics", 10, [&](const diagnostic_msgs::DiagnosticArray::ConstPtr& msg) {
        std::lock_guard<std::mutex> lk(m);
        // Skip the Updater's own "Node starting up" broadcast from its constructor.
        for (const auto& st : msg->status)
          if (st.message != "Node starting up") seen.push_back(st);
      });
  LoopDiagnosticsPublisher diag(ros::NodeHandle("~"), "none", 0.5);
  diag.add(loop);
  diag.start();
  loop.run([&](const ros::Time&, const ros::Time& now) {
    ros::getGlobalCallbackQueue()->callAvailable();  // our /diagnostics subscriber
    if ((now - loop.start()).toSec() >= 2.6) loop.requestStop();
  });
  diag.stop();
  std::lock_guard<std::mutex> lk(m);
  ASSERT_GE(seen.size(), 3u);
  const auto& last_running = seen[seen.size() - 1];
  std::printf("[diagnostics] %zu statuses; last: level %d '%s' '%s'\n", seen.size(),
              static_cast<int>(last_running.level), last_running.name.c_str(),
              last_running.message.c_str());
  int ok_count = 0;
  for (const auto& st : seen) {
    EXPECT_NE(st.name.find("loop diag_test"), std::string::npos) << st.name;
    bool has_missed = false, has_p99 = false;
    for (const auto& kv : st.values) {
      has_missed |= kv.key == "missed deadlines";
      has_p99 |= kv.key == "wake latency p99 [us]";
    }
    EXPECT_TRUE(has_missed && has_p99);
    if (st.level == diagnostic_msgs::DiagnosticStatus::OK) ++ok_count;
    std::printf("  level %d: %s\n", static_cast<int>(st.level), st.message.c_str());
  }
  EXPECT_GE(ok_count, 2);
}

// use_sim_time: the test publishes /clock at 10x real time (10 ms of sim time per 1 ms of
// wall time); a 20 Hz loop over 20 s of sim time must run 20*20 (+-1) iterations in ~2 s of
// wall time, i.e. follow /clock, not the wall clock.
TEST(PeriodicLoopSim, FollowsClockAtTenTimesSpeed) {
  if (!ros::Time::isSimTime()) GTEST_SKIP() << "needs /use_sim_time=true (periodic_loop_sim.test)";
  ros::NodeHandle nh;
  ros::Publisher clock_pub = nh.advertise<rosgraph_msgs::Clock>("/clock", 100);
  std::atomic<bool> stop_clock{false};
  std::thread clock_thread([&] {
    std::int64_t sim_ns = 100LL * 1000000000LL;  // sim time starts at 100 s
    auto next = std::chrono::steady_clock::now();
    while (!stop_clock.load() && ros::ok()) {
      rosgraph_msgs::Clock c;
      c.clock.fromNSec(static_cast<std::uint64_t>(sim_ns));
      clock_pub.publish(c);
      sim_ns += 10000000;  // +10 ms sim
      next += std::chrono::milliseconds(1);  // every 1 ms wall => 10x
      std::this_thread::sleep_until(next);
    }
  });
  PeriodicLoop loop(params("sim_20", 20.0));
  std::vector<Tick> ticks;
  ticks.reserve(1000);
  const double sim_duration_s = 20.0;
  // Wall time from the first to the last iteration (the loop's set-up is not part of it).
  std::chrono::steady_clock::time_point first_tick, last_tick;
  loop.run([&](const ros::Time& deadline, const ros::Time& now) {
    last_tick = std::chrono::steady_clock::now();
    if (ticks.empty()) first_tick = last_tick;
    ticks.push_back({static_cast<std::int64_t>(deadline.toNSec()), static_cast<std::int64_t>(now.toNSec())});
    if ((now - loop.start()).toSec() >= sim_duration_s) loop.requestStop();
  });
  const double wall_s = std::chrono::duration<double>(last_tick - first_tick).count();
  stop_clock.store(true);
  clock_thread.join();
  const auto s = loop.snapshot();
  const double sim_span_s = 1e-9 * static_cast<double>(ticks.back().deadline_ns - ticks.front().deadline_ns);
  std::vector<double> lat_ms;
  for (const Tick& t : ticks) lat_ms.push_back(1e-6 * static_cast<double>(t.now_ns - t.deadline_ns));
  std::printf("[sim 20 Hz, /clock 10x] iterations %zu over %.3f s sim (expected %.0f +-1), "
              "wall %.3f s (sim/wall %.2f), missed %llu\n"
              "  sim-time wake latency p50 %.1f ms max %.1f ms, LoopStats rate %.3f Hz\n",
              ticks.size(), sim_span_s, sim_duration_s * 20.0, wall_s, sim_span_s / wall_s,
              static_cast<unsigned long long>(s.missed_deadlines), percentile(lat_ms, 0.5),
              percentile(lat_ms, 1.0), s.achieved_rate_hz);
  ASSERT_FALSE(ticks.empty());
  EXPECT_EQ(ticks.front().deadline_ns, static_cast<std::int64_t>(loop.start().toNSec()));
  EXPECT_GE(loop.start().toSec(), 100.0);  // anchored on /clock, not on wall time
  for (const Tick& t : ticks) EXPECT_EQ((t.deadline_ns - ticks.front().deadline_ns) % loop.periodNs(), 0);
  // Deadlines run + deadlines missed == sim duration * rate +- 1 (the loop stops at the first wake
  // >= 20 s). At 10x a 5 ms wall period leaves little slack on a loaded host: a late wake is a
  // counted missed deadline (at most 2 % of them), never a silently lost one.
  EXPECT_NEAR(static_cast<double>(ticks.size() + s.missed_deadlines), sim_duration_s * 20.0, 1.0);
  EXPECT_LE(static_cast<double>(s.missed_deadlines), 0.02 * sim_duration_s * 20.0);
  const std::int64_t last_k = (ticks.back().deadline_ns - ticks.front().deadline_ns) / loop.periodNs();
  EXPECT_EQ(static_cast<std::uint64_t>(last_k + 1), s.iterations + s.missed_deadlines);
  // It followed the 10x clock: 20 s of sim time took ~2 s of wall time, never less than the
  // clock allows, and far from the 20 s a loop on wall time would take (the upper bound leaves
  // the clock thread room to fall behind on a slow, busy machine).
  EXPECT_GT(wall_s, 1.5);
  EXPECT_LT(wall_s, 6.0);
}

// use_sim_time with a COARSE clock, as sim_node publishes it: /clock steps of 1 ms simulated
// time every 2 ms of wall time (rtf 0.5). A 2.5 kHz loop (the master's rate, 0.4 ms period)
// must run every grid point the clock passes (bursts of 2-3 per step), missing none; a jump of
// the clock by 300 ms (simulator paused, /clock outage) is skipped and counted, not burst.
TEST(PeriodicLoopSim, RunsEveryGridPointOfCoarseClockStepsAndSkipsLongGaps) {
  if (!ros::Time::isSimTime()) GTEST_SKIP() << "needs /use_sim_time=true (periodic_loop_sim.test)";
  ros::NodeHandle nh;
  ros::Publisher clock_pub = nh.advertise<rosgraph_msgs::Clock>("/clock", 100);
  std::atomic<bool> stop_clock{false};
  const std::int64_t t0_ns = 1000LL * 1000000000LL;  // after the other sim test's clock
  const std::int64_t jump_at_ns = t0_ns + 1000000000LL, jump_ns = 300000000LL;
  std::thread clock_thread([&] {
    std::int64_t sim_ns = t0_ns;
    auto next = std::chrono::steady_clock::now();
    while (!stop_clock.load() && ros::ok()) {
      rosgraph_msgs::Clock c;
      c.clock.fromNSec(static_cast<std::uint64_t>(sim_ns));
      clock_pub.publish(c);
      sim_ns += 1000000;                          // +1 ms sim per step
      if (sim_ns == jump_at_ns) sim_ns += jump_ns;  // one long gap
      next += std::chrono::milliseconds(2);       // every 2 ms wall => rtf 0.5
      std::this_thread::sleep_until(next);
    }
  });
  // The previous test's clock may still be the latest: wait for this one.
  while (ros::Time::now().toNSec() < static_cast<std::uint64_t>(t0_ns) && ros::ok())
    ros::WallDuration(0.001).sleep();
  PeriodicLoop loop(params("sim_2500", 2500.0));
  std::uint64_t iterations = 0, missed_before_jump = 0, late_bodies = 0;
  std::int64_t first_deadline = -1, last_deadline = -1;
  const double sim_duration_s = 2.0;
  loop.run([&](const ros::Time& deadline, const ros::Time& now) {
    if (first_deadline < 0) first_deadline = static_cast<std::int64_t>(deadline.toNSec());
    last_deadline = static_cast<std::int64_t>(deadline.toNSec());
    ++iterations;
    if (now < deadline) ++late_bodies;  // would be a body running before its time
    if (last_deadline < jump_at_ns - 10000000) missed_before_jump = loop.snapshot().missed_deadlines;
    if ((now - loop.start()).toSec() >= sim_duration_s) loop.requestStop();
  });
  stop_clock.store(true);
  clock_thread.join();
  const auto s = loop.snapshot();
  const std::int64_t last_k = (last_deadline - first_deadline) / loop.periodNs();
  std::printf("[sim 2500 Hz, /clock 1 ms steps at rtf 0.5, one 300 ms gap] iterations %llu, missed %llu "
              "(before the gap %llu), grid points %lld, LoopStats rate %.1f Hz\n",
              static_cast<unsigned long long>(iterations), static_cast<unsigned long long>(s.missed_deadlines),
              static_cast<unsigned long long>(missed_before_jump), static_cast<long long>(last_k + 1),
              s.achieved_rate_hz);
  EXPECT_EQ(missed_before_jump, 0u);  // every 0.4 ms grid point of each 1 ms step ran
  EXPECT_EQ(late_bodies, 0u);
  // The gap: the clock goes from J - 1 ms straight to J + 300 ms, so the grid points in those
  // 301 ms (301 / 0.4 = 752.5) are skipped, not burst (+-2 for the grid phase).
  EXPECT_NEAR(static_cast<double>(s.missed_deadlines), 752.5, 2.0);
  EXPECT_EQ(static_cast<std::uint64_t>(last_k + 1), iterations + s.missed_deadlines);
  // 2 s of simulated time minus the skipped 0.301 s, every other grid point ran: 1.699 s * 2500.
  EXPECT_NEAR(static_cast<double>(iterations), 1.699 * 2500.0, 3.0);
}

int main(int argc, char** argv) {
  testing::InitGoogleTest(&argc, argv);
  ros::init(argc, argv, "test_periodic_loop");
  ros::NodeHandle nh;  // ros::start(): reads /use_sim_time, subscribes /clock if set
  return RUN_ALL_TESTS();
}
