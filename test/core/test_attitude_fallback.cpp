// AttitudeFallback: the attitude loop's last resort when its setpoint or its IMU goes missing,
// on both sides of every threshold (setpoint timeout, IMU timeout, blind descent duration), and
// the rule that a disarmed vehicle's motors never spin again on a fallback.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdint>
#include <limits>
#include <string>

#include "swarm_teleop/core/attitude_fallback.hpp"
#include "swarm_teleop/core/common.hpp"
#include "swarm_teleop/core/safe_module.hpp"

using namespace swarm_teleop::core;

namespace {

constexpr double kHover_N = 10.0;
constexpr double kInf = std::numeric_limits<double>::infinity();
constexpr double kEps = 1e-6;
constexpr double kFreshImu_s = 0.002;  // one 500 Hz period

AttitudeSetpoint tilted() { return AttitudeSetpoint{11.0, 0.1, -0.05, 0.3}; }

// Armed, in normal flight at t = 0 with a fresh IMU.
AttitudeFallback flying(const AttitudeFallbackParams& p = {}) {
  AttitudeFallback f(p, kHover_N);
  f.observeSetpoint(0.0, tilted(), true);
  EXPECT_EQ(f.step(0.0, kFreshImu_s, 0.0).mode, AttitudeFallbackMode::kNormal);
  return f;
}

double rotorThrust(const AttitudeFallbackCommand& c) {
  if (!c.motors_enabled) return 0.0;
  return c.stabilise ? c.setpoint.thrust_N : c.open_loop_thrust_N;
}

}  // namespace

TEST(AttitudeFallback, NormalFlightPassesTheSetpointThrough) {
  AttitudeFallback f = flying();
  const AttitudeFallbackCommand c = f.step(0.1, kFreshImu_s, 1.0);
  EXPECT_EQ(c.mode, AttitudeFallbackMode::kNormal);
  EXPECT_TRUE(c.motors_enabled);
  EXPECT_TRUE(c.stabilise);
  EXPECT_EQ(c.setpoint.thrust_N, 11.0);
  EXPECT_EQ(c.setpoint.roll_rad, 0.1);
  EXPECT_EQ(c.setpoint.yaw_rad, 0.3);  // the setpoint's yaw, not the vehicle's
}

// The bug this unit fixes: after the Safe Module landed and disarmed a vehicle, an IMU dropout
// sent 0.9 m g / 4 to every rotor, with no time limit.
TEST(AttitudeFallback, ImuLossOnADisarmedVehicleKeepsTheMotorsOff) {
  AttitudeFallback f = flying();
  f.observeSetpoint(1.0, AttitudeSetpoint{0.0, 0.0, 0.0, 0.0}, false);  // landed: motors off
  EXPECT_EQ(f.step(1.0, kFreshImu_s, 0.0).mode, AttitudeFallbackMode::kDisarmed);
  for (double t = 1.0; t < 20.0; t += 0.01) {
    const AttitudeFallbackCommand c = f.step(t, kInf, 0.0);  // no IMU from now on
    ASSERT_FALSE(c.motors_enabled) << "t = " << t;
    ASSERT_EQ(rotorThrust(c), 0.0) << "t = " << t;
    ASSERT_EQ(c.mode, AttitudeFallbackMode::kDisarmed) << "t = " << t;
  }
}

TEST(AttitudeFallback, AStaleSetpointOnADisarmedVehicleKeepsTheMotorsOff) {
  AttitudeFallback f = flying();
  f.observeSetpoint(1.0, AttitudeSetpoint{}, false);
  for (double t = 1.0; t < 20.0; t += 0.01) ASSERT_FALSE(f.step(t, kFreshImu_s, 0.0).motors_enabled) << "t = " << t;
  // Re-armed by the Safe Module (reset): flies again.
  f.observeSetpoint(20.0, tilted(), true);
  EXPECT_EQ(f.step(20.0, kFreshImu_s, 0.0).mode, AttitudeFallbackMode::kNormal);
}

TEST(AttitudeFallback, SetpointTimeoutBothSides) {
  const AttitudeFallbackParams p;
  AttitudeFallback f = flying(p);
  // Just below the timeout: still the setpoint.
  EXPECT_EQ(f.step(p.setpoint_timeout_s - kEps, kFreshImu_s, 0.7).mode, AttitudeFallbackMode::kNormal);
  // Just above: a level blind descent at the fraction of m g, the vehicle's own yaw.
  const AttitudeFallbackCommand c = f.step(p.setpoint_timeout_s + kEps, kFreshImu_s, 0.7);
  EXPECT_EQ(c.mode, AttitudeFallbackMode::kBlindDescent);
  EXPECT_TRUE(c.motors_enabled);
  EXPECT_TRUE(c.stabilise);
  EXPECT_DOUBLE_EQ(c.setpoint.thrust_N, p.blind.thrust_fraction * kHover_N);
  EXPECT_EQ(c.setpoint.roll_rad, 0.0);
  EXPECT_EQ(c.setpoint.pitch_rad, 0.0);
  EXPECT_EQ(c.setpoint.yaw_rad, 0.7);
}

