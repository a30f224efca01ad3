// Position tracking eqs. (7)-(8): algebraic properties, limits, singularity and bad-input policy.
// (The closed loop with the attitude controller and the rigid body is in test_uav_closed_loop.)
#include <gtest/gtest.h>

#include <random>

#include "swarm_teleop/core/position_control.hpp"
#include "swarm_teleop/core/rotation.hpp"

using namespace swarm_teleop::core;

namespace {
double tiltOf(const AttitudeSetpoint& sp) {
  return std::acos(std::clamp(std::cos(sp.roll_rad) * std::cos(sp.pitch_rad), -1.0, 1.0));
}
bool finite(const AttitudeSetpoint& sp) {
  return std::isfinite(sp.thrust_N) && std::isfinite(sp.roll_rad) && std::isfinite(sp.pitch_rad) &&
         std::isfinite(sp.yaw_rad);
}
void expectLimited(const AttitudeSetpoint& sp, const PositionControlParams& p) {
  ASSERT_TRUE(finite(sp));
  ASSERT_GE(sp.thrust_N, p.min_thrust_N);
  ASSERT_LE(sp.thrust_N, p.max_thrust_N);
  ASSERT_LE(tiltOf(sp), p.max_tilt_rad + 1e-12);
  ASSERT_GT(sp.yaw_rad, -kPi);
  ASSERT_LE(sp.yaw_rad, kPi);
}
}  // namespace

TEST(PositionControl, HoverAtReferenceGivesWeightAndLevelAttitude) {
  std::mt19937 rng(41);
  std::uniform_real_distribution<double> pos(-50.0, 50.0), yaw(-3.0, 3.0);
  PositionController ctl{PositionControlParams{}};
  for (int i = 0; i < 1000; ++i) {
    const Vec3 x(pos(rng), pos(rng), pos(rng));
    const double psi = yaw(rng);
    const AttitudeSetpoint sp = ctl.update(PositionReference{x, Vec3::Zero(), Vec3::Zero()},
                                           UavState{x, Vec3::Zero(), 0.0, 0.0, psi}, psi);
    EXPECT_NEAR(sp.thrust_N, 1.2 * kGravity_mps2, 1e-9);
    EXPECT_NEAR(sp.roll_rad, 0.0, 1e-12);
    EXPECT_NEAR(sp.pitch_rad, 0.0, 1e-12);
    EXPECT_NEAR(sp.yaw_rad, psi, 1e-12);
  }
}

TEST(PositionControl, FixedPointAttitudeRealisesDesiredAcceleration) {
  // At the fixed point (measured attitude = commanded attitude) eqs. (7)-(8) invert eq. (5):
  // g e3 - rho/m R(phi_d, theta_d, psi) e3 == a = p_ddot + k_dp e_v + k_pp e_p.
  std::mt19937 rng(42);
  // Errors within the gains' unsaturated range (|a| well below the tilt limit).
  std::uniform_real_distribution<double> e(-0.2, 0.2), yaw(-kPi, kPi);
  PositionControlParams p;
  const double m = p.quad.mass_kg;
  for (int c = 0; c < 2000; ++c) {
    PositionController ctl(p);
    const PositionReference ref{Vec3(e(rng), e(rng), e(rng)), Vec3(e(rng), e(rng), e(rng)),
                                Vec3(e(rng), e(rng), e(rng))};
    UavState s{Vec3::Zero(), Vec3::Zero(), 0.0, 0.0, yaw(rng)};
    AttitudeSetpoint sp;
    for (int it = 0; it < 60; ++it) {
      sp = ctl.update(ref, s, s.yaw_rad);
      s.roll_rad = sp.roll_rad;
      s.pitch_rad = sp.pitch_rad;
    }
    ASSERT_FALSE(ctl.status().tilt_saturated || ctl.status().thrust_saturated);
    const Vec3 a = ctl.desiredAcceleration(ref, s);
    const Vec3 acc = kGravity_mps2 * Vec3::UnitZ() -
                     sp.thrust_N / m * (rotationFromEuler(Vec3(sp.roll_rad, sp.pitch_rad, s.yaw_rad)) *
                                        Vec3::UnitZ());
    EXPECT_LT((acc - a).norm(), 1e-9) << "case " << c;
  }
}

TEST(PositionControl, OutputsLimitedForRandomAndHugeInputs) {
  std::mt19937 rng(43);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  PositionControlParams p;
  PositionController ctl(p);
  int tilt_sat = 0, thrust_sat = 0;
  for (int i = 0; i < 20000; ++i) {
    const double scale = std::pow(10.0, 3.0 * std::abs(u(rng)));  // 1 .. 1000
    const PositionReference ref{scale * Vec3(u(rng), u(rng), u(rng)),
                                std::min(scale, 50.0) * Vec3(u(rng), u(rng), u(rng)),
                                std::min(scale, 50.0) * Vec3(u(rng), u(rng), u(rng))};
    const UavState s{5.0 * Vec3(u(rng), u(rng), u(rng)), 10.0 * Vec3(u(rng), u(rng), u(rng)),
                     kPi * u(rng), kPi / 2.0 * u(rng), kPi * u(rng)};
    const AttitudeSetpoint sp = ctl.update(ref, s, 10.0 * u(rng));
    expectLimited(sp, p);
    tilt_sat += ctl.status().tilt_saturated;
    thrust_sat += ctl.status().thrust_saturated;
  }
  EXPECT_EQ(ctl.health().rejected(), 0u);
  EXPECT_GT(tilt_sat, 1000);
  EXPECT_GT(thrust_sat, 1000);
}

