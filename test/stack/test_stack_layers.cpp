// The per-UAV stack's layers (include/swarm_teleop/stack), each threshold from both sides:
// the position layer's VP hold, the Safe Module layer's IMU rule on the heartbeat's sample age
// and its output policy, the attitude layer's IMU and setpoint fallbacks, the VP layer's
// withheld y_i and its control set. Plain structs, no ROS.
#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <vector>

#include "swarm_teleop/stack/attitude_layer.hpp"
#include "swarm_teleop/stack/position_layer.hpp"
#include "swarm_teleop/stack/safe_layer.hpp"
#include "swarm_teleop/stack/uav_stack.hpp"
#include "swarm_teleop/stack/vp_layer.hpp"

namespace st = swarm_teleop;
using st::core::Vec3;

namespace {

constexpr double kEps = 1e-6;
const Vec3 kStart(0.0, 0.0, -1.5);

/// A position layer with two poses at the start (the tracker is valid) and a VP reference
/// moving North at 1 m/s received at t = 0.1 s.
st::stack::PositionLayer movingReference(double vp_timeout_s) {
  st::stack::PositionLayerParams p;
  p.vp_timeout_s = vp_timeout_s;
  st::stack::PositionLayer layer(p, kStart);
  layer.observeMocap(0.0, kStart, Vec3::Zero());
  layer.observeMocap(1.0 / 120.0, kStart, Vec3::Zero());
  layer.observeReference(0.1, st::core::PositionReference{kStart, Vec3(1.0, 0.0, 0.0), Vec3::Zero()});
  return layer;
}

st::stack::SafeLayerParams safeParams() {
  st::stack::SafeLayerParams p;
  p.module.startup_grace_s = 0.5;
  return p;
}

/// Feeds a Safe Module layer a healthy UAV at its nominal rates from t0 to t1: setpoints and
/// mocap at 120 Hz, a heartbeat every 2 ms with `imu_age(t)`, steps at 250 Hz. Returns the time
/// of the first takeover (NaN: none).
template <typename AgeFn>
double fly(st::stack::SafeLayer* s, double t0, double t1, AgeFn imu_age) {
  const st::core::AttitudeSetpoint hover{11.8, 0.0, 0.0, 0.0};
  for (long k = std::lround(t0 * 1e4); k <= std::lround(t1 * 1e4); ++k) {  // 0.1 ms grid
    const double t = k * 1e-4;
    if (k % 83 == 0) {  // ~120 Hz; the pose moves by tracker noise (an unchanging one is a frozen tracker)
      s->observeSetpoint(t, hover);
      s->observeMocap(t, t, kStart + Vec3(1e-4 * std::sin(0.37 * k), 0.0, 0.0), Vec3::Zero());
    }
    if (k % 20 == 0) s->observeImuHeartbeat(t, imu_age(t));
    if (k % 40 == 0) {
      s->step(t);
      if (s->status().taken_over) return s->status().t_takeover_s;
    }
  }
  return std::numeric_limits<double>::quiet_NaN();
}

st::stack::AttitudeLayerParams attitudeParams() {
  st::stack::AttitudeLayerParams p;
  p.filter.dt_s = 1.0 / 500.0;
  return p;
}

}  // namespace

TEST(PositionLayer, NoSetpointBeforeTheTrackerHasTwoPoses) {
  st::stack::PositionLayer layer(st::stack::PositionLayerParams{}, kStart);
  EXPECT_FALSE(layer.step(0.0).valid);
  layer.observeMocap(0.0, kStart, Vec3::Zero());
  EXPECT_FALSE(layer.step(0.005).valid);
  layer.observeMocap(0.01, kStart, Vec3::Zero());
  EXPECT_TRUE(layer.step(0.012).valid);
  EXPECT_EQ(layer.noMocapSteps(), 2u);
  // A non-finite pose is not taken.
  EXPECT_FALSE(layer.observeMocap(0.02, Vec3(NAN, 0, 0), Vec3::Zero()));
  EXPECT_FALSE(layer.observeMocap(0.02, kStart, Vec3(0, INFINITY, 0)));
}

