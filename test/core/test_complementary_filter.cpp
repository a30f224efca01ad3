// Complementary filter of Section III-B on synthetic IMU data with the paper's sensor
// characteristics (LIS344alh accelerometer 0.0039 g resolution, +-2 g; ADXRS610 gyros
// 0.586 deg/s resolution, +-300 deg/s), white noise and constant gyro bias.
#include <gtest/gtest.h>

#include <cstdio>
#include <random>

#include "swarm_teleop/core/complementary_filter.hpp"
#include "swarm_teleop/core/rotation.hpp"

using namespace swarm_teleop::core;

namespace {
constexpr double kDeg = kPi / 180.0;
constexpr double kDt = 0.002;  // 500 Hz

double quantise(double v, double res, double range) {
  return std::clamp(std::round(v / res) * res, -range, range);
}

struct ImuModel {
  double accel_noise_mps2 = 0.02 * kGravity_mps2;
  double gyro_noise_rps = 0.5 * kDeg;
  Vec3 gyro_bias_rps = Vec3::Zero();
  std::normal_distribution<double> n{0.0, 1.0};

  void sample(std::mt19937& rng, const Mat3& R, const Vec3& w, Vec3* gyro, Vec3* acc) {
    const Vec3 a_true = -kGravity_mps2 * (R.transpose() * Vec3::UnitZ());  // gravity only
    for (int i = 0; i < 3; ++i) {
      (*acc)(i) = quantise(a_true(i) + accel_noise_mps2 * n(rng), 0.0039 * kGravity_mps2,
                           2.0 * kGravity_mps2);
      (*gyro)(i) = quantise(w(i) + gyro_bias_rps(i) + gyro_noise_rps * n(rng), 0.586 * kDeg,
                            300.0 * kDeg);
    }
  }
};

// Smooth random attitude: each angle a sum of three sinusoids (amplitude <= 0.35 rad total).
struct SmoothTrajectory {
  double amp[3][3], freq[3][3], phase[3][3];
  explicit SmoothTrajectory(std::mt19937& rng) {
    std::uniform_real_distribution<double> a(0.0, 0.12), f(0.05, 0.8), ph(0.0, 2.0 * kPi);
    for (int i = 0; i < 3; ++i)
      for (int j = 0; j < 3; ++j) amp[i][j] = a(rng), freq[i][j] = f(rng), phase[i][j] = ph(rng);
  }
  void at(double t, Vec3* eta, Vec3* eta_dot) const {
    for (int i = 0; i < 3; ++i) {
      (*eta)(i) = 0.0, (*eta_dot)(i) = 0.0;
      for (int j = 0; j < 3; ++j) {
        const double om = 2.0 * kPi * freq[i][j];
        (*eta)(i) += amp[i][j] * std::sin(om * t + phase[i][j]);
        (*eta_dot)(i) += amp[i][j] * om * std::cos(om * t + phase[i][j]);
      }
    }
    (*eta)(2) *= 5.0, (*eta_dot)(2) *= 5.0;  // larger yaw excursions
  }
};

ComplementaryFilterParams defaultParams(double k) {
  ComplementaryFilterParams p;
  p.gain_k_per_s = k;
  p.dt_s = kDt;
  return p;
}

// Runs the filter along a random trajectory; returns RMS roll/pitch error [rad] after t_conv.
Vec2 runTrajectory(std::mt19937& rng, double k, const Vec3& bias, double nan_rate, double T,
                   ComplementaryFilter* cf_out = nullptr, int* n_bad = nullptr) {
  SmoothTrajectory traj(rng);
  ImuModel imu;
  imu.gyro_bias_rps = bias;
  ComplementaryFilter cf(defaultParams(k));
  cf.reset(0.4, -0.3);  // wrong start: must converge
  std::uniform_real_distribution<double> u(0.0, 1.0);
  const double t_conv = 6.0 / k;
  double se_r = 0.0, se_p = 0.0;
  int n = 0, bad = 0;
  for (double t = 0.0; t < T; t += kDt) {
    Vec3 eta, eta_dot, gyro, acc;
    traj.at(t + kDt, &eta, &eta_dot);  // the sample describes the end of the interval
    const Vec3 w = eulerRateMatrixInverse(eta) * eta_dot;
    imu.sample(rng, rotationFromEuler(eta), w, &gyro, &acc);
    if (u(rng) < nan_rate) {
      const double bad_v[3] = {std::nan(""), INFINITY, 1e6};
      (bad % 2 ? gyro : acc)(bad % 3) = bad_v[bad % 3];
      ++bad;
    }
    const RollPitchEstimate e = cf.update(gyro, acc);
    EXPECT_TRUE(std::isfinite(e.roll_rad) && std::isfinite(e.pitch_rad));
    if (t > t_conv) {
      se_r += std::pow(wrapAngle(e.roll_rad - eta(0)), 2);
      se_p += std::pow(e.pitch_rad - eta(1), 2);
      ++n;
    }
  }
  if (cf_out) *cf_out = cf;
  if (n_bad) *n_bad = bad;
  return Vec2(std::sqrt(se_r / n), std::sqrt(se_p / n));
}
}  // namespace

