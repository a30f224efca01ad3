// MocapVelocityEstimator (core/mocap_velocity.hpp): velocity/acceleration of a vehicle from the
// tracker's position samples (the paper's tracker gives pose only, Section III-A/C).
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>
#include <random>

#include "core/mocap_test_support.hpp"
#include "core/test_support.hpp"
#include "swarm_teleop/core/mocap_velocity.hpp"

using namespace swarm_teleop::core;
using swarm_teleop::core::testing::expectParamError;
using swarm_teleop::core::testing::randomVec3;
using swarm_teleop::core::testing::kMocapDt_s;
using swarm_teleop::core::testing::kMocapNoise_m;
using swarm_teleop::core::testing::kMocapRate_hz;
using swarm_teleop::core::testing::Quadratic;

namespace {

constexpr double kRate = kMocapRate_hz;
constexpr double kDt = kMocapDt_s;

// alpha of the estimator for a given dt, tau (mirrors the documented formula).
double alphaOf(double dt, double tau) { return tau > 0.0 ? 1.0 - std::exp(-dt / tau) : 1.0; }

}  // namespace

TEST(MocapVelocity, ParamValidationNamesTheKey) {
  EXPECT_NO_THROW(MocapVelocityParams{}.validate());
  auto bad = [](auto mutate, const char* key) {
    MocapVelocityParams p;
    mutate(p);
    expectParamError([&] { p.validate(); }, key);
    expectParamError([&] { MocapVelocityEstimator e(p); }, key);
  };
  bad([](MocapVelocityParams& p) { p.tau_s = -0.01; }, "mocap_velocity.tau_s");
  bad([](MocapVelocityParams& p) { p.tau_s = 1.5; }, "mocap_velocity.tau_s");
  bad([](MocapVelocityParams& p) { p.accel_tau_s = std::nan(""); }, "mocap_velocity.accel_tau_s");
  bad([](MocapVelocityParams& p) { p.max_gap_s = 0.0; }, "mocap_velocity.max_gap_s");
  bad([](MocapVelocityParams& p) { p.max_speed_mps = -1.0; }, "mocap_velocity.max_speed_mps");
  bad([](MocapVelocityParams& p) { p.max_accel_mps2 = 0.0; }, "mocap_velocity.max_accel_mps2");
}

TEST(MocapVelocity, FirstSampleOnlyInitialises) {
  MocapVelocityEstimator e;
  EXPECT_FALSE(e.valid());
  EXPECT_TRUE(e.update(0.0, Vec3(1, 2, 3)));
  EXPECT_FALSE(e.valid());
  EXPECT_EQ(e.velocity_ned_mps(), Vec3::Zero());
  EXPECT_TRUE(e.update(kDt, Vec3(1, 2, 3) + kDt * Vec3(0.5, -1, 2)));
  EXPECT_TRUE(e.valid());
  // Second sample: v = the first difference directly (no transient from 0).
  EXPECT_LT((e.velocity_ned_mps() - Vec3(0.5, -1, 2)).norm(), 1e-12);
  EXPECT_EQ(e.acceleration_ned_mps2(), Vec3::Zero());
  EXPECT_EQ(e.health().accepted, 2u);
}

TEST(MocapVelocity, ConstantVelocityConvergesToTruth) {
  std::mt19937 rng(11);
  double worst_all = 0.0;
  for (int trial = 0; trial < 20; ++trial) {
    const Quadratic q{randomVec3(rng, 5.0), randomVec3(rng, 3.0), Vec3::Zero()};
    MocapVelocityEstimator e;
    double worst_v = 0.0, worst_a = 0.0;
    for (int k = 0; k <= 240; ++k) {
      const double t = k * kDt;
      ASSERT_TRUE(e.update(t, q.pos(t)));
      if (t >= 0.3) {
        worst_v = std::max(worst_v, (e.velocity_ned_mps() - q.vel(t)).norm());
        worst_a = std::max(worst_a, e.acceleration_ned_mps2().norm());
      }
    }
    EXPECT_LT(worst_v, 1e-9);
    EXPECT_LT(worst_a, 1e-6);
    worst_all = std::max(worst_all, worst_v);
  }
  std::printf("constant velocity, 120 Hz, tau 0.03: worst |v_err| after 0.3 s = %.3e m/s\n",
              worst_all);
}

