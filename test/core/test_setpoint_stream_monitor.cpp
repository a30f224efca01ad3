// core::SetpointStreamMonitor alone (the Safe Module's setpoint rules, Section III-C): each
// verdict on both sides of its threshold (staleness, the rate window and its start-up grace,
// the p99 jitter), bad setpoints never stored, non-finite and out-of-order times ignored and
// counted, reset() clearing the stream but not the counters. The parameters are powers of two
// (128 Hz, 1/16 s, 1/4 s, 1/64 s) so that every time below and every difference the monitor
// takes of them is exact and "at the threshold" means exactly at it.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <initializer_list>
#include <limits>
#include <string>

#include "core/test_support.hpp"
#include "swarm_teleop/core/setpoint_stream_monitor.hpp"

using namespace swarm_teleop::core;
using swarm_teleop::core::testing::expectParamError;

namespace {

constexpr double kRate_hz = 128.0;
constexpr double kPeriod_s = 1.0 / kRate_hz;
constexpr double kTimeout_s = 0.0625;
constexpr double kWindow_s = 0.25;      // 32 nominal periods
constexpr double kFraction = 0.75;      // rate threshold: 24 setpoints in the window
constexpr double kMaxJitter_s = 1.0 / 64.0;
constexpr double kGrace_s = 1.0;

SetpointStreamParams testParams() {
  SetpointStreamParams p;
  p.setpoint_timeout_s = kTimeout_s;
  p.setpoint_nominal_rate_hz = kRate_hz;
  p.min_rate_fraction = kFraction;
  p.rate_window_s = kWindow_s;
  p.max_jitter_s = kMaxJitter_s;
  p.jitter_window_samples = 120;
  p.startup_grace_s = kGrace_s;
  return p;
}

AttitudeSetpoint good(double yaw_rad = 0.3) {
  AttitudeSetpoint sp;
  sp.thrust_N = 15.0;
  sp.roll_rad = 0.1;
  sp.pitch_rad = -0.1;
  sp.yaw_rad = yaw_rad;
  return sp;
}

/// n good setpoints at t0_s + k / 128 s, k = 0..n-1; returns the last time.
double feedNominal(SetpointStreamMonitor* m, double t0_s, int n) {
  double t = t0_s;
  for (int k = 0; k < n; ++k) {
    t = t0_s + k * kPeriod_s;
    EXPECT_EQ(m->observe(t, good()), SetpointInput::kAccepted) << t;
  }
  return t;
}

double after(double t_s) { return std::nextafter(t_s, std::numeric_limits<double>::infinity()); }
double before(double t_s) { return std::nextafter(t_s, -std::numeric_limits<double>::infinity()); }

}  // namespace

TEST(SetpointStreamMonitor, ValidationNamesKeys) {
  auto bad = [](auto mut, const std::string& key) {
    SetpointStreamParams p = testParams();
    mut(p);
    expectParamError([&] { p.validate(); }, key);
    expectParamError([&] { SetpointStreamMonitor m(p); }, key);
  };
  bad([](SetpointStreamParams& p) { p.setpoint_timeout_s = 0.0; }, "safe_module.setpoint_timeout_s");
  bad([](SetpointStreamParams& p) { p.setpoint_nominal_rate_hz = std::nan(""); },
      "safe_module.setpoint_nominal_rate_hz");
  bad([](SetpointStreamParams& p) { p.min_rate_fraction = 1.5; }, "safe_module.min_rate_fraction");
  bad([](SetpointStreamParams& p) { p.rate_window_s = 1.0 / 64.0; }, "safe_module.rate_window_s");  // 2 periods
  bad([](SetpointStreamParams& p) { p.rate_window_s = 4.0; }, "safe_module.rate_window_s");  // 512 > ring/2
  bad([](SetpointStreamParams& p) { p.max_jitter_s = -1.0; }, "safe_module.max_jitter_s");
  bad([](SetpointStreamParams& p) { p.jitter_window_samples = 15; }, "safe_module.jitter_window_samples");
  bad([](SetpointStreamParams& p) { p.jitter_window_samples = 513; }, "safe_module.jitter_window_samples");
  EXPECT_NO_THROW(SetpointStreamParams{}.validate());
  EXPECT_NO_THROW(testParams().validate());
}