TEST(ComplementaryFilter, ExactDiscretisationMatchesClosedForm) {
  // w = (p, 0, 0) gives phi_dot = p exactly (T row 1), so the roll ODE is linear:
  // phi(t) = a + p/k + (phi0 - a - p/k) e^{-k t}.
  std::mt19937 rng(21);
  std::uniform_real_distribution<double> k_d(0.2, 20.0), a_d(-0.5, 0.5), p_d(-0.3, 0.3);
  for (int c = 0; c < 200; ++c) {
    const double k = k_d(rng), a = a_d(rng), p = p_d(rng), phi0 = a_d(rng);
    ComplementaryFilter cf(defaultParams(k));
    cf.reset(phi0, 0.0);
    const Vec3 acc = kGravity_mps2 * Vec3(0.0, -std::sin(a), -std::cos(a));  // a_phi = a
    const int steps = 700;
    for (int i = 0; i < steps; ++i) cf.update(Vec3(p, 0, 0), acc);
    const double t = steps * kDt;
    const double expect = a + p / k + (phi0 - a - p / k) * std::exp(-k * t);
    EXPECT_NEAR(cf.estimate().roll_rad, expect, 1e-9);
    EXPECT_NEAR(cf.estimate().pitch_rad, 0.0, 1e-12);
  }
}

TEST(ComplementaryFilter, ConvergesAndRmsErrorBoundedOnQuantisedNoisyImu) {
  // Error budget (k = 1/s): without noise the gyro quantisation (<= 0.293 deg/s, slowly
  // varying) could act as a bias of up to 0.29 deg and the accelerometer resolution
  // (0.0039 g = 0.22 deg) as a step; the 0.5 deg/s gyro and 0.02 g accelerometer noise dither
  // both, so they average out through the low-pass (white-noise share: sqrt(dt/2k) sigma_g
  // ~ 0.016 deg and sqrt(k dt/2) sigma_a ~ 0.036 deg). Measured worst ~0.05 deg; the bound
  // 0.2 deg keeps a 4x margin and still fails if either sensor path is mis-scaled.
  std::mt19937 rng(22);
  double worst = 0.0;
  for (int c = 0; c < 8; ++c) {
    const Vec2 rms = runTrajectory(rng, 1.0, Vec3::Zero(), 0.0, 30.0);
    worst = std::max(worst, rms.maxCoeff());
    EXPECT_LT(rms(0), 0.2 * kDeg);
    EXPECT_LT(rms(1), 0.2 * kDeg);
  }
  std::printf("cf RMS roll/pitch error (k=1/s, no bias), worst of 8 runs: %.3f deg\n",
              worst / kDeg);
}

