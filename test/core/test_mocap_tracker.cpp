// MocapTracker (core/mocap_tracker.hpp): fading-memory alpha-beta-gamma tracker giving x, x_dot
// and x_ddot of a UAV from the motion-capture positions for the position loop (7)-(8)
// (Section III-A: the tracker gives poses only). Compared with what it replaced, a finite
// difference followed by a first-order low-pass (FiniteDifferenceLowPass below), which lags a ramp.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <limits>
#include <random>

#include "core/mocap_test_support.hpp"
#include "core/test_support.hpp"
#include "swarm_teleop/core/mocap_tracker.hpp"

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

/// The velocity estimate the tracker replaced: v_raw = (p_k - p_{k-1}) / dt, then the exact
/// first-order low-pass v_k = v_{k-1} + alpha (v_raw - v_{k-1}), alpha = 1 - exp(-dt / tau_s),
/// starting from the first difference. For a constant acceleration it converges to the truth
/// delayed by delay_s() = dt/2 (the difference is the midpoint's velocity) + dt (1 - alpha) / alpha
/// (the low-pass's lag of a ramp): 30.2 ms at 120 Hz, tau 0.03 s. White position noise sigma gives
/// sigma (alpha / dt) sqrt(2 / (2 - alpha)) per axis (0.0155 m/s at 0.5 mm).
struct FiniteDifferenceLowPass {
  double tau_s = 0.03;
  int samples = 0;
  double last_stamp_s = 0.0;
  Vec3 last_pos_ned_m = Vec3::Zero();
  Vec3 velocity_ned_mps = Vec3::Zero();

  double alpha(double dt_s) const { return -std::expm1(-dt_s / tau_s); }
  void update(double stamp_s, const Vec3& pos_ned_m) {
    if (samples > 0) {
      const double dt = stamp_s - last_stamp_s;
      const Vec3 v_raw = (pos_ned_m - last_pos_ned_m) / dt;
      velocity_ned_mps = (samples == 1) ? v_raw : Vec3(velocity_ned_mps + alpha(dt) * (v_raw - velocity_ned_mps));
    }
    ++samples;
    last_stamp_s = stamp_s;
    last_pos_ned_m = pos_ned_m;
  }
  double delay_s(double dt_s) const { return dt_s / 2.0 + dt_s * (1.0 - alpha(dt_s)) / alpha(dt_s); }
  double noise_mps(double dt_s, double sigma_m) const {
    return sigma_m * (alpha(dt_s) / dt_s) * std::sqrt(2.0 / (2.0 - alpha(dt_s)));
  }
};

Quadratic randomQuadratic(std::mt19937& rng, bool with_accel) {
  Quadratic q;
  q.p0 = randomVec3(rng, 5.0);
  q.v0 = randomVec3(rng, 3.0);
  q.a = with_accel ? randomVec3(rng, 4.0) : Vec3::Zero();
  return q;
}

// Bitwise equality of two vectors (a rejected sample must change nothing, not "almost nothing").
bool sameBits(const Vec3& a, const Vec3& b) { return std::memcmp(a.data(), b.data(), sizeof(double) * 3) == 0; }

// Steady-state velocity-noise standard deviation per axis of the tracker for white position
// noise sigma, derived from the header's equations (not from the implementation): the
// estimation error e = [x, v, a] - truth obeys e+ = (I - K H) F e + K n with
//   F = [[1, h, h^2/2], [0, 1, h], [0, 0, 1]],  H = [1 0 0],  K = [alpha, beta/h, 2 gamma/h^2]^T,
// so its covariance solves the discrete Lyapunov equation P = A P A^T + sigma^2 K K^T,
// A = (I - K H) F (eigenvalues theta, theta, theta: stable). Solved by fixed-point iteration.
double derivedVelocityNoise(double theta, double h, double sigma) {
  const double alpha = 1.0 - theta * theta * theta;
  const double beta = 1.5 * (1.0 - theta) * (1.0 - theta) * (1.0 + theta);
  const double gamma = 0.5 * std::pow(1.0 - theta, 3);
  Mat3 F;
  F << 1.0, h, 0.5 * h * h, 0.0, 1.0, h, 0.0, 0.0, 1.0;
  const Vec3 K(alpha, beta / h, 2.0 * gamma / (h * h));
  Eigen::RowVector3d H(1.0, 0.0, 0.0);
  const Mat3 A = (Mat3::Identity() - K * H) * F;
  const Mat3 Q = sigma * sigma * K * K.transpose();
  Mat3 P = Mat3::Zero();
  for (int i = 0; i < 20000; ++i) P = A * P * A.transpose() + Q;
  return std::sqrt(P(1, 1));
}

}  // namespace

