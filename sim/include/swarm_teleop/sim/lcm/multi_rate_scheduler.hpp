// The simulator bridge's multi-rate schedule (sim_bridge.hpp, "Schedule"): one integer base
// tick of lcm(physics_hz, master_hz) [Hz] (5 kHz for 1000 / 2500), so that every loop is exact.
// An event is the physics and/or device ticks due at one base tick: begin() makes the next one
// current (its time t = tick / base_hz [s], eventTime_ns() exact in integer ns), finish() moves
// each loop that was clocked on by one period [base ticks]. Physics tick k (0, 1, ...) samples
// the IMU when k % imuDivider() == 0 and sends SIM_CLOCK when k % clockDivider() == 0
// (clockDivider() 0 = never).
#pragma once

#include <cstdint>

namespace swarm_teleop {
namespace sim {

class MultiRateScheduler {
 public:
  /// physics_hz, master_hz [Hz]; clock_hz [Hz] 0 (off) or a divider of physics_hz (checked by
  /// SimBridgeParams::validate); against the plant, throws core::ParamError naming the key:
  /// physics_hz == 1 / physics_dt_s [s], master_hz == 1 / device_dt_s [s] (relative 1e-9), and
  /// imu_rate_hz [Hz] an integer dividing physics_hz.
  MultiRateScheduler(int physics_hz, int master_hz, int clock_hz, double physics_dt_s, double device_dt_s,
                     double imu_rate_hz);

  /// Makes the next event (the earliest due tick) the current one.
  void begin();
  /// Moves on past the current event: the next physics and/or device tick one period later.
  void finish();

  /// Whether an event was begun, and whether it clocks physics / the device.
  bool begun() const { return begun_; }
  bool physicsClocked() const { return begun_physics_; }
  bool deviceClocked() const { return begun_device_; }
  /// Whether the current physics tick samples the IMU / sends SIM_CLOCK.
  bool imuDue() const { return physics_index_ % static_cast<std::uint64_t>(imu_div_) == 0; }
  bool clockDue() const { return clock_div_ > 0 && physics_index_ % static_cast<std::uint64_t>(clock_div_) == 0; }

  /// Simulation time of the current event [s] (0 before the first).
  double time_s() const { return static_cast<double>(tick_) / static_cast<double>(base_hz_); }
  /// The current event's time [ns] (-1 before the first).
  std::int64_t eventTime_ns() const;
  /// The exact time [ns] of the current tick (0 before the first).
  std::int64_t tickTime_ns() const;
  /// Simulation time of the next event [s].
  double nextEventTime_s() const;

  /// Base tick rate [Hz] = lcm(physics_hz, master_hz).
  std::int64_t baseHz() const { return base_hz_; }
  /// Physics ticks per IMU sample.
  int imuDivider() const { return imu_div_; }
  /// Physics ticks per SIM_CLOCK message (0 = off).
  int clockDivider() const { return clock_div_; }

 private:
  std::int64_t base_hz_ = 0, physics_period_ = 0, device_period_ = 0;  // periods [base ticks]
  int imu_div_ = 1;
  int clock_div_ = 0;
  std::int64_t tick_ = 0, next_physics_ = 0, next_device_ = 0;
  std::uint64_t physics_index_ = 0;  // physics ticks finished
  bool begun_ = false, begun_physics_ = false, begun_device_ = false;
};

}  // namespace sim
}  // namespace swarm_teleop
