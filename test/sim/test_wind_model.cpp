// Tests of the wind disturbance (wind_model.hpp): mean force, "1 - cos" gusts, the exactly
// discretised Ornstein-Uhlenbeck turbulence (stationary std, correlation time, independence of
// dt), determinism by seed, validation and bad-dt handling.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <limits>
#include <vector>

#include "core/test_support.hpp"
#include "swarm_teleop/sim/wind_model.hpp"

using swarm_teleop::core::kPi;
using swarm_teleop::core::Vec3;
using swarm_teleop::core::testing::expectParamError;
using swarm_teleop::sim::DiscreteGust;
using swarm_teleop::sim::WindModel;
using swarm_teleop::sim::WindParams;

namespace {

double gustValue(double a, double t0, double T, double t) {  // independent reference
  if (t < t0 || t > t0 + T) return 0.0;
  return a * 0.5 * (1.0 - std::cos(2.0 * kPi * (t - t0) / T));
}

struct OuStats {
  double std_N = 0.0;        // pooled over the three axes
  double tau_s = 0.0;        // from the autocorrelation at lag = tau_true: -lag / ln(rho)
  double rho_two = 0.0;      // autocorrelation at lag 2 tau
  double cross_corr = 0.0;   // largest |correlation| between two axes at lag 0
};

// Runs the turbulence alone for duration_s at dt_s and measures its statistics, discarding
// the first 10 tau (the process starts at 0, not in its stationary law).
OuStats measureOu(double std_N, double tau_s, double dt_s, double duration_s,
                  std::uint64_t seed) {
  WindParams p;
  p.turbulence_std_N = std_N;
  p.turbulence_tau_s = tau_s;
  WindModel w(p, seed);
  const long warm = std::lround(10.0 * tau_s / dt_s);
  const long n = std::lround(duration_s / dt_s);
  for (long k = 0; k < warm; ++k) w.step(dt_s);
  std::vector<Vec3> g(static_cast<std::size_t>(n));
  for (long k = 0; k < n; ++k) g[static_cast<std::size_t>(k)] = w.step(dt_s);
  const auto acf = [&](long lag) {
    double s = 0.0, v = 0.0;
    for (long k = 0; k + lag < n; ++k) {
      s += g[k].dot(g[k + lag]);
    }
    for (long k = 0; k < n; ++k) v += g[k].squaredNorm();
    return (s / static_cast<double>(n - lag)) / (v / static_cast<double>(n));
  };
  OuStats st;
  double v = 0.0, xy = 0.0, yz = 0.0, zx = 0.0;
  for (const Vec3& x : g) {
    v += x.squaredNorm();
    xy += x(0) * x(1);
    yz += x(1) * x(2);
    zx += x(2) * x(0);
  }
  v /= 3.0 * n;
  st.std_N = std::sqrt(v);
  st.cross_corr = std::max({std::abs(xy), std::abs(yz), std::abs(zx)}) / (n * v);
  const long lag = std::lround(tau_s / dt_s);
  st.tau_s = -tau_s / std::log(acf(lag));
  st.rho_two = acf(2 * lag);
  return st;
}

}  // namespace

TEST(WindModel, MeanForceExactWhenTurbulenceOff) {
  WindParams p;
  p.mean_force_ned_N = Vec3(1.25, -2.5, 0.75);
  WindModel w(p, 7);
  EXPECT_EQ(w.force_ned_N(), p.mean_force_ned_N);  // before the first step
  for (int k = 0; k < 10000; ++k) {
    const Vec3& f = w.step(k % 2 ? 0.001 : 0.01);
    ASSERT_EQ(f, p.mean_force_ned_N) << "step " << k;
  }
  EXPECT_NEAR(w.time_s(), 5000 * 0.011, 1e-9);
  EXPECT_EQ(w.health().accepted, 10000u);
  EXPECT_EQ(w.health().rejected(), 0u);
}

