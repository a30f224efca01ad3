// Tests of the simulated operator (human_hand.hpp): the scripted target (ramps, holds, steps,
// release), the spring-damper force and its norm clamp, validation, and, coupled to
// the device model (3) (core::HapticDeviceModel), passivity for a fixed target (the human of
// Theorem 1, eq. (18)) and tracking of a moving target.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>
#include <random>

#include "core/test_support.hpp"
#include "swarm_teleop/core/haptic_device_model.hpp"
#include "swarm_teleop/sim/human_hand.hpp"

using swarm_teleop::core::clampNorm;
using swarm_teleop::core::HapticDeviceModel;
using swarm_teleop::core::HapticDeviceParams;
using swarm_teleop::core::Vec3;
using swarm_teleop::core::testing::expectParamError;
using swarm_teleop::core::testing::randomVec3;
using swarm_teleop::sim::HumanHand;
using swarm_teleop::sim::HumanHandParams;
using swarm_teleop::sim::OperatorKeyframe;

namespace {

OperatorKeyframe key(double t, const Vec3& q, bool hold = false, bool released = false) {
  OperatorKeyframe k;
  k.t_s = t;
  k.target_m = q;
  k.hold = hold;
  k.released = released;
  return k;
}

// The hand's storage for a fixed target (header): K|e|^2/2, linear beyond the saturation.
double handStorage_J(const HumanHandParams& p, const Vec3& e) {
  const double k = p.stiffness_Npm, f = p.max_force_N, n = e.norm();
  if (k <= 0.0) return 0.0;
  return k * n <= f ? 0.5 * k * n * n : f * n - 0.5 * f * f / k;
}

}  // namespace

TEST(HumanHand, TargetPiecewiseLinearWithHoldsStepsAndRelease) {
  HumanHandParams p;
  const Vec3 q0(0.01, -0.02, 0.03), q1(0.1, -0.05, 0.02), q2(-0.1, 0.15, -0.2),
      q3(0.05, 0.0, 0.1), q4(0.0, 0.2, -0.05);
  p.script = {key(1.0, q0), key(2.0, q1, /*hold=*/true), key(3.0, q2),
              key(4.0, q3, false, /*released=*/true), key(5.0, q4)};
  HumanHand h(p);
  // Holds before the first and after the last keyframe.
  EXPECT_EQ(h.target_m(0.0), q0);
  EXPECT_EQ(h.target_m(-5.0), q0);
  EXPECT_EQ(h.target_m(1.0), q0);
  EXPECT_EQ(h.target_m(5.0), q4);
  EXPECT_EQ(h.target_m(1e9), q4);
  EXPECT_EQ(h.target_m(std::numeric_limits<double>::infinity()), q4);
  EXPECT_EQ(h.target_m(std::nan("")), q0);
  // Ramp 1 -> 2: linear; checked against an independent interpolation on a grid.
  double worst = 0.0;
  for (int k = 0; k <= 1000; ++k) {
    const double t = 1.0 + k * 1e-3;
    const Vec3 ref = q0 + (t - 1.0) * (q1 - q0);
    worst = std::max(worst, (h.target_m(t) - ref).norm());
  }
  EXPECT_LT(worst, 1e-15);
  EXPECT_LT((h.target_m(1.5) - 0.5 * (q0 + q1)).norm(), 1e-16);
  // Hold at 2: q1 until 3 (a step), exactly.
  for (double t : {2.0, 2.3, 2.999999}) EXPECT_EQ(h.target_m(t), q1) << t;
  EXPECT_EQ(h.target_m(3.0), q2);
  // Ramp 3 -> 4 and, though released, the target still ramps 4 -> 5.
  EXPECT_LT((h.target_m(3.25) - (0.75 * q2 + 0.25 * q3)).norm(), 1e-16);
  EXPECT_LT((h.target_m(4.5) - 0.5 * (q3 + q4)).norm(), 1e-16);
  // Released exactly on [4, 5).
  EXPECT_FALSE(h.released(0.0));
  EXPECT_FALSE(h.released(3.9999));
  EXPECT_TRUE(h.released(4.0));
  EXPECT_TRUE(h.released(4.9999));
  EXPECT_FALSE(h.released(5.0));
  EXPECT_FALSE(h.released(std::nan("")));
  const Vec3 q(0.01, 0.02, -0.03), v(0.3, -0.2, 0.1);
  EXPECT_EQ(h.force_N(4.5, q, v), Vec3::Zero());
  EXPECT_NE(h.force_N(5.0, q, v), Vec3::Zero());
  // A release on the last keyframe lasts for ever; an empty script targets the origin.
  HumanHandParams r;
  r.script = {key(0.0, q0), key(1.0, q1, false, true)};
  HumanHand hr(r);
  EXPECT_FALSE(hr.released(0.5));
  EXPECT_TRUE(hr.released(1e6));
  EXPECT_EQ(hr.force_N(1e6, q, v), Vec3::Zero());
  HumanHand he{HumanHandParams{}};
  EXPECT_EQ(he.target_m(3.0), Vec3::Zero());
  EXPECT_FALSE(he.released(3.0));
  std::printf("[hand] ramp vs reference interpolation: max error %.3g m\n", worst);
}

