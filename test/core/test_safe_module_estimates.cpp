// The Safe Module rules that judge the estimates rather than the streams' timing: the mocap jump,
// the attitude estimate against the mocap, the clock going back (core::MonotonicClock), and a
// lost rotor during a takeover. Each from both sides of its threshold, on a hand-driven hover:
// setpoints and mocap at 120 Hz, the attitude estimate at 500 Hz, update() at 500 Hz.
#include <gtest/gtest.h>

#include <cmath>

#include "core/safe_module_test_support.hpp"
#include "swarm_teleop/core/monotonic_clock.hpp"
#include "swarm_teleop/core/safe_module.hpp"

using namespace swarm_teleop::core;  // NOLINT
using swarm_teleop::core::testing::kSafeUpdateDt_s;
using swarm_teleop::core::testing::outputWithinLimits;

namespace {

/// What a fault does to the streams from t_fault_s on (one field per rule).
struct Disturbance {
  double t_fault_s = 1e9;
  double mocap_jump_m = 0.0;       ///< north offset of the mocap position
  double estimate_error_rad = 0.0;  ///< roll estimate error, reached at once
  double clock_back_s = 0.0;       ///< the input clock steps back this much at t_fault_s
  bool rotor_fault = false;        ///< the attitude side reports a lost rotor at t_fault_s
  bool silent = false;             ///< the setpoints stop at t_fault_s (a takeover first)
  double second_fault_s = 1e9;     ///< with silent: rotor_fault at this time instead
};

struct Outcome {
  bool took_over = false;
  SafeReason reason = SafeReason::kNone;
  SafeMode final_mode = SafeMode::kWaitingForSetpoints;
  double t_takeover_s = 0.0;  ///< on the module's internal clock
  bool outputs_ok = true;
};

/// A level hover at 2 m for `duration_s` with the disturbance applied.
Outcome hover(const SafeModuleParams& prm, const Disturbance& d, double duration_s = 4.0) {
  SafeModule sm(prm);
  const Vec3 p(0.0, 0.0, -2.0);
  AttitudeSetpoint sp;
  sp.thrust_N = prm.hover_controller.quad.hoverThrust_N();
  Outcome o;
  const int steps = static_cast<int>(std::lround(duration_s / kSafeUpdateDt_s));
  for (int k = 0; k <= steps; ++k) {
    const double t = k * kSafeUpdateDt_s;  // true time
    const bool after = t >= d.t_fault_s;
    const double t_in = after ? t - d.clock_back_s : t;  // what the module is handed
    const bool tick120 = static_cast<long>(std::floor(t * 120.0)) != static_cast<long>(std::floor((t - kSafeUpdateDt_s) * 120.0));
    if (tick120) {
      if (!(d.silent && after)) sm.observeSetpoint(t_in, sp);
      UavState m;
      m.pos_ned_m = p + Vec3(after ? d.mocap_jump_m : 0.0, 0.0, 0.0) + Vec3(1e-4 * std::sin(37.0 * t), 0.0, 0.0);
      sm.observeMocap(t_in, m, t_in);
    }
    sm.observeAttitudeEstimate(t_in, after ? d.estimate_error_rad : 0.0, 0.0);
    sm.observeImuHeartbeat(t_in, 0.0);
    if ((d.rotor_fault && after) || t >= d.second_fault_s) sm.observeRotorFault(t_in);
    const SafeOutput out = sm.update(t_in);
    o.outputs_ok = o.outputs_ok && outputWithinLimits(out.setpoint, prm);
  }
  const SafeStatus& st = sm.status();
  o.took_over = st.taken_over;
  o.reason = st.takeover_reason;
  o.final_mode = st.mode;
  o.t_takeover_s = st.t_takeover_s;
  return o;
}

}  // namespace

TEST(MonotonicClock, BackwardJumpBecomesAnOffsetSmallStepsPass) {
  MonotonicClock c(0.02);
  EXPECT_DOUBLE_EQ(c.toInternal(1.0), 1.0);
  EXPECT_DOUBLE_EQ(c.toInternal(0.99), 0.99);  // within the tolerance: passed on (caller ignores it)
  EXPECT_EQ(c.jumps(), 0u);
  EXPECT_DOUBLE_EQ(c.toInternal(0.5), 1.0);  // 0.5 s back: the internal clock goes on from 1.0
  EXPECT_EQ(c.jumps(), 1u);
  EXPECT_DOUBLE_EQ(c.offset_s(), 0.5);
  EXPECT_DOUBLE_EQ(c.toInternal(0.6), 1.1);
  EXPECT_DOUBLE_EQ(c.shift(0.55), 1.05);
  EXPECT_DOUBLE_EQ(c.shift(0.9), 1.1);  // a stamp from before the jump: not in the future
  EXPECT_DOUBLE_EQ(c.toInternal(5.0), 5.5);  // forward: time that passed
  EXPECT_TRUE(std::isnan(c.toInternal(std::nan(""))));
  EXPECT_EQ(c.jumps(), 1u);
}

TEST(SafeModuleEstimates, CleanHoverNeverTakesOver) {
  const SafeModuleParams prm;
  const Outcome o = hover(prm, Disturbance{});
  EXPECT_FALSE(o.took_over) << toString(o.reason);
  EXPECT_EQ(o.final_mode, SafeMode::kPassThrough);
  EXPECT_TRUE(o.outputs_ok);
}