TEST(WindModel, OneMinusCosGustShapeExactAndOverlappingGustsAdd) {
  WindParams p;
  p.mean_force_ned_N = Vec3(0.5, 0.0, -1.0);
  DiscreteGust g1;
  g1.start_s = 2.0;
  g1.duration_s = 1.0;
  g1.amplitude_ned_N = Vec3(4.0, -3.0, 2.0);
  DiscreteGust g2;
  g2.start_s = 2.25;
  g2.duration_s = 2.0;
  g2.amplitude_ned_N = Vec3(-1.0, 6.0, 0.0);
  p.gusts = {g1, g2};
  WindModel w(p, 1);
  WindParams only1 = p;
  only1.gusts = {g1};
  WindModel w1(only1, 1);

  // Single gust: zero at t0 and t0 + T, amplitude A at t0 + T/2, zero outside.
  EXPECT_EQ(w1.deterministicForce_ned_N(g1.start_s), p.mean_force_ned_N);
  EXPECT_EQ(w1.deterministicForce_ned_N(2.5), p.mean_force_ned_N + g1.amplitude_ned_N);
  EXPECT_LT((w1.deterministicForce_ned_N(3.0) - p.mean_force_ned_N).norm(), 1e-14);
  EXPECT_EQ(w1.deterministicForce_ned_N(1.999), p.mean_force_ned_N);
  EXPECT_EQ(w1.deterministicForce_ned_N(3.001), p.mean_force_ned_N);
  EXPECT_EQ(w1.deterministicForce_ned_N(0.0), p.mean_force_ned_N);
  EXPECT_EQ(w1.deterministicForce_ned_N(1e6), p.mean_force_ned_N);
  EXPECT_EQ(w1.deterministicForce_ned_N(std::nan("")), p.mean_force_ned_N);
  // Symmetry about the peak and the quarter points (A/2).
  const Vec3 q1 = w1.deterministicForce_ned_N(2.25) - p.mean_force_ned_N;
  const Vec3 q3 = w1.deterministicForce_ned_N(2.75) - p.mean_force_ned_N;
  EXPECT_LT((q1 - 0.5 * g1.amplitude_ned_N).norm(), 1e-14);
  EXPECT_LT((q3 - 0.5 * g1.amplitude_ned_N).norm(), 1e-14);

  // Both gusts: equals the sum of the two reference shapes everywhere on a fine grid.
  double worst = 0.0;
  for (int k = 0; k <= 60000; ++k) {
    const double t = k * 1e-4;
    Vec3 ref = p.mean_force_ned_N;
    for (int i = 0; i < 3; ++i) {
      ref(i) += gustValue(g1.amplitude_ned_N(i), g1.start_s, g1.duration_s, t) +
                gustValue(g2.amplitude_ned_N(i), g2.start_s, g2.duration_s, t);
    }
    worst = std::max(worst, (w.deterministicForce_ned_N(t) - ref).norm());
  }
  EXPECT_LT(worst, 1e-13);
  // In the overlap both contribute: at t = 2.5 gust 1 is at its peak, gust 2 at (1-cos(pi/4))/2.
  const Vec3 at = w.deterministicForce_ned_N(2.5) - p.mean_force_ned_N;
  const Vec3 expect = g1.amplitude_ned_N + g2.amplitude_ned_N * 0.5 * (1.0 - std::cos(kPi / 4));
  EXPECT_LT((at - expect).norm(), 1e-13);

  // step() returns the deterministic force at the new time when turbulence is off.
  double worst_step = 0.0;
  for (int k = 0; k < 6000; ++k) {
    const Vec3 f = w.step(0.001);
    worst_step = std::max(worst_step, (f - w.deterministicForce_ned_N(w.time_s())).norm());
  }
  EXPECT_EQ(worst_step, 0.0);
  std::printf("[wind] gust sum vs reference on 60001 points: max error %.3g N\n", worst);
}

