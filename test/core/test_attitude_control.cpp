// Mixer ('+' allocation) and attitude regulation eq. (9), closed loop on the rigid-body model
// of eqs. (1)-(2) with the first-order rotor model.
#include <gtest/gtest.h>

#include <cstdio>
#include <random>

#include "swarm_teleop/core/attitude_control.hpp"
#include "swarm_teleop/core/mixer.hpp"
#include "swarm_teleop/core/rigid_body_model.hpp"
#include "swarm_teleop/core/rotation.hpp"

using namespace swarm_teleop::core;

namespace {
const QuadrotorParams kQuad{};
}  // namespace

TEST(Mixer, RotorForcesAlwaysWithinLimits) {
  std::mt19937 rng(31);
  std::uniform_real_distribution<double> thr(-20.0, 60.0), tq(-3.0, 3.0), yaw(-1.0, 1.0);
  Mixer mixer(kQuad);
  int saturated = 0;
  for (int i = 0; i < 20000; ++i) {
    const double scale = (i % 4 == 0) ? 0.05 : 1.0;  // a quarter of mostly feasible requests
    const MixerOutput out =
        mixer.mix(thr(rng), Vec3(scale * tq(rng), scale * tq(rng), scale * yaw(rng)));
    ASSERT_TRUE(out.rotor_force_N.allFinite());
    ASSERT_GE(out.rotor_force_N.minCoeff(), kQuad.rotor_force_min_N);
    ASSERT_LE(out.rotor_force_N.maxCoeff(), kQuad.rotor_force_max_N);
    saturated += out.saturated();
  }
  EXPECT_GT(saturated, 1000);  // the sweep really exercised the infeasible branch
  EXPECT_LT(saturated, 20000);
}

TEST(Mixer, InverseOfMixIsIdentityWhenFeasible) {
  std::mt19937 rng(32);
  std::uniform_real_distribution<double> f(0.0, 9.0);
  Mixer mixer(kQuad);
  for (int i = 0; i < 10000; ++i) {
    const Vec4 forces(f(rng), f(rng), f(rng), f(rng));
    const Wrench w = mixer.wrenchFromRotorForces(forces);
    const MixerOutput out = mixer.mix(w);
    ASSERT_FALSE(out.saturated()) << forces.transpose();
    ASSERT_LT((out.rotor_force_N - forces).norm(), 1e-9);
    ASSERT_NEAR(out.achieved.thrust_N, w.thrust_N, 1e-9);
    ASSERT_LT((out.achieved.torque_body_Nm - w.torque_body_Nm).norm(), 1e-12);
  }
}

TEST(Mixer, GeometryIsPlusConfiguration) {
  Mixer mixer(kQuad);
  const double L = kQuad.arm_length_m, c = kQuad.yaw_torque_coeff_m;
  // Front rotor alone: nose-up pitch torque, CW rotor -> negative yaw torque.
  Wrench w = mixer.wrenchFromRotorForces(Vec4(1, 0, 0, 0));
  EXPECT_NEAR(w.torque_body_Nm.y(), L, 1e-15);
  EXPECT_NEAR(w.torque_body_Nm.z(), -c, 1e-15);
  // Left rotor alone: right side down (positive roll), CCW rotor -> positive yaw torque.
  w = mixer.wrenchFromRotorForces(Vec4(0, 0, 0, 1));
  EXPECT_NEAR(w.torque_body_Nm.x(), L, 1e-15);
  EXPECT_NEAR(w.torque_body_Nm.z(), c, 1e-15);
  // Max torque 0.141 N m at 9 N.
  EXPECT_NEAR(mixer.wrenchFromRotorForces(Vec4(0, 9, 0, 0)).torque_body_Nm.z(), 0.141, 1e-12);
}

