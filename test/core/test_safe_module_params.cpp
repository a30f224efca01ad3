// Safe Module (Section III-C), parameters and inputs: every invalid parameter is rejected with
// its dotted key (validate() and the constructor), the enum names are stable, and a stream of
// garbage inputs (NaN/Inf, out-of-range values, bad times) never produces a non-finite or
// out-of-limit output while every verdict and rejection is counted.
#include <gtest/gtest.h>

#include <cstdint>
#include <cstdio>
#include <limits>
#include <random>
#include <string>

#include "core/safe_module_test_support.hpp"
#include "core/test_support.hpp"
#include "swarm_teleop/core/safe_module.hpp"

using namespace swarm_teleop::core;
using swarm_teleop::core::testing::expectParamError;
using swarm_teleop::core::testing::kSafeUpdateDt_s;
using swarm_teleop::core::testing::outputWithinLimits;

TEST(SafeModule, ValidationNamesKeys) {
  auto bad = [](auto mut, const std::string& key) {
    SafeModuleParams p;
    mut(p);
    expectParamError([&] { p.validate(); }, key);
    expectParamError([&] { SafeModule m(p); }, key);
  };
  bad([](SafeModuleParams& p) { p.setpoint_timeout_s = 0.0; }, "safe_module.setpoint_timeout_s");
  bad([](SafeModuleParams& p) { p.setpoint_nominal_rate_hz = -1.0; },
      "safe_module.setpoint_nominal_rate_hz");
  bad([](SafeModuleParams& p) { p.min_rate_fraction = 1.5; }, "safe_module.min_rate_fraction");
  bad([](SafeModuleParams& p) { p.rate_window_s = std::nan(""); }, "safe_module.rate_window_s");
  bad([](SafeModuleParams& p) { p.rate_window_s = 0.01; }, "safe_module.rate_window_s");
  bad([](SafeModuleParams& p) { p.rate_window_s = 5.0; }, "safe_module.rate_window_s");
  bad([](SafeModuleParams& p) { p.max_jitter_s = 0.0; }, "safe_module.max_jitter_s");
  bad([](SafeModuleParams& p) { p.jitter_window_samples = 8; },
      "safe_module.jitter_window_samples");
  bad([](SafeModuleParams& p) { p.jitter_window_samples = 100000; },
      "safe_module.jitter_window_samples");
  bad([](SafeModuleParams& p) { p.mocap_timeout_s = -0.1; }, "safe_module.mocap_timeout_s");
  bad([](SafeModuleParams& p) { p.mocap_frozen_s = 0.0; }, "safe_module.mocap_frozen_s");
  bad([](SafeModuleParams& p) { p.imu_timeout_s = 11.0; }, "safe_module.imu_timeout_s");
  bad([](SafeModuleParams& p) { p.startup_grace_s = -1.0; }, "safe_module.startup_grace_s");
  bad([](SafeModuleParams& p) { p.hover_s = 1e4; }, "safe_module.hover_s");
  bad([](SafeModuleParams& p) { p.landing_speed_mps = 0.0; }, "safe_module.landing_speed_mps");
  bad([](SafeModuleParams& p) { p.land_altitude_m = -0.1; }, "safe_module.land_altitude_m");
  bad([](SafeModuleParams& p) { p.landing_extra_s = 0.0; }, "safe_module.landing_extra_s");
  bad([](SafeModuleParams& p) { p.blind_descent_thrust_fraction = 1.0; },
      "safe_module.blind_descent_thrust_fraction");
  bad([](SafeModuleParams& p) { p.blind_descent_thrust_fraction = 0.2; },
      "safe_module.blind_descent_thrust_fraction");
  bad([](SafeModuleParams& p) { p.blind_descent_max_s = 0.0; }, "safe_module.blind_descent_max_s");
  bad([](SafeModuleParams& p) { p.hover_controller.max_tilt_rad = 2.0; }, "position.max_tilt_rad");
  bad([](SafeModuleParams& p) { p.hover_controller.quad.mass_kg = -1.0; }, "quadrotor.mass_kg");
  bad([](SafeModuleParams& p) { p.hover_controller.max_thrust_N = 10.0; },
      "safe_module.hover_controller");
  EXPECT_NO_THROW(SafeModuleParams{}.validate());
  EXPECT_STREQ(toString(SafeReason::kMocapFrozen), "mocap_frozen");
  EXPECT_STREQ(toString(SafeReason::kSetpointJitter), "setpoint_jitter");
  EXPECT_STREQ(toString(SafeMode::kBlindDescent), "blind_descent");
  for (std::size_t i = 0; i < kNumSafeReasons; ++i) {
    EXPECT_STRNE(toString(static_cast<SafeReason>(i)), "unknown");
  }
}

