// The runner's schedule (run_schedule.hpp): the integer base tick [Hz] of the default rates,
// each loop stepping exactly at its rate over one second of base ticks, the run's last tick,
// and the schedules it refuses (a non-integer Safe Module rate, rates whose least common
// multiple exceeds 2 MHz), each error naming the key.
#include <gtest/gtest.h>

#include <string>

#include "swarm_teleop/sim/run_schedule.hpp"
#include "swarm_teleop/sim/scenario.hpp"

namespace {

using swarm_teleop::sim::loadScenario;
using swarm_teleop::sim::RunSchedule;
using swarm_teleop::sim::Scenario;
using swarm_teleop::sim::ScenarioError;

Scenario defaults() {
  Scenario sc = loadScenario("config/scenarios/free_flight.yaml");
  sc.rates.physics_hz = 1000;
  sc.rates.master_hz = 2500;
  sc.rates.attitude_hz = 500;
  sc.rates.vp_hz = 150;
  sc.rates.position_hz = 120;
  sc.safe.rate_hz = 250.0;
  sc.duration_s = 2.0;
  return sc;
}

long long stepsInOneSecond(const RunSchedule& s, long long div) {
  long long n = 0;
  for (long long tick = 0; tick < s.base_hz; ++tick) n += tick % div == 0;
  return n;
}

std::string errorOf(const Scenario& sc) {
  try {
    RunSchedule::of(sc);
  } catch (const ScenarioError& e) {
    return e.what();
  }
  return "";
}

}  // namespace

TEST(RunSchedule, DefaultRatesShareA15kHzBaseTick) {
  const RunSchedule s = RunSchedule::of(defaults());
  EXPECT_EQ(s.base_hz, 15000);
  EXPECT_EQ(s.div_physics, 15);
  EXPECT_EQ(s.div_master, 6);
  EXPECT_EQ(s.div_attitude, 30);
  EXPECT_EQ(s.div_safe, 60);
  EXPECT_EQ(s.div_vp, 100);
  EXPECT_EQ(s.div_position, 125);
  EXPECT_EQ(s.div_figures, 150);
  EXPECT_EQ(s.ticks, 30000);  // 2 s
}

TEST(RunSchedule, EveryLoopStepsExactlyAtItsRate) {
  Scenario sc = defaults();
  sc.rates.physics_hz = 2000;
  sc.rates.vp_hz = 200;
  sc.safe.rate_hz = 400.0;
  const RunSchedule s = RunSchedule::of(sc);
  EXPECT_EQ(s.base_hz, 30000);  // 2^4 * 3 * 5^4
  EXPECT_EQ(stepsInOneSecond(s, s.div_physics), 2000);
  EXPECT_EQ(stepsInOneSecond(s, s.div_master), 2500);
  EXPECT_EQ(stepsInOneSecond(s, s.div_attitude), 500);
  EXPECT_EQ(stepsInOneSecond(s, s.div_safe), 400);
  EXPECT_EQ(stepsInOneSecond(s, s.div_vp), 200);
  EXPECT_EQ(stepsInOneSecond(s, s.div_position), 120);
  EXPECT_EQ(stepsInOneSecond(s, s.div_figures), RunSchedule::kFigures_Hz);
}

TEST(RunSchedule, LastTickIsTheDurationRoundedToTheNearestTick) {
  Scenario sc = defaults();
  sc.duration_s = 0.1 + 0.4 / 15000.0;  // 1500.4 ticks
  EXPECT_EQ(RunSchedule::of(sc).ticks, 1500);
  sc.duration_s = 0.1 + 0.6 / 15000.0;  // 1500.6 ticks
  EXPECT_EQ(RunSchedule::of(sc).ticks, 1501);
}

TEST(RunSchedule, RefusesANonIntegerSafeModuleRate) {
  Scenario sc = defaults();
  sc.safe.rate_hz = 250.5;
  const std::string e = errorOf(sc);
  EXPECT_NE(e.find("safe_module.rate_hz"), std::string::npos) << e;
  EXPECT_NE(e.find(sc.file), std::string::npos) << e;
}

TEST(RunSchedule, RefusesRatesWhoseCommonTickExceeds2MHz) {
  Scenario sc = defaults();
  sc.rates.physics_hz = 1009;  // primes: their product is far above 2 MHz
  sc.rates.master_hz = 2503;
  const std::string e = errorOf(sc);
  EXPECT_NE(e.find("rates:"), std::string::npos) << e;
  EXPECT_NE(e.find("2 MHz"), std::string::npos) << e;
  // At the bound: lcm(5^6, 2^7, 1000) = 2 MHz is accepted; twice the 2^7 is one too many.
  sc = defaults();
  sc.rates.physics_hz = 15625;
  sc.rates.master_hz = 128;
  for (int* hz : {&sc.rates.attitude_hz, &sc.rates.vp_hz, &sc.rates.position_hz}) *hz = 1000;
  sc.safe.rate_hz = 1000.0;
  EXPECT_EQ(RunSchedule::of(sc).base_hz, RunSchedule::kMaxBase_Hz);
  sc.rates.master_hz = 256;
  EXPECT_NE(errorOf(sc).find("2 MHz"), std::string::npos);
}