namespace {
// Independent brute-force feasibility check: does some yaw shift d (grid search) put all four
// forces t +/- g, t -/+ g' +/- d in [0, 9]?
bool someYawMakesFeasible(double thrust, const Vec2& rp_torque) {
  const double L = kQuad.arm_length_m, t = thrust / 4.0;
  const double gx = rp_torque.x() / (2 * L), gy = rp_torque.y() / (2 * L);
  for (int i = 0; i <= 4000; ++i) {
    const double d = -9.0 + 18.0 * i / 4000.0;
    const Vec4 f(t + gy - d, t - gx + d, t - gy - d, t + gx + d);
    if (f.minCoeff() >= -1e-9 && f.maxCoeff() <= 9.0 + 1e-9) return true;
  }
  return false;
}
}  // namespace

TEST(Mixer, PriorityThrustThenRollPitchThenYaw) {
  std::mt19937 rng(33);
  std::uniform_real_distribution<double> thr(-10.0, 50.0), tq(-6.0, 6.0), yaw(-2.0, 2.0);
  Mixer mixer(kQuad);
  int rp_scaled = 0, yaw_cut = 0;
  for (int i = 0; i < 4000; ++i) {
    Wrench req{thr(rng), Vec3(tq(rng), tq(rng), yaw(rng))};
    if (i % 3 == 0) req.torque_body_Nm.head<2>() *= 0.1;  // roll/pitch feasible, yaw maybe not
    const MixerOutput out = mixer.mix(req);
    const double thrust = std::clamp(req.thrust_N, 0.0, 36.0);
    ASSERT_NEAR(out.achieved.thrust_N, thrust, 1e-9);  // 1. thrust kept (clamped)
    const Vec2 rp_req = req.torque_body_Nm.head<2>(), rp = out.achieved.torque_body_Nm.head<2>();
    if (someYawMakesFeasible(thrust, rp_req)) {
      ASSERT_LT((rp - rp_req).norm(), 1e-9) << "feasible roll/pitch must be kept, case " << i;
    } else {
      // 2. scaled together: same direction, smaller, and maximal (1 % more is infeasible).
      ++rp_scaled;
      ASSERT_LT(std::abs(rp.x() * rp_req.y() - rp.y() * rp_req.x()), 1e-9 * (1 + rp_req.squaredNorm()));
      ASSERT_GE(rp.dot(rp_req), 0.0);
      ASSERT_LE(rp.norm(), rp_req.norm() + 1e-12);
      const Vec2 bigger = (rp.norm() > 1e-9) ? Vec2(1.01 * rp) : Vec2(1e-3 * rp_req.normalized());
      ASSERT_FALSE(someYawMakesFeasible(thrust, bigger))
          << "roll/pitch not maximal, case " << i << " thrust " << thrust << " rp " << rp.transpose();
    }
    // 3. yaw: never larger than requested; if cut, 1 % more towards the request is infeasible.
    const double yz = out.achieved.torque_body_Nm.z(), yr = req.torque_body_Nm.z();
    if (std::abs(yz - yr) > 1e-9) {
      ++yaw_cut;
      ASSERT_TRUE(out.yaw_saturated);
      const Vec4 more = mixer.rotorForcesUnconstrained(
          Wrench{thrust, Vec3(rp.x(), rp.y(), yz + 0.01 * (yr - yz) + 1e-6 * (yr - yz > 0 ? 1 : -1))});
      ASSERT_TRUE(more.minCoeff() < 0.0 || more.maxCoeff() > 9.0) << "yaw not maximal, case " << i;
    }
  }
  EXPECT_GT(rp_scaled, 200);
  EXPECT_GT(yaw_cut, 400);
}

TEST(Mixer, NonFiniteRequestHoldsLastOutput) {
  Mixer mixer(kQuad);
  const MixerOutput good = mixer.mix(12.0, Vec3(0.1, -0.1, 0.01));
  for (const Wrench& bad : {Wrench{NAN, Vec3::Zero()}, Wrench{10.0, Vec3(INFINITY, 0, 0)},
                            Wrench{10.0, Vec3(0, 0, -INFINITY)}}) {
    const MixerOutput out = mixer.mix(bad);
    EXPECT_EQ(out.rotor_force_N, good.rotor_force_N);
  }
  EXPECT_EQ(mixer.health().non_finite, 3u);
  EXPECT_EQ(mixer.health().accepted, 1u);
}