TEST(ComplementaryFilter, ConvergesFromLargeInitialErrorAtRateK) {
  std::mt19937 rng(23);
  std::uniform_real_distribution<double> k_d(0.5, 5.0), e0(-0.6, 0.6);
  for (int c = 0; c < 30; ++c) {
    const double k = k_d(rng);
    ComplementaryFilter cf(defaultParams(k));
    const double r0 = 0.2, p0 = -0.1;
    cf.reset(r0 + e0(rng), p0 + e0(rng));
    ImuModel imu;
    const Mat3 R = rotationFromEuler(Vec3(r0, p0, 0.3));
    Vec3 gyro, acc;
    const int steps = static_cast<int>(6.0 / k / kDt);
    for (int i = 0; i < steps; ++i) {
      imu.sample(rng, R, Vec3::Zero(), &gyro, &acc);
      cf.update(gyro, acc);
    }
    // e^{-6} * 0.6 rad = 0.09 deg plus sensor effects.
    EXPECT_NEAR(cf.estimate().roll_rad, r0, 0.5 * kDeg);
    EXPECT_NEAR(cf.estimate().pitch_rad, p0, 0.5 * kDeg);
  }
}

TEST(ComplementaryFilter, GyroBiasGivesSteadyErrorBiasOverK) {
  // Level, static vehicle: 0 = b + k (a - x)  =>  x - a = b / k (roll from b_x, pitch from b_y).
  std::mt19937 rng(24);
  std::uniform_real_distribution<double> k_d(0.5, 4.0), b_d(-2.0 * kDeg, 2.0 * kDeg);
  for (int c = 0; c < 20; ++c) {
    const double k = k_d(rng);
    ImuModel imu;
    imu.gyro_bias_rps = Vec3(b_d(rng), b_d(rng), 0.0);
    ComplementaryFilter cf(defaultParams(k));
    Vec3 gyro, acc;
    double sum_r = 0.0, sum_p = 0.0;
    int n = 0;
    const int settle = static_cast<int>(8.0 / k / kDt), avg = 20000;
    for (int i = 0; i < settle + avg; ++i) {
      imu.sample(rng, Mat3::Identity(), Vec3::Zero(), &gyro, &acc);
      cf.update(gyro, acc);
      if (i >= settle) sum_r += cf.estimate().roll_rad, sum_p += cf.estimate().pitch_rad, ++n;
    }
    const Vec2 expect = imu.gyro_bias_rps.head<2>() / k;
    // Tolerance: 5 % + 0.03 deg (noise average, quantisation dither residue).
    EXPECT_NEAR(sum_r / n, expect(0), 0.05 * std::abs(expect(0)) + 0.03 * kDeg);
    EXPECT_NEAR(sum_p / n, expect(1), 0.05 * std::abs(expect(1)) + 0.03 * kDeg);
  }
}

TEST(ComplementaryFilter, RmsWithBiasOnTrajectoryNearBiasOverK) {
  std::mt19937 rng(25);
  const double k = 2.0, b = 1.0 * kDeg;
  const Vec2 rms = runTrajectory(rng, k, Vec3(b, -b, 0.5 * b), 0.0, 30.0);
  std::printf("cf RMS error with 1 deg/s bias, k=2/s: roll %.3f pitch %.3f deg (b/k = %.3f)\n",
              rms(0) / kDeg, rms(1) / kDeg, b / k / kDeg);
  EXPECT_GT(rms.minCoeff(), 0.6 * b / k);  // the bias really shows up ...
  EXPECT_LT(rms.maxCoeff(), 1.6 * b / k);  // ... and only as ~ b/k
}