TEST(SetpointStreamMonitor, BadSetpointsAreCountedAndNeverStored) {
  SetpointStreamMonitor m(testParams());
  const SetpointStreamParams& p = m.params();
  const double inf = std::numeric_limits<double>::infinity();
  ASSERT_EQ(m.observe(1.0, good(0.7)), SetpointInput::kAccepted);
  AttitudeSetpoint sp = good();
  sp.thrust_N = std::nan("");
  EXPECT_EQ(m.observe(1.0, sp), SetpointInput::kNonFinite);
  sp = good();
  sp.yaw_rad = -inf;
  EXPECT_EQ(m.observe(1.0, sp), SetpointInput::kNonFinite);
  // The thrust limits, with their 1e-6 rounding slack, on both sides.
  sp = good();
  sp.thrust_N = p.max_thrust_N + 0.5e-6;
  EXPECT_EQ(m.observe(1.0, sp), SetpointInput::kAccepted);
  sp.thrust_N = p.max_thrust_N + 2e-6;
  EXPECT_EQ(m.observe(1.0, sp), SetpointInput::kOutOfRange);
  sp.thrust_N = p.min_thrust_N - 0.5e-6;
  EXPECT_EQ(m.observe(1.0, sp), SetpointInput::kAccepted);
  sp.thrust_N = p.min_thrust_N - 2e-6;
  EXPECT_EQ(m.observe(1.0, sp), SetpointInput::kOutOfRange);
  // The tilt limit acos(cos(roll) cos(pitch)) <= max_tilt_rad, by roll and by pitch.
  sp = good();
  sp.pitch_rad = 0.0;
  sp.roll_rad = p.max_tilt_rad;
  EXPECT_EQ(m.observe(1.0, sp), SetpointInput::kAccepted);
  sp.roll_rad = p.max_tilt_rad + 2e-6;
  EXPECT_EQ(m.observe(1.0, sp), SetpointInput::kOutOfRange);
  sp.roll_rad = 0.0;
  sp.pitch_rad = -(p.max_tilt_rad + 2e-6);
  EXPECT_EQ(m.observe(1.0, sp), SetpointInput::kOutOfRange);

  EXPECT_EQ(m.health().accepted, 4u);
  EXPECT_EQ(m.health().non_finite, 2u);
  EXPECT_EQ(m.health().out_of_range, 4u);
  EXPECT_EQ(m.timeHealth().rejected(), 0u);
  // The newest good one is held (the last accepted: roll = max tilt), the bad ones never.
  EXPECT_DOUBLE_EQ(m.lastSetpoint().roll_rad, p.max_tilt_rad);
  EXPECT_TRUE(std::isfinite(m.lastSetpoint().thrust_N));
  EXPECT_EQ(m.lastSetpoint_s(), 1.0);
}

TEST(SetpointStreamMonitor, BadTimesAreIgnoredAndCounted) {
  SetpointStreamMonitor m(testParams());
  EXPECT_EQ(m.observe(std::nan(""), good()), SetpointInput::kTimeNonFinite);
  EXPECT_EQ(m.observe(std::numeric_limits<double>::infinity(), good()), SetpointInput::kTimeNonFinite);
  EXPECT_FALSE(m.haveSetpoint());
  ASSERT_EQ(m.observe(2.0, good(0.1)), SetpointInput::kAccepted);
  EXPECT_EQ(m.observe(before(2.0), good()), SetpointInput::kTimeBackward);
  EXPECT_EQ(m.observe(2.0, good(0.2)), SetpointInput::kAccepted);  // the same time is not older
  // A bad setpoint moves the order on too: a good one older than it is out of order.
  AttitudeSetpoint nan_sp = good();
  nan_sp.roll_rad = std::nan("");
  EXPECT_EQ(m.observe(2.5, nan_sp), SetpointInput::kNonFinite);
  EXPECT_EQ(m.observe(2.25, good()), SetpointInput::kTimeBackward);
  EXPECT_EQ(m.timeHealth().non_finite, 2u);
  EXPECT_EQ(m.timeHealth().malformed, 2u);
  EXPECT_EQ(m.health().accepted, 2u);  // the rejected times are not counted as setpoints
  EXPECT_EQ(m.lastSetpoint().yaw_rad, 0.2);
  EXPECT_EQ(m.lastSetpoint_s(), 2.0);
  // ... and does not refresh the staleness: the last good one is 2.0.
  const SetpointVerdicts v = m.verdicts(2.5, 0.0);
  EXPECT_TRUE(v.stale);
  EXPECT_EQ(v.stale_since_s, 2.0);
}