TEST(AttitudeControl, TorqueLawIsEquation9) {
  std::mt19937 rng(34);
  std::uniform_real_distribution<double> a(-0.8, 0.8), w(-3.0, 3.0);
  AttitudeControlParams p;
  AttitudeController ctl(p);
  for (int i = 0; i < 2000; ++i) {
    const Vec3 eta(a(rng), a(rng), 3.0 * a(rng)), eta_d(a(rng), a(rng), 3.0 * a(rng));
    const Vec3 rate(w(rng), w(rng), w(rng));
    Vec3 e = eta_d - eta;
    e(2) = wrapAngle(e(2));
    const Vec3 expect = p.quad.inertia() * eulerRateMatrix(eta).inverse() *
                        (-p.kd_A.cwiseProduct(eulerRateMatrix(eta) * rate) + p.kp_A.cwiseProduct(e));
    EXPECT_LT((ctl.torqueLaw(eta, eta_d, rate) - expect).norm(), 1e-9);
  }
  // Yaw error wrapped: psi = 3.0, psi_d = -3.0 -> turn +0.283 rad (positive torque), not -6.
  EXPECT_GT(ctl.torqueLaw(Vec3(0, 0, 3.0), Vec3(0, 0, -3.0), Vec3::Zero()).z(), 0.0);
}

namespace {
// Attitude loop at 500 Hz, model at 2 kHz, mixer + rotor lag; truth attitude as feedback.
struct SwingRun {
  double settled_at_s = -1.0;  ///< time after which the error stays below tol (-1: never)
  double peak_rate_rps = 0.0;  ///< largest body rate norm
  double final_error_rad = 0.0;
  double max_force_N = 0.0;    ///< largest rotor force
};
SwingRun flySwing(const AttitudeControlParams& params, const Vec3& start, const Vec3& goal, double T, double tol) {
  AttitudeController ctl{params};
  Mixer mixer(kQuad);
  RigidBodyState s0;
  s0.R_body_to_ned = rotationFromEuler(start);
  RigidBodyModel model(kQuad, s0);
  RotorModel rotors(kQuad, Vec4::Constant(kQuad.hoverThrust_N() / 4.0));
  const double dt = 0.0005;
  const int ratio = 4;
  AttitudeSetpoint sp{kQuad.hoverThrust_N(), goal(0), goal(1), goal(2)};
  Vec4 cmd = rotors.force_N();
  SwingRun run;
  const int steps = static_cast<int>(T / dt);
  for (int k = 0; k < steps; ++k) {
    if (k % ratio == 0) {
      const Vec3 eta = model.euler();
      const AttitudeCommand ac =
          ctl.update(sp, AttitudeEstimate{eta(0), eta(1), eta(2), model.state().rate_body_rps});
      cmd = mixer.mix(ac.thrust_N, ac.torque_body_Nm).rotor_force_N;
    }
    const Vec4& f = rotors.step(dt, cmd);
    run.max_force_N = std::max(run.max_force_N, f.maxCoeff());
    const Wrench w = mixer.wrenchFromRotorForces(f);
    model.step(dt, w.thrust_N, w.torque_body_Nm);
    run.peak_rate_rps = std::max(run.peak_rate_rps, model.state().rate_body_rps.norm());
    // Error as the rotation angle between R and R_d (independent of the Euler split).
    const Mat3 Re = rotationFromEuler(goal).transpose() * model.state().R_body_to_ned;
    run.final_error_rad = Eigen::AngleAxisd(Re).angle();
    if (run.final_error_rad > tol || model.state().rate_body_rps.norm() > 0.05) {
      run.settled_at_s = -1.0;
    } else if (run.settled_at_s < 0.0) {
      run.settled_at_s = (k + 1) * dt;
    }
  }
  return run;
}
// The default controller's settle time [s] from start to goal (or -1).
double settleTime(const Vec3& start, const Vec3& goal, double T, double tol, double* max_force) {
  const SwingRun run = flySwing(AttitudeControlParams{}, start, goal, T, tol);
  *max_force = std::max(*max_force, run.max_force_N);
  return run.settled_at_s;
}
}  // namespace