TEST(MocapTracker, ParamValidationNamesTheKey) {
  EXPECT_NO_THROW(MocapTrackerParams{}.validate());
  auto bad = [](auto mutate, const char* key) {
    MocapTrackerParams p;
    mutate(p);
    expectParamError([&] { p.validate(); }, key);
    expectParamError([&] { MocapTracker t(p); }, key);
  };
  bad([](MocapTrackerParams& p) { p.theta = 0.0; }, "mocap_tracker.theta");
  bad([](MocapTrackerParams& p) { p.theta = 1.0; }, "mocap_tracker.theta");
  bad([](MocapTrackerParams& p) { p.theta = -0.5; }, "mocap_tracker.theta");
  bad([](MocapTrackerParams& p) { p.theta = std::nan(""); }, "mocap_tracker.theta");
  bad([](MocapTrackerParams& p) { p.latency_s = -0.001; }, "mocap_tracker.latency_s");
  bad([](MocapTrackerParams& p) { p.latency_s = 2.0; }, "mocap_tracker.latency_s");
  bad([](MocapTrackerParams& p) { p.max_gap_s = 0.0; }, "mocap_tracker.max_gap_s");
  bad([](MocapTrackerParams& p) { p.max_speed_mps = 0.0; }, "mocap_tracker.max_speed_mps");
  bad([](MocapTrackerParams& p) { p.max_accel_mps2 = -1.0; }, "mocap_tracker.max_accel_mps2");
  // The edges of the documented range are accepted.
  MocapTrackerParams p;
  p.theta = 0.05;
  EXPECT_NO_THROW(MocapTracker{p});
  p.theta = 0.99;
  EXPECT_NO_THROW(MocapTracker{p});
}

TEST(MocapTracker, FirstSampleGivesPositionOnly) {
  MocapTracker t;
  EXPECT_FALSE(t.valid());
  EXPECT_TRUE(t.update(0.0, Vec3(1, 2, 3)));
  EXPECT_FALSE(t.valid());
  EXPECT_EQ(t.position_ned_m(), Vec3(1, 2, 3));
  EXPECT_EQ(t.velocity_ned_mps(), Vec3::Zero());
  EXPECT_EQ(t.acceleration_ned_mps2(), Vec3::Zero());
  EXPECT_TRUE(t.update(kDt, Vec3(1, 2, 3) + kDt * Vec3(0.5, -1, 2)));
  EXPECT_TRUE(t.valid());
  EXPECT_EQ(t.health().accepted, 2u);
}

TEST(MocapTracker, ExactOnConstantVelocityFromTheSecondSample) {
  // A constant-velocity trajectory is in the tracker's model with a = 0; the second sample sets
  // v to the first difference (exact for a line), and from then on the residual is zero.
  std::mt19937 rng(11);
  double worst_x = 0.0, worst_v = 0.0, worst_a = 0.0;
  for (double theta : {0.3, 0.5, 0.8, 0.95}) {
    for (int trial = 0; trial < 50; ++trial) {
      const Quadratic q = randomQuadratic(rng, false);
      MocapTrackerParams p;
      p.theta = theta;
      MocapTracker t(p);
      const double t0 = std::uniform_real_distribution<double>(0.0, 100.0)(rng);
      for (int k = 0; k < 240; ++k) {
        const double s = t0 + k * kDt;
        ASSERT_TRUE(t.update(s, q.pos(s)));
        if (k >= 1) {
          worst_x = std::max(worst_x, (t.position_ned_m() - q.pos(s)).norm());
          worst_v = std::max(worst_v, (t.velocity_ned_mps() - q.vel(s)).norm());
          worst_a = std::max(worst_a, t.acceleration_ned_mps2().norm());
        }
      }
    }
  }
  // Only rounding: positions ~100 m * eps, velocities ~ that / dt.
  EXPECT_LT(worst_x, 1e-9);
  EXPECT_LT(worst_v, 1e-6);
  EXPECT_LT(worst_a, 1e-3);
  std::printf("constant velocity, 120 Hz, theta 0.3..0.95, from sample 2: worst |x err| %.2e m, "
              "|v err| %.2e m/s, |a| %.2e m/s^2\n",
              worst_x, worst_v, worst_a);
}