TEST(SetpointStreamMonitor, StaleOnBothSidesOfTheTimeout) {
  SetpointStreamMonitor m(testParams());
  // Before any setpoint: the start-up grace from t_start.
  const double t_start = 0.5;
  EXPECT_FALSE(m.verdicts(t_start + kGrace_s, t_start).stale);
  SetpointVerdicts v = m.verdicts(after(t_start + kGrace_s), t_start);
  EXPECT_TRUE(v.stale);
  EXPECT_EQ(v.stale_since_s, t_start);
  // After one: the timeout from its reception.
  ASSERT_EQ(m.observe(2.0, good()), SetpointInput::kAccepted);
  EXPECT_FALSE(m.verdicts(2.0 + kTimeout_s, t_start).stale);
  v = m.verdicts(after(2.0 + kTimeout_s), t_start);
  EXPECT_TRUE(v.stale);
  EXPECT_EQ(v.stale_since_s, 2.0);
  ASSERT_EQ(m.observe(2.0625, good()), SetpointInput::kAccepted);
  EXPECT_FALSE(m.verdicts(after(2.0 + kTimeout_s), t_start).stale);
}

TEST(SetpointStreamMonitor, RateOnBothSidesOfTheThreshold) {
  // 1 s of nominal stream, a pause, then a burst of m setpoints at the nominal spacing: the
  // window ending at the burst's last one holds exactly those m.
  for (int n : {24, 23}) {
    SCOPED_TRACE(n);
    SetpointStreamMonitor m(testParams());
    feedNominal(&m, 0.0, 129);
    const double t = feedNominal(&m, 2.0, n);
    const SetpointVerdicts v = m.verdicts(t, 0.0);
    EXPECT_EQ(m.setpointsInRateWindow(), n);
    EXPECT_EQ(v.rate_low, n < 24);
    if (v.rate_low) {
      EXPECT_EQ(v.rate_low_since_s, t - kWindow_s);
    }
  }
}

TEST(SetpointStreamMonitor, RateWindowStopsOneNominalPeriodAfterTheLastSetpoint) {
  SetpointStreamMonitor m(testParams());
  const double t_last = feedNominal(&m, 0.0, 256);
  // Long after the stream stopped: the window ends at t_last + 1/128 and still holds 31 of the
  // 32 (rate fine); the stop is the staleness rule's.
  const SetpointVerdicts v = m.verdicts(t_last + 10.0, 0.0);
  EXPECT_EQ(m.setpointsInRateWindow(), 31);
  EXPECT_FALSE(v.rate_low);
  EXPECT_TRUE(v.stale);
}

TEST(SetpointStreamMonitor, NoRateVerdictBeforeTheGraceAfterTheFirstSetpoint) {
  SetpointStreamMonitor m(testParams());
  // A 64 Hz stream from t = 0: half the nominal rate, 16 in a window.
  for (int k = 0; k <= 63; ++k) ASSERT_EQ(m.observe(k / 64.0, good()), SetpointInput::kAccepted);
  EXPECT_FALSE(m.verdicts(127.0 / 128.0, 0.0).rate_low);  // window end 1/128 s before the grace
  EXPECT_EQ(m.setpointsInRateWindow(), 0);                 // not judged yet
  ASSERT_EQ(m.observe(1.0, good()), SetpointInput::kAccepted);
  EXPECT_TRUE(m.verdicts(1.0, 0.0).rate_low);  // exactly the grace after the first
  EXPECT_EQ(m.setpointsInRateWindow(), 16);
}

namespace {
/// n setpoints of a nominal stream from t = 0 in which the gaps ending at the indices `late` are
/// extra_s longer than the period; returns the last time and, in *first_late_start_s when it is
/// negative, the reception that opened the first late gap.
double feedWithLate(SetpointStreamMonitor* m, int n, std::initializer_list<int> late, double extra_s,
                    double* first_late_start_s = nullptr) {
  double t = 0.0;
  for (int k = 0; k < n; ++k) {
    if (k > 0) {
      const bool is_late = std::find(late.begin(), late.end(), k) != late.end();
      if (is_late && first_late_start_s && *first_late_start_s < 0.0) *first_late_start_s = t;
      t += kPeriod_s;
      if (is_late) t += extra_s;
    }
    EXPECT_EQ(m->observe(t, good()), SetpointInput::kAccepted);
  }
  return t;
}
}  // namespace