TEST(MocapVelocity, ConstantAccelerationConvergesToDelayedTruth) {
  // A finite difference measures the midpoint velocity and the low-pass lags a ramp, so the
  // estimate converges exactly to v(t - delay_s()) and a_hat converges exactly to a.
  std::mt19937 rng(12);
  double worst_delayed = 0.0, worst_a = 0.0, worst_undelayed = 0.0, delay = 0.0;
  for (int trial = 0; trial < 20; ++trial) {
    const Quadratic q{randomVec3(rng, 5.0), randomVec3(rng, 2.0),
                      randomVec3(rng, 3.0)};
    MocapVelocityEstimator e;
    double wd = 0.0, wa = 0.0, wu = 0.0;
    for (int k = 0; k <= 240; ++k) {
      const double t = k * kDt;
      ASSERT_TRUE(e.update(t, q.pos(t)));
      if (t >= 0.3) {
        delay = e.delay_s();
        wd = std::max(wd, (e.velocity_ned_mps() - q.vel(t - delay)).norm() / q.a.norm());
        wa = std::max(wa, (e.acceleration_ned_mps2() - q.a).norm() / q.a.norm());
        wu = std::max(wu, (e.velocity_ned_mps() - q.vel(t)).norm() / q.a.norm());
      }
    }
    // After 0.3 s (36 samples) the start-up transient has decayed to < 1 % of a (the velocity
    // transient decays as (1 - alpha)^k = 0.76^k, the acceleration one as k 0.76^k).
    EXPECT_LT(wd, 1e-3);
    EXPECT_LT(wa, 1e-2);
    // The final sample (2 s) must be exact to rounding.
    const double t_end = 240 * kDt;
    EXPECT_LT((e.velocity_ned_mps() - q.vel(t_end - e.delay_s())).norm(), 1e-9);
    EXPECT_LT((e.acceleration_ned_mps2() - q.a).norm(), 1e-7);
    worst_delayed = std::max(worst_delayed, wd);
    worst_a = std::max(worst_a, wa);
    worst_undelayed = std::max(worst_undelayed, wu);
  }
  const double alpha = alphaOf(kDt, 0.03);
  const double delay_expected = 0.5 * kDt + kDt * (1.0 - alpha) / alpha;
  EXPECT_NEAR(delay, delay_expected, 1e-15);
  // Against the undelayed truth the error is a * delay (to the transient's 1e-3).
  EXPECT_NEAR(worst_undelayed, delay_expected, 2e-3);
  std::printf(
      "constant acceleration, 120 Hz, tau 0.03: delay_s = %.5f s; after 0.3 s worst "
      "|v - v(t - delay)|/|a| = %.3e s, worst |a_hat - a|/|a| = %.3e, worst |v - v(t)|/|a| = "
      "%.5f s\n",
      delay, worst_delayed, worst_a, worst_undelayed);
}

TEST(MocapVelocity, TauZeroIsExactOnLinearTrajectory) {
  MocapVelocityParams p;
  p.tau_s = 0.0;
  p.accel_tau_s = 0.0;
  std::mt19937 rng(13);
  const Quadratic q{randomVec3(rng, 5.0), randomVec3(rng, 3.0), Vec3::Zero()};
  MocapVelocityEstimator e(p);
  std::uniform_real_distribution<double> jitter(0.5, 1.5);
  double t = 0.0, worst = 0.0;
  for (int k = 0; k < 200; ++k) {
    ASSERT_TRUE(e.update(t, q.pos(t)));
    if (k >= 1) worst = std::max(worst, (e.velocity_ned_mps() - q.vel(t)).norm());
    t += kDt * jitter(rng);  // irregular stamps: the true dt is used
  }
  EXPECT_LT(worst, 1e-10);
  EXPECT_NEAR(e.delay_s(), 0.0, kDt);  // tau 0: only the midpoint delay dt/2 is left
  std::printf("tau = 0, linear trajectory, jittered stamps: worst |v_err| = %.3e m/s\n", worst);
}