TEST(HumanHand, SpringDamperForceAndNormClamp) {
  HumanHandParams p;  // K 150, B 4, F 20
  std::mt19937 rng(3);
  HumanHand h(p);
  // Unsaturated: exactly K e - B v.
  double worst_lin = 0.0;
  int n_lin = 0, n_sat = 0;
  for (int n = 0; n < 20000; ++n) {
    p.script = {key(0.0, randomVec3(rng, 0.2))};
    HumanHand hh(p);
    const Vec3 q = randomVec3(rng, 0.07), v = randomVec3(rng, 1.5);
    const Vec3 lin = p.stiffness_Npm * (p.script[0].target_m - q) - p.damping_Nspm * v;
    const Vec3 f = hh.force_N(0.3, q, v);
    ASSERT_LE(f.norm(), p.max_force_N * (1 + 1e-15));
    if (lin.norm() <= p.max_force_N) {
      ++n_lin;
      worst_lin = std::max(worst_lin, (f - lin).norm());
    } else {  // saturated: exactly at the limit, direction of K e - B v kept
      ASSERT_NEAR(f.norm(), p.max_force_N, 1e-12);
      ASSERT_LT((f.normalized() - lin.normalized()).norm(), 1e-14);
      ++n_sat;
    }
  }
  EXPECT_LT(worst_lin, 1e-13);
  EXPECT_GT(n_lin, 1000);
  EXPECT_GT(n_sat, 1000);
  // Saturated, no velocity: F along e.
  p.script = {key(0.0, Vec3(0.2, 0.0, -0.2))};
  HumanHand hs(p);
  const Vec3 fsat = hs.force_N(1.0, Vec3::Zero(), Vec3::Zero());
  EXPECT_LT((fsat - p.max_force_N * Vec3(1, 0, -1).normalized()).norm(), 1e-13);
  // A specific value: e = (0.02, -0.01, 0), v = (0.1, 0, 0.2) -> (3 - 0.4, -1.5, -0.8) N.
  p.script = {key(0.0, Vec3(0.03, -0.01, 0.01))};
  HumanHand hv(p);
  const Vec3 fv = hv.force_N(0.0, Vec3(0.01, 0.0, 0.01), Vec3(0.1, 0.0, 0.2));
  EXPECT_LT((fv - Vec3(2.6, -1.5, -0.8)).norm(), 1e-13);
  // K = B = 0: no force.
  HumanHandParams z = p;
  z.stiffness_Npm = 0.0;
  z.damping_Nspm = 0.0;
  HumanHand hz(z);
  EXPECT_EQ(hz.force_N(0.0, Vec3(0.01, 0.0, 0.01), Vec3(0.1, 0.0, 0.2)), Vec3::Zero());
  // Non-finite inputs: zero force, counted.
  const double nan = std::numeric_limits<double>::quiet_NaN();
  EXPECT_EQ(h.force_N(nan, Vec3::Zero(), Vec3::Zero()), Vec3::Zero());
  EXPECT_EQ(h.force_N(0.0, Vec3(nan, 0, 0), Vec3::Zero()), Vec3::Zero());
  EXPECT_EQ(h.force_N(0.0, Vec3::Zero(), Vec3(0, 0, std::numeric_limits<double>::infinity())),
            Vec3::Zero());
  EXPECT_EQ(h.health().non_finite, 3u);
  std::printf("[hand] %d unsaturated cases: max |f - (K e - B v)| = %.3g N; %d saturated at "
              "|f| = F along K e - B v\n", n_lin, worst_lin, n_sat);
}

