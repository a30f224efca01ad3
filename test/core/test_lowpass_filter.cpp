// Tests of H[.] in eq. (14) (lowpass_filter.hpp).
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <random>

#include "swarm_teleop/core/lowpass_filter.hpp"

using namespace swarm_teleop::core;

namespace {
LowPassFilterParams randomParams(std::mt19937& rng, double zeta_lo, double zeta_hi) {
  std::uniform_real_distribution<double> lt(std::log(0.005), std::log(2.0));
  std::uniform_real_distribution<double> z(zeta_lo, zeta_hi);
  std::uniform_real_distribution<double> ldt(std::log(1e-4), std::log(0.05));
  LowPassFilterParams p;
  p.time_constant_s = std::exp(lt(rng));
  p.damping = z(rng);
  p.dt_s = std::exp(ldt(rng));
  return p;
}
}  // namespace

// Exact ZOH: Phi must equal exp(A dt) computed independently (Taylor series with scaling and
// squaring), for under-, critically and over-damped filters.
TEST(LowPassFilter, TransitionMatchesIndependentMatrixExponential) {
  std::mt19937 rng(11);
  double worst = 0.0;
  for (int n = 0; n < 2000; ++n) {
    const LowPassFilterParams p = randomParams(rng, 0.1, 5.0);
    const double wn = 1.0 / p.time_constant_s;
    Eigen::Matrix2d a;
    a << 0.0, 1.0, -wn * wn, -2.0 * p.damping * wn;
    Eigen::Matrix2d x = a * p.dt_s;
    int squarings = 0;
    while (x.norm() > 0.01) {
      x /= 2.0;
      ++squarings;
    }
    Eigen::Matrix2d e = Eigen::Matrix2d::Identity();
    Eigen::Matrix2d term = Eigen::Matrix2d::Identity();
    for (int k = 1; k < 20; ++k) {
      term = term * x / k;
      e += term;
    }
    for (int s = 0; s < squarings; ++s) e = e * e;
    const Eigen::Matrix2d phi = LowPassFilter3::transition(wn, p.damping, p.dt_s);
    const double err = (phi - e).norm() / std::max(1.0, e.norm());
    worst = std::max(worst, err);
    ASSERT_LT(err, 1e-9) << "tau=" << p.time_constant_s << " zeta=" << p.damping;
  }
  std::printf("[lowpass] worst |Phi - expm| / |expm| = %.3g over 2000 filters\n", worst);
}

TEST(LowPassFilter, UnityDcGain) {
  std::mt19937 rng(12);
  std::uniform_real_distribution<double> r(-5.0, 5.0);
  double worst = 0.0;
  for (int n = 0; n < 300; ++n) {
    LowPassFilter3 h(randomParams(rng, 0.3, 4.0));
    const Vec3 in(r(rng), r(rng), r(rng));
    // Fixed point: reset at the input value and step: must stay put.
    h.reset(in);
    for (int k = 0; k < 100; ++k) h.step(in);
    worst = std::max(worst, (h.output() - in).norm());
    ASSERT_LT((h.output() - in).norm(), 1e-12 * (1.0 + in.norm()));
    ASSERT_LT(h.derivative().norm(), 1e-9 * (1.0 + in.norm()) / h.params().dt_s);
    // From zero: converges to the input (60 time constants).
    h.reset();
    const int steps = static_cast<int>(60.0 * h.params().time_constant_s *
                                       std::max(1.0, h.params().damping * 2.0) / h.params().dt_s) + 10;
    for (int k = 0; k < steps && k < 2000000; ++k) h.step(in);
    ASSERT_LT((h.output() - in).norm(), 1e-8 * (1.0 + in.norm()));
  }
  std::printf("[lowpass] worst DC fixed-point error %.3g\n", worst);
}

TEST(LowPassFilter, CriticallyDampedStepResponseIsMonotoneWithoutOvershoot) {
  std::mt19937 rng(13);
  std::uniform_real_distribution<double> r(-3.0, 3.0);
  for (int n = 0; n < 300; ++n) {
    LowPassFilterParams p = randomParams(rng, 1.0, 1.0);
    if (n % 3 == 1) p.damping = 1.0 + 3.0 * (n % 7) / 7.0;  // also overdamped
    LowPassFilter3 h(p);
    const Vec3 in(r(rng), r(rng), r(rng));
    Vec3 prev = h.output();
    const int steps = std::min(200000, static_cast<int>(20.0 * p.time_constant_s / p.dt_s) + 20);
    for (int k = 0; k < steps; ++k) {
      h.step(in);
      for (int i = 0; i < 3; ++i) {
        // monotone towards the target, never beyond it
        ASSERT_GE((h.output()(i) - prev(i)) * in(i), -1e-15) << "k=" << k;
        ASSERT_LE(std::abs(h.output()(i)), std::abs(in(i)) * (1.0 + 1e-12) + 1e-300);
        // derivative has the sign of the step (non-negative impulse response)
        ASSERT_GE(h.derivative()(i) * in(i), -1e-12);
      }
      prev = h.output();
    }
  }
}

