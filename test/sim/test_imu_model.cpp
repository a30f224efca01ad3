// ImuModel (sim/imu_model.hpp): LIS344alh accelerometer (0.0039 g0 resolution, +-2 g0) and
// ADXRS610 gyros (0.586 deg/s, +-300 deg/s) of Section III-A, sampled at >= 500 Hz.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <limits>
#include <random>
#include <vector>

#include "core/test_support.hpp"
#include "swarm_teleop/sim/imu_model.hpp"

using swarm_teleop::core::kGravity_mps2;
using swarm_teleop::core::kPi;
using swarm_teleop::core::Vec3;
using swarm_teleop::core::testing::expectParamError;
using swarm_teleop::sim::ImuModel;
using swarm_teleop::sim::ImuParams;
using swarm_teleop::sim::ImuSample;
using swarm_teleop::sim::quantise;

namespace {

constexpr double kDeg = kPi / 180.0;
constexpr double kDt = 1.0 / 500.0;

ImuParams noiseless() {
  ImuParams p;
  p.accel_noise_std_mps2 = 0.0;
  p.accel_bias_std_mps2 = 0.0;
  p.gyro_noise_std_rps = 0.0;
  p.gyro_bias_std_rps = 0.0;
  return p;
}

// |x - r round(x / r)| <= 1e-12 max(|x|, r): x is an integer multiple of r.
bool isMultiple(double x, double r) {
  return std::abs(x - r * std::round(x / r)) <= 1e-12 * std::max(std::abs(x), r);
}

double Phi(double x) { return 0.5 * std::erfc(-x / std::sqrt(2.0)); }

// Exact mean and standard deviation of r * round(X / r) with X ~ N(mu, sigma^2) (far from the
// range limits), by summing the code probabilities. Quantisation makes the output std differ
// from sigma (about sqrt(sigma^2 + r^2/12) when sigma >~ r, not so when sigma < r).
void quantisedMoments(double mu, double sigma, double r, double* mean, double* std_dev) {
  const long lo = static_cast<long>(std::floor((mu - 12.0 * sigma) / r)) - 1;
  const long hi = static_cast<long>(std::ceil((mu + 12.0 * sigma) / r)) + 1;
  double m1 = 0.0, m2 = 0.0;
  for (long n = lo; n <= hi; ++n) {
    const double pn = Phi(((n + 0.5) * r - mu) / sigma) - Phi(((n - 0.5) * r - mu) / sigma);
    m1 += pn * n * r;
    m2 += pn * (n * r) * (n * r);
  }
  *mean = m1;
  *std_dev = std::sqrt(m2 - m1 * m1);
}

}  // namespace

TEST(ImuModel, ParamValidationNamesTheKey) {
  EXPECT_NO_THROW(ImuParams{}.validate());
  auto bad = [](auto mutate, const char* key) {
    ImuParams p;
    mutate(p);
    expectParamError([&] { p.validate(); }, key);
    expectParamError([&] { ImuModel m(p, 1); }, key);
  };
  bad([](ImuParams& p) { p.rate_hz = 100.0; }, "imu.rate_hz");
  bad([](ImuParams& p) { p.rate_hz = std::nan(""); }, "imu.rate_hz");
  bad([](ImuParams& p) { p.accel_resolution_mps2 = 0.0; }, "imu.accel_resolution_mps2");
  bad([](ImuParams& p) { p.accel_range_mps2 = -1.0; }, "imu.accel_range_mps2");
  bad([](ImuParams& p) { p.accel_range_mps2 = 0.01; }, "imu.accel_range_mps2");  // < 1 step
  bad([](ImuParams& p) { p.accel_noise_std_mps2 = -0.1; }, "imu.accel_noise_std_mps2");
  bad([](ImuParams& p) { p.accel_bias_std_mps2 = 6.0; }, "imu.accel_bias_std_mps2");
  bad([](ImuParams& p) { p.gyro_resolution_rps = 2.0; }, "imu.gyro_resolution_rps");
  bad([](ImuParams& p) { p.gyro_range_rps = 0.0; }, "imu.gyro_range_rps");
  bad([](ImuParams& p) { p.gyro_noise_std_rps = -1e-3; }, "imu.gyro_noise_std_rps");
  bad([](ImuParams& p) { p.gyro_bias_std_rps = 1.5; }, "imu.gyro_bias_std_rps");
  bad([](ImuParams& p) { p.gyro_bias_walk_rps_per_sqrt_s = -1.0; },
      "imu.gyro_bias_walk_rps_per_sqrt_s");
}