TEST(MocapTracker, NoSteadyStateLagOnConstantAccelerationUnlikeFiniteDifference) {
  std::mt19937 rng(12);
  double worst_trk_v = 0.0, worst_trk_a = 0.0, worst_trk_x = 0.0, worst_fd_v = 0.0;
  double delay_fd = 0.0;
  for (int trial = 0; trial < 100; ++trial) {
    const Quadratic q = randomQuadratic(rng, true);
    MocapTracker trk;  // default theta 0.8
    FiniteDifferenceLowPass fd;  // tau 0.03 s
    double ev = 0, ea = 0, ex = 0, ef = 0;
    for (int k = 0; k < 360; ++k) {  // 3 s
      const double s = k * kDt;
      ASSERT_TRUE(trk.update(s, q.pos(s)));
      fd.update(s, q.pos(s));
      if (s >= 1.0) {  // after convergence (theta^120 k^2 ~ 1e-8)
        const double an = q.a.norm();
        ex = std::max(ex, (trk.position_ned_m() - q.pos(s)).norm() / an);
        ev = std::max(ev, (trk.velocity_ned_mps() - q.vel(s)).norm() / an);
        ea = std::max(ea, (trk.acceleration_ned_mps2() - q.a).norm() / an);
        ef = std::max(ef, (fd.velocity_ned_mps - q.vel(s)).norm() / an);
      }
    }
    worst_trk_x = std::max(worst_trk_x, ex);
    worst_trk_v = std::max(worst_trk_v, ev);
    worst_trk_a = std::max(worst_trk_a, ea);
    worst_fd_v = std::max(worst_fd_v, ef);
    delay_fd = fd.delay_s(kDt);
  }
  // The tracker: exact to rounding and the residual transient. The finite difference: the
  // velocity is the truth delayed by delay_s(), an error of |a| * delay_s() that does not decay.
  EXPECT_LT(worst_trk_x, 1e-8);
  EXPECT_LT(worst_trk_v, 1e-6);
  EXPECT_LT(worst_trk_a, 1e-4);
  EXPECT_NEAR(worst_fd_v, delay_fd, 1e-3);
  EXPECT_GT(worst_fd_v, 1e4 * worst_trk_v);
  std::printf("constant acceleration, 120 Hz, t >= 1 s, worst |v_hat - v(t)| / |a| [s]:\n"
              "  finite diff + low-pass (tau 0.03 s): %.4e (delay_s() = %.4f s)\n"
              "  alpha-beta-gamma tracker (theta 0.8): %.4e   (|x err|/|a| %.2e s^2, |a err|/|a| %.2e)\n",
              worst_fd_v, delay_fd, worst_trk_v, worst_trk_x, worst_trk_a);
}

TEST(MocapTracker, LatencyPredictionGivesTheTruthAtStampPlusLatency) {
  std::mt19937 rng(13);
  double worst_x = 0.0, worst_v = 0.0, worst_a = 0.0, worst_unpred = 0.0;
  for (double L : {0.005, 0.02, 0.1}) {
    for (int trial = 0; trial < 30; ++trial) {
      const Quadratic q = randomQuadratic(rng, true);
      MocapTrackerParams p;
      p.latency_s = L;
      MocapTracker t(p);
      for (int k = 0; k < 360; ++k) {
        const double s = k * kDt;
        ASSERT_TRUE(t.update(s, q.pos(s)));
        if (s >= 1.0) {
          const double an = q.a.norm();
          worst_x = std::max(worst_x, (t.position_ned_m() - q.pos(s + L)).norm() / an);
          worst_v = std::max(worst_v, (t.velocity_ned_mps() - q.vel(s + L)).norm() / an);
          worst_a = std::max(worst_a, (t.acceleration_ned_mps2() - q.a).norm() / an);
          worst_unpred = std::max(worst_unpred, (t.velocity_ned_mps() - q.vel(s)).norm() / an);
        }
      }
    }
  }
  EXPECT_LT(worst_x, 1e-7);
  EXPECT_LT(worst_v, 1e-6);
  EXPECT_LT(worst_a, 1e-4);
  // ...and the prediction is really there: against the stamp-time truth it is off by ~L.
  EXPECT_GT(worst_unpred, 0.004);
  std::printf("latency 5/20/100 ms, constant acceleration: worst error / |a| vs truth at stamp + L: "
              "x %.2e s^2, v %.2e s, a %.2e; vs truth at stamp: v %.4f s\n",
              worst_x, worst_v, worst_a, worst_unpred);
}

