// PSPM (16): the exact projection onto the energy ellipsoid, E(k) >= 0 for any y(k) sequence,
// bad input and parameters. Closed-loop passivity: test_pspm_passivity.cpp; Theorem 1's steady
// states: test_pspm_steady_state.cpp.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <queue>
#include <random>
#include <vector>

#include "swarm_teleop/core/agent_sets.hpp"
#include "swarm_teleop/core/haptic_device_model.hpp"
#include "swarm_teleop/core/haptic_feedback.hpp"
#include "swarm_teleop/core/pspm.hpp"
#include "swarm_teleop/core/velocity_command.hpp"
#include "core/test_support.hpp"

using namespace swarm_teleop::core;
using swarm_teleop::core::testing::randomVec3;

namespace {
double halfK(const Vec3& v, const Vec3& k) { return 0.5 * (k.array() * v.array().square()).sum(); }

// Random diagonal K: isotropic, strongly non-isotropic (1e-3 .. 1e3 ratio) or with zeros.
Vec3 randomK(std::mt19937& rng, int kind) {
  std::uniform_real_distribution<double> u(0.0, 1.0);
  switch (kind % 4) {
    case 0: return Vec3::Constant(10.0 + 290.0 * u(rng));
    case 1: return Vec3(std::pow(10.0, -1.0 + 5.0 * u(rng)), std::pow(10.0, -1.0 + 5.0 * u(rng)),
                        std::pow(10.0, -1.0 + 5.0 * u(rng)));
    case 2: {
      Vec3 k(50.0 + 500.0 * u(rng), 0.5 + 5.0 * u(rng), 0.0);
      std::swap(k(static_cast<int>(rng() % 3)), k(2));
      return k;
    }
    default: {
      Vec3 k = Vec3::Zero();
      k(static_cast<int>(rng() % 3)) = 1.0 + 300.0 * u(rng);
      return k;
    }
  }
}
}  // namespace

// ------------------------------------------------------------------ the exact projection

TEST(Pspm, ProjectionIsOptimalAgainstBruteForce) {
  std::mt19937 rng(51);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  std::normal_distribution<double> g(0.0, 1.0);
  double worst_gain = -1e300, worst_feas = 0.0, worst_kkt = 0.0;
  int projected = 0;
  for (int n = 0; n < 3000; ++n) {
    const Vec3 k = randomK(rng, n);
    const Vec3 q = randomVec3(rng, 0.06);
    const double scale = std::pow(10.0, -3.0 + 6.0 * u(rng));  // |y - q| from 1 mm to 1 km
    const Vec3 y = q + scale * Vec3(g(rng), g(rng), g(rng));
    const double c = (n % 50 == 0) ? 0.0 : std::pow(10.0, -4.0 + 4.0 * u(rng));
    double mu = -1.0;
    const Vec3 yb = Pspm::project(q, y, k, c, &mu);
    ASSERT_TRUE(yb.allFinite());
    const double f = halfK(yb - q, k);
    const double feas = (f - c) / std::max(c, 1e-300);
    worst_feas = std::max(worst_feas, c > 0 ? feas : f);
    ASSERT_LE(f, c * (1.0 + 1e-12) + 1e-300) << "infeasible ybar";
    if (halfK(y - q, k) <= c) {
      ASSERT_EQ(yb, y);  // bit-exact when y(k) satisfies the constraint
      ASSERT_EQ(mu, 0.0);
      continue;
    }
    ++projected;
    for (int i = 0; i < 3; ++i) {
      if (k(i) == 0.0) {
        ASSERT_EQ(yb(i), y(i));  // unconstrained axis
      }
    }
    // KKT: ybar - q = (I + mu K)^-1 (y - q) with the constraint active.
    if (std::isfinite(mu) && c > 0.0) {
      const Vec3 z = ((y - q).array() / (1.0 + mu * k.array())).matrix();
      const double kkt = (yb - q - z).norm() / std::max(1e-300, z.norm());
      worst_kkt = std::max(worst_kkt, kkt);
      ASSERT_LT(kkt, 1e-12);
      ASSERT_NEAR(f, c, 1e-12 * c);
    }
    // Brute force: random feasible points (inside the ellipsoid, anywhere on k_i = 0 axes)
    // and points on the boundary near ybar: none is closer to y.
    const double best = (y - yb).norm();
    for (int s = 0; s < 1500; ++s) {
      Vec3 z;
      if (s % 2 == 0) {
        Vec3 dir(g(rng), g(rng), g(rng));
        dir.normalize();
        const double r = std::cbrt(u(rng));  // uniform in the ball
        for (int i = 0; i < 3; ++i) {
          z(i) = (k(i) > 0.0) ? r * dir(i) * std::sqrt(2.0 * c / k(i))
                              : (y(i) - q(i)) + scale * g(rng);
        }
      } else {  // boundary points near the optimum: perturb, then rescale radially
        z = (yb - q) + (yb - q).norm() * std::pow(10.0, -6.0 * u(rng)) *
                           Vec3(g(rng), g(rng), g(rng));
        const double fz = halfK(z, k);
        if (fz > 0.0) {
          const double sc = std::sqrt(c / fz);
          for (int i = 0; i < 3; ++i) {
            if (k(i) > 0.0) z(i) *= sc;
          }
        }
      }
      if (halfK(z, k) > c) continue;  // rounding: keep only strictly feasible samples
      const double d = (y - (q + z)).norm();
      worst_gain = std::max(worst_gain, (best - d) / best);
      ASSERT_GE(d, best * (1.0 - 1e-12)) << "a feasible point is closer than ybar";
    }
  }
  EXPECT_GT(projected, 1500);
  std::printf("[pspm] %d projections; worst feasibility excess %.2g (rel), worst KKT %.2g, "
              "best brute-force improvement %.2g (rel, <= 0 means none)\n",
              projected, worst_feas, worst_kkt, worst_gain);
}