// The turbulence's stationary std and correlation time match the parameters, at dt = 1 ms
// and 10 ms alike. tau is short on purpose (dt/tau = 0.2 at 10 ms): the exact discretisation
// has no dt bias, whereas an Euler step would bias the std by +5.4 % and the estimated tau by
// -10 %, far outside the tolerances below (5 standard errors, ~1 % and ~3 %).
TEST(WindModel, TurbulenceStatisticsMatchParamsAndDoNotDependOnDt) {
  const double std_N = 3.0, tau_s = 0.05, duration_s = 2000.0;
  // Standard errors (Bartlett's formula for an OU process observed over T = 3 axes x
  // duration): relative se of the sample variance sqrt(2 tau/T), of the std half of that;
  // se of rho(tau) = sqrt((1 - 3 e^-2) tau / T), and rel. se(tau_hat) = se(rho) / rho.
  const double T = 3.0 * duration_s;
  const double se_std_rel = 0.5 * std::sqrt(2.0 * tau_s / T);
  const double se_tau_rel = std::sqrt((1.0 - 3.0 * std::exp(-2.0)) * tau_s / T) / std::exp(-1.0);
  const OuStats a = measureOu(std_N, tau_s, 0.001, duration_s, 11);
  const OuStats b = measureOu(std_N, tau_s, 0.010, duration_s, 12);
  std::printf("[wind] OU target std %.3f N tau %.3f s; se: std %.2f %%, tau %.2f %%\n", std_N,
              tau_s, 100 * se_std_rel, 100 * se_tau_rel);
  for (const auto& [name, s] : {std::pair<const char*, OuStats>{"dt=1ms ", a}, {"dt=10ms", b}}) {
    std::printf("[wind] %s: std %.4f N (%+.2f %%), tau %.5f s (%+.2f %%), rho(2tau) %.4f "
                "(exp %.4f), max |cross corr| %.4f\n",
                name, s.std_N, 100 * (s.std_N / std_N - 1), s.tau_s, 100 * (s.tau_s / tau_s - 1),
                s.rho_two, std::exp(-2.0), s.cross_corr);
    EXPECT_NEAR(s.std_N / std_N, 1.0, 5.0 * se_std_rel) << name;
    EXPECT_NEAR(s.tau_s / tau_s, 1.0, 5.0 * se_tau_rel) << name;
    EXPECT_NEAR(s.rho_two, std::exp(-2.0), 0.02) << name;
    // Axes independent: se of a cross-correlation ~ sqrt(tau / duration) = 0.005.
    EXPECT_LT(s.cross_corr, 0.025) << name;
  }
  // Same statistics at both steps (independent runs: sqrt(2) x the single-run se).
  EXPECT_NEAR(a.std_N / b.std_N, 1.0, 5.0 * std::sqrt(2.0) * se_std_rel);
  EXPECT_NEAR(a.tau_s / b.tau_s, 1.0, 5.0 * std::sqrt(2.0) * se_tau_rel);
  std::printf("[wind] dt=1ms vs 10ms: std ratio %.4f, tau ratio %.4f\n", a.std_N / b.std_N,
              a.tau_s / b.tau_s);
}

TEST(WindModel, TurbulenceAddsToMeanAndGusts) {
  WindParams p;
  p.mean_force_ned_N = Vec3(1.0, 2.0, 3.0);
  p.turbulence_std_N = 1.5;
  p.turbulence_tau_s = 0.5;
  DiscreteGust g;
  g.start_s = 1.0;
  g.duration_s = 2.0;
  g.amplitude_ned_N = Vec3(0.0, 0.0, 5.0);
  p.gusts = {g};
  WindParams q = p;
  q.mean_force_ned_N.setZero();
  q.gusts.clear();
  WindModel full(p, 99), turb_only(q, 99);  // same seed => same turbulence
  double worst = 0.0;
  for (int k = 0; k < 5000; ++k) {
    const Vec3 f = full.step(0.001);
    const Vec3 t = turb_only.step(0.001);
    worst = std::max(worst, (f - (full.deterministicForce_ned_N(full.time_s()) + t)).norm());
  }
  EXPECT_LT(worst, 1e-14);
}