TEST(AttitudeControl, ClosedLoopConvergesForAllGridPairs) {
  const double v[3] = {-0.6, 0.0, 0.6};
  std::vector<Vec3> grid;
  for (double r : v)
    for (double p : v)
      for (double y : v) grid.emplace_back(r, p, y);
  double worst = 0.0, max_force = 0.0;
  Vec3 worst_a = Vec3::Zero(), worst_b = Vec3::Zero();
  int pairs = 0;
  for (const Vec3& a : grid) {
    for (const Vec3& b : grid) {
      const double t = settleTime(a, b, 3.0, 0.01, &max_force);
      ASSERT_GT(t, 0.0) << "no convergence " << a.transpose() << " -> " << b.transpose();
      EXPECT_LT(t, 2.5) << a.transpose() << " -> " << b.transpose();
      if (t > worst) worst = t, worst_a = a, worst_b = b;
      ++pairs;
    }
  }
  EXPECT_LE(max_force, kQuad.rotor_force_max_N);
  std::printf("attitude: %d start/goal pairs, worst settle time (0.01 rad, 0.05 rad/s) %.4f s "
              "for (%.1f %.1f %.1f) -> (%.1f %.1f %.1f)\n", pairs, worst, worst_a(0), worst_a(1),
              worst_a(2), worst_b(0), worst_b(1), worst_b(2));
}

// The tilt-rate guard: a 60 deg pitch swing, from braking at the position loop's 30 deg tilt
// limit to accelerating at it (as when a link outage ends and every VP steps to full speed),
// stays under the gyro's 300 deg/s range with the guard, and goes beyond it without (so the
// assertion can fail); small errors are not touched.
TEST(AttitudeControl, TiltRateGuardKeepsSwingsInsideTheGyroRange) {
  const double gyro_range_rps = 300.0 * kPi / 180.0;
  const Vec3 from(0.0, 0.52, 0.0), to(0.0, -0.52, 0.0);
  AttitudeControlParams guarded;
  AttitudeControlParams unguarded;
  unguarded.max_tilt_rate_rps = 1000.0;
  const SwingRun g = flySwing(guarded, from, to, 2.0, 0.01);
  const SwingRun u = flySwing(unguarded, from, to, 2.0, 0.01);
  const double peak_g = g.peak_rate_rps, peak_u = u.peak_rate_rps;
  std::printf("tilt-rate guard: 60 deg pitch swing, peak rate %.2f rad/s guarded (limit %.2f), %.2f rad/s "
              "unguarded (gyro range %.2f)\n", peak_g, guarded.max_tilt_rate_rps, peak_u, gyro_range_rps);
  EXPECT_LT(peak_g, 1.2 * guarded.max_tilt_rate_rps);
  EXPECT_LT(peak_g, gyro_range_rps);
  EXPECT_GT(peak_u, gyro_range_rps);
  EXPECT_LT(g.final_error_rad, 0.01);  // it still gets there
  EXPECT_LT(u.final_error_rad, 0.01);

  // Below the clamp (36 deg at the defaults) update() is eq. (9) itself.
  AttitudeController ctl{guarded};
  const AttitudeEstimate est{0.05, -0.1, 0.2, Vec3(0.3, -0.2, 0.1)};
  const AttitudeSetpoint sp{kQuad.hoverThrust_N(), 0.3, 0.2, 0.1};
  const Vec3 eta(est.roll_rad, est.pitch_rad, est.yaw_rad);
  const Vec3 law = ctl.torqueLaw(eta, Vec3(sp.roll_rad, sp.pitch_rad, sp.yaw_rad), est.rate_body_rps);
  const AttitudeCommand c = ctl.update(sp, est);
  if (!c.torque_saturated) {
    EXPECT_NEAR((c.torque_body_Nm - law).norm(), 0.0, 1e-12);
  }
  // Beyond it, the error is clamped: the torque is that of the clamped setpoint.
  const AttitudeSetpoint far{kQuad.hoverThrust_N(), 0.05, 1.0, 0.2};
  const double e_max = guarded.max_tilt_rate_rps * guarded.kd_A(1) / guarded.kp_A(1);
  const Vec3 law_far = ctl.torqueLaw(eta, Vec3(0.05, -0.1 + e_max, 0.2), est.rate_body_rps);
  const AttitudeCommand cf = ctl.update(far, est);
  if (!cf.torque_saturated) {
    EXPECT_NEAR((cf.torque_body_Nm - law_far).norm(), 0.0, 1e-12);
  }
}