TEST(ImuModel, QuantiseRoundsHalfAwayFromZero) {
  EXPECT_EQ(quantise(2.5, 1.0), 3.0);
  EXPECT_EQ(quantise(-2.5, 1.0), -3.0);
  EXPECT_EQ(quantise(2.49, 1.0), 2.0);
  EXPECT_EQ(quantise(-2.49, 1.0), -2.0);
  EXPECT_EQ(quantise(0.0, 0.1), 0.0);
}

TEST(ImuModel, QuantisationIsExact) {
  // Noisy, biased default model: every output is an integer multiple of the resolution.
  const ImuParams p;
  ImuModel imu(p, 42);
  std::mt19937 rng(1);
  std::uniform_real_distribution<double> ua(-1.9 * kGravity_mps2, 1.9 * kGravity_mps2);
  std::uniform_real_distribution<double> uw(-290.0 * kDeg, 290.0 * kDeg);
  int bad_a = 0, bad_w = 0;
  for (int k = 0; k < 20000; ++k) {
    const ImuSample s = imu.measure(k * kDt, Vec3(ua(rng), ua(rng), ua(rng)),
                                    Vec3(uw(rng), uw(rng), uw(rng)));
    ASSERT_TRUE(s.valid);
    for (int i = 0; i < 3; ++i) {
      bad_a += !isMultiple(s.accel_body_mps2(i), p.accel_resolution_mps2);
      bad_w += !isMultiple(s.gyro_body_rps(i), p.gyro_resolution_rps);
    }
  }
  EXPECT_EQ(bad_a, 0);
  EXPECT_EQ(bad_w, 0);

  // Noise and bias 0: k r + 0.49 r -> k r, k r - 0.49 r -> k r, k r + 0.51 r -> (k + 1) r,
  // over every code k the range allows (both signs).
  const ImuParams q = noiseless();
  ImuModel exact(q, 7);
  const double ra = q.accel_resolution_mps2, rw = q.gyro_resolution_rps;
  double t = 0.0;
  int mismatches = 0, checked = 0;
  for (int k = -510; k <= 510; ++k) {
    const double kd = static_cast<double>(k);
    for (double frac : {0.49, -0.49, 0.51}) {
      const double expect_code = (frac > 0.5) ? kd + 1.0 : kd;
      const ImuSample s =
          exact.measure(t += kDt, Vec3::Constant(ra * (kd + frac)), Vec3::Constant(rw * (kd + frac)));
      for (int i = 0; i < 3; ++i) {
        mismatches += s.accel_body_mps2(i) != ra * expect_code;
        mismatches += s.gyro_body_rps(i) != rw * expect_code;
        checked += 2;
      }
      EXPECT_FALSE(s.accel_saturated);
      EXPECT_FALSE(s.gyro_saturated);
    }
  }
  EXPECT_EQ(mismatches, 0);
  std::printf("quantisation: %d noisy samples all on the grid; %d noiseless axis values exact "
              "(accel step %.6f m/s^2, gyro step %.6f rad/s)\n",
              20000, checked, ra, rw);
}

TEST(ImuModel, SaturatesAtRangeWithFlagsAndCounters) {
  const ImuParams p = noiseless();
  ImuModel imu(p, 3);
  const double g = kGravity_mps2;
  const double na = std::floor(p.accel_range_mps2 / p.accel_resolution_mps2);  // 512
  const double nw = std::floor(p.gyro_range_rps / p.gyro_resolution_rps);      // 511
  const double a_end = na * p.accel_resolution_mps2, w_end = nw * p.gyro_resolution_rps;

  ImuSample s = imu.measure(0.0, Vec3(0.0, 0.0, -g), Vec3(0.1, -0.2, 0.3));  // hover, in range
  EXPECT_FALSE(s.accel_saturated);
  EXPECT_FALSE(s.gyro_saturated);
  EXPECT_NEAR(s.accel_body_mps2.z(), -g, 0.5 * p.accel_resolution_mps2);

  s = imu.measure(kDt, Vec3(3.0 * g, -3.0 * g, 1.9 * g), Vec3(400 * kDeg, -350 * kDeg, 0.0));
  EXPECT_TRUE(s.accel_saturated);
  EXPECT_TRUE(s.gyro_saturated);
  EXPECT_EQ(s.accel_body_mps2.x(), a_end);
  EXPECT_EQ(s.accel_body_mps2.y(), -a_end);
  EXPECT_EQ(s.accel_body_mps2.z(), quantise(1.9 * g, p.accel_resolution_mps2));
  EXPECT_EQ(s.gyro_body_rps.x(), w_end);
  EXPECT_EQ(s.gyro_body_rps.y(), -w_end);
  EXPECT_EQ(s.gyro_body_rps.z(), 0.0);
  EXPECT_LE(a_end, p.accel_range_mps2);
  EXPECT_LE(w_end, p.gyro_range_rps);
  EXPECT_EQ(imu.accelSaturations(), 1u);
  EXPECT_EQ(imu.gyroSaturations(), 1u);

  // Exactly at the range counts as saturated; accel only -> only the accel counter moves.
  s = imu.measure(2 * kDt, Vec3(0.0, 0.0, -2.0 * g), Vec3::Zero());
  EXPECT_TRUE(s.accel_saturated);
  EXPECT_FALSE(s.gyro_saturated);
  EXPECT_EQ(s.accel_body_mps2.z(), -a_end);
  s = imu.measure(3 * kDt, Vec3::Zero(), Vec3(0.0, 0.0, 1e3));
  EXPECT_FALSE(s.accel_saturated);
  EXPECT_TRUE(s.gyro_saturated);
  EXPECT_EQ(s.gyro_body_rps.z(), w_end);
  EXPECT_EQ(imu.accelSaturations(), 2u);
  EXPECT_EQ(imu.gyroSaturations(), 2u);
  std::printf("end codes: accel +-%.0f steps = %.5f m/s^2 (%.4f g0, range 2 g0), gyro +-%.0f "
              "steps = %.3f deg/s (range 300)\n",
              na, a_end, a_end / g, nw, w_end / kDeg);
}