TEST(SafeModuleEstimates, MocapJumpBothSidesOfThreshold) {
  const SafeModuleParams prm;  // 0.1 m
  Disturbance d;
  d.t_fault_s = 2.0;
  d.mocap_jump_m = 0.9 * prm.mocap_max_jump_m;
  EXPECT_FALSE(hover(prm, d).took_over);
  d.mocap_jump_m = -1.1 * prm.mocap_max_jump_m;
  const Outcome o = hover(prm, d, 6.0);  // the blind descent lasts blind_descent_max_s (3 s)
  ASSERT_TRUE(o.took_over);
  EXPECT_EQ(o.reason, SafeReason::kMocapJump);
  EXPECT_NEAR(o.t_takeover_s, 2.0, 1.0 / 120.0 + 2 * kSafeUpdateDt_s);  // the first jumped sample
  EXPECT_EQ(o.final_mode, SafeMode::kLanded);  // a blind descent: the position is not trusted
  EXPECT_TRUE(o.outputs_ok);
}

TEST(SafeModuleEstimates, AttitudeMismatchBothSidesOfThreshold) {
  const SafeModuleParams prm;  // 10 deg, low-passed over 0.2 s
  Disturbance d;
  d.t_fault_s = 1.5;
  d.estimate_error_rad = 0.95 * prm.max_attitude_error_rad;
  EXPECT_FALSE(hover(prm, d).took_over);
  d.estimate_error_rad = 1.05 * prm.max_attitude_error_rad;
  const Outcome o = hover(prm, d);
  ASSERT_TRUE(o.took_over);
  EXPECT_EQ(o.reason, SafeReason::kAttitudeMismatch);
  // A step of 1.05 x the threshold crosses it after tau ln(1 / (1 - 1/1.05)) = 3.04 tau.
  const double expected = 1.5 + prm.attitude_error_tau_s * std::log(1.0 / (1.0 - 1.0 / 1.05));
  EXPECT_NEAR(o.t_takeover_s, expected, 0.02);
  EXPECT_TRUE(o.outputs_ok);
}

TEST(SafeModuleEstimates, ClockJumpBothSidesOfTolerance) {
  const SafeModuleParams prm;  // 20 ms
  Disturbance d;
  d.t_fault_s = 2.0;
  d.clock_back_s = 0.5 * prm.clock_jump_tolerance_s;
  EXPECT_FALSE(hover(prm, d).took_over);
  for (double back : {1.5 * prm.clock_jump_tolerance_s, 1.0, 100.0}) {
    d.clock_back_s = back;
    const Outcome o = hover(prm, d, 3.5);
    ASSERT_TRUE(o.took_over) << back;
    EXPECT_EQ(o.reason, SafeReason::kClockJump) << back;
    EXPECT_NEAR(o.t_takeover_s, 2.0, 2 * kSafeUpdateDt_s) << back;  // internal clock: no gap, no stall
    EXPECT_EQ(o.final_mode, SafeMode::kHover) << back;  // 2 s of hover after the takeover at 2 s
    EXPECT_TRUE(o.outputs_ok);
  }
}

TEST(SafeModuleEstimates, RotorLostDuringATakeoverStopsTheMotors) {
  const SafeModuleParams prm;
  Disturbance d;
  d.t_fault_s = 1.5;
  d.silent = true;
  EXPECT_EQ(hover(prm, d, 3.0).final_mode, SafeMode::kHover);  // the silent setpoints alone: hovering
  d.second_fault_s = 1.8;
  const Outcome o = hover(prm, d, 3.0);
  ASSERT_TRUE(o.took_over);
  EXPECT_EQ(o.reason, SafeReason::kSetpointStale);  // the first reason stays
  EXPECT_EQ(o.final_mode, SafeMode::kLanded);
}

TEST(SafeModuleEstimates, NonFiniteEstimateIsCountedAndIgnored) {
  SafeModule sm(SafeModuleParams{});
  const auto before = sm.timeHealth().rejected();
  sm.observeAttitudeEstimate(0.0, std::nan(""), 0.0);
  sm.observeAttitudeEstimate(0.0, 0.0, INFINITY);
  EXPECT_EQ(sm.timeHealth().rejected(), before + 2);
}

TEST(SafeModuleEstimates, ImuAgeOfNoSampleYetIsNoNewsAndBadAgesAreCounted) {
  SafeModule sm(SafeModuleParams{});
  const auto before = sm.timeHealth().rejected();
  // "No IMU sample yet": +inf in the stack, 1e9 from attitude_node. Neither is an error.
  sm.observeImuHeartbeat(0.1, INFINITY);
  sm.observeImuHeartbeat(0.1, 1e9);
  sm.observeImuHeartbeat(0.1, SafeModule::kImuAgeNoneYet_s);
  EXPECT_EQ(sm.timeHealth().rejected(), before);
  sm.observeImuHeartbeat(0.1, 0.002);  // a real one
  EXPECT_EQ(sm.timeHealth().rejected(), before);
  sm.observeImuHeartbeat(0.2, std::nan(""));
  sm.observeImuHeartbeat(0.2, -INFINITY);
  sm.observeImuHeartbeat(0.2, -0.001);
  EXPECT_EQ(sm.timeHealth().rejected(), before + 3);
  EXPECT_EQ(sm.timeHealth().non_finite, 2u);
  EXPECT_EQ(sm.timeHealth().malformed, 1u);
}
