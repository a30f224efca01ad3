// The bridge's schedule (multi_rate_scheduler.hpp): the base tick of the rates [Hz], each loop
// clocked exactly at its rate over one simulated second, the IMU and SIM_CLOCK dividers, exact
// event times [ns] and the order of events, and the plant checks (each error names its key).
#include <gtest/gtest.h>

#include <cstdint>
#include <string>

#include "swarm_teleop/core/common.hpp"
#include "swarm_teleop/sim/lcm/multi_rate_scheduler.hpp"

namespace {

using swarm_teleop::sim::MultiRateScheduler;

struct Counts {
  int events = 0, physics = 0, device = 0, imu = 0, clock = 0;
};

/// Runs every event with t < t_end_s and counts what each clocked.
Counts runUntil(MultiRateScheduler* s, double t_end_s) {
  Counts c;
  while (s->nextEventTime_s() < t_end_s - 1e-12) {
    s->begin();
    ++c.events;
    if (s->physicsClocked()) {
      ++c.physics;
      c.imu += s->imuDue();
      c.clock += s->clockDue();
    }
    c.device += s->deviceClocked();
    s->finish();
  }
  return c;
}

std::string errorOf(int physics_hz, int master_hz, double physics_dt_s, double device_dt_s, double imu_hz) {
  try {
    MultiRateScheduler(physics_hz, master_hz, 0, physics_dt_s, device_dt_s, imu_hz);
  } catch (const swarm_teleop::core::ParamError& e) {
    return e.what();
  }
  return "";
}

}  // namespace

TEST(MultiRateScheduler, EveryLoopIsClockedExactlyAtItsRate) {
  struct Case {
    int physics_hz, master_hz, clock_hz;
    double imu_hz, seconds;
    std::int64_t base_hz;
    int imu_div, clock_div;
    Counts want;
  };
  const Case cases[] = {
      // The defaults: both loops at every 1 kHz tick that is a 2.5 kHz one (500 a second).
      {1000, 2500, 250, 500.0, 1.0, 5000, 2, 4, {1000 + 2500 - 500, 1000, 2500, 500, 250}},
      // clock_hz 0: never a SIM_CLOCK.
      {3000, 400, 0, 1000.0, 2.0, 6000, 3, 0, {6000 + 800 - 400, 6000, 800, 2000, 0}},
  };
  for (const Case& k : cases) {
    MultiRateScheduler s(k.physics_hz, k.master_hz, k.clock_hz, 1.0 / k.physics_hz, 1.0 / k.master_hz, k.imu_hz);
    EXPECT_EQ(s.baseHz(), k.base_hz);
    EXPECT_EQ(s.imuDivider(), k.imu_div);
    EXPECT_EQ(s.clockDivider(), k.clock_div);
    const Counts c = runUntil(&s, k.seconds);
    EXPECT_EQ(c.events, k.want.events) << k.physics_hz;
    EXPECT_EQ(c.physics, k.want.physics) << k.physics_hz;
    EXPECT_EQ(c.device, k.want.device) << k.physics_hz;
    EXPECT_EQ(c.imu, k.want.imu) << k.physics_hz;
    EXPECT_EQ(c.clock, k.want.clock) << k.physics_hz;
  }
}

TEST(MultiRateScheduler, EventTimesAreExactAndInOrder) {
  MultiRateScheduler s(1000, 2500, 1000, 1e-3, 4e-4, 500.0);
  EXPECT_FALSE(s.begun());
  EXPECT_EQ(s.eventTime_ns(), -1);
  EXPECT_EQ(s.time_s(), 0.0);
  // Ticks of 200 us: both at 0, device at 400 us and 800 us, physics at 1 ms, ...
  const std::int64_t want_ns[] = {0, 400000, 800000, 1000000, 1200000, 1600000, 2000000};
  const bool want_physics[] = {true, false, false, true, false, false, true};
  const bool want_device[] = {true, true, true, false, true, true, true};
  for (int k = 0; k < 7; ++k) {
    EXPECT_NEAR(s.nextEventTime_s(), 1e-9 * static_cast<double>(want_ns[k]), 1e-15);
    s.begin();
    EXPECT_TRUE(s.begun());
    EXPECT_EQ(s.eventTime_ns(), want_ns[k]) << k;
    EXPECT_EQ(s.tickTime_ns(), want_ns[k]) << k;
    EXPECT_EQ(s.physicsClocked(), want_physics[k]) << k;
    EXPECT_EQ(s.deviceClocked(), want_device[k]) << k;
    s.finish();
  }
}

TEST(MultiRateScheduler, RefusesAScheduleThePlantDoesNotFollow) {
  EXPECT_EQ(errorOf(1000, 2500, 1e-3, 4e-4, 500.0), "");
  EXPECT_NE(errorOf(1000, 2500, 2e-3, 4e-4, 500.0).find("plant.physics_dt_s"), std::string::npos);
  EXPECT_NE(errorOf(1000, 2500, 1e-3, 5e-4, 500.0).find("device.dt_s"), std::string::npos);
  EXPECT_NE(errorOf(1000, 2500, 1e-3, 4e-4, 333.0).find("imu.rate_hz"), std::string::npos);  // does not divide
  EXPECT_NE(errorOf(1000, 2500, 1e-3, 4e-4, 250.5).find("imu.rate_hz"), std::string::npos);  // not an integer
  EXPECT_NE(errorOf(1000, 2500, 1e-3, 4e-4, 0.0).find("imu.rate_hz"), std::string::npos);
  // Within 1e-9 relative is the rate (1e-3 and 4e-4 are not exact doubles).
  EXPECT_EQ(errorOf(1000, 2500, 1e-3 * (1.0 + 5e-10), 4e-4, 500.0), "");
}
