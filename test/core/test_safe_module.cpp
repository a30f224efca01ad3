// Safe Module (Section III-C): clean streams never trip it, each fault kind is caught within
// 100 ms with the right reason, bad setpoints never reach the attitude side, and in closed loop
// (rigid body (1)-(2) + attitude control (9) + mixer + rotor lag) it hovers and lands the vehicle
// after the position node dies, or descends blind and cuts the motors after the mocap dies.
#include <gtest/gtest.h>

#include <algorithm>
#include <cstdio>
#include <random>
#include <vector>

#include "core/test_support.hpp"
#include "swarm_teleop/core/attitude_control.hpp"
#include "swarm_teleop/core/mixer.hpp"
#include "swarm_teleop/core/position_control.hpp"
#include "swarm_teleop/core/rigid_body_model.hpp"
#include "swarm_teleop/core/rotation.hpp"
#include "swarm_teleop/core/safe_module.hpp"

using namespace swarm_teleop::core;
using swarm_teleop::core::testing::expectParamError;

namespace {

constexpr double kUpdateDt = 1.0 / 500.0;
constexpr double kSpPeriod = 1.0 / 120.0;
constexpr double kMocapPeriod = 1.0 / 120.0;

double tiltOf(const AttitudeSetpoint& s) {
  return std::acos(std::clamp(std::cos(s.roll_rad) * std::cos(s.pitch_rad), -1.0, 1.0));
}
bool finiteSp(const AttitudeSetpoint& s) {
  return std::isfinite(s.thrust_N) && std::isfinite(s.roll_rad) && std::isfinite(s.pitch_rad) &&
         std::isfinite(s.yaw_rad);
}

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
// random-walk position with 0.5 mm noise), IMU heartbeat with every update. The fault starts at
// t_fault (applied to the events nominally due at or after it).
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
      const double nominal = t_off + 0.0007 + k * kMocapPeriod;
      if (nominal > duration_s) break;
      p += 0.002 * Vec3(n(rng), n(rng), n(rng));
      UavState s;
      s.pos_ned_m = p + 0.0005 * Vec3(n(rng), n(rng), n(rng));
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
  const double max_thrust = prm.hover_controller.max_thrust_N;
  for (long k = 0;; ++k) {
    const double t = t_off + k * kUpdateDt;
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
    r.output_ok &= finiteSp(o.setpoint) && o.setpoint.thrust_N >= 0.0 &&
                   o.setpoint.thrust_N <= max_thrust + 1e-9 &&
                   tiltOf(o.setpoint) <= prm.hover_controller.max_tilt_rad + 1e-9;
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
  std::printf("[clean 120 Hz +-2 ms, %d x 60 s] takeovers 0; max jitter p99 %.2f ms (limit %.0f ms); "
              "min setpoints in %.2f s window %d (threshold %.1f); max setpoint age %.2f ms "
              "(timeout %.0f ms)\n",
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

TEST(SafeModule, CountersEdgesAndGarbageInputsStayFinite) {
  SafeModuleParams prm;
  SafeModule sm(prm);
  std::mt19937_64 rng(77);
  std::uniform_real_distribution<double> u(-1.0, 1.0), u01(0.0, 1.0);
  const double nan = std::numeric_limits<double>::quiet_NaN();
  bool all_ok = true;
  int sent_sp = 0;
  for (int k = 0; k < 20000; ++k) {
    const double t = k * kUpdateDt;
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
    all_ok &= finiteSp(o.setpoint) && o.setpoint.thrust_N >= 0.0 &&
              o.setpoint.thrust_N <= prm.hover_controller.max_thrust_N + 1e-9 &&
              tiltOf(o.setpoint) <= prm.hover_controller.max_tilt_rad + 1e-9;
  }
  EXPECT_TRUE(all_ok);
  EXPECT_TRUE(sm.status().taken_over);
  std::uint64_t total = 0;
  for (std::size_t i = 1; i < kNumSafeReasons; ++i) total += sm.verdictCount(static_cast<SafeReason>(i));
  std::printf("[garbage 20000 updates, %d setpoints] reason %s, mode %s, verdicts total %llu (non-finite %llu, "
              "out-of-range %llu, mocap stale %llu); rejected setpoint %llu, mocap %llu, "
              "times %llu\n",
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

TEST(SafeModule, ResetSemanticsAndManualTrigger) {
  SafeModuleParams prm;
  prm.hover_s = 0.5;
  SafeModule sm(prm);
  UavState s;
  s.pos_ned_m = Vec3(1.0, 2.0, -1.5);
  const double mg = prm.hover_controller.quad.hoverThrust_N();
  AttitudeSetpoint sp;
  sp.thrust_N = mg;
  sp.yaw_rad = 0.4;
  double t = 10.0;
  auto tick = [&](bool send_sp, double z) {
    s.pos_ned_m.z() = z;
    s.pos_ned_m.x() += 1e-6;  // live tracker
    sm.observeMocap(t, s);
    sm.observeImuHeartbeat(t);
    if (send_sp) sm.observeSetpoint(t, sp);
    const SafeOutput o = sm.update(t);
    t += 0.004;
    return o;
  };
  // Waiting: flies the first mocap position at hover-ish thrust, motors on.
  SafeOutput o = tick(false, -1.5);
  EXPECT_EQ(o.mode, SafeMode::kWaitingForSetpoints);
  EXPECT_TRUE(o.motors_enabled);
  EXPECT_NEAR(o.setpoint.thrust_N, mg, 0.5);
  o = tick(true, -1.5);
  EXPECT_EQ(o.mode, SafeMode::kPassThrough);
  EXPECT_EQ(o.setpoint.yaw_rad, 0.4);
  // reset() from pass-through is accepted.
  EXPECT_TRUE(sm.reset());
  o = tick(false, -1.5);
  EXPECT_EQ(o.mode, SafeMode::kWaitingForSetpoints);
  o = tick(true, -1.5);
  EXPECT_EQ(o.mode, SafeMode::kPassThrough);
  EXPECT_FALSE(sm.trigger(t, SafeReason::kNone));
  EXPECT_FALSE(sm.trigger(std::nan(""), SafeReason::kManual));
  EXPECT_TRUE(sm.trigger(t, SafeReason::kManual));
  o = tick(true, -1.5);
  EXPECT_EQ(o.mode, SafeMode::kHover);
  EXPECT_EQ(o.reason, SafeReason::kManual);
  EXPECT_EQ(o.setpoint.yaw_rad, 0.4);  // keeps the last commanded heading
  // Latched: setpoints keep coming, it does not go back; reset refused mid-emergency.
  for (int i = 0; i < 50; ++i) o = tick(true, -1.5);
  EXPECT_EQ(o.mode, SafeMode::kHover);
  EXPECT_FALSE(sm.reset());
  int guard = 0;
  while (o.mode == SafeMode::kHover && guard++ < 1000) o = tick(true, -1.5);
  EXPECT_EQ(o.mode, SafeMode::kLanding);
  EXPECT_FALSE(sm.reset());
  o = tick(true, -0.05);  // touched down
  EXPECT_EQ(o.mode, SafeMode::kLanded);
  EXPECT_FALSE(o.motors_enabled);
  EXPECT_EQ(o.setpoint.thrust_N, 0.0);
  const std::uint64_t manual = sm.verdictCount(SafeReason::kManual);
  EXPECT_EQ(manual, 1u);
  EXPECT_TRUE(sm.reset());
  EXPECT_FALSE(sm.status().taken_over);
  EXPECT_EQ(sm.verdictCount(SafeReason::kManual), manual);  // cumulative
  o = tick(true, -1.5);
  EXPECT_EQ(o.mode, SafeMode::kPassThrough);
  EXPECT_TRUE(o.motors_enabled);
  // Landing timeout: stuck above the landing altitude -> motors off after the deadline.
  EXPECT_TRUE(sm.trigger(t));
  guard = 0;
  while (o.mode != SafeMode::kLanded && guard++ < 10000) o = tick(false, -0.5);
  const double t_landing_total = sm.status().t_mode_entered_s - sm.status().t_takeover_s;
  std::printf("[reset] stuck at z=-0.5: motors off %.2f s after takeover (hover %.1f + descent "
              "%.2f + extra %.1f)\n",
              t_landing_total, prm.hover_s, (0.5 - prm.land_altitude_m) / prm.landing_speed_mps,
              prm.landing_extra_s);
  EXPECT_EQ(o.mode, SafeMode::kLanded);
  // Hover point z = -0.5 (captured at takeover): nominal descent (0.5 - 0.1) / 0.3 s.
  EXPECT_NEAR(t_landing_total,
              prm.hover_s + (0.5 - prm.land_altitude_m) / prm.landing_speed_mps +
                  prm.landing_extra_s,
              0.02);
}

TEST(SafeModule, NoSetpointEverTakesOverAfterGrace) {
  SafeModuleParams prm;
  SafeModule sm(prm);
  UavState s;
  s.pos_ned_m = Vec3(0.0, 0.0, -1.5);
  double t_take = -1.0;
  for (int k = 0; k < 1000; ++k) {
    const double t = k * kUpdateDt;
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
  EXPECT_NEAR(t_take, prm.startup_grace_s, 2.5 * kUpdateDt);
}

namespace {
// Closed loop: rigid body at 3 kHz, SafeModule + attitude controller at 500 Hz (every 6 steps),
// "position node" (PositionController on mocap) and mocap at 120 Hz (every 25 steps).
struct ClosedLoop {
  static constexpr double kDt = 1.0 / 3000.0;
  QuadrotorParams quad;
  SafeModuleParams prm;
  SafeModule safe{prm};
  PositionController pos{PositionControlParams{}};
  AttitudeController att{AttitudeControlParams{}};
  Mixer mixer{quad};
  RotorModel rotors{quad, Vec4::Constant(quad.hoverThrust_N() / 4.0)};
  RigidBodyModel model;
  std::mt19937_64 rng;
  std::normal_distribution<double> n{0.0, 1.0};
  Vec4 rotor_cmd = Vec4::Constant(quad.hoverThrust_N() / 4.0);
  SafeOutput out;
  long k = 0;
  bool any_nan = false;

  ClosedLoop(const RigidBodyState& s0, std::uint64_t seed) : model(quad, s0), rng(seed) {}
  double t() const { return k * kDt; }
  UavState measured() {
    const RigidBodyState& s = model.state();
    const Vec3 eta = model.euler();
    return UavState{s.pos_ned_m + 0.0005 * Vec3(n(rng), n(rng), n(rng)), s.vel_ned_mps, eta(0),
                    eta(1), eta(2)};
  }
  void step(const PositionReference& ref, bool setpoints_alive, bool mocap_alive) {
    const double t_now = t();
    if (k % 25 == 0) {
      const UavState m = measured();
      if (mocap_alive) safe.observeMocap(t_now, m);
      if (setpoints_alive) safe.observeSetpoint(t_now, pos.update(ref, m, 0.0));
    }
    if (k % 6 == 0) {
      const RigidBodyState& s = model.state();
      const Vec3 eta = model.euler();
      safe.observeImuHeartbeat(t_now);
      out = safe.update(t_now);
      any_nan |= !finiteSp(out.setpoint);
      if (out.motors_enabled) {
        const AttitudeCommand cmd =
            att.update(out.setpoint, AttitudeEstimate{eta(0), eta(1), eta(2), s.rate_body_rps});
        rotor_cmd = mixer.mix(cmd.thrust_N, cmd.torque_body_Nm).rotor_force_N;
      } else {
        rotor_cmd = Vec4::Zero();
      }
      any_nan |= !rotor_cmd.allFinite();
    }
    const Vec4& f = rotors.step(kDt, rotor_cmd);
    const Wrench w = mixer.wrenchFromRotorForces(f);
    model.step(kDt, w.thrust_N, w.torque_body_Nm);
    any_nan |= !model.state().pos_ned_m.allFinite() || !model.state().vel_ned_mps.allFinite();
    ++k;
  }
};

// Circle of radius 0.5 m at 0.5 rad/s (0.25 m/s) at 1.5 m altitude.
PositionReference circleRef(double t, double phase) {
  const double w = 0.5, r = 0.5, a = w * t + phase;
  PositionReference ref;
  ref.p_ned_m = Vec3(r * std::cos(a), r * std::sin(a), -1.5);
  ref.dp_ned_mps = Vec3(-r * w * std::sin(a), r * w * std::cos(a), 0.0);
  ref.ddp_ned_mps2 = Vec3(-r * w * w * std::cos(a), -r * w * w * std::sin(a), 0.0);
  return ref;
}
RigidBodyState startOn(const PositionReference& ref) {
  RigidBodyState s0;
  s0.pos_ned_m = ref.p_ned_m;
  s0.vel_ned_mps = ref.dp_ned_mps;
  return s0;
}
}  // namespace

TEST(SafeModule, ClosedLoopHoverThenLandAfterPositionNodeDies) {
  double worst_drift_hover = 0.0, worst_drift_kill = 0.0, worst_td = 0.0, worst_lat = 0.0,
         worst_land_xy = 0.0, max_time = 0.0;
  for (std::uint64_t seed = 1; seed <= 5; ++seed) {
    std::mt19937_64 g(seed);
    std::uniform_real_distribution<double> u(0.0, 1.0);
    const double phase = 2.0 * kPi * u(g), t_kill = 2.5 + 1.5 * u(g);
    ClosedLoop cl(startOn(circleRef(0.0, phase)), seed);
    Vec3 p_kill = Vec3::Zero();
    double drift_hover = 0.0, drift_kill = 0.0, land_xy = 0.0, td_speed = -1.0, td_z = -9.0;
    bool took = false, captured = false;
    while (cl.t() < 25.0) {
      const bool alive = cl.t() < t_kill;
      if (!alive && !captured) {
        captured = true;
        p_kill = cl.model.state().pos_ned_m;
      }
      cl.step(circleRef(cl.t(), phase), alive, true);
      if (alive) {
        ASSERT_EQ(cl.out.mode, SafeMode::kPassThrough);
      }
      const Vec3 x = cl.model.state().pos_ned_m;
      if (cl.out.mode == SafeMode::kHover) {
        took = true;
        drift_hover = std::max(drift_hover, (x - cl.safe.status().hover_point_ned_m).norm());
        drift_kill = std::max(drift_kill, (x - p_kill).norm());
      }
      if (cl.out.mode == SafeMode::kLanding) {
        land_xy = std::max(land_xy,
                           (x - cl.safe.status().hover_point_ned_m).head<2>().norm());
      }
      if (cl.out.mode == SafeMode::kLanded) {
        td_speed = cl.model.state().vel_ned_mps.z();
        td_z = x.z();
        break;
      }
    }
    ASSERT_TRUE(took);
    EXPECT_EQ(cl.safe.status().takeover_reason, SafeReason::kSetpointStale);
    EXPECT_EQ(cl.out.mode, SafeMode::kLanded);
    EXPECT_FALSE(cl.out.motors_enabled);
    EXPECT_FALSE(cl.any_nan);
    EXPECT_LT(drift_hover, 0.3);
    EXPECT_LT(drift_kill, 0.3);
    EXPECT_LT(land_xy, 0.3);
    EXPECT_GE(td_z, -cl.prm.land_altitude_m - 0.002);  // decided on mocap (0.5 mm noise)
    EXPECT_GT(td_speed, 0.0);
    EXPECT_LT(td_speed, 0.5);
    const double react = cl.safe.status().t_takeover_s - t_kill;
    EXPECT_LE(react, 0.1);
    worst_drift_hover = std::max(worst_drift_hover, drift_hover);
    worst_drift_kill = std::max(worst_drift_kill, drift_kill);
    worst_land_xy = std::max(worst_land_xy, land_xy);
    worst_td = std::max(worst_td, td_speed);
    worst_lat = std::max(worst_lat, react);
    max_time = std::max(max_time, cl.t() - t_kill);
    std::printf("[closed loop seed %llu] kill %.2f s, takeover +%.1f ms (exposed %.1f ms), drift "
                "from hover point %.3f m / from kill point %.3f m, landing xy %.3f m, touchdown "
                "vz %.3f m/s at z %.3f m, landed %.2f s after kill\n",
                static_cast<unsigned long long>(seed), t_kill, 1e3 * react,
                1e3 * cl.safe.status().detection_latency_s, drift_hover, drift_kill, land_xy,
                td_speed, td_z, cl.t() - t_kill);
  }
  std::printf("[closed loop worst] reaction %.1f ms, drift %.3f / %.3f m, landing xy %.3f m, "
              "touchdown %.3f m/s, kill-to-landed %.2f s\n",
              1e3 * worst_lat, worst_drift_hover, worst_drift_kill, worst_land_xy, worst_td,
              max_time);
}

TEST(SafeModule, ClosedLoopBlindDescentWhenMocapDies) {
  for (std::uint64_t seed = 1; seed <= 3; ++seed) {
    std::mt19937_64 g(seed + 50);
    std::uniform_real_distribution<double> u(0.0, 1.0);
    const double phase = 2.0 * kPi * u(g), t_kill = 2.5 + 1.5 * u(g);
    ClosedLoop cl(startOn(circleRef(0.0, phase)), seed);
    double max_vz = 0.0, max_tilt = 0.0, t_blind = -1.0, t_off = -1.0, vz0 = 0.0;
    while (cl.t() < t_kill + 6.0) {
      cl.step(circleRef(cl.t(), phase), true, cl.t() < t_kill);
      const RigidBodyState& s = cl.model.state();
      if (cl.out.mode == SafeMode::kBlindDescent) {
        if (t_blind < 0) {
          t_blind = cl.t();
          vz0 = std::abs(s.vel_ned_mps.z());
        }
        max_vz = std::max(max_vz, std::abs(s.vel_ned_mps.z()));
        max_tilt = std::max(max_tilt, std::acos(std::clamp(s.R_body_to_ned(2, 2), -1.0, 1.0)));
      }
      if (cl.out.mode == SafeMode::kLanded && t_off < 0) t_off = cl.t();
    }
    const SafeModuleParams& p = cl.prm;
    const double bound =
        vz0 + (1.0 - p.blind_descent_thrust_fraction) * kGravity_mps2 * p.blind_descent_max_s;
    std::printf("[blind descent seed %llu] mocap lost %.2f s, blind from +%.1f ms, max |vz| %.2f "
                "m/s (bound %.2f), max tilt %.3f rad, motors off %.3f s after blind start\n",
                static_cast<unsigned long long>(seed), t_kill, 1e3 * (t_blind - t_kill), max_vz,
                bound, max_tilt, t_off - t_blind);
    EXPECT_EQ(cl.safe.status().takeover_reason, SafeReason::kMocapStale);
    EXPECT_LE(t_blind - t_kill, 0.1);
    EXPECT_LE(max_vz, bound * 1.05 + 0.05);
    EXPECT_LT(max_tilt, 0.1);
    EXPECT_NEAR(t_off - t_blind, p.blind_descent_max_s, 0.005);
    EXPECT_FALSE(cl.out.motors_enabled);
    EXPECT_FALSE(cl.any_nan);
  }
}