TEST(MocapTracker, VelocityNoiseRmsMatchesDerivedValue) {
  // 0.5 mm white position noise at 120 Hz on a constant-velocity trajectory.
  const double fd_noise = FiniteDifferenceLowPass{}.noise_mps(kDt, kMocapNoise_m);  // the same noise
  for (double theta : {0.5, 0.8}) {
    const double derived = derivedVelocityNoise(theta, kDt, kMocapNoise_m);
    MocapTrackerParams p;
    p.theta = theta;
    double sum_sq = 0.0;
    long n = 0;
    for (int seed = 0; seed < 4; ++seed) {
      MocapTracker t(p);
      std::mt19937_64 rng(100 + seed);
      std::normal_distribution<double> noise(0.0, kMocapNoise_m);
      const Vec3 v0(1.0, -0.5, 0.2);
      for (int k = 0; k < 30000; ++k) {
        const double s = k * kDt;
        const Vec3 z = v0 * s + Vec3(noise(rng), noise(rng), noise(rng));
        ASSERT_TRUE(t.update(s, z));
        if (k >= 600) {  // past the start-up transient
          sum_sq += (t.velocity_ned_mps() - v0).squaredNorm();
          n += 3;
        }
      }
    }
    const double rms = std::sqrt(sum_sq / n);
    std::printf("theta %.1f, sigma 0.5 mm, 120 Hz: velocity noise RMS per axis measured %.5f m/s, "
                "derived (Lyapunov) %.5f m/s; finite diff + low-pass (tau .03) %.4f m/s\n",
                theta, rms, derived, fd_noise);
    // ~350k correlated samples: the estimate of the RMS is within a few percent.
    EXPECT_NEAR(rms, derived, 0.08 * derived);
  }
  // More memory, less noise.
  EXPECT_LT(derivedVelocityNoise(0.8, kDt, kMocapNoise_m), derivedVelocityNoise(0.5, kDt, kMocapNoise_m));
}

TEST(MocapTracker, BadSamplesAreRejectedCountedAndChangeNothing) {
  std::mt19937 rng(14);
  const Quadratic q = randomQuadratic(rng, true);
  MocapTracker t, twin;  // twin sees only the good samples
  const double nan = std::numeric_limits<double>::quiet_NaN();
  const double inf = std::numeric_limits<double>::infinity();
  std::uint64_t expected_rejected = 0, expected_nonfinite = 0;
  for (int k = 0; k < 120; ++k) {
    const double s = k * kDt;
    ASSERT_TRUE(t.update(s, q.pos(s)));
    ASSERT_TRUE(twin.update(s, q.pos(s)));
    if (k % 10 == 5) {
      const Vec3 x = t.position_ned_m(), v = t.velocity_ned_mps(), a = t.acceleration_ned_mps2();
      const bool valid = t.valid();
      struct Bad {
        double stamp;
        Vec3 pos;
        bool nonfinite;
      };
      const Bad bads[] = {
          {s + kDt, Vec3(nan, 0, 0), true},        // NaN position
          {s + kDt, Vec3(0, inf, 0), true},        // Inf position
          {nan, q.pos(s + kDt), true},             // NaN stamp
          {s, q.pos(s) + Vec3(1, 1, 1), false},    // duplicate stamp
          {s - 0.5 * kDt, q.pos(s), false},        // out of order
          {s - 10.0, q.pos(s - 10.0), false},      // far out of order
      };
      for (const Bad& b : bads) {
        EXPECT_FALSE(t.update(b.stamp, b.pos));
        ++expected_rejected;
        if (b.nonfinite) ++expected_nonfinite;
        EXPECT_TRUE(sameBits(t.position_ned_m(), x));
        EXPECT_TRUE(sameBits(t.velocity_ned_mps(), v));
        EXPECT_TRUE(sameBits(t.acceleration_ned_mps2(), a));
        EXPECT_EQ(t.valid(), valid);
      }
    }
  }
  EXPECT_EQ(t.health().rejected(), expected_rejected);
  EXPECT_EQ(t.health().non_finite, expected_nonfinite);
  EXPECT_EQ(t.health().stale + t.health().malformed, expected_rejected - expected_nonfinite);
  EXPECT_EQ(t.health().accepted, 120u);
  EXPECT_EQ(t.reinitialisations(), 0u);
  // The rejected samples left no trace: the state equals the twin's bit for bit.
  EXPECT_TRUE(sameBits(t.position_ned_m(), twin.position_ned_m()));
  EXPECT_TRUE(sameBits(t.velocity_ned_mps(), twin.velocity_ned_mps()));
  EXPECT_TRUE(sameBits(t.acceleration_ned_mps2(), twin.acceleration_ned_mps2()));
  std::printf("bad samples: %llu rejected (%llu non-finite, %llu stale, %llu malformed), state "
              "identical to the clean twin\n",
              static_cast<unsigned long long>(t.health().rejected()),
              static_cast<unsigned long long>(t.health().non_finite),
              static_cast<unsigned long long>(t.health().stale),
              static_cast<unsigned long long>(t.health().malformed));
}

