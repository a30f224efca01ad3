// Safe Module (Section III-C), fault detection on open-loop streams: clean 120 Hz setpoint and
// mocap streams never trip it, each fault kind is caught within 100 ms with the right reason,
// bad setpoints never reach the attitude side (caught in the same update()), and without any
// setpoint it takes over exactly at the end of the start-up grace period.
#include <gtest/gtest.h>

#include <algorithm>
#include <cstdint>
#include <cstdio>
#include <limits>
#include <random>
#include <vector>

#include "core/mocap_test_support.hpp"
#include "core/safe_module_test_support.hpp"
#include "swarm_teleop/core/position_control.hpp"
#include "swarm_teleop/core/safe_module.hpp"

using namespace swarm_teleop::core;
using swarm_teleop::core::testing::kMocapDt_s;
using swarm_teleop::core::testing::kMocapNoise_m;
using swarm_teleop::core::testing::kSafeUpdateDt_s;
using swarm_teleop::core::testing::outputWithinLimits;

namespace {

constexpr double kSpPeriod = 1.0 / 120.0;  // position node rate (setpoint_nominal_rate_hz)

enum class Fault {
  kNone,
  kStale,
  kNaN,
  kOutOfRange,
  kRateLow,
  kJitter,
  kMocapFrozen,
  kMocapStale,
  kImuStale
};
const char* faultName(Fault f) {
  switch (f) {
    case Fault::kNone: return "none";
    case Fault::kStale: return "stale setpoints (position node killed)";
    case Fault::kNaN: return "NaN setpoint";
    case Fault::kOutOfRange: return "out-of-range tilt/thrust";
    case Fault::kRateLow: return "low rate (60 Hz)";
    case Fault::kJitter: return "jitter (bursts of 4-5)";
    case Fault::kMocapFrozen: return "frozen mocap";
    case Fault::kMocapStale: return "mocap stale";
    case Fault::kImuStale: return "IMU heartbeat stale";
  }
  return "?";
}
SafeReason expectedReason(Fault f) {
  switch (f) {
    case Fault::kStale: return SafeReason::kSetpointStale;
    case Fault::kNaN: return SafeReason::kSetpointNonFinite;
    case Fault::kOutOfRange: return SafeReason::kSetpointOutOfRange;
    case Fault::kRateLow: return SafeReason::kSetpointRateLow;
    case Fault::kJitter: return SafeReason::kSetpointJitter;
    case Fault::kMocapFrozen: return SafeReason::kMocapFrozen;
    case Fault::kMocapStale: return SafeReason::kMocapStale;
    case Fault::kImuStale: return SafeReason::kImuStale;
    default: return SafeReason::kNone;
  }
}

struct SpEvent {
  double t;
  AttitudeSetpoint sp;
  bool bad;
};
struct MocapEvent {
  double t;
  UavState s;
};

// Open-loop streams: setpoints at 120 Hz (arrival jitter +-2 ms), mocap at 120 Hz (+-1 ms,
// random-walk position with kMocapNoise_m = 0.5 mm noise), IMU heartbeat with every update. The
// fault starts at t_fault (applied to the events nominally due at or after it).
struct Streams {
  std::vector<SpEvent> sp;
  std::vector<MocapEvent> mocap;
  double imu_stop_s = 1e9;
  double t_bad_s = -1.0;  // reception time of the bad setpoint (NaN / out-of-range faults)