TEST(AttitudeFallback, ImuTimeoutBothSides) {
  const AttitudeFallbackParams p;
  AttitudeFallback f = flying(p);
  EXPECT_EQ(f.step(0.01, p.imu_timeout_s - kEps, 0.0).mode, AttitudeFallbackMode::kNormal);
  const AttitudeFallbackCommand c = f.step(0.012, p.imu_timeout_s + kEps, 0.0);
  EXPECT_EQ(c.mode, AttitudeFallbackMode::kOpenLoop);
  EXPECT_TRUE(c.motors_enabled);
  EXPECT_FALSE(c.stabilise);  // no attitude feedback without the IMU
  EXPECT_DOUBLE_EQ(c.open_loop_thrust_N, p.blind.thrust_fraction * kHover_N);
}

// Without a setpoint the descent is blind; without the IMU it is open loop. Either way it ends
// blind.max_s after it began, and stays ended.
TEST(AttitudeFallback, BlindDescentIsBoundedInTimeBothSides) {
  const AttitudeFallbackParams p;
  AttitudeFallback f = flying(p);
  const double t0 = p.setpoint_timeout_s + kEps;  // the setpoint went stale here
  EXPECT_EQ(f.step(t0, kFreshImu_s, 0.0).mode, AttitudeFallbackMode::kBlindDescent);
  EXPECT_TRUE(f.step(t0 + p.blind.max_s - kEps, kFreshImu_s, 0.0).motors_enabled);
  const AttitudeFallbackCommand off = f.step(t0 + p.blind.max_s + kEps, kFreshImu_s, 0.0);
  EXPECT_EQ(off.mode, AttitudeFallbackMode::kStopped);
  EXPECT_FALSE(off.motors_enabled);
  for (double t = t0 + p.blind.max_s + kEps; t < 30.0; t += 0.05) ASSERT_FALSE(f.step(t, kFreshImu_s, 0.0).motors_enabled);
}

TEST(AttitudeFallback, ImuLossIsBoundedInTimeBothSides) {
  const AttitudeFallbackParams p;
  AttitudeFallback f = flying(p);
  double t = 0.0;
  const double lost = 1.0;  // the last IMU sample arrived at t = 1 s; the setpoint stays fresh
  f.step(lost, 0.0, 0.0);
  double first_open_loop = kInf;
  for (t = lost; t < lost + 10.0; t += 0.001) {
    f.observeSetpoint(t, tilted(), true);
    const AttitudeFallbackCommand c = f.step(t, t - lost, 0.0);
    if (c.mode == AttitudeFallbackMode::kOpenLoop && first_open_loop == kInf) first_open_loop = t;
    if (!c.motors_enabled) break;
  }
  ASSERT_LT(first_open_loop, kInf);
  EXPECT_NEAR(first_open_loop - lost, p.imu_timeout_s, 0.0011);
  EXPECT_NEAR(t - first_open_loop, p.blind.max_s, 0.0011) << "the open-loop descent must end after blind.max_s";
  EXPECT_EQ(f.mode(), AttitudeFallbackMode::kStopped);
}

TEST(AttitudeFallback, ADegradedSpellCountsFromItsStartWhateverItsKind) {
  const AttitudeFallbackParams p;
  AttitudeFallback f = flying(p);
  // The setpoint goes stale at 0.25 s (blind descent), then the IMU too at 1 s (open loop):
  // one spell, which ends 3 s after 0.25 s, not after 1 s.
  const double t0 = p.setpoint_timeout_s + kEps;
  EXPECT_EQ(f.step(t0, kFreshImu_s, 0.0).mode, AttitudeFallbackMode::kBlindDescent);
  EXPECT_EQ(f.step(1.0, kInf, 0.0).mode, AttitudeFallbackMode::kOpenLoop);
  EXPECT_TRUE(f.step(t0 + p.blind.max_s - kEps, kInf, 0.0).motors_enabled);
  EXPECT_FALSE(f.step(t0 + p.blind.max_s + kEps, kInf, 0.0).motors_enabled);
}