TEST(MocapVelocity, NoiseRmsAtDefaultMocapNoise) {
  // Position noise sigma (white) -> velocity noise per axis sigma (alpha/dt) sqrt(2/(2-alpha))
  // (derivation in the header). The bound asserted is that prediction + 5 % (the statistical
  // spread of an RMS over 3 x 12000 correlated samples is ~1.5 %), and the measured value must
  // also be within 5 % of it from below (the formula is exact, so this checks it).
  const double alpha = alphaOf(kDt, 0.03);
  const double predicted_axis = kMocapNoise_m * alpha / kDt * std::sqrt(2.0 / (2.0 - alpha));
  std::mt19937_64 rng(14);
  std::normal_distribution<double> n(0.0, kMocapNoise_m);
  const Quadratic q{Vec3(1, 2, -1), Vec3(0.7, -0.4, 0.2), Vec3::Zero()};
  MocapVelocityEstimator e;
  double sum2 = 0.0, sum_a2 = 0.0;
  Vec3 mean_err = Vec3::Zero();
  int count = 0;
  for (int k = 0; k < 12000; ++k) {  // 100 s
    const double t = k * kDt;
    e.update(t, q.pos(t) + Vec3(n(rng), n(rng), n(rng)));
    if (t >= 1.0) {
      const Vec3 err = e.velocity_ned_mps() - q.vel(t);
      sum2 += err.squaredNorm();
      sum_a2 += e.acceleration_ned_mps2().squaredNorm();
      mean_err += err;
      ++count;
    }
  }
  const double rms_axis = std::sqrt(sum2 / (3.0 * count));
  const double rms_norm = std::sqrt(sum2 / count);
  const double rms_acc_axis = std::sqrt(sum_a2 / (3.0 * count));
  mean_err /= count;
  EXPECT_LT(rms_axis, 1.05 * predicted_axis);
  EXPECT_GT(rms_axis, 0.95 * predicted_axis);
  EXPECT_LT(mean_err.cwiseAbs().maxCoeff(), 0.002);  // unbiased (a random walk of the mean)
  std::printf(
      "noise 0.5 mm, 120 Hz, tau 0.03: velocity RMS per axis = %.5f m/s (predicted %.5f), "
      "|v_err| RMS = %.5f m/s, mean error = (%.1e, %.1e, %.1e), accel RMS per axis = %.3f m/s^2\n",
      rms_axis, predicted_axis, rms_norm, mean_err.x(), mean_err.y(), mean_err.z(), rms_acc_axis);
}

TEST(MocapVelocity, DroppedSamplesDoNotBias) {
  // Noiseless constant velocity with 30 % of the samples dropped (gaps of 1..several dt, all
  // below max_gap_s): exact, because the difference uses the true stamp gap.
  std::mt19937 rng(15);
  std::bernoulli_distribution drop(0.3);
  const Quadratic q{Vec3(0, 0, -1), Vec3(2.0, -1.0, 0.5), Vec3::Zero()};
  MocapVelocityEstimator e;
  double worst = 0.0;
  int dropped = 0;
  for (int k = 0; k < 1200; ++k) {
    const double t = k * kDt;
    if (k > 0 && drop(rng)) {
      ++dropped;
      continue;
    }
    e.update(t, q.pos(t));
    if (e.valid()) worst = std::max(worst, (e.velocity_ned_mps() - q.vel(t)).norm());
  }
  EXPECT_LT(worst, 1e-9);
  EXPECT_EQ(e.reinitialisations(), 0u);

  // Noisy, same drops: the mean error stays at the no-drop noise floor (no bias).
  std::mt19937_64 nrng(16);
  std::normal_distribution<double> n(0.0, kMocapNoise_m);
  MocapVelocityEstimator en;
  Vec3 mean = Vec3::Zero();
  double sum2 = 0.0;
  int count = 0;
  for (int k = 0; k < 60000; ++k) {  // 500 s
    const double t = k * kDt;
    if (k > 0 && drop(rng)) continue;
    en.update(t, q.pos(t) + Vec3(n(nrng), n(nrng), n(nrng)));
    if (t > 1.0) {
      const Vec3 err = en.velocity_ned_mps() - q.vel(t);
      mean += err;
      sum2 += err.squaredNorm();
      ++count;
    }
  }
  mean /= count;
  const double rms_axis = std::sqrt(sum2 / (3.0 * count));
  // The error is correlated over ~(2-alpha)/alpha samples; 5 sigma of the mean with a x10
  // correlation allowance is 5 * rms * sqrt(10 / count).
  const double tol = 5.0 * rms_axis * std::sqrt(10.0 / count);
  EXPECT_LT(mean.cwiseAbs().maxCoeff(), tol);
  std::printf(
      "30 %% drops: noiseless worst |v_err| = %.3e m/s (%d of 1200 dropped); noisy mean error = "
      "(%.2e, %.2e, %.2e) m/s (tolerance %.2e), RMS per axis %.5f m/s\n",
      worst, dropped, mean.x(), mean.y(), mean.z(), tol, rms_axis);
}