TEST(WindModel, DeterministicBySeed) {
  WindParams p;
  p.turbulence_std_N = 2.0;
  p.turbulence_tau_s = 0.3;
  WindModel a(p, 1234), b(p, 1234), c(p, 1235);
  int identical = 0, differ_c = 0;
  for (int k = 0; k < 20000; ++k) {
    const Vec3 fa = a.step(0.002), fb = b.step(0.002), fc = c.step(0.002);
    identical += (fa.array() == fb.array()).all() ? 1 : 0;  // bit-identical
    differ_c += (fa.array() != fc.array()).any() ? 1 : 0;
  }
  EXPECT_EQ(identical, 20000);
  EXPECT_EQ(differ_c, 20000);
  std::printf("[wind] same seed: %d/20000 steps bit-identical; other seed: %d/20000 differ\n",
              identical, differ_c);
}

TEST(WindModel, ValidationNamesTheKey) {
  const auto bad = [](auto edit, const char* key) {
    WindParams p;
    p.gusts.resize(3);
    edit(p);
    expectParamError([&] { p.validate(); }, key);
    expectParamError([&] { WindModel w(p, 1); }, key);
  };
  const double nan = std::numeric_limits<double>::quiet_NaN();
  bad([](WindParams& p) { p.mean_force_ned_N(1) = 60.0; }, "wind.mean_force_ned_N[1]");
  bad([&](WindParams& p) { p.mean_force_ned_N(2) = nan; }, "wind.mean_force_ned_N[2]");
  bad([](WindParams& p) { p.turbulence_std_N = -0.1; }, "wind.turbulence_std_N");
  bad([](WindParams& p) { p.turbulence_std_N = 20.5; }, "wind.turbulence_std_N");
  bad([](WindParams& p) { p.turbulence_tau_s = 0.0; }, "wind.turbulence_tau_s");
  bad([](WindParams& p) { p.turbulence_tau_s = 101.0; }, "wind.turbulence_tau_s");
  bad([](WindParams& p) { p.gusts[0].start_s = -1.0; }, "wind.gusts[0].start_s");
  bad([&](WindParams& p) { p.gusts[2].start_s = nan; }, "wind.gusts[2].start_s");
  bad([](WindParams& p) { p.gusts[1].duration_s = 0.0; }, "wind.gusts[1].duration_s");
  bad([](WindParams& p) { p.gusts[1].duration_s = 100.5; }, "wind.gusts[1].duration_s");
  bad([](WindParams& p) { p.gusts[2].amplitude_ned_N(0) = -51.0; },
      "wind.gusts[2].amplitude_ned_N[0]");
  // Edges are accepted.
  WindParams ok;
  ok.mean_force_ned_N = Vec3(50.0, -50.0, 0.0);
  ok.turbulence_std_N = 20.0;
  ok.turbulence_tau_s = 100.0;
  ok.gusts.resize(1);
  ok.gusts[0].duration_s = 100.0;
  EXPECT_NO_THROW(WindModel(ok, 1));
}

TEST(WindModel, BadDtRefusedCountedAndLastForceHeld) {
  WindParams p;
  p.turbulence_std_N = 1.0;
  WindModel w(p, 5);
  for (int k = 0; k < 10; ++k) w.step(0.01);
  const Vec3 last = w.force_ned_N();
  const double t = w.time_s();
  const double bad[] = {0.0, -0.01, 1.0001, std::nan(""),
                        std::numeric_limits<double>::infinity()};
  for (double dt : bad) {
    const Vec3& f = w.step(dt);
    EXPECT_EQ(f, last) << dt;
    EXPECT_EQ(w.time_s(), t) << dt;
  }
  EXPECT_EQ(w.health().out_of_range, 3u);
  EXPECT_EQ(w.health().non_finite, 2u);
  EXPECT_EQ(w.health().accepted, 10u);
  // The turbulence stream is untouched by refused steps: same as a run without them.
  WindModel ref(p, 5);
  for (int k = 0; k < 11; ++k) ref.step(0.01);
  EXPECT_EQ(w.step(0.01), ref.force_ned_N());
  EXPECT_NO_THROW(w.step(1.0));  // the upper edge is accepted
  EXPECT_EQ(w.health().accepted, 12u);
}