TEST(HumanHand, ValidationNamesTheKey) {
  const auto bad = [](auto edit, const char* k) {
    HumanHandParams p;
    p.script = {key(0.0, Vec3::Zero()), key(1.0, Vec3(0.1, 0, 0)), key(2.0, Vec3::Zero())};
    edit(p);
    expectParamError([&] { p.validate(); }, k);
    expectParamError([&] { HumanHand h(p); }, k);
  };
  const double nan = std::numeric_limits<double>::quiet_NaN();
  const double inf = std::numeric_limits<double>::infinity();
  bad([](HumanHandParams& p) { p.stiffness_Npm = -1.0; }, "operator.stiffness_Npm");
  bad([](HumanHandParams& p) { p.stiffness_Npm = 5001.0; }, "operator.stiffness_Npm");
  bad([](HumanHandParams& p) { p.damping_Nspm = 201.0; }, "operator.damping_Nspm");
  bad([&](HumanHandParams& p) { p.damping_Nspm = nan; }, "operator.damping_Nspm");
  bad([](HumanHandParams& p) { p.max_force_N = 0.0; }, "operator.max_force_N");
  bad([](HumanHandParams& p) { p.max_force_N = 100.5; }, "operator.max_force_N");
  bad([](HumanHandParams& p) { p.script[1].t_s = 0.0; }, "operator.script[1].t_s");  // equal
  bad([](HumanHandParams& p) { p.script[2].t_s = 0.5; }, "operator.script[2].t_s");  // back
  bad([](HumanHandParams& p) { p.script[0].t_s = -0.1; }, "operator.script[0].t_s");
  bad([&](HumanHandParams& p) { p.script[2].t_s = nan; }, "operator.script[2].t_s");
  bad([&](HumanHandParams& p) { p.script[2].t_s = inf; }, "operator.script[2].t_s");
  bad([&](HumanHandParams& p) { p.script[1].target_m(2) = nan; }, "operator.script[1].target_m");
  bad([&](HumanHandParams& p) { p.script[0].target_m(0) = inf; }, "operator.script[0].target_m");
  bad([](HumanHandParams& p) { p.script[2].target_m(1) = 0.2001; }, "operator.script[2].target_m");
  bad([](HumanHandParams& p) { p.script[1].target_m(0) = -0.25; }, "operator.script[1].target_m");
  // Edges are accepted.
  HumanHandParams ok;
  ok.stiffness_Npm = 5000.0;
  ok.damping_Nspm = 0.0;
  ok.max_force_N = 100.0;
  ok.script = {key(0.0, Vec3(0.2, -0.2, 0.2))};
  EXPECT_NO_THROW(HumanHand h(ok));
}