// ------------------------------------------------------------------ random sequences

// Random y(k) (huge jumps up to 1e3 m), random t_k spacing (zero, regular, very long gaps),
// random device motion q(t) sampled at 2.5 kHz, random K (non-isotropic, zeros), B, E0, E_max:
// E(k) >= 0 (raw, to rounding), E(k) <= E_max, ybar == y(k) exactly iff feasible, the
// constraint recomputed independently from the test's own D_min, and the energy ledger.
TEST(Pspm, EnergyReservoirNeverNegativeForRandomSequences) {
  std::mt19937 rng(52);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  std::normal_distribution<double> g(0.0, 1.0);
  double min_raw = 1e300, worst_ledger = 0.0;
  std::uint64_t n_updates = 0, n_mod = 0, n_pass = 0;
  const double dt = 1.0 / 2500.0;
  for (int n = 0; n < 2000; ++n) {
    PspmParams p;
    p.K_Npm = randomK(rng, n);
    p.B_Nspm = Vec3(0.1 + 10 * u(rng), 0.1 + 10 * u(rng), 0.1 + 10 * u(rng));
    p.Kf_Npm = (n % 3 == 0) ? Vec3(20 * u(rng), 20 * u(rng), 0.0) : Vec3::Zero();
    p.E_max_J = std::pow(10.0, -2.0 + 3.0 * u(rng));
    p.E0_J = p.E_max_J * u(rng) * (n % 5 == 0 ? 0.0 : 1.0);
    p.zoh_compensation = (n % 2 == 1);
    Pspm pspm(p);
    double t = 10.0 * u(rng);
    Vec3 q = randomVec3(rng, 0.06);
    Vec3 v = randomVec3(rng, 0.5);
    pspm.reset(t, q, randomVec3(rng, 0.05));
    Vec3 qmax = q, qmin = q;
    double t_prev = t;
    for (int k = 0; k < 40; ++k) {
      // gap: 0 (same tick), one tick, typical 20 ms, or very long (up to 100 s).
      const double r = u(rng);
      const int ticks = r < 0.15 ? 0 : r < 0.3 ? 1 : r < 0.9 ? static_cast<int>(1 + 100 * u(rng))
                                                             : static_cast<int>(2500 * 100 * u(rng));
      if (ticks > 2000) {  // long gap: device at rest (no samples needed to be exact)
        t += ticks * dt;
        v.setZero();
        pspm.sample(t, q);
      } else {
        for (int s = 0; s < ticks; ++s) {
          t += dt;
          v += dt * (randomVec3(rng, 20.0) - 5.0 * q);
          q += dt * v;
          pspm.sample(t, q);
          qmax = qmax.cwiseMax(q);
          qmin = qmin.cwiseMin(q);
        }
      }
      const double jump = (u(rng) < 0.3) ? 1e3 : (u(rng) < 0.5 ? 1.0 : 0.05);
      const Vec3 y = (u(rng) < 0.2) ? pspm.ybar_m() : Vec3(jump * g(rng), jump * g(rng), jump * g(rng));
      const double e_before = pspm.E_J();
      const Vec3 yb_before = pspm.ybar_m();
      const double interval = t - t_prev;
      const double dmin = interval > 0.0 ? (p.B_Nspm.array() * (qmax - qmin).array().square()).sum() / interval : 0.0;
      const PspmUpdate res = pspm.update(t, q, y);
      ASSERT_NE(res, PspmUpdate::kRejected);
      ++n_updates;
      const double raw = pspm.energy().last_raw_E_J;
      min_raw = std::min(min_raw, raw / std::max(1.0, e_before + dmin));
      ASSERT_GE(raw, -1e-12 * std::max(1.0, e_before + dmin));
      ASSERT_GE(pspm.E_J(), 0.0);
      ASSERT_LE(pspm.E_J(), p.E_max_J);
      ASSERT_TRUE(pspm.ybar_m().allFinite());
      EXPECT_NEAR(pspm.energy().last_D_min_J, dmin, 1e-9 * (1.0 + dmin));
      // Independent constraint check (without compensation the budget is known here).
      if (!p.zoh_compensation) {
        const double budget = halfK(q - yb_before, p.K_Npm) + e_before + dmin;
        const bool feasible = halfK(q - y, p.K_Npm) <= budget * (1.0 - 1e-12);
        if (feasible) {
          ASSERT_EQ(res, PspmUpdate::kPassThrough);
          ASSERT_EQ(pspm.ybar_m(), y);
        }
        if (halfK(q - y, p.K_Npm) > budget * (1.0 + 1e-12)) {
          ASSERT_EQ(res, PspmUpdate::kModulated);
        }
        // never farther from y than holding the old ybar (which is feasible)
        ASSERT_LE((pspm.ybar_m() - y).norm(), (yb_before - y).norm() * (1 + 1e-12) + 1e-15);
      }
      (res == PspmUpdate::kModulated ? n_mod : n_pass)++;
      const auto& b = pspm.energy();
      const double ledger = b.E0_J + b.harvested_J - b.jumps_J - b.discarded_J + b.rounding_J;
      const double scale = 1.0 + b.harvested_J + std::abs(b.jumps_J) + b.discarded_J;
      worst_ledger = std::max(worst_ledger, std::abs(ledger - pspm.E_J()) / scale);
      ASSERT_NEAR(ledger, pspm.E_J(), 1e-9 * scale);
      qmax = qmin = q;
      t_prev = t;
    }
  }
  EXPECT_GT(n_mod, 10000u);
  EXPECT_GT(n_pass, 10000u);
  std::printf("[pspm] %llu updates (%llu modulated, %llu pass-through): min raw E(k) %.3g "
              "(relative), worst ledger error %.2g\n",
              static_cast<unsigned long long>(n_updates), static_cast<unsigned long long>(n_mod),
              static_cast<unsigned long long>(n_pass), min_raw, worst_ledger);
}