TEST(PositionLayer, VpHoldJustAboveTheTimeoutNotBelow) {
  for (double timeout : {0.05, 0.2, 1.0}) {
    SCOPED_TRACE(timeout);
    st::stack::PositionLayer below = movingReference(timeout);
    const auto& ob = below.step(0.1 + timeout - kEps);
    EXPECT_FALSE(ob.holding);
    EXPECT_EQ(below.vpHoldSteps(), 0u);
    st::stack::PositionLayer above = movingReference(timeout);
    const auto& oa = above.step(0.1 + timeout + kEps);
    EXPECT_TRUE(oa.holding);
    EXPECT_EQ(above.vpHoldSteps(), 1u);
    // The hold keeps the last position without its motion: the setpoints differ (the moving
    // reference asks for a forward tilt), the held one is the hover at the start.
    EXPECT_GT(std::abs(ob.setpoint.pitch_rad - oa.setpoint.pitch_rad), 1e-3);
    // A fresh reference ends the hold.
    above.observeReference(0.1 + timeout + 0.01, st::core::PositionReference{kStart, Vec3::Zero(), Vec3::Zero()});
    EXPECT_FALSE(above.step(0.1 + timeout + 0.011).holding);
  }
}

TEST(SafeLayer, ImuRuleJudgesTheSampleAgeBothSidesOfTheTimeout) {
  const double timeout = safeParams().module.imu_timeout_s;
  ASSERT_DOUBLE_EQ(timeout, 0.08);
  // The IMU goes silent at t = 3 s; the heartbeats go on, carrying the growing age.
  const double t_loss = 3.0;
  auto age = [&](double t) { return t < t_loss ? 0.0 : t - t_loss; };
  st::stack::SafeLayer s(safeParams());
  const double t_takeover = fly(&s, 0.0, 4.0, age);
  ASSERT_TRUE(std::isfinite(t_takeover));
  EXPECT_EQ(s.status().takeover_reason, st::core::SafeReason::kImuStale);
  EXPECT_GT(t_takeover - t_loss, timeout);                       // never before the threshold
  EXPECT_LE(t_takeover - t_loss, timeout + 0.004 + kEps);        // within one 250 Hz step after it
  EXPECT_NEAR(s.status().t_fault_estimate_s, t_loss, 0.0021);    // the sample's time, not the heartbeat's
  // An IMU just within the threshold all along: no takeover.
  st::stack::SafeLayer ok(safeParams());
  auto old = [&](double t) { return t < 1.0 ? 0.0 : timeout - 0.003; };
  EXPECT_TRUE(std::isnan(fly(&ok, 0.0, 4.0, old)));
  // Bad ages are not news (counted): a negative or non-finite age never refreshes the IMU.
  st::stack::SafeLayer bad(safeParams());
  auto negative = [&](double t) { return t < t_loss ? 0.0 : -1.0; };
  const double tb = fly(&bad, 0.0, 4.0, negative);
  EXPECT_EQ(bad.status().takeover_reason, st::core::SafeReason::kImuStale);
  EXPECT_LE(tb - t_loss, timeout + 0.004 + 0.002 + kEps);
  EXPECT_GT(bad.module().timeHealth().rejected(), 0u);
}