// The hand on the device with a FIXED target: the energy E = device kinetic + hand storage U
// (K|e|^2/2, linear beyond the saturation: header) + wall potential never increases, over
// random targets, initial states and hand gains (saturation and walls exercised). Per device
// step, the change of E splits exactly into
//   [d(kinetic + wall) - f^T dq]   the device's own balance: <= 0 in continuous time (the
//                                  device is passive), > 0 only by RK4 integration error;
//   [dU + f^T dq]                  the hand's: by convexity of U and |Hess U| <= K it is
//                                  <= (f - grad U)^T dq + K |dq|^2 / 2 (the ZOH term), whose
//                                  first part is <= 0 to first order (passivity of the law).
// The measured error budget is the running sum of the positive parts of both; the test
// requires E(t) - E(0) <= budget(t) (+ rounding) at every step, prints the figures, and shows
// that the check is sensitive: with B = 0 (an undamped spring sampled by a zero-order hold,
// active by Colgate's criterion) E grows, by an amount that shrinks with the step; with the
// plain storage K|e|^2/2 instead of U the "energy" rises as soon as the spring saturates.
namespace {
struct PassivityResult {
  double worst_step_J = 0.0;    // largest per-step increase of E
  double worst_total_J = 0.0;   // largest E(t) - E(0) over all runs and times
  double worst_excess_J = -1e300;  // largest E(t) - E(0) - budget(t)
  double worst_step_excess_J = -1e300;  // largest step increase minus that step's error terms
  double worst_total_quad_J = 0.0;  // largest E(t) - E(0) with K|e|^2/2 as the hand storage
  double worst_budget_J = 0.0;  // largest budget at the end of a run
  double worst_device_J = 0.0;  // largest single-step device residual
  double mean_E0_J = 0.0;
  long saturated_steps = 0, wall_steps = 0;
};
enum class Variant { kLaw, kUndamped };

PassivityResult runPassivity(double dt_s, Variant variant, int runs, double duration_s) {
  PassivityResult r;
  std::mt19937 rng(2024);
  HapticDeviceParams dp;
  dp.dt_s = dt_s;
  for (int n = 0; n < runs; ++n) {
    HumanHandParams hp;  // defaults: K 150, B 4, F 20 (the spring saturates for |e| > 0.133 m)
    if (n % 4 == 1) hp.damping_Nspm = 0.5;  // lightly damped
    if (n % 4 == 2) hp.max_force_N = 5.0;   // mostly saturated
    if (n % 4 == 3) hp.stiffness_Npm = 600.0;
    if (variant == Variant::kUndamped) hp.damping_Nspm = 0.0;
    hp.script = {key(0.0, randomVec3(rng, 0.2))};
    HumanHand hand(hp);
    HapticDeviceModel dev(dp);
    dev.setState(randomVec3(rng, 0.06), randomVec3(rng, 1.0));
    const Vec3 target = hp.script[0].target_m;
    const auto energy = [&](const Vec3& q, const Vec3& v) {
      return dev.kineticEnergy_J(q, v) + handStorage_J(hp, target - q) + dev.wallPotential_J(q);
    };
    const auto energyQuad = [&](const Vec3& q, const Vec3& v) {
      return dev.kineticEnergy_J(q, v) + 0.5 * hp.stiffness_Npm * (target - q).squaredNorm() +
             dev.wallPotential_J(q);
    };
    const double e0 = energy(dev.q_m(), dev.qdot_mps());
    const double e0_quad = energyQuad(dev.q_m(), dev.qdot_mps());
    r.mean_E0_J += e0 / runs;
    double e = e0, budget = 0.0;
    const long steps = std::lround(duration_s / dt_s);
    for (long k = 0; k < steps; ++k) {
      const Vec3 q = dev.q_m(), v = dev.qdot_mps();
      const Vec3 f = hand.force_N(dev.time_s(), q, v);
      if ((hp.stiffness_Npm * (target - q) - hp.damping_Nspm * v).norm() > hp.max_force_N) {
        ++r.saturated_steps;
      }
      if (dev.wallPotential_J(q) > 0.0) ++r.wall_steps;
      const double dev0 = dev.kineticEnergy_J() + dev.wallPotential_J(q);
      dev.step(Vec3::Zero(), f);
      const Vec3 dq = dev.q_m() - q;
      const double dev1 = dev.kineticEnergy_J() + dev.wallPotential_J(dev.q_m());
      const double device_residual = dev1 - dev0 - f.dot(dq);
      const Vec3 grad_u = clampNorm(hp.stiffness_Npm * (target - q), hp.max_force_N);
      const double zoh = (f - grad_u).dot(dq) + 0.5 * hp.stiffness_Npm * dq.squaredNorm();
      const double step_errors = std::max(0.0, device_residual) + std::max(0.0, zoh);
      budget += step_errors;
      const double e1 = energy(dev.q_m(), dev.qdot_mps());
      r.worst_step_excess_J = std::max(r.worst_step_excess_J, e1 - e - step_errors);
      r.worst_total_quad_J =
          std::max(r.worst_total_quad_J, energyQuad(dev.q_m(), dev.qdot_mps()) - e0_quad);
      r.worst_step_J = std::max(r.worst_step_J, e1 - e);
      r.worst_total_J = std::max(r.worst_total_J, e1 - e0);
      r.worst_excess_J = std::max(r.worst_excess_J, e1 - e0 - budget);
      r.worst_device_J = std::max(r.worst_device_J, device_residual);
      e = e1;
    }
    r.worst_budget_J = std::max(r.worst_budget_J, budget);
  }
  return r;
}

void printPassivity(const char* name, const PassivityResult& r) {
  std::printf("[hand] %s: E0 mean %.4f J; worst step increase %.3g J, worst E(t)-E(0) %.3g J;\n"
              "       measured errors: device RK4 residual/step <= %.3g J, worst step increase "
              "minus its (device + ZOH) error %.3g J, worst E(t)-E(0)-budget(t) %.3g J "
              "(budget <= %.3g J);\n       with K|e|^2/2 as storage worst E(t)-E(0) %.3g J; "
              "saturated steps %ld, wall steps %ld\n",
              name, r.mean_E0_J, r.worst_step_J, r.worst_total_J, r.worst_device_J,
              r.worst_step_excess_J, r.worst_excess_J, r.worst_budget_J, r.worst_total_quad_J,
              r.saturated_steps, r.wall_steps);
}
}  // namespace