TEST(PositionControl, NoNaNNearSingularity) {
  std::mt19937 rng(44);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  PositionControlParams p;
  PositionController ctl(p);
  const double near[6] = {kPi / 2.0, -kPi / 2.0, kPi / 2.0 - 1e-12, -kPi / 2.0 + 1e-9, kPi, -kPi};
  for (int i = 0; i < 20000; ++i) {
    const double roll = (i % 3 == 0) ? near[i % 6] : kPi * u(rng);
    const double pitch = (i % 3 == 1) ? near[i % 4] : kPi / 2.0 * u(rng);
    const PositionReference ref{5e3 * Vec3(u(rng), u(rng), u(rng)), 99.0 * Vec3(u(rng), 0, 0),
                                99.0 * Vec3(0, 0, u(rng))};
    const UavState s{Vec3(u(rng), u(rng), u(rng)), Vec3::Zero(), roll, pitch, kPi * u(rng)};
    expectLimited(ctl.update(ref, s, 0.0), p);
  }
  EXPECT_EQ(ctl.health().rejected(), 0u);
}

TEST(PositionControl, ReferenceErrorSaturation) {
  // A reference 1000 m away commands exactly what a reference max_pos_error_m away does.
  std::mt19937 rng(45);
  std::normal_distribution<double> n(0.0, 1.0);
  PositionControlParams p;
  for (int i = 0; i < 1000; ++i) {
    PositionController a(p), b(p);
    const Vec3 dir = Vec3(n(rng), n(rng), 0.3 * n(rng)).normalized();
    const UavState s{Vec3::Zero(), Vec3::Zero(), 0.0, 0.0, 0.0};
    const AttitudeSetpoint far = a.update(PositionReference{1000.0 * dir, Vec3::Zero(), Vec3::Zero()}, s, 0.0);
    const AttitudeSetpoint edge =
        b.update(PositionReference{p.max_pos_error_m * dir, Vec3::Zero(), Vec3::Zero()}, s, 0.0);
    EXPECT_TRUE(a.status().error_saturated);
    EXPECT_NEAR(far.thrust_N, edge.thrust_N, 1e-9);
    EXPECT_NEAR(far.roll_rad, edge.roll_rad, 1e-9);
    EXPECT_NEAR(far.pitch_rad, edge.pitch_rad, 1e-9);
  }
}

TEST(PositionControl, BadInputHoldsOrHoversAndIsCounted) {
  PositionControlParams p;
  PositionController ctl(p);
  const UavState s{Vec3(1, 2, -3), Vec3(0.5, 0, 0), 0.05, -0.02, 0.3};
  // No good reference yet: a NaN reference makes the vehicle hold where it is.
  const AttitudeSetpoint hold =
      ctl.update(PositionReference{Vec3(NAN, 0, 0), Vec3::Zero(), Vec3::Zero()}, s, 0.3);
  PositionController ref_ctl(p);
  const AttitudeSetpoint expect_hold =
      ref_ctl.update(PositionReference{s.pos_ned_m, Vec3::Zero(), Vec3::Zero()}, s, 0.3);
  EXPECT_EQ(hold.thrust_N, expect_hold.thrust_N);
  EXPECT_EQ(hold.roll_rad, expect_hold.roll_rad);
  EXPECT_EQ(hold.pitch_rad, expect_hold.pitch_rad);

  const PositionReference good{Vec3(3, 2, -4), Vec3(0.2, 0.1, 0), Vec3(0.1, 0, 0)};
  const AttitudeSetpoint g = ctl.update(good, s, 0.3);
  std::uint64_t rejects = 1;
  for (const PositionReference& bad :
       {PositionReference{Vec3(INFINITY, 0, 0), Vec3::Zero(), Vec3::Zero()},
        PositionReference{Vec3::Zero(), Vec3(0, NAN, 0), Vec3::Zero()},
        PositionReference{Vec3::Zero(), Vec3::Zero(), Vec3(0, 0, -INFINITY)},
        PositionReference{Vec3(2e4, 0, 0), Vec3::Zero(), Vec3::Zero()},
        PositionReference{Vec3::Zero(), Vec3(500, 0, 0), Vec3::Zero()},
        PositionReference{Vec3::Zero(), Vec3::Zero(), Vec3(0, 0, 1e3)}}) {
    const AttitudeSetpoint sp = ctl.update(bad, s, 0.3);  // last good reference reused
    ++rejects;
    EXPECT_EQ(sp.thrust_N, g.thrust_N);
    EXPECT_EQ(sp.roll_rad, g.roll_rad);
    EXPECT_EQ(sp.pitch_rad, g.pitch_rad);
  }
  // NaN yaw setpoint: last good yaw kept.
  EXPECT_EQ(ctl.update(good, s, NAN).yaw_rad, wrapAngle(0.3));
  ++rejects;
  // Bad state: hover value (m g, level, last yaw setpoint).
  for (const UavState& bad : {UavState{Vec3(NAN, 0, 0), Vec3::Zero(), 0, 0, 0},
                              UavState{Vec3::Zero(), Vec3(0, INFINITY, 0), 0, 0, 0},
                              UavState{Vec3::Zero(), Vec3::Zero(), NAN, 0, 0},
                              UavState{Vec3::Zero(), Vec3::Zero(), 0, 0, -INFINITY},
                              UavState{Vec3(0, 0, -2e4), Vec3::Zero(), 0, 0, 0},
                              UavState{Vec3::Zero(), Vec3(0, 0, 300), 0, 0, 0}}) {
    const AttitudeSetpoint sp = ctl.update(good, bad, 0.3);
    ++rejects;
    EXPECT_TRUE(ctl.status().hover_fallback);
    EXPECT_NEAR(sp.thrust_N, p.quad.hoverThrust_N(), 1e-12);
    EXPECT_EQ(sp.roll_rad, 0.0);
    EXPECT_EQ(sp.pitch_rad, 0.0);
    EXPECT_NEAR(sp.yaw_rad, 0.3, 1e-15);
  }
  EXPECT_EQ(ctl.health().rejected(), rejects);
  EXPECT_EQ(ctl.health().accepted, 1u);
  EXPECT_GT(ctl.health().non_finite, 0u);
  EXPECT_GT(ctl.health().out_of_range, 0u);
}