TEST(AttitudeControl, BadSetpointKeepsRegulatingBadEstimateHoldsCommand) {
  AttitudeController ctl{AttitudeControlParams{}};
  const AttitudeSetpoint good{12.0, 0.1, -0.1, 0.5};
  const AttitudeEstimate est{0.0, 0.0, 0.0, Vec3::Zero()};
  const AttitudeCommand c_good = ctl.update(good, est);
  int expected_rejects = 0;
  // Bad setpoints: the controller regulates towards the last good one with the new estimate.
  for (const AttitudeSetpoint& bad :
       {AttitudeSetpoint{NAN, 0, 0, 0}, AttitudeSetpoint{12, INFINITY, 0, 0},
        AttitudeSetpoint{12, 0, 1.4, 0}, AttitudeSetpoint{-1, 0, 0, 0},
        AttitudeSetpoint{100, 0, 0, 0}, AttitudeSetpoint{12, 0, 0, NAN}}) {
    const AttitudeCommand c = ctl.update(bad, est);
    ++expected_rejects;
    EXPECT_LT((c.torque_body_Nm - c_good.torque_body_Nm).norm(), 1e-12);
    EXPECT_EQ(c.thrust_N, good.thrust_N);
  }
  const AttitudeEstimate moved{0.05, 0.0, 0.0, Vec3::Zero()};
  EXPECT_NE(ctl.update(AttitudeSetpoint{NAN, 0, 0, 0}, moved).torque_body_Nm, c_good.torque_body_Nm);
  ++expected_rejects;
  // Bad estimates: hold the last command exactly.
  const AttitudeCommand last = ctl.update(good, moved);
  for (const AttitudeEstimate& bad :
       {AttitudeEstimate{NAN, 0, 0, Vec3::Zero()}, AttitudeEstimate{0, 0, 0, Vec3(0, INFINITY, 0)},
        AttitudeEstimate{0, 2.0, 0, Vec3::Zero()}, AttitudeEstimate{0, 0, 0, Vec3(100, 0, 0)}}) {
    const AttitudeCommand c = ctl.update(good, bad);
    ++expected_rejects;
    EXPECT_EQ(c.torque_body_Nm, last.torque_body_Nm);
    EXPECT_EQ(c.thrust_N, last.thrust_N);
  }
  EXPECT_EQ(ctl.health().rejected(), static_cast<std::uint64_t>(expected_rejects));
  EXPECT_EQ(ctl.health().accepted, 2u);
  EXPECT_GT(ctl.health().non_finite, 0u);
  EXPECT_GT(ctl.health().out_of_range, 0u);
}

TEST(AttitudeControl, NearSingularityFiniteAndWithinCapacity) {
  std::mt19937 rng(35);
  std::uniform_real_distribution<double> u(-1.0, 1.0), thr(0.0, 36.0);
  AttitudeController ctl{AttitudeControlParams{}};
  Mixer mixer(kQuad);
  for (int i = 0; i < 20000; ++i) {
    const double pitch = (i % 2 ? 1.0 : -1.0) * (kPi / 2.0 - std::abs(u(rng)) * 1e-3 * (i % 3));
    const AttitudeEstimate est{kPi * u(rng), pitch, kPi * u(rng), Vec3(20 * u(rng), 20 * u(rng), 20 * u(rng))};
    const AttitudeSetpoint sp{thr(rng), 1.19 * u(rng), 1.19 * u(rng), 1e3 * u(rng)};
    const AttitudeCommand c = ctl.update(sp, est);
    ASSERT_TRUE(c.torque_body_Nm.allFinite() && std::isfinite(c.thrust_N));
    const Vec3 cap = mixer.torqueCapacity(c.thrust_N);
    ASSERT_TRUE((c.torque_body_Nm.cwiseAbs().array() <= cap.array() + 1e-12).all());
  }
  EXPECT_EQ(ctl.health().rejected(), 0u);
}