TEST(SafeLayer, PublishesEachNewSetpointInPassThroughElseEveryNthStep) {
  st::stack::SafeLayerParams p = safeParams();
  p.output_divider = 2;
  st::stack::SafeLayer s(p);
  // Waiting for setpoints: every 2nd step and the first.
  std::vector<bool> pub;
  for (int k = 0; k < 6; ++k) pub.push_back(s.step(0.004 * k).publish);
  EXPECT_EQ(pub, (std::vector<bool>{true, false, true, false, true, false}));
  // Pass-through: exactly when a setpoint came in since the last step.
  const st::core::AttitudeSetpoint hover{11.8, 0.0, 0.0, 0.0};
  double t = 0.024;
  s.observeMocap(t, t, kStart, Vec3::Zero());
  s.observeImuHeartbeat(t, 0.0);
  s.observeSetpoint(t, hover);
  const auto& first = s.step(t);
  EXPECT_EQ(first.out.mode, st::core::SafeMode::kPassThrough);
  EXPECT_TRUE(first.mode_changed);
  EXPECT_TRUE(first.publish);
  t += 0.004;
  s.observeMocap(t, t, kStart, Vec3::Zero());
  s.observeImuHeartbeat(t, 0.0);
  EXPECT_FALSE(s.step(t).publish);  // no new setpoint
  t += 0.004;
  s.observeSetpoint(t, hover);
  EXPECT_TRUE(s.step(t).publish);
}

TEST(AttitudeLayer, ImuFallbackJustAboveItsTimeoutNotBelow) {
  const st::stack::AttitudeLayerParams p = attitudeParams();
  const double timeout = p.fallback.imu_timeout_s;
  const double mg = p.control.quad.hoverThrust_N();
  const Vec3 hover_accel(0.0, 0.0, -st::core::kGravity_mps2);
  for (double age : {timeout - kEps, timeout + kEps}) {
    st::stack::AttitudeLayer layer(p);
    layer.observeSetpoint(0.0, st::core::AttitudeSetpoint{mg, 0.0, 0.0, 0.0}, true);
    const auto& o = layer.step(0.002, st::stack::ImuReading{age, Vec3::Zero(), hover_accel}, 0.0, Vec3::Zero());
    if (age < timeout) {
      EXPECT_TRUE(o.imu_fresh);
      EXPECT_EQ(o.mode, st::core::AttitudeFallbackMode::kNormal);
      EXPECT_NEAR(o.rotor_force_N.sum(), mg, 1e-6);
    } else {
      EXPECT_FALSE(o.imu_fresh);
      EXPECT_EQ(o.mode, st::core::AttitudeFallbackMode::kOpenLoop);
      for (int r = 0; r < 4; ++r) EXPECT_NEAR(o.rotor_force_N(r), p.fallback.blind.thrust_fraction * mg / 4.0, 1e-9);
    }
  }
}

TEST(AttitudeLayer, SetpointFallbackAndDisarmedStaysOff) {
  const st::stack::AttitudeLayerParams p = attitudeParams();
  const double timeout = p.fallback.setpoint_timeout_s;
  const double mg = p.control.quad.hoverThrust_N();
  const st::stack::ImuReading imu{0.0, Vec3::Zero(), Vec3(0.0, 0.0, -st::core::kGravity_mps2)};
  for (double dt : {timeout - kEps, timeout + kEps}) {
    st::stack::AttitudeLayer layer(p);
    layer.observeSetpoint(1.0, st::core::AttitudeSetpoint{mg, 0.1, 0.0, 0.0}, true);
    const auto& o = layer.step(1.0 + dt, imu, 0.0, Vec3::Zero());
    EXPECT_EQ(o.mode, dt < timeout ? st::core::AttitudeFallbackMode::kNormal : st::core::AttitudeFallbackMode::kBlindDescent);
  }
  // Disarmed by the Safe Module (landed): no IMU and no setpoint never spin the motors.
  st::stack::AttitudeLayer layer(p);
  layer.observeSetpoint(1.0, st::core::AttitudeSetpoint{0.0, 0.0, 0.0, 0.0}, false);
  for (double t = 1.0; t < 10.0; t += 0.5) {
    const auto& o = layer.step(t, st::stack::ImuReading{std::numeric_limits<double>::infinity(), Vec3::Zero(), Vec3::Zero()},
                               0.0, Vec3::Zero());
    EXPECT_EQ(o.mode, st::core::AttitudeFallbackMode::kDisarmed);
    EXPECT_EQ(o.rotor_force_N, st::core::Vec4::Zero());
  }
}