TEST(PositionControl, ParamErrorsNameTheKey) {
  auto expectKey = [](const PositionControlParams& p, const std::string& key) {
    try {
      PositionController c(p);
      ADD_FAILURE() << "no throw for " << key;
    } catch (const ParamError& e) {
      EXPECT_NE(std::string(e.what()).find(key), std::string::npos) << e.what();
    }
  };
  PositionControlParams p;
  p.kp_p(0) = -1.0;
  expectKey(p, "position.kp_p[0]");
  p = PositionControlParams{};
  p.kd_p(2) = NAN;
  expectKey(p, "position.kd_p[2]");
  p = PositionControlParams{};
  p.max_tilt_rad = 1.5;
  expectKey(p, "position.max_tilt_rad");
  p = PositionControlParams{};
  p.max_thrust_N = 40.0;  // above 4 * 9 N
  expectKey(p, "position.max_thrust_N");
  p = PositionControlParams{};
  p.min_thrust_N = 0.0;
  expectKey(p, "position.min_thrust_N");
  p = PositionControlParams{};
  p.min_cos_tilt = 0.0;
  expectKey(p, "position.min_cos_tilt");
  p = PositionControlParams{};
  p.max_pos_error_m = INFINITY;
  expectKey(p, "position.max_pos_error_m");
  p = PositionControlParams{};
  p.quad.arm_length_m = -0.25;
  expectKey(p, "quadrotor.arm_length_m");
}

// Runtime retuning (dynamic_reconfigure): the new gains are the ones eq. (7)-(8) uses; a bad
// set is refused as a whole, names the key, and leaves the running gains untouched.
TEST(PositionControl, SetGainsRetunesAndRejectsBadSetsWhole) {
  PositionControlParams p;
  PositionController c(p);
  PositionReference ref;
  ref.p_ned_m = Vec3(0.3, -0.2, -1.0);
  UavState x;
  x.pos_ned_m = Vec3(0.0, 0.0, -1.1);
  x.vel_ned_mps = Vec3(0.1, 0.05, 0.0);
  const Vec3 kp(6.0, 7.0, 9.0), kd(4.0, 4.5, 5.0);
  c.setGains(kp, kd);
  const Vec3 expect = kd.cwiseProduct(ref.dp_ned_mps - x.vel_ned_mps) + kp.cwiseProduct(ref.p_ned_m - x.pos_ned_m);
  const Vec3 a = c.desiredAcceleration(ref, x);
  std::printf("  retuned a = (%.4f, %.4f, %.4f) m/s^2, expected (%.4f, %.4f, %.4f)\n", a.x(), a.y(), a.z(),
              expect.x(), expect.y(), expect.z());
  EXPECT_LT((a - expect).norm(), 1e-12);
  for (const double bad : {-1.0, 0.0, 1e4, static_cast<double>(NAN), static_cast<double>(INFINITY)}) {
    try {
      c.setGains(Vec3(5.0, 5.0, 5.0), Vec3(3.0, 3.0, bad));  // the good kp must NOT be applied
      ADD_FAILURE() << "no throw for kd_p[2] = " << bad;
    } catch (const ParamError& e) {
      EXPECT_NE(std::string(e.what()).find("position.kd_p[2]"), std::string::npos) << e.what();
    }
    EXPECT_EQ(c.params().kp_p, kp);
    EXPECT_EQ(c.params().kd_p, kd);
  }
  EXPECT_LT((c.desiredAcceleration(ref, x) - expect).norm(), 1e-12);
}