TEST(MocapVelocity, BadSamplesAreRejectedAndChangeNothing) {
  const Quadratic q{Vec3(0, 0, 0), Vec3(1.0, 0.5, -0.2), Vec3(0.3, 0.1, 0.0)};
  MocapVelocityEstimator e;
  for (int k = 0; k < 30; ++k) e.update(k * kDt, q.pos(k * kDt));
  const Vec3 v0 = e.velocity_ned_mps(), a0 = e.acceleration_ned_mps2();
  const double t_last = 29 * kDt;
  const double nan = std::numeric_limits<double>::quiet_NaN();
  const double inf = std::numeric_limits<double>::infinity();

  EXPECT_FALSE(e.update(t_last, q.pos(t_last) + Vec3(0.1, 0, 0)));  // duplicate stamp
  EXPECT_FALSE(e.update(t_last - kDt, Vec3(5, 5, 5)));              // out of order
  EXPECT_FALSE(e.update(t_last + kDt, Vec3(nan, 0, 0)));            // NaN position
  EXPECT_FALSE(e.update(t_last + kDt, Vec3(0, inf, 0)));            // Inf position
  EXPECT_FALSE(e.update(nan, q.pos(t_last + kDt)));                 // NaN stamp
  EXPECT_EQ(e.health().malformed, 1u);
  EXPECT_EQ(e.health().stale, 1u);
  EXPECT_EQ(e.health().non_finite, 3u);
  EXPECT_EQ(e.health().accepted, 30u);
  EXPECT_EQ(e.velocity_ned_mps(), v0);  // bit-identical
  EXPECT_EQ(e.acceleration_ned_mps2(), a0);
  EXPECT_TRUE(e.valid());

  // The next good sample continues as if the bad ones had never been offered.
  MocapVelocityEstimator ref;
  for (int k = 0; k <= 30; ++k) ref.update(k * kDt, q.pos(k * kDt));
  EXPECT_TRUE(e.update(30 * kDt, q.pos(30 * kDt)));
  EXPECT_EQ(e.velocity_ned_mps(), ref.velocity_ned_mps());
  EXPECT_EQ(e.acceleration_ned_mps2(), ref.acceleration_ned_mps2());
}

TEST(MocapVelocity, LongGapReinitialises) {
  MocapVelocityParams p;  // max_gap_s 0.1
  MocapVelocityEstimator e(p);
  const Quadratic q{Vec3(0, 0, 0), Vec3(1.0, 0.0, 0.0), Vec3::Zero()};
  for (int k = 0; k < 24; ++k) e.update(k * kDt, q.pos(k * kDt));
  ASSERT_TRUE(e.valid());
  // A gap just below max_gap_s (11 periods, 0.092 s) is still differenced...
  double t = 23 * kDt + 11 * kDt;
  ASSERT_LE(t - 23 * kDt, p.max_gap_s);
  EXPECT_TRUE(e.update(t, q.pos(t)));
  EXPECT_TRUE(e.valid());
  EXPECT_EQ(e.reinitialisations(), 0u);
  // ... a longer one re-initialises: the object teleported by 1 m, but no velocity spike.
  t += p.max_gap_s + 0.05;
  EXPECT_TRUE(e.update(t, q.pos(t) + Vec3(0, 1.0, 0)));
  EXPECT_FALSE(e.valid());
  EXPECT_EQ(e.reinitialisations(), 1u);
  EXPECT_EQ(e.velocity_ned_mps(), Vec3::Zero());
  EXPECT_EQ(e.acceleration_ned_mps2(), Vec3::Zero());
  t += kDt;
  EXPECT_TRUE(e.update(t, q.pos(t) + Vec3(0, 1.0, 0)));
  EXPECT_TRUE(e.valid());
  EXPECT_LT((e.velocity_ned_mps() - q.vel(t)).norm(), 1e-9);
}

TEST(MocapVelocity, OutputsAreClampedAndCounted) {
  MocapVelocityParams p;
  p.max_speed_mps = 5.0;
  p.max_accel_mps2 = 20.0;
  MocapVelocityEstimator e(p);
  e.update(0.0, Vec3::Zero());
  e.update(kDt, Vec3(1.0, 0.0, 0.0));  // a 1 m glitch in one sample: 120 m/s raw
  EXPECT_LE(e.velocity_ned_mps().norm(), 5.0 + 1e-12);
  EXPECT_GE(e.clamps(), 1u);
  for (int k = 2; k < 10; ++k) e.update(k * kDt, Vec3(1.0 + 10.0 * k * kDt, 0.0, 0.0));
  EXPECT_LE(e.velocity_ned_mps().norm(), 5.0 + 1e-12);
  EXPECT_LE(e.acceleration_ned_mps2().norm(), 20.0 + 1e-12);
  EXPECT_TRUE(e.velocity_ned_mps().allFinite());
  std::printf("clamps counted: %llu\n", static_cast<unsigned long long>(e.clamps()));
}

TEST(MocapVelocity, ResetForgetsStateKeepsCounters) {
  MocapVelocityEstimator e;
  for (int k = 0; k < 5; ++k) e.update(k * kDt, Vec3(k * 0.01, 0, 0));
  e.update(0.0, Vec3::Zero());  // stale
  e.reset();
  EXPECT_FALSE(e.valid());
  EXPECT_EQ(e.velocity_ned_mps(), Vec3::Zero());
  EXPECT_EQ(e.health().stale, 1u);
  EXPECT_TRUE(e.update(0.0, Vec3::Zero()));  // an earlier stamp is fine after a reset
  EXPECT_FALSE(e.valid());
}