  Streams(std::mt19937_64& rng, double duration_s, Fault fault, double t_fault, double t_off) {
    std::uniform_real_distribution<double> jit(-0.002, 0.002), mjit(-0.001, 0.001),
        u(-1.0, 1.0), u01(0.0, 1.0);
    std::normal_distribution<double> n(0.0, 1.0);
    const double mg = QuadrotorParams{}.hoverThrust_N();
    const int burst = (u01(rng) < 0.5) ? 4 : 5;
    long k_fault = -1;
    for (long k = 0;; ++k) {
      const double nominal = t_off + k * kSpPeriod;
      if (nominal > duration_s) break;
      SpEvent e{nominal + jit(rng), AttitudeSetpoint{}, false};
      e.sp.thrust_N = mg + 0.8 * u(rng);
      e.sp.roll_rad = 0.15 * u(rng);
      e.sp.pitch_rad = 0.15 * u(rng);
      e.sp.yaw_rad = 0.3 * u(rng);
      const bool after = nominal >= t_fault;
      if (after && k_fault < 0) k_fault = k;
      if (after) {
        const long j = k - k_fault;
        if (fault == Fault::kStale) break;
        if (fault == Fault::kRateLow && j % 2 == 0) continue;  // first one after t_fault dropped
        if (fault == Fault::kNaN && j == 0) {
          const double nan = std::numeric_limits<double>::quiet_NaN();
          const int which = static_cast<int>(u01(rng) * 4.0);
          if (which == 0) e.sp.thrust_N = nan;
          if (which == 1) e.sp.roll_rad = nan;
          if (which == 2) e.sp.pitch_rad = std::numeric_limits<double>::infinity();
          if (which == 3) e.sp.yaw_rad = nan;
          e.bad = true;
          t_bad_s = e.t;
        }
        if (fault == Fault::kOutOfRange && j == 0) {
          const int which = static_cast<int>(u01(rng) * 4.0);
          if (which == 0) e.sp.roll_rad = 0.55 + 0.3 * u01(rng);     // tilt > 0.5 rad
          if (which == 1) e.sp.pitch_rad = -0.55 - 0.3 * u01(rng);
          if (which == 2) e.sp.thrust_N = 36.5 + 10.0 * u01(rng);    // > max_thrust_N
          if (which == 3) e.sp.thrust_N = 0.9 * u01(rng) - 0.5;      // < min_thrust_N
          e.bad = true;
          t_bad_s = e.t;
        }
        if (fault == Fault::kJitter) {
          // Starved position thread: setpoints delivered in bursts at the end of each group.
          const long group_end = k_fault + (j / burst) * burst + burst - 1;
          e.t = t_off + group_end * kSpPeriod + 1e-5 * static_cast<double>(j % burst);
        }
      }
      sp.push_back(e);
    }
    Vec3 p(0.0, 0.0, -1.5);
    UavState frozen;
    bool have_frozen = false;
    for (long k = 0;; ++k) {
      const double nominal = t_off + 0.0007 + k * kMocapDt_s;
      if (nominal > duration_s) break;
      p += 0.002 * Vec3(n(rng), n(rng), n(rng));
      UavState s;
      s.pos_ned_m = p + kMocapNoise_m * Vec3(n(rng), n(rng), n(rng));
      s.vel_ned_mps = 0.05 * Vec3(n(rng), n(rng), n(rng));
      s.roll_rad = 0.02 * n(rng);
      s.pitch_rad = 0.02 * n(rng);
      s.yaw_rad = 0.1 * n(rng);
      if (nominal >= t_fault) {
        if (fault == Fault::kMocapStale) break;
        if (fault == Fault::kMocapFrozen) {
          if (!have_frozen) {
            frozen = mocap.empty() ? s : mocap.back().s;
            have_frozen = true;
          }
          s = frozen;
        }
      }
      mocap.push_back(MocapEvent{nominal + mjit(rng), s});
    }
    if (fault == Fault::kImuStale) imu_stop_s = t_fault;
  }
};

struct RunResult {
  bool took_over = false;
  bool early = false;  // took over before the fault
  double t_takeover = 0.0;
  SafeReason reason = SafeReason::kNone;
  double latency_exposed = 0.0;
  bool bad_passed = false;       // a bad setpoint reached the output
  bool same_update = true;       // bad setpoint: takeover in the first update after it
  bool output_ok = true;         // always finite and inside the limits
  double max_p99 = -1.0;
  int min_rate_count = 1 << 30;
  double max_sp_age = 0.0;
  bool passthrough_exact = true;
};

RunResult runOpenLoop(const SafeModuleParams& prm, const Streams& st, double duration_s,
                      double t_fault, double t_off) {
  SafeModule sm(prm);
  RunResult r;
  std::size_t i_sp = 0, i_m = 0;
  AttitudeSetpoint last_good;
  bool have_good = false, bad_seen = false, bad_checked = false;
  double t_last_sp = 0.0;
  for (long k = 0;; ++k) {
    const double t = t_off + k * kSafeUpdateDt_s;
    if (t > duration_s) break;
    while (i_sp < st.sp.size() && st.sp[i_sp].t <= t) {
      sm.observeSetpoint(st.sp[i_sp].t, st.sp[i_sp].sp);
      if (st.sp[i_sp].bad) {
        bad_seen = true;
      } else {
        last_good = st.sp[i_sp].sp;
        have_good = true;
        t_last_sp = st.sp[i_sp].t;
      }
      ++i_sp;
    }
    while (i_m < st.mocap.size() && st.mocap[i_m].t <= t) {
      sm.observeMocap(st.mocap[i_m].t, st.mocap[i_m].s);
      ++i_m;
    }
    if (t < st.imu_stop_s) sm.observeImuHeartbeat(t - 0.0003);
    const SafeOutput o = sm.update(t);
    r.output_ok &= outputWithinLimits(o.setpoint, prm);
    if (bad_seen && !bad_checked) {
      bad_checked = true;
      r.same_update = (o.mode != SafeMode::kPassThrough);
    }
    if (o.mode == SafeMode::kPassThrough) {
      if (bad_seen) r.bad_passed = true;
      if (have_good) {
        r.passthrough_exact &= o.setpoint.thrust_N == last_good.thrust_N &&
                               o.setpoint.roll_rad == last_good.roll_rad &&
                               o.setpoint.pitch_rad == last_good.pitch_rad &&
                               o.setpoint.yaw_rad == last_good.yaw_rad;
      }
      if (t > t_off + prm.startup_grace_s + 0.1) {
        r.max_p99 = std::max(r.max_p99, sm.jitterP99_s());
        r.min_rate_count = std::min(r.min_rate_count, sm.setpointsInRateWindow());
        r.max_sp_age = std::max(r.max_sp_age, t - t_last_sp);
      }
    }
    if (!r.took_over && sm.status().taken_over) {
      r.took_over = true;
      r.t_takeover = t;
      r.reason = sm.status().takeover_reason;
      r.latency_exposed = sm.status().detection_latency_s;
      r.early = t < t_fault;
      if (t_fault < 1e8) break;
    }
  }
  return r;
}

}  // namespace