TEST(MocapTracker, LongGapReinitialises) {
  MocapTrackerParams p;
  p.max_gap_s = 0.1;
  MocapTracker t(p);
  const Vec3 v0(2.0, 0.0, -1.0);
  double s = 0.0;
  for (int k = 0; k < 60; ++k) {
    s = k * kDt;
    ASSERT_TRUE(t.update(s, v0 * s));
  }
  // A gap just under max_gap_s is bridged (a dropout of ~11 samples), still exact on a line.
  s += 0.095;
  ASSERT_TRUE(t.update(s, v0 * s));
  EXPECT_EQ(t.reinitialisations(), 0u);
  EXPECT_TRUE(t.valid());
  EXPECT_LT((t.velocity_ned_mps() - v0).norm(), 1e-9);
  // A longer gap: the state is stale; the tracker restarts from the new sample.
  s += 0.25;
  const Vec3 z(10.0, 20.0, -3.0);  // the vehicle is somewhere else now
  ASSERT_TRUE(t.update(s, z));
  EXPECT_EQ(t.reinitialisations(), 1u);
  EXPECT_FALSE(t.valid());
  EXPECT_EQ(t.position_ned_m(), z);
  EXPECT_EQ(t.velocity_ned_mps(), Vec3::Zero());
  EXPECT_EQ(t.acceleration_ned_mps2(), Vec3::Zero());
  // And tracks again from there on (new line through z).
  for (int k = 1; k <= 10; ++k) ASSERT_TRUE(t.update(s + k * kDt, z + v0 * (k * kDt)));
  EXPECT_TRUE(t.valid());
  EXPECT_LT((t.velocity_ned_mps() - v0).norm(), 1e-9);
  EXPECT_EQ(t.reinitialisations(), 1u);
  std::printf("gap 95 ms bridged, gap 250 ms re-initialised: reinitialisations = %llu\n",
              static_cast<unsigned long long>(t.reinitialisations()));
}

TEST(MocapTracker, OutputsStayFiniteAndBoundedUnderGlitches) {
  // Random glitches of up to 100 m: the clamps keep v and a within their limits, never NaN.
  std::mt19937 rng(15);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  MocapTracker t;
  for (int k = 0; k < 5000; ++k) {
    const double s = k * kDt;
    Vec3 z = Vec3(s, 0, 0);
    if (u(rng) < 0.05) z += randomVec3(rng, 100.0);
    ASSERT_TRUE(t.update(s, z));
    ASSERT_TRUE(allFinite(t.position_ned_m()));
    ASSERT_LE(t.velocity_ned_mps().norm(), t.params().max_speed_mps * (1 + 1e-12));
    ASSERT_LE(t.acceleration_ned_mps2().norm(), t.params().max_accel_mps2 * (1 + 1e-12));
  }
}