TEST(HumanHand, PassiveOnTheDeviceForAFixedTarget) {
  const double dt = 1.0 / 2500.0;  // the master rate
  const PassivityResult law = runPassivity(dt, Variant::kLaw, 300, 1.0);
  printPassivity("law     ", law);
  EXPECT_GT(law.saturated_steps, 10000);  // the saturation is really exercised
  EXPECT_GT(law.wall_steps, 1000);        // and the walls
  // Every increase is covered by the measured integration/ZOH error (+ rounding) ...
  EXPECT_LE(law.worst_step_excess_J, 1e-14);
  EXPECT_LE(law.worst_excess_J, 1e-13);
  // ... which is negligible: the hand+device energy does not grow.
  EXPECT_LT(law.worst_total_J, 1e-9 * law.mean_E0_J);

  // Sensitivity 1: an undamped sampled spring creates energy, explained by the ZOH term and
  // O(dt): 4x smaller step => >= 3x smaller growth over the same time.
  const PassivityResult und = runPassivity(dt, Variant::kUndamped, 60, 1.0);
  const PassivityResult und4 = runPassivity(dt / 4, Variant::kUndamped, 60, 1.0);
  printPassivity("B=0, dt  ", und);
  printPassivity("B=0, dt/4", und4);
  EXPECT_GT(und.worst_total_J, 1e3 * std::max(law.worst_total_J, 1e-15));
  EXPECT_LE(und.worst_step_excess_J, 1e-14);
  EXPECT_LE(und4.worst_step_excess_J, 1e-14);
  EXPECT_LE(und.worst_excess_J, 1e-13);
  EXPECT_LE(und4.worst_excess_J, 1e-13);
  EXPECT_LT(und4.worst_total_J, und.worst_total_J / 3.0);
  // Sensitivity 2: K|e|^2/2 is not a storage under saturation (same runs as `law`).
  EXPECT_GT(law.worst_total_quad_J, 1e-3 * law.mean_E0_J);
}

// A moving target: for a ramp at speed V the tip settles to the classical type-1 ramp error
// e = B V / K of m x'' + B x' = K (r - x), i.e. it follows the target with a time lag B/K.
TEST(HumanHand, TipFollowsMovingTargetWithLagBOverK) {
  HumanHandParams hp;  // K 150, B 4
  const Vec3 dir = Vec3(0.04, -0.03, 0.02);
  hp.script = {key(0.5, Vec3::Zero()), key(2.5, dir), key(4.0, dir)};
  HumanHand hand(hp);
  HapticDeviceModel dev{HapticDeviceParams{}};
  const double V = dir.norm() / 2.0;  // m/s along dir
  double lag_sum = 0.0, lag_min = 1e9, lag_max = 0.0, worst_perp = 0.0, max_f = 0.0;
  int n = 0;
  while (dev.time_s() < 4.0 - 1e-9) {
    const double t = dev.time_s();
    const Vec3 f = hand.force_N(t, dev.q_m(), dev.qdot_mps());
    max_f = std::max(max_f, f.norm());
    dev.step(Vec3::Zero(), f);
    const double t1 = dev.time_s();
    if (t1 > 1.5 && t1 < 2.5) {  // last second of the ramp: transient (~0.45 s) settled
      const Vec3 err = hand.target_m(t1) - dev.q_m();
      const double lag = err.dot(dir.normalized()) / V;
      lag_sum += lag;
      lag_min = std::min(lag_min, lag);
      lag_max = std::max(lag_max, lag);
      worst_perp = std::max(worst_perp, (err - err.dot(dir.normalized()) * dir.normalized()).norm());
      ++n;
    }
  }
  const double lag = lag_sum / n, expect = hp.damping_Nspm / hp.stiffness_Npm;
  const double final_err = (dev.q_m() - dir).norm();
  std::printf("[hand] ramp %.4f m/s: lag %.2f ms (min %.2f, max %.2f; B/K = %.2f ms), off-path "
              "%.3g m, final error %.3g m after 1.5 s hold, max |f| %.3f N\n",
              V, 1e3 * lag, 1e3 * lag_min, 1e3 * lag_max, 1e3 * expect, worst_perp, final_err,
              max_f);
  EXPECT_NEAR(lag, expect, 0.05 * expect);
  EXPECT_NEAR(lag_min, expect, 0.1 * expect);
  EXPECT_NEAR(lag_max, expect, 0.1 * expect);
  EXPECT_LT(worst_perp, 1e-4);
  EXPECT_LT(final_err, 1e-4);
}