TEST(ComplementaryFilter, BadSamplesRejectedCountedNeverNaN) {
  std::mt19937 rng(26);
  ComplementaryFilter cf(defaultParams(1.0));
  int n_bad = 0;
  const Vec2 rms = runTrajectory(rng, 1.0, Vec3::Zero(), 0.02, 30.0, &cf, &n_bad);
  EXPECT_GT(n_bad, 100);
  EXPECT_EQ(cf.health().rejected(), static_cast<std::uint64_t>(n_bad));
  EXPECT_GT(cf.health().non_finite, 0u);
  EXPECT_GT(cf.health().out_of_range, 0u);
  // Each held sample loses w dt of angle, recovered at rate k: measured ~0.11 deg at 2 % loss.
  EXPECT_LT(rms.maxCoeff(), 0.3 * kDeg);
  std::printf("cf with %d bad samples: RMS %.3f deg, rejected %llu\n", n_bad,
              rms.maxCoeff() / kDeg, static_cast<unsigned long long>(cf.health().rejected()));
  // A rejected sample holds the estimate exactly.
  const RollPitchEstimate before = cf.estimate();
  const RollPitchEstimate after = cf.update(Vec3(NAN, 0, 0), Vec3(0, 0, -kGravity_mps2));
  EXPECT_EQ(before.roll_rad, after.roll_rad);
  EXPECT_EQ(before.pitch_rad, after.pitch_rad);
  cf.reset(NAN, 0.0);
  EXPECT_EQ(cf.estimate().roll_rad, before.roll_rad);
}

TEST(ComplementaryFilter, AccelerometerDistrustedWhenAcceleratingOrClipped) {
  std::mt19937 rng(27);
  std::uniform_real_distribution<double> ang(-0.5, 0.5), mag(1.55, 1.95);
  ComplementaryFilter cf(defaultParams(5.0));
  for (int c = 0; c < 200; ++c) {
    cf.reset(0.1, -0.1);
    const double r = ang(rng), s = mag(rng);
    // Strong acceleration: ||a|| = s g, zero trust (dev > 0.5) -> gyro-only (w = 0: held).
    const Vec3 acc = s * kGravity_mps2 * Vec3(0.0, -std::sin(r), -std::cos(r));
    for (int i = 0; i < 100; ++i) cf.update(Vec3::Zero(), acc);
    EXPECT_NEAR(cf.estimate().roll_rad, 0.1, 1e-12);
    EXPECT_EQ(cf.lastAccelTrust(), 0.0);
    // A clipped axis (at the +-2 g range) also gets zero trust.
    EXPECT_EQ(cf.accelTrust(Vec3(2.0 * kGravity_mps2, 0.0, -0.3 * kGravity_mps2)), 0.0);
  }
  // Trust is 1 in the band, in (0, 1) between, monotone in the deviation.
  double prev = 1.0;
  for (double s = 1.0; s < 1.6; s += 0.01) {
    const double tr = cf.accelTrust(Vec3(0, 0, -s * kGravity_mps2));
    EXPECT_LE(tr, prev + 1e-12);
    EXPECT_GE(tr, 0.0);
    prev = tr;
  }
  EXPECT_EQ(cf.accelTrust(Vec3(0, 0, -kGravity_mps2)), 1.0);
}