// BIBO: |u| <= ||g||_1 max|r| where g is the discrete impulse response of the ZOH system
// (taken from the filter itself); for zeta >= 1 that is 1 (no overshoot for any input).
TEST(LowPassFilter, BiboBoundedForRandomBoundedInput) {
  std::mt19937 rng(14);
  std::uniform_real_distribution<double> r(-1.0, 1.0);
  for (int n = 0; n < 100; ++n) {
    const LowPassFilterParams p = randomParams(rng, 0.15, 3.0);
    // ||g||_1 from the step response increments of a scalar axis.
    LowPassFilter3 s(p);
    double l1 = 0.0;
    double prev = 0.0;
    const int horizon = std::min(400000, static_cast<int>(80.0 * p.time_constant_s *
                                                         std::max(1.0, 1.0 / p.damping) *
                                                         std::max(1.0, p.damping * 2.0) / p.dt_s) + 50);
    for (int k = 0; k < horizon; ++k) {
      s.step(Vec3(1.0, 0.0, 0.0));
      l1 += std::abs(s.output()(0) - prev);
      prev = s.output()(0);
    }
    if (p.damping >= 1.0) {
      ASSERT_LT(l1, 1.0 + 1e-9);
    }
    LowPassFilter3 h(p);
    double peak = 0.0;
    const int steps = std::min(horizon, 20000);
    for (int k = 0; k < steps; ++k) {
      // random bounded input, held for random durations (including sign flips every step)
      const Vec3 in(r(rng), (k % 2 ? 1.0 : -1.0), r(rng) > 0 ? 1.0 : -1.0);
      h.step(in);
      peak = std::max(peak, h.output().cwiseAbs().maxCoeff());
      ASSERT_TRUE(h.output().allFinite());
    }
    ASSERT_LE(peak, l1 * 1.0 * (1.0 + 1e-9) + 1e-12) << "zeta=" << p.damping;
  }
}

// The derivative state is the exact derivative of the output: between two samples the
// trapezoid rule must hold to O(dt^3) (u''' bounded by ~wn^3 |input| for a step).
TEST(LowPassFilter, DerivativeMatchesFiniteDifferenceOfOutput) {
  std::mt19937 rng(15);
  std::uniform_real_distribution<double> r(-2.0, 2.0);
  double worst_rel = 0.0;
  for (int n = 0; n < 200; ++n) {
    LowPassFilterParams p = randomParams(rng, 0.5, 3.0);
    p.dt_s = p.time_constant_s / (20.0 + 200.0 * (n % 5));  // resolve the dynamics
    LowPassFilter3 h(p);
    const double wn = 1.0 / p.time_constant_s;
    Vec3 in(r(rng), r(rng), r(rng));
    for (int k = 0; k < 400; ++k) {
      if (k % 97 == 0) in = Vec3(r(rng), r(rng), r(rng));
      const Vec3 u0 = h.output();
      const Vec3 d0 = h.derivative();
      h.step(in);
      const Vec3 fd = (h.output() - u0) / p.dt_s;
      const Vec3 trap = 0.5 * (d0 + h.derivative());
      const double tol = 4.0 * std::pow(wn, 3) * p.dt_s * p.dt_s * (4.0 * 2.0) *
                             std::max(1.0, p.damping * p.damping) + 1e-12;
      const double err = (fd - trap).cwiseAbs().maxCoeff();
      worst_rel = std::max(worst_rel, err / (wn * 4.0));
      ASSERT_LT(err, tol) << "k=" << k;
    }
  }
  std::printf("[lowpass] worst |FD(u) - trapezoid(du)| / (wn |range|) = %.3g\n", worst_rel);
}

TEST(LowPassFilter, BadParametersThrowNamingTheKey) {
  auto expectKey = [](LowPassFilterParams p, const char* key) {
    try {
      LowPassFilter3 h(p);
      FAIL() << "no throw for " << key;
    } catch (const ParamError& e) {
      EXPECT_NE(std::string(e.what()).find(key), std::string::npos) << e.what();
    }
  };
  const double bad[] = {0.0, -1.0, std::nan(""), INFINITY, 1e9};
  for (double b : bad) {
    LowPassFilterParams p;
    p.time_constant_s = b;
    expectKey(p, "lowpass.time_constant_s");
    p = LowPassFilterParams{};
    p.damping = b;
    expectKey(p, "lowpass.damping");
    p = LowPassFilterParams{};
    p.dt_s = b;
    expectKey(p, "lowpass.dt_s");
  }
}

TEST(LowPassFilter, NonFiniteInputIsCountedAndHeld) {
  std::mt19937 rng(16);
  std::uniform_real_distribution<double> r(-1.0, 1.0);
  LowPassFilter3 h(LowPassFilterParams{});
  LowPassFilter3 ref(LowPassFilterParams{});
  std::uint64_t bad = 0;
  Vec3 good(0.3, -0.2, 0.1);
  for (int k = 0; k < 5000; ++k) {
    Vec3 in(r(rng), r(rng), r(rng));
    if (k % 7 == 3) {
      in(k % 3) = (k % 2) ? std::nan("") : -INFINITY;
      ++bad;
      ref.step(good);  // the reference sees the held input
    } else {
      good = in;
      ref.step(in);
    }
    h.step(in);
    ASSERT_TRUE(h.output().allFinite());
    ASSERT_TRUE(h.derivative().allFinite());
    ASSERT_EQ(h.output(), ref.output());
  }
  EXPECT_EQ(h.health().non_finite, bad);
  h.reset(Vec3(std::nan(""), 0, 0));
  EXPECT_EQ(h.health().non_finite, bad + 1);
  EXPECT_TRUE(h.output().allFinite());
}