TEST(ImuModel, NoiseMeanAndStdMatchParams) {
  // 50000 samples of a constant truth. Expected moments are exact for the quantised Gaussian
  // (code probabilities), so the comparison holds even for the gyro, whose noise (0.003 rad/s)
  // is below its resolution (0.0102 rad/s). Tolerances: 5 sigma of the sample mean
  // (std / sqrt(N)) and of the sample std (std / sqrt(2 N), i.e. 1.6 % here).
  constexpr int kN = 50000;
  const ImuParams p;
  ImuModel imu(p, 2024);
  const Vec3 f_true(0.31, -0.57, -kGravity_mps2);
  const Vec3 w_true(0.0123, -0.0456, 0.2);
  Vec3 sa = Vec3::Zero(), sa2 = Vec3::Zero(), sw = Vec3::Zero(), sw2 = Vec3::Zero();
  for (int k = 0; k < kN; ++k) {
    const ImuSample s = imu.measure(k * kDt, f_true, w_true);
    sa += s.accel_body_mps2;
    sa2 += s.accel_body_mps2.cwiseProduct(s.accel_body_mps2);
    sw += s.gyro_body_rps;
    sw2 += s.gyro_body_rps.cwiseProduct(s.gyro_body_rps);
  }
  for (int i = 0; i < 3; ++i) {
    const double ma = sa(i) / kN, mw = sw(i) / kN;
    const double stda = std::sqrt(sa2(i) / kN - ma * ma), stdw = std::sqrt(sw2(i) / kN - mw * mw);
    double ea = 0.0, esa = 0.0, ew = 0.0, esw = 0.0;
    quantisedMoments(f_true(i) + imu.accelBias_mps2()(i), p.accel_noise_std_mps2,
                     p.accel_resolution_mps2, &ea, &esa);
    quantisedMoments(w_true(i) + imu.gyroBias_rps()(i), p.gyro_noise_std_rps,
                     p.gyro_resolution_rps, &ew, &esw);
    EXPECT_NEAR(ma, ea, 5.0 * esa / std::sqrt(kN)) << "accel axis " << i;
    EXPECT_NEAR(stda, esa, 5.0 * esa / std::sqrt(2.0 * kN)) << "accel axis " << i;
    EXPECT_NEAR(mw, ew, 5.0 * esw / std::sqrt(kN)) << "gyro axis " << i;
    EXPECT_NEAR(stdw, esw, 5.0 * esw / std::sqrt(2.0 * kN)) << "gyro axis " << i;
    std::printf("axis %d: accel std %.5f (exact quantised %.5f, raw param %.3f), mean - exact "
                "%+.1e; gyro std %.5f (exact quantised %.5f, raw param %.3f), mean - exact "
                "%+.1e\n",
                i, stda, esa, p.accel_noise_std_mps2, ma - ea, stdw, esw, p.gyro_noise_std_rps,
                mw - ew);
  }

  // With a negligible resolution the output std is the noise parameter itself.
  ImuParams fine = p;
  fine.accel_resolution_mps2 = 1e-7;
  fine.gyro_resolution_rps = 1e-7;
  ImuModel imu_fine(fine, 99);
  double a1 = 0, a2 = 0, w1 = 0, w2 = 0;
  for (int k = 0; k < kN; ++k) {
    const ImuSample s = imu_fine.measure(k * kDt, f_true, w_true);
    const double da = s.accel_body_mps2.x() - f_true.x() - imu_fine.accelBias_mps2().x();
    const double dw = s.gyro_body_rps.y() - w_true.y() - imu_fine.gyroBias_rps().y();
    a1 += da, a2 += da * da, w1 += dw, w2 += dw * dw;
  }
  const double sda = std::sqrt(a2 / kN - (a1 / kN) * (a1 / kN));
  const double sdw = std::sqrt(w2 / kN - (w1 / kN) * (w1 / kN));
  EXPECT_NEAR(a1 / kN, 0.0, 5.0 * fine.accel_noise_std_mps2 / std::sqrt(kN));
  EXPECT_NEAR(w1 / kN, 0.0, 5.0 * fine.gyro_noise_std_rps / std::sqrt(kN));
  EXPECT_NEAR(sda, fine.accel_noise_std_mps2, 5.0 * fine.accel_noise_std_mps2 / std::sqrt(2.0 * kN));
  EXPECT_NEAR(sdw, fine.gyro_noise_std_rps, 5.0 * fine.gyro_noise_std_rps / std::sqrt(2.0 * kN));
  std::printf("fine resolution: accel noise std %.5f (param %.5f), gyro noise std %.6f (param "
              "%.6f), N = %d\n",
              sda, fine.accel_noise_std_mps2, sdw, fine.gyro_noise_std_rps, kN);
}