TEST(VpLayer, WithholdsYJustAboveTheVelocityTimeoutAndIgnoresQOutsideNt) {
  st::stack::VpLayerParams p;
  p.vp.dt_s = 1.0 / 150.0;
  p.teleop.filter.dt_s = 1.0 / 150.0;
  const std::vector<st::core::Obstacle> none;
  for (double dt : {p.velocity_timeout_s - kEps, p.velocity_timeout_s + kEps}) {
    st::stack::VpLayer layer(p, 0, kStart, {}, {});
    layer.observeUav(1.0, kStart, Vec3(0.5, 0.0, 0.0));
    const auto& o = layer.step(1.0 + dt, none);
    EXPECT_EQ(o.send_y, dt < p.velocity_timeout_s);
    if (o.send_y) {
      EXPECT_EQ(o.y.id.value(), 1);
      EXPECT_EQ(o.y.vel_ned_mps, Vec3(0.5, 0.0, 0.0));
    }
  }
  // Outside N_s: no y_i; outside N_t: q(k) is not taken and the VP stays put.
  st::stack::VpLayer out(p, 0, kStart, {}, {});
  out.setSets(false, false);
  out.observeUav(0.0, kStart, Vec3::Zero());
  EXPECT_FALSE(out.observeMasterCommand(0.0, Vec3(0.05, 0.0, 0.0)));
  for (int k = 0; k < 150; ++k) {
    const auto& o = out.step(k / 150.0, none);
    EXPECT_FALSE(o.send_y);
  }
  EXPECT_LT((out.vp().state().p_ned_m - kStart).norm(), 1e-9);
  // In N_t the same q(k) moves it North (eq. (14): lambda q).
  // Its UAV follows it (the position layer reports the VP's own position): the leash never acts.
  st::stack::VpLayer in(p, 0, kStart, {}, {});
  for (int k = 0; k < 150; ++k) {
    in.observeMasterCommand(k / 150.0, Vec3(0.05, 0.0, 0.0));
    in.observeUav(k / 150.0, in.vp().state().p_ned_m, Vec3::Zero());
    in.step(k / 150.0, none);
  }
  EXPECT_GT(in.vp().state().p_ned_m.x() - kStart.x(), 0.3);
  EXPECT_EQ(in.leashSteps(), 0u);
}

// The leash (core/tracking_leash.hpp) in the layer: with its UAV left behind, u^t stops moving the
// VP away once the error reaches e_1, and resumes as the UAV catches up; when the UAV's states stop,
// the VP is held within e_1 of where it was last seen; before the first, of where it starts.
TEST(VpLayer, TheLeashHoldsTheVpWithinReachOfItsUav) {
  st::stack::VpLayerParams p;
  const std::vector<st::core::Obstacle> none;
  st::stack::VpLayer layer(p, 0, kStart, {}, {});
  double max_err = 0.0;
  for (int k = 0; k < 300; ++k) {  // 2 s of 0.06 m of q (1.2 m/s North), the UAV left at the start
    const double t = k / 150.0;
    layer.observeMasterCommand(t, Vec3(0.06, 0.0, 0.0));
    layer.observeUav(t, kStart, Vec3::Zero());
    layer.step(t, none);
    max_err = std::max(max_err, (layer.vp().state().p_ned_m - kStart).norm());
  }
  EXPECT_LE(max_err, p.leash.stop_m + 1e-9);
  EXPECT_GT(max_err, p.leash.free_m);
  EXPECT_GT(layer.leashSteps(), 200u);
  // The UAV catches up: the command moves the VP again.
  const double before = layer.vp().state().p_ned_m.x();
  for (int k = 300; k < 330; ++k) {
    const double t = k / 150.0;
    layer.observeMasterCommand(t, Vec3(0.06, 0.0, 0.0));
    layer.observeUav(t, layer.vp().state().p_ned_m, Vec3(1.2, 0.0, 0.0));
    layer.step(t, none);
  }
  EXPECT_GT(layer.vp().state().p_ned_m.x() - before, 0.2);
  // The UAV's states stop: the VP is held within e_1 of where it was last seen.
  const st::core::Vec3 last_seen = layer.vp().state().p_ned_m;
  layer.observeUav(330 / 150.0, last_seen, Vec3::Zero());
  for (int k = 330; k < 500; ++k) {
    layer.observeMasterCommand(k / 150.0, Vec3(0.06, 0.0, 0.0));
    layer.step(k / 150.0, none);
  }
  EXPECT_LE((layer.vp().state().p_ned_m - last_seen).norm(), p.leash.stop_m + 1e-9);
  EXPECT_LT(layer.vp().state().ut_ned_mps.norm(), 0.05) << "at the end of its leash the command has faded";
  // Before the first state the UAV is where it starts.
  st::stack::VpLayer fresh(p, 0, kStart, {}, {});
  for (int k = 0; k < 300; ++k) {
    fresh.observeMasterCommand(k / 150.0, Vec3(0.06, 0.0, 0.0));
    fresh.step(k / 150.0, none);
  }
  EXPECT_LE((fresh.vp().state().p_ned_m - kStart).norm(), p.leash.stop_m + 1e-9);
}