TEST(SafeModule, CleanStreamsNeverTakeOver) {
  const SafeModuleParams prm;
  double max_p99 = -1.0, max_age = 0.0;
  int min_count = 1 << 30;
  int runs = 0;
  for (std::uint64_t seed = 1; seed <= 4; ++seed) {
    std::mt19937_64 rng(seed);
    const double t_off = 100.0 + 0.37 * static_cast<double>(seed);  // clock need not start at 0
    const Streams st(rng, t_off + 60.0, Fault::kNone, 1e9, t_off);
    const RunResult r = runOpenLoop(prm, st, t_off + 60.0, 1e9, t_off);
    EXPECT_FALSE(r.took_over) << "seed " << seed << " reason " << toString(r.reason);
    EXPECT_TRUE(r.passthrough_exact);
    EXPECT_TRUE(r.output_ok);
    max_p99 = std::max(max_p99, r.max_p99);
    max_age = std::max(max_age, r.max_sp_age);
    min_count = std::min(min_count, r.min_rate_count);
    ++runs;
  }
  std::printf("[clean 120 Hz +-2 ms, %d x 60 s] takeovers 0; max jitter p99 %.2f ms "
              "(limit %.0f ms); min setpoints in %.2f s window %d (threshold %.1f); max setpoint "
              "age %.2f ms (timeout %.0f ms)\n",
              runs, 1e3 * max_p99, 1e3 * prm.max_jitter_s, prm.rate_window_s, min_count,
              prm.min_rate_fraction * prm.rate_window_s * prm.setpoint_nominal_rate_hz,
              1e3 * max_age, 1e3 * prm.setpoint_timeout_s);
  EXPECT_LT(max_p99, prm.max_jitter_s);
}