TEST(ImuModel, TurnOnBiasSpreadOverSeeds) {
  constexpr int kSeeds = 4000;
  const ImuParams p;
  Vec3 ma = Vec3::Zero(), ma2 = Vec3::Zero(), mw = Vec3::Zero(), mw2 = Vec3::Zero();
  double cross = 0.0;  // accel x vs gyro x correlation (independent draws)
  for (int s = 0; s < kSeeds; ++s) {
    ImuModel imu(p, static_cast<std::uint64_t>(s) * 7919u + 1u);
    const Vec3 ba = imu.accelBias_mps2(), bw = imu.gyroBias_rps();
    ma += ba, ma2 += ba.cwiseProduct(ba), mw += bw, mw2 += bw.cwiseProduct(bw);
    cross += ba.x() * bw.x() / (p.accel_bias_std_mps2 * p.gyro_bias_std_rps);
  }
  for (int i = 0; i < 3; ++i) {
    const double sa = std::sqrt(ma2(i) / kSeeds - std::pow(ma(i) / kSeeds, 2));
    const double sw = std::sqrt(mw2(i) / kSeeds - std::pow(mw(i) / kSeeds, 2));
    EXPECT_NEAR(ma(i) / kSeeds, 0.0, 5.0 * p.accel_bias_std_mps2 / std::sqrt(kSeeds));
    EXPECT_NEAR(mw(i) / kSeeds, 0.0, 5.0 * p.gyro_bias_std_rps / std::sqrt(kSeeds));
    EXPECT_NEAR(sa, p.accel_bias_std_mps2, 5.0 * p.accel_bias_std_mps2 / std::sqrt(2.0 * kSeeds));
    EXPECT_NEAR(sw, p.gyro_bias_std_rps, 5.0 * p.gyro_bias_std_rps / std::sqrt(2.0 * kSeeds));
    std::printf("axis %d over %d seeds: accel bias std %.5f (param %.3f), gyro bias std %.6f "
                "(param %.4f)\n",
                i, kSeeds, sa, p.accel_bias_std_mps2, sw, p.gyro_bias_std_rps);
  }
  EXPECT_NEAR(cross / kSeeds, 0.0, 5.0 / std::sqrt(kSeeds));
}

TEST(ImuModel, GyroBiasRandomWalkVariance) {
  // b(T) - b(0) ~ N(0, walk^2 T) per axis whatever the step.
  ImuParams p;
  p.gyro_bias_walk_rps_per_sqrt_s = 0.01;
  constexpr int kSeeds = 1000;
  constexpr double kT = 1.0;
  double s2 = 0.0;
  for (int s = 0; s < kSeeds; ++s) {
    ImuModel imu(p, 1000u + s);
    const Vec3 b0 = imu.gyroBias_rps();
    for (int k = 0; k <= 500; ++k) imu.measure(k * kDt, Vec3(0, 0, -kGravity_mps2), Vec3::Zero());
    s2 += (imu.gyroBias_rps() - b0).squaredNorm();
  }
  const double std_meas = std::sqrt(s2 / (3.0 * kSeeds));
  const double std_exp = p.gyro_bias_walk_rps_per_sqrt_s * std::sqrt(kT);
  EXPECT_NEAR(std_meas, std_exp, 5.0 * std_exp / std::sqrt(2.0 * 3.0 * kSeeds));
  std::printf("gyro bias walk after %.1f s: std %.5f rad/s (expected %.5f)\n", kT, std_meas,
              std_exp);
}

