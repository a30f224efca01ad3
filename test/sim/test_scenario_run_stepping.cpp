// sim::ScenarioRun stepped by its caller (the Python module's engine): stepped in any chunks of
// physics steps with the scripted hand it is the runner's run, log byte for byte; the end is
// reached exactly once; the hand's target is refused when out of range; the state is the
// plant's and the stack's. Runs from the package source directory (config/...).
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <stdexcept>
#include <string>

#include "swarm_teleop/sim/scenario.hpp"
#include "swarm_teleop/sim/scenario_run.hpp"

namespace {

using swarm_teleop::core::Vec3;
using swarm_teleop::sim::loadScenario;
using swarm_teleop::sim::RunOptions;
using swarm_teleop::sim::RunState;
using swarm_teleop::sim::RunSummary;
using swarm_teleop::sim::Scenario;
using swarm_teleop::sim::ScenarioRun;

Scenario passage(double duration_s) {
  return loadScenario("config/scenarios/square_passage.yaml", {"duration_s=" + std::to_string(duration_s)});
}

/// log.csv of a run stepped n physics steps at a time (n = 0: runScenario), and its summary.
std::string logOf(const Scenario& sc, long long n, RunSummary* summary) {
  std::FILE* f = std::tmpfile();
  RunOptions opt;
  opt.log = f;
  if (n == 0) {
    *summary = swarm_teleop::sim::runScenario(sc, opt);
  } else {
    ScenarioRun run(sc, opt);
    while (!run.done()) run.step(n);
    *summary = run.finish();
  }
  std::fflush(f);
  std::rewind(f);
  std::string text;
  char buf[65536];
  for (std::size_t k; (k = std::fread(buf, 1, sizeof buf, f)) > 0;) text.append(buf, k);
  std::fclose(f);
  return text;
}

TEST(ScenarioRunStepping, AnyChunksGiveTheRunnersLogByteForByte) {
  const Scenario sc = passage(4.0);
  RunSummary whole, s;
  const std::string expected = logOf(sc, 0, &whole);
  ASSERT_GT(expected.size(), 10000u);
  for (long long n : {1LL, 7LL, 20LL, 333LL, 4000LL, 100000LL}) {
    EXPECT_EQ(logOf(sc, n, &s), expected) << "chunks of " << n << " physics steps";
    EXPECT_EQ(s.ticks_physics, whole.ticks_physics);
    EXPECT_EQ(s.log_rows, whole.log_rows);
    EXPECT_EQ(s.min_energy_reservoir_J, whole.min_energy_reservoir_J);
    EXPECT_EQ(s.max_tracking_error_m, whole.max_tracking_error_m);
  }
}

TEST(ScenarioRunStepping, StepsCountTimeAndStopAtTheEnd) {
  ScenarioRun run(passage(1.0), RunOptions{});
  EXPECT_EQ(run.t_s(), 0.0);
  EXPECT_EQ(run.step(300), 300);
  EXPECT_DOUBLE_EQ(run.t_s(), 0.3);
  EXPECT_FALSE(run.done());
  EXPECT_EQ(run.step(1000), 700);  // fewer at the end
  EXPECT_TRUE(run.done());
  EXPECT_DOUBLE_EQ(run.t_s(), 1.0);
  EXPECT_THROW(run.step(0), std::invalid_argument);
  const RunSummary s = run.finish();
  EXPECT_EQ(s.ticks_physics, 1000u);
  EXPECT_DOUBLE_EQ(s.sim_time_s, 1.0);
  EXPECT_THROW(run.finish(), std::logic_error);
  EXPECT_THROW(run.step(1), std::logic_error);
}

TEST(ScenarioRunStepping, HandTargetRefusedOutOfRangeAndFollowedInRange) {
  ScenarioRun run(passage(3.0), RunOptions{});
  EXPECT_FALSE(run.setHandTarget(Vec3(0.25, 0.0, 0.0)));
  EXPECT_FALSE(run.setHandTarget(Vec3(std::nan(""), 0.0, 0.0)));
  EXPECT_TRUE(run.state().hand_target_m.isZero());  // the script's start, unchanged
  ASSERT_TRUE(run.setHandTarget(Vec3(0.0, 0.04, 0.0)));  // East
  run.step(2000);
  const RunState s = run.state();
  EXPECT_EQ(s.hand_target_m, Vec3(0.0, 0.04, 0.0));
  EXPECT_NEAR(s.q_m.y(), 0.04, 0.01) << "the device follows the hand";
  EXPECT_GT(s.centroid_vel_ned_mps.y(), 0.2) << "the team goes East [m/s]";
  EXPECT_LT(std::abs(s.centroid_vel_ned_mps.x()), 0.1);
  run.clearHandTarget();  // back to the script: at 2 s it pushes North (0.035)
  EXPECT_NEAR(run.state().hand_target_m.x(), 0.035, 1e-12);
}

TEST(ScenarioRunStepping, StateIsThePlantsAndTheStacks) {
  ScenarioRun run(passage(3.0), RunOptions{});
  run.step(3000);
  const RunState s = run.state();
  ASSERT_EQ(s.pos_ned_m.size(), 4u);
  for (const auto* v : {&s.vel_ned_mps, &s.rpy_rad, &s.est_pos_ned_m, &s.est_vel_ned_mps, &s.est_rpy_rad,
                        &s.vp_pos_ned_m, &s.vp_vel_ned_mps})
    EXPECT_EQ(v->size(), 4u);
  EXPECT_EQ(s.safe_mode.size(), 4u);
  EXPECT_TRUE(s.done);
  Vec3 c = Vec3::Zero();
  double north = 1e9;
  for (std::size_t i = 0; i < 4; ++i) {
    c += s.pos_ned_m[i] / 4.0;
    north = std::min(north, s.pos_ned_m[i].x());
    EXPECT_LT((s.est_pos_ned_m[i] - s.pos_ned_m[i]).norm(), 0.05) << "mocap estimate vs truth [m]";
    EXPECT_LT((s.vp_pos_ned_m[i] - s.pos_ned_m[i]).norm(), 0.3) << "the UAV tracks its VP [m]";
    EXPECT_EQ(s.safe_mode[i], "pass_through");
    EXPECT_GT(s.obstacle_distance_m[i], 0.5);  // the wall, 6 m North at the start
    EXPECT_LT(s.obstacle_distance_m[i], 7.5);
  }
  EXPECT_LT((s.centroid_ned_m - c).norm(), 1e-12);
  EXPECT_EQ(s.min_north_m, north);
  EXPECT_NEAR(s.centroid_ned_m.z(), -1.5, 0.1) << "1.5 m up (NED: z down)";
  EXPECT_GT(s.E_J, 0.0);
  EXPECT_EQ(s.uav_uav_contacts + s.uav_obstacle_contacts, 0u);
  EXPECT_LT(s.max_edge_error_m, 0.1);
}

}  // namespace