TEST(SafeModule, CountersEdgesAndGarbageInputsStayFinite) {
  SafeModuleParams prm;
  SafeModule sm(prm);
  std::mt19937_64 rng(77);
  std::uniform_real_distribution<double> u(-1.0, 1.0), u01(0.0, 1.0);
  const double nan = std::numeric_limits<double>::quiet_NaN();
  bool all_ok = true;
  int sent_sp = 0;
  for (int k = 0; k < 20000; ++k) {
    const double t = k * kSafeUpdateDt_s;
    AttitudeSetpoint sp;
    sp.thrust_N = 12.0 + 40.0 * u(rng);
    sp.roll_rad = u01(rng) < 0.1 ? nan : 2.0 * u(rng);
    sp.pitch_rad = u(rng);
    sp.yaw_rad = 100.0 * u(rng);
    if (u01(rng) < 0.3) {
      sm.observeSetpoint(u01(rng) < 0.05 ? nan : t, sp);
      ++sent_sp;
    }
    UavState s;
    s.pos_ned_m = 10.0 * Vec3(u(rng), u(rng), u(rng));
    if (u01(rng) < 0.1) s.pos_ned_m.x() = nan;
    s.vel_ned_mps = 1e3 * Vec3(u(rng), u(rng), u(rng));
    s.roll_rad = 3.0 * u(rng);
    s.pitch_rad = 3.0 * u(rng);
    s.yaw_rad = 1e3 * u(rng);
    if (u01(rng) < 0.3) sm.observeMocap(u01(rng) < 0.05 ? -1.0 : t, s);
    if (u01(rng) < 0.5) sm.observeImuHeartbeat(t);
    const SafeOutput o = sm.update(u01(rng) < 0.01 ? nan : t);
    all_ok &= outputWithinLimits(o.setpoint, prm);
  }
  EXPECT_TRUE(all_ok);
  EXPECT_TRUE(sm.status().taken_over);
  std::uint64_t total = 0;
  for (std::size_t i = 1; i < kNumSafeReasons; ++i) {
    total += sm.verdictCount(static_cast<SafeReason>(i));
  }
  std::printf("[garbage 20000 updates, %d setpoints] reason %s, mode %s, verdicts total %llu "
              "(non-finite %llu, out-of-range %llu, mocap stale %llu); rejected setpoint %llu, "
              "mocap %llu, times %llu\n",
              sent_sp, toString(sm.status().takeover_reason), toString(sm.status().mode),
              static_cast<unsigned long long>(total),
              static_cast<unsigned long long>(sm.verdictCount(SafeReason::kSetpointNonFinite)),
              static_cast<unsigned long long>(sm.verdictCount(SafeReason::kSetpointOutOfRange)),
              static_cast<unsigned long long>(sm.verdictCount(SafeReason::kMocapStale)),
              static_cast<unsigned long long>(sm.setpointHealth().rejected()),
              static_cast<unsigned long long>(sm.mocapHealth().rejected()),
              static_cast<unsigned long long>(sm.timeHealth().rejected()));
  EXPECT_EQ(sm.verdictCount(SafeReason::kSetpointNonFinite), sm.setpointHealth().non_finite);
  EXPECT_EQ(sm.verdictCount(SafeReason::kSetpointOutOfRange), sm.setpointHealth().out_of_range);
  EXPECT_GT(sm.timeHealth().rejected(), 0u);
}