TEST(ImuModel, DeterministicBySeed) {
  const ImuParams p;
  auto run = [&](std::uint64_t seed) {
    ImuModel imu(p, seed);
    std::vector<double> out;
    for (int k = 0; k < 2000; ++k) {
      const double t = k * kDt;
      const ImuSample s = imu.measure(t, Vec3(std::sin(t), 0.2, -kGravity_mps2),
                                      Vec3(0.1 * std::cos(3 * t), 0.0, 0.05));
      for (int i = 0; i < 3; ++i) out.push_back(s.accel_body_mps2(i));
      for (int i = 0; i < 3; ++i) out.push_back(s.gyro_body_rps(i));
    }
    return out;
  };
  const auto a = run(5), b = run(5), c = run(6);
  EXPECT_EQ(a, b);  // bit-identical
  int differing = 0;
  for (size_t i = 0; i < a.size(); ++i) differing += a[i] != c[i];
  EXPECT_GT(differing, static_cast<int>(a.size() / 2));
  std::printf("seed 5 vs 6: %d of %zu outputs differ; seed 5 vs 5: identical\n", differing,
              a.size());
}

TEST(ImuModel, NonFiniteTruthHoldsLastGoodSample) {
  const ImuParams p;
  ImuModel imu(p, 8);
  ImuModel ref(p, 8);
  const Vec3 f(0.1, 0.2, -kGravity_mps2), w(0.01, 0.02, 0.03);
  const ImuSample good = imu.measure(0.0, f, w);
  ref.measure(0.0, f, w);
  const double nan = std::numeric_limits<double>::quiet_NaN();
  const double inf = std::numeric_limits<double>::infinity();
  const ImuSample b1 = imu.measure(kDt, Vec3(nan, 0, 0), w);
  const ImuSample b2 = imu.measure(kDt, f, Vec3(0, inf, 0));
  const ImuSample b3 = imu.measure(nan, f, w);
  for (const ImuSample& b : {b1, b2, b3}) {
    EXPECT_FALSE(b.valid);
    EXPECT_EQ(b.accel_body_mps2, good.accel_body_mps2);
    EXPECT_EQ(b.gyro_body_rps, good.gyro_body_rps);
    EXPECT_EQ(b.seq, good.seq);
    EXPECT_EQ(b.stamp_s, good.stamp_s);
    EXPECT_TRUE(b.accel_body_mps2.allFinite() && b.gyro_body_rps.allFinite());
  }
  EXPECT_EQ(imu.health().non_finite, 3u);
  EXPECT_EQ(imu.health().accepted, 1u);
  // Rejections draw no random numbers: the next good sample equals the reference's.
  const ImuSample next = imu.measure(kDt, f, w), next_ref = ref.measure(kDt, f, w);
  EXPECT_TRUE(next.valid);
  EXPECT_EQ(next.seq, 2u);
  EXPECT_EQ(next.accel_body_mps2, next_ref.accel_body_mps2);
  EXPECT_EQ(next.gyro_body_rps, next_ref.gyro_body_rps);
}

TEST(ImuModel, TimeGoingBackwardsIsRejected) {
  ImuModel imu(ImuParams{}, 9);
  const Vec3 f(0.0, 0.0, -kGravity_mps2);
  const ImuSample s1 = imu.measure(1.0, f, Vec3::Zero());
  const ImuSample s2 = imu.measure(0.999, f, Vec3(0.5, 0.5, 0.5));
  EXPECT_TRUE(s1.valid);
  EXPECT_FALSE(s2.valid);
  EXPECT_EQ(s2.seq, s1.seq);
  EXPECT_EQ(s2.gyro_body_rps, s1.gyro_body_rps);
  EXPECT_EQ(imu.health().stale, 1u);
  const ImuSample s3 = imu.measure(1.0, f, Vec3::Zero());  // equal time is allowed
  EXPECT_TRUE(s3.valid);
  EXPECT_EQ(s3.seq, 2u);
}