TEST(ComplementaryFilter, CompensatedUpdateRecoversTiltDuringAcceleration) {
  // A thrust-only vehicle holding tilt eta while accelerating: f = R^T (x_ddot - g e3) with
  // x_ddot = g e3 - (rho/m) R e3, i.e. f = (0, 0, -rho/m). The paper's update() drifts to level;
  // updateCompensated() with the known x_ddot converges to the true tilt.
  std::mt19937 rng(29);
  std::uniform_real_distribution<double> ang(-0.4, 0.4), yaw(-kPi, kPi), thr(0.8, 1.3);
  for (int c = 0; c < 50; ++c) {
    const Vec3 eta(ang(rng), ang(rng), yaw(rng));
    const Mat3 R = rotationFromEuler(eta);
    const double rho_over_m = thr(rng) * kGravity_mps2;
    const Vec3 x_ddot = kGravity_mps2 * Vec3::UnitZ() - rho_over_m * (R * Vec3::UnitZ());
    const Vec3 f = R.transpose() * (x_ddot - kGravity_mps2 * Vec3::UnitZ());
    ComplementaryFilter paper(defaultParams(2.0)), comp(defaultParams(2.0));
    paper.reset(eta(0), eta(1));
    comp.reset(0.0, 0.0);
    for (int i = 0; i < 5000; ++i) {  // 10 s (the compensation uses the estimate: slower than e^{-kt})
      paper.update(Vec3::Zero(), f);
      comp.updateCompensated(Vec3::Zero(), f, x_ddot, eta(2));
    }
    EXPECT_NEAR(comp.estimate().roll_rad, eta(0), 1e-4);
    EXPECT_NEAR(comp.estimate().pitch_rad, eta(1), 1e-4);
    EXPECT_NEAR(paper.estimate().roll_rad, 0.0, 1e-3);  // the known limitation
  }
  ComplementaryFilter cf(defaultParams(1.0));
  cf.updateCompensated(Vec3::Zero(), Vec3(0, 0, -kGravity_mps2), Vec3(NAN, 0, 0), 0.0);
  cf.updateCompensated(Vec3::Zero(), Vec3(0, 0, -kGravity_mps2), Vec3::Zero(), INFINITY);
  cf.updateCompensated(Vec3::Zero(), Vec3(0, 0, -kGravity_mps2), Vec3(1e4, 0, 0), 0.0);
  EXPECT_EQ(cf.health().non_finite, 2u);
  EXPECT_EQ(cf.health().out_of_range, 1u);
  EXPECT_EQ(cf.health().accepted, 0u);
}

TEST(ComplementaryFilter, NearSingularityStaysFinite) {
  std::mt19937 rng(28);
  std::uniform_real_distribution<double> w(-10.0, 10.0), a(-19.0, 19.0);
  ComplementaryFilter cf(defaultParams(1.0));
  for (int i = 0; i < 20000; ++i) {
    if (i % 1000 == 0) cf.reset(w(rng), (i % 2000 ? 1.0 : -1.0) * (kPi / 2.0 - 1e-9));
    const RollPitchEstimate e = cf.update(Vec3(w(rng), w(rng), w(rng)), Vec3(a(rng), a(rng), a(rng)));
    ASSERT_TRUE(std::isfinite(e.roll_rad) && std::isfinite(e.pitch_rad));
    ASSERT_LE(std::abs(e.pitch_rad), kPi / 2.0);
    ASSERT_LE(std::abs(e.roll_rad), kPi);
  }
}

TEST(ComplementaryFilter, ParamErrorsNameTheKey) {
  auto expectKey = [](ComplementaryFilterParams p, const std::string& key) {
    try {
      ComplementaryFilter cf(p);
      ADD_FAILURE() << "no throw for " << key;
    } catch (const ParamError& e) {
      EXPECT_NE(std::string(e.what()).find(key), std::string::npos) << e.what();
    }
  };
  ComplementaryFilterParams p = defaultParams(1.0);
  for (double bad : {-1.0, 0.0, double(NAN), double(INFINITY), 1e3}) {
    ComplementaryFilterParams q = p;
    q.gain_k_per_s = bad;
    expectKey(q, "complementary_filter.gain_k_per_s");
    q = p;
    q.dt_s = bad;
    expectKey(q, "complementary_filter.dt_s");
  }
  ComplementaryFilterParams q = p;
  q.accel_trust_zero_dev = 0.05;
  expectKey(q, "complementary_filter.accel_trust_zero_dev");
  q = p;
  q.accel_saturation_mps2 = -2.0;
  expectKey(q, "complementary_filter.accel_saturation_mps2");
  q = p;
  q.max_rate_rps = NAN;
  expectKey(q, "complementary_filter.max_rate_rps");
}