TEST(AttitudeFallback, RecoveryEndsTheSpellAndANewSpellGetsItsFullTime) {
  const AttitudeFallbackParams p;
  AttitudeFallback f = flying(p);
  EXPECT_EQ(f.step(1.0, kFreshImu_s, 0.0).mode, AttitudeFallbackMode::kBlindDescent);
  f.observeSetpoint(2.0, tilted(), true);  // the Safe Module is back after 1 s of blind descent
  EXPECT_EQ(f.step(2.0, kFreshImu_s, 0.0).mode, AttitudeFallbackMode::kNormal);
  // A new spell from 2.25 s gets the whole blind.max_s.
  const double t1 = 2.0 + p.setpoint_timeout_s + kEps;
  EXPECT_EQ(f.step(t1, kFreshImu_s, 0.0).mode, AttitudeFallbackMode::kBlindDescent);
  EXPECT_TRUE(f.step(t1 + p.blind.max_s - kEps, kFreshImu_s, 0.0).motors_enabled);
  EXPECT_FALSE(f.step(t1 + p.blind.max_s + kEps, kFreshImu_s, 0.0).motors_enabled);
  // Stopped, then both inputs fresh again: the setpoint decides.
  f.observeSetpoint(20.0, tilted(), true);
  EXPECT_EQ(f.step(20.0, kFreshImu_s, 0.0).mode, AttitudeFallbackMode::kNormal);
  f.observeSetpoint(21.0, tilted(), false);
  EXPECT_EQ(f.step(21.0, kFreshImu_s, 0.0).mode, AttitudeFallbackMode::kDisarmed);
}

TEST(AttitudeFallback, StartArmedOrDisarmedBeforeTheFirstSetpoint) {
  AttitudeFallbackParams p;
  {
    AttitudeFallback f(p, kHover_N);  // start_armed (default): a bounded blind descent
    EXPECT_EQ(f.step(0.0, kFreshImu_s, 0.0).mode, AttitudeFallbackMode::kBlindDescent);
    EXPECT_TRUE(f.step(p.blind.max_s - kEps, kFreshImu_s, 0.0).motors_enabled);
    EXPECT_FALSE(f.step(p.blind.max_s + kEps, kFreshImu_s, 0.0).motors_enabled);
  }
  p.start_armed = false;
  AttitudeFallback f(p, kHover_N);
  std::uint64_t n = 0;
  for (int k = 0; k < 1000; ++k, n += 2) {
    ASSERT_FALSE(f.step(0.01 * k, kFreshImu_s, 0.0).motors_enabled);
    ASSERT_FALSE(f.step(0.01 * k, kInf, 0.0).motors_enabled);
  }
  f.observeSetpoint(10.0, tilted(), true);
  EXPECT_EQ(f.step(10.0, kFreshImu_s, 0.0).mode, AttitudeFallbackMode::kNormal);
  EXPECT_EQ(f.steps(AttitudeFallbackMode::kNormal), 1u);
  EXPECT_EQ(f.steps(AttitudeFallbackMode::kDisarmed), n);
}

TEST(AttitudeFallback, EveryParameterIsValidatedNamingItsKey) {
  auto bad = [](void (*set)(AttitudeFallbackParams&), const std::string& key) {
    AttitudeFallbackParams p;
    set(p);
    try {
      p.validate();
      ADD_FAILURE() << "no error for " << key;
    } catch (const ParamError& e) {
      EXPECT_NE(std::string(e.what()).find(key), std::string::npos) << e.what();
    }
  };
  AttitudeFallbackParams().validate();
  bad([](AttitudeFallbackParams& p) { p.setpoint_timeout_s = 0.0; }, "attitude_fallback.setpoint_timeout_s");
  bad([](AttitudeFallbackParams& p) { p.setpoint_timeout_s = std::nan(""); }, "attitude_fallback.setpoint_timeout_s");
  bad([](AttitudeFallbackParams& p) { p.imu_timeout_s = 2.0; }, "attitude_fallback.imu_timeout_s");
  bad([](AttitudeFallbackParams& p) { p.blind.thrust_fraction = 1.0; }, "attitude_fallback.blind.thrust_fraction");
  bad([](AttitudeFallbackParams& p) { p.blind.thrust_fraction = 0.4; }, "attitude_fallback.blind.thrust_fraction");
  bad([](AttitudeFallbackParams& p) { p.blind.max_s = 0.0; }, "attitude_fallback.blind.max_s");
  bad([](AttitudeFallbackParams& p) { p.blind.max_s = 61.0; }, "attitude_fallback.blind.max_s");
  EXPECT_THROW(AttitudeFallback(AttitudeFallbackParams{}, 0.0), ParamError);
}

TEST(AttitudeFallback, ItsDefaultsAreTheSafeModulesBlindDescent) {
  // One default: the Safe Module's blind descent and this one are the same numbers.
  const SafeModuleParams s;
  const AttitudeFallbackParams p;
  EXPECT_EQ(p.blind.thrust_fraction, s.blind_descent_thrust_fraction);
  EXPECT_EQ(p.blind.max_s, s.blind_descent_max_s);
}
