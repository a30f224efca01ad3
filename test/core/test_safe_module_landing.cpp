// Safe Module (Section III-C), the emergency sequence: mode transitions, reset() and trigger()
// semantics and the landing timeout; and in closed loop (rigid body (1)-(2) + attitude control
// (9) + mixer + rotor lag) it hovers and lands the vehicle after the position node dies, or
// descends blind and cuts the motors after the mocap dies.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <random>

#include "core/mocap_test_support.hpp"
#include "core/safe_module_test_support.hpp"
#include "swarm_teleop/core/attitude_control.hpp"
#include "swarm_teleop/core/mixer.hpp"
#include "swarm_teleop/core/position_control.hpp"
#include "swarm_teleop/core/rigid_body_model.hpp"
#include "swarm_teleop/core/rotation.hpp"
#include "swarm_teleop/core/safe_module.hpp"

using namespace swarm_teleop::core;
using swarm_teleop::core::testing::finiteSp;
using swarm_teleop::core::testing::kMocapNoise_m;

TEST(SafeModule, ResetSemanticsAndManualTrigger) {
  SafeModuleParams prm;
  prm.hover_s = 0.5;
  prm.mocap_max_jump_m = 10.0;  // this test moves the mocap by metres in one sample (touch-down)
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
    return UavState{s.pos_ned_m + kMocapNoise_m * Vec3(n(rng), n(rng), n(rng)), s.vel_ned_mps,
                    eta(0), eta(1), eta(2)};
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