TEST(SafeModule, EachFaultDetectedWithin100ms) {
  const SafeModuleParams prm;
  const Fault kinds[] = {Fault::kStale,   Fault::kNaN,         Fault::kOutOfRange,
                         Fault::kRateLow, Fault::kJitter,      Fault::kMocapFrozen,
                         Fault::kMocapStale, Fault::kImuStale};
  constexpr int kSeeds = 60;
  for (Fault f : kinds) {
    double max_react = 0.0, sum_react = 0.0, min_react = 1e9, max_lat = 0.0;
    int ok_reason = 0, in_time = 0;
    for (int s = 0; s < kSeeds; ++s) {
      std::mt19937_64 rng(1000 * static_cast<std::uint64_t>(f) + static_cast<std::uint64_t>(s));
      std::uniform_real_distribution<double> u(2.0, 5.0), off(0.0, 0.01);
      const double t_off = off(rng);
      const double t_fault = t_off + u(rng);
      const Streams st(rng, t_fault + 1.0, f, t_fault, t_off);
      const RunResult r =
          runOpenLoop(prm, st, t_fault + 1.0, st.t_bad_s >= 0.0 ? st.t_bad_s : t_fault, t_off);
      ASSERT_TRUE(r.took_over) << faultName(f) << " seed " << s;
      EXPECT_FALSE(r.early) << faultName(f) << " seed " << s;
      EXPECT_EQ(r.reason, expectedReason(f)) << faultName(f) << " got " << toString(r.reason);
      EXPECT_TRUE(r.output_ok);
      // Bad values: the fault exists from the moment the bad setpoint is received (with +-2 ms
      // arrival jitter that can be just before t_fault).
      const double t_ref = st.t_bad_s >= 0.0 ? st.t_bad_s : t_fault;
      const double react = r.t_takeover - t_ref;
      if (r.reason == expectedReason(f)) ++ok_reason;
      if (react >= 0.0 && react <= 0.1) ++in_time;
      EXPECT_LE(react, 0.1) << faultName(f) << " seed " << s;
      max_react = std::max(max_react, react);
      min_react = std::min(min_react, react);
      sum_react += react;
      max_lat = std::max(max_lat, r.latency_exposed);
      if (f == Fault::kNaN || f == Fault::kOutOfRange) {
        EXPECT_FALSE(r.bad_passed);
        EXPECT_TRUE(r.same_update) << "bad setpoint not caught in the same update()";
      }
    }
    std::printf("[fault %-38s] %d/%d reason ok, %d/%d within 100 ms; reaction min %.1f mean %.1f "
                "max %.1f ms; exposed latency max %.1f ms\n",
                faultName(f), ok_reason, kSeeds, in_time, kSeeds, 1e3 * min_react,
                1e3 * sum_react / kSeeds, 1e3 * max_react, 1e3 * max_lat);
  }
}

TEST(SafeModule, NoSetpointEverTakesOverAfterGrace) {
  SafeModuleParams prm;
  SafeModule sm(prm);
  UavState s;
  s.pos_ned_m = Vec3(0.0, 0.0, -1.5);
  double t_take = -1.0;
  for (int k = 0; k < 1000; ++k) {
    const double t = k * kSafeUpdateDt_s;
    s.pos_ned_m.y() = 1e-5 * k;
    sm.observeMocap(t, s);
    sm.observeImuHeartbeat(t);
    const SafeOutput o = sm.update(t);
    if (o.mode != SafeMode::kWaitingForSetpoints && t_take < 0) {
      t_take = t;
      EXPECT_EQ(o.reason, SafeReason::kSetpointStale);
      EXPECT_EQ(o.mode, SafeMode::kHover);
    }
  }
  std::printf("[no setpoints] takeover at %.3f s (grace %.1f s)\n", t_take, prm.startup_grace_s);
  EXPECT_NEAR(t_take, prm.startup_grace_s, 2.5 * kSafeUpdateDt_s);
}