TEST(SetpointStreamMonitor, JitterOnBothSidesOfTheThreshold) {
  // 120 gaps in the window: the p99 exceeds the threshold once 2 gaps do.
  {
    SCOPED_TRACE("two gaps exactly at the threshold");
    SetpointStreamMonitor m(testParams());
    const double t = feedWithLate(&m, 200, {150, 170}, kMaxJitter_s);
    EXPECT_FALSE(m.verdicts(t, 0.0).jitter);
    EXPECT_EQ(m.jitterP99_s(), kMaxJitter_s);
  }
  {
    SCOPED_TRACE("one gap above it: tolerated");
    SetpointStreamMonitor m(testParams());
    const double t = feedWithLate(&m, 200, {150}, kMaxJitter_s + kPeriod_s);
    EXPECT_FALSE(m.verdicts(t, 0.0).jitter);
    EXPECT_EQ(m.jitterP99_s(), 0.0);
  }
  {
    SCOPED_TRACE("two gaps above it");
    SetpointStreamMonitor m(testParams());
    double start = -1.0;
    const double t = feedWithLate(&m, 200, {150, 170}, kMaxJitter_s + kPeriod_s, &start);
    const SetpointVerdicts v = m.verdicts(t, 0.0);
    EXPECT_TRUE(v.jitter);
    EXPECT_EQ(v.jitter_since_s, start);  // the reception that opened the oldest late gap
    EXPECT_EQ(m.jitterP99_s(), kMaxJitter_s + kPeriod_s);
    // The window slides: the older late gap (the 150th of 199) leaves it with the 71st regular
    // gap that follows, and one late gap is tolerated again.
    const double t2 = feedNominal(&m, t + kPeriod_s, 70);
    EXPECT_TRUE(m.verdicts(t2, 0.0).jitter);
    EXPECT_EQ(m.verdicts(t2, 0.0).jitter_since_s, start);
    ASSERT_EQ(m.observe(t2 + kPeriod_s, good()), SetpointInput::kAccepted);
    EXPECT_FALSE(m.verdicts(t2 + kPeriod_s, 0.0).jitter);
  }
}

TEST(SetpointStreamMonitor, NoJitterVerdictBeforeTheGraceAfterTheFirstSetpoint) {
  SetpointStreamMonitor m(testParams());
  feedWithLate(&m, 80, {20, 40}, kMaxJitter_s + kPeriod_s);  // ends at ~0.64 s
  EXPECT_FALSE(m.verdicts(before(kGrace_s), 0.0).jitter);
  EXPECT_TRUE(m.verdicts(kGrace_s, 0.0).jitter);
}

TEST(SetpointStreamMonitor, ResetClearsTheStreamButNotTheCounters) {
  SetpointStreamMonitor m(testParams());
  feedWithLate(&m, 200, {150, 170}, kMaxJitter_s + kPeriod_s);
  EXPECT_EQ(m.observe(std::nan(""), good()), SetpointInput::kTimeNonFinite);
  m.reset();
  EXPECT_FALSE(m.haveSetpoint());
  EXPECT_EQ(m.lastSetpoint_s(), 0.0);
  EXPECT_EQ(m.jitterP99_s(), 0.0);
  EXPECT_EQ(m.setpointsInRateWindow(), 0);
  EXPECT_EQ(m.health().accepted, 200u);
  EXPECT_EQ(m.timeHealth().non_finite, 1u);
  // The order restarts (an earlier time is accepted) and so does the grace, from the next one.
  const double t = feedNominal(&m, 0.5, 100);  // regular, at the nominal rate
  EXPECT_FALSE(m.verdicts(t, 0.0).jitter);
  EXPECT_FALSE(m.verdicts(t, 0.0).rate_low);
  EXPECT_EQ(m.setpointsInRateWindow(), 0);  // t - 0.5 < grace: not judged
}