TEST(UavStack, TheLayersAreWiredAsTheNodesWireThem) {
  st::stack::UavStackParams p;
  p.vp.vp.dt_s = 1.0 / 150.0;
  p.vp.teleop.filter.dt_s = 1.0 / 150.0;
  p.attitude = attitudeParams();
  p.safe = safeParams();
  st::stack::UavStack s(p, 0, kStart, {}, {});
  // The VP's state is the position layer's reference; the tracked velocity reaches the VP layer.
  s.position.observeMocap(0.0, kStart, Vec3::Zero());
  s.position.observeMocap(0.01, kStart + Vec3(0.01, 0, 0), Vec3::Zero());
  s.stepVp(0.02, {});
  const auto& po = s.stepPosition(0.02);
  ASSERT_TRUE(po.valid);
  EXPECT_FALSE(po.holding);
  EXPECT_TRUE(s.stepVp(0.03, {}).send_y);
  // A published safe setpoint reaches the attitude layer (armed: normal flight).
  s.deliverSetpoint(0.02, po.setpoint);
  s.safe.observeMocap(0.02, 0.02, kStart, Vec3::Zero());
  s.stepSafe(0.02);
  const auto& ao = s.stepAttitude(0.022, st::stack::ImuReading{0.0, Vec3::Zero(), Vec3(0, 0, -st::core::kGravity_mps2)});
  EXPECT_EQ(ao.mode, st::core::AttitudeFallbackMode::kNormal);
  EXPECT_GT(ao.rotor_force_N.sum(), 0.0);
}

TEST(SafeLayer, ALostRotorStopsTheMotorsAtTheNextStep) {
  // Without a report: pass-through; with one: the next step takes over, motors off, reason named.
  const st::core::AttitudeSetpoint hover{11.8, 0.0, 0.0, 0.0};
  st::stack::SafeLayer s(safeParams());
  double t = 0.0;
  for (; t < 1.0; t += 0.004) {
    s.observeSetpoint(t, hover);
    s.observeMocap(t, t, kStart + Vec3(1e-4 * std::sin(100.0 * t), 0.0, 0.0), Vec3::Zero());
    s.observeImuHeartbeat(t, 0.0);
    EXPECT_TRUE(s.step(t).out.motors_enabled);
  }
  EXPECT_FALSE(s.status().taken_over);
  s.observeRotorFault(t);
  const auto& o = s.step(t + 0.004);
  EXPECT_EQ(o.out.mode, st::core::SafeMode::kLanded);
  EXPECT_FALSE(o.out.motors_enabled);
  EXPECT_EQ(s.status().takeover_reason, st::core::SafeReason::kRotorFault);
  EXPECT_NEAR(s.status().detection_latency_s, 0.004, 1e-9);
}