// ------------------------------------------------------------------ bad input

TEST(Pspm, BadInputIsCountedAndHeldNeverNaN) {
  Pspm pspm(PspmParams{});
  const double nan = std::nan("");
  pspm.reset(0.0, Vec3::Zero(), Vec3(0.01, 0, 0));
  ASSERT_EQ(pspm.update(0.01, Vec3::Zero(), Vec3(0.02, 0, 0)), PspmUpdate::kPassThrough);
  const Vec3 yb = pspm.ybar_m();
  const double e = pspm.E_J();
  EXPECT_EQ(pspm.update(0.02, Vec3::Zero(), Vec3(nan, 0, 0)), PspmUpdate::kRejected);
  EXPECT_EQ(pspm.update(0.02, Vec3(0, INFINITY, 0), Vec3::Zero()), PspmUpdate::kRejected);
  EXPECT_EQ(pspm.update(nan, Vec3::Zero(), Vec3::Zero()), PspmUpdate::kRejected);
  EXPECT_EQ(pspm.update(0.005, Vec3::Zero(), Vec3::Zero()), PspmUpdate::kRejected);  // backwards
  EXPECT_EQ(pspm.update(0.02, Vec3::Zero(), Vec3(1e7, 0, 0)), PspmUpdate::kRejected);
  EXPECT_FALSE(pspm.sample(0.02, Vec3(nan, 0, 0)));
  EXPECT_FALSE(pspm.sample(0.0, Vec3::Zero()));
  EXPECT_EQ(pspm.ybar_m(), yb);
  EXPECT_EQ(pspm.E_J(), e);
  EXPECT_EQ(pspm.health().non_finite, 3u);
  EXPECT_EQ(pspm.health().malformed, 1u);
  EXPECT_EQ(pspm.health().out_of_range, 3u);
  EXPECT_EQ(pspm.force_N(Vec3(nan, 0, 0), Vec3::Zero()), Vec3::Zero());
  EXPECT_EQ(pspm.health().non_finite, 4u);
  // Two updates at the same t_k: D_min = 0, no division by zero.
  ASSERT_NE(pspm.update(0.03, Vec3(0.01, 0, 0), Vec3(5, 5, 5)), PspmUpdate::kRejected);
  ASSERT_NE(pspm.update(0.03, Vec3(0.01, 0, 0), Vec3(-5, 5, 5)), PspmUpdate::kRejected);
  EXPECT_EQ(pspm.energy().last_D_min_J, 0.0);
  EXPECT_TRUE(pspm.ybar_m().allFinite());
  EXPECT_TRUE(std::isfinite(pspm.E_J()));
  // Denormal interval with motion: harvest defined (finite or 0), never inf/NaN.
  ASSERT_NE(pspm.update(0.03 + 1e-310, Vec3(0.05, 0, 0), Vec3(1, 1, 1)), PspmUpdate::kRejected);
  EXPECT_TRUE(std::isfinite(pspm.E_J()));
  EXPECT_LE(pspm.E_J(), pspm.params().E_max_J);
}

TEST(Pspm, BadParametersThrowNamingTheKey) {
  auto expectKey = [](const PspmParams& p, const char* key) {
    try {
      Pspm x(p);
      FAIL() << key;
    } catch (const ParamError& e) {
      EXPECT_NE(std::string(e.what()).find(key), std::string::npos) << e.what();
    }
  };
  const double nan = std::nan("");
  for (double b : {0.0, -1.0, nan, static_cast<double>(INFINITY)}) {
    PspmParams p;
    p.B_Nspm(2) = b;
    expectKey(p, "pspm.B[2]");
    if (b != 0.0) {
      p = PspmParams{};
      p.K_Npm(0) = b;
      expectKey(p, "pspm.K[0]");
      p = PspmParams{};
      p.Kf_Npm(1) = b;
      expectKey(p, "pspm.K_f[1]");
      p = PspmParams{};
      p.E0_J = b;
      expectKey(p, "pspm.E0");
    }
    p = PspmParams{};
    p.E_max_J = b;
    expectKey(p, "pspm.E_max");
  }
  PspmParams p;
  p.E0_J = 2.0;  // > E_max
  expectKey(p, "pspm.E0");
}