TEST(AttitudeControl, ParamErrorsNameTheKey) {
  auto expectKey = [](const AttitudeControlParams& p, const std::string& key) {
    try {
      AttitudeController c(p);
      ADD_FAILURE() << "no throw for " << key;
    } catch (const ParamError& e) {
      EXPECT_NE(std::string(e.what()).find(key), std::string::npos) << e.what();
    }
  };
  AttitudeControlParams p;
  p.kp_A(1) = -1.0;
  expectKey(p, "attitude.kp_A[1]");
  p = AttitudeControlParams{};
  p.kd_A(2) = NAN;
  expectKey(p, "attitude.kd_A[2]");
  p = AttitudeControlParams{};
  p.max_setpoint_tilt_rad = 2.0;
  expectKey(p, "attitude.max_setpoint_tilt_rad");
  p = AttitudeControlParams{};
  p.max_tilt_rate_rps = 0.0;
  expectKey(p, "attitude.max_tilt_rate_rps");
  p = AttitudeControlParams{};
  p.quad.mass_kg = 0.0;
  expectKey(p, "quadrotor.mass_kg");
  p = AttitudeControlParams{};
  p.quad.mass_kg = 5.0;  // 36 N cannot lift 49 N
  expectKey(p, "quadrotor.rotor_force_max_N");
  p = AttitudeControlParams{};
  p.quad.inertia_diag_kgm2(0) = INFINITY;
  expectKey(p, "quadrotor.inertia_diag_kgm2[0]");
  QuadrotorParams q;
  q.rotor_force_max_N = -1;
  EXPECT_THROW(Mixer m(q), ParamError);
}

// Runtime retuning (dynamic_reconfigure): eq. (9) uses the new gains; a bad set is refused as a
// whole, names the key, and leaves the running gains untouched.
TEST(AttitudeControl, SetGainsRetunesAndRejectsBadSetsWhole) {
  AttitudeControlParams p;
  AttitudeController ctl(p);
  const Vec3 eta(0.1, -0.05, 0.2), eta_d(0.0, 0.1, 0.0), rate(0.3, -0.2, 0.1);
  const Vec3 kp(50.0, 55.0, 12.0), kd(10.0, 11.0, 6.0);
  ctl.setGains(kp, kd);
  Vec3 e = eta_d - eta;
  const Vec3 expect = p.quad.inertia() * eulerRateMatrix(eta).inverse() *
                      (-kd.cwiseProduct(eulerRateMatrix(eta) * rate) + kp.cwiseProduct(e));
  EXPECT_LT((ctl.torqueLaw(eta, eta_d, rate) - expect).norm(), 1e-12);
  for (const double bad : {-1.0, 0.0, 2e4, static_cast<double>(NAN)}) {
    try {
      ctl.setGains(Vec3(bad, 40.0, 10.0), Vec3(9.0, 9.0, 5.0));
      ADD_FAILURE() << "no throw for kp_A[0] = " << bad;
    } catch (const ParamError& e2) {
      EXPECT_NE(std::string(e2.what()).find("attitude.kp_A[0]"), std::string::npos) << e2.what();
    }
    EXPECT_EQ(ctl.params().kp_A, kp);
    EXPECT_EQ(ctl.params().kd_A, kd);
  }
  std::printf("  retuned torque matches eq. (9) with the new gains; 4 bad sets refused whole\n");
}
