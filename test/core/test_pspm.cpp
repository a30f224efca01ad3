// Tests of PSPM and the master control (16) (pspm.hpp), with the device model (3), the
// aggregator (15) and the velocity command (14): E(k) >= 0, exact optimality of ybar,
// master passivity (17) in closed loop over an imperfect network, Theorem 1 point 2.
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

using namespace swarm_teleop::core;

namespace {
Vec3 rnd(std::mt19937& rng, double a) {
  std::uniform_real_distribution<double> u(-a, a);
  return Vec3(u(rng), u(rng), u(rng));
}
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
    const Vec3 q = rnd(rng, 0.06);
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
    Vec3 q = rnd(rng, 0.06);
    Vec3 v = rnd(rng, 0.5);
    pspm.reset(t, q, rnd(rng, 0.05));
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
          v += dt * (rnd(rng, 20.0) - 5.0 * q);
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

// ------------------------------------------------------------------ closed-loop passivity

namespace {
enum class Human { kSpringDamperMovingTarget, kRandomForce, kAbsorbing };

struct LoopConfig {
  unsigned seed = 1;
  Human human = Human::kSpringDamperMovingTarget;
  bool use_pspm = true;
  bool zoh_compensation = false;
  bool adversarial_y = false;   // y(k) = q + 0.05 sign(q_dot): pumps energy if unpassified
  double force_limit_N = 1e4;   // (17) is about the unsaturated law (16)
  double duration_s = 8.0;
};

struct LoopResult {
  double d2 = 0.0;          // kappa(0) + P(0) + E(0)
  double min_margin = 0.0;  // min_t [int_0^t f^T q_dot + d2]
  double work = 0.0;        // int_0^T f^T q_dot
  double zoh_gen = 0.0;     // sum ||dq||^2_{K+K_f}/2: exact sampled-data spring leak
  double min_E = 1e300;
  std::uint64_t updates = 0, modulated = 0, saturations = 0, dropped = 0;
};

struct Packet {
  double t_arrive;
  HapticFeedbackSample s;
  bool operator<(const Packet& o) const { return t_arrive > o.t_arrive; }  // min-heap
};

// Master at 2.5 kHz: device (3) + PSPM (16) with ZOH; N = 4 UAVs send (x_dot_i, u^o_i) at
// 50 Hz over a network with 5-80 ms random delay (so reordering), 20 % loss, 10 % duplicates;
// the aggregator forms y(k) (eq. (15)) whenever new data arrived.
LoopResult runMasterLoop(const LoopConfig& cfg) {
  std::mt19937 rng(cfg.seed);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  const double dt = 1.0 / 2500.0;
  PspmParams pp;
  pp.K_Npm = Vec3(50 + 150 * u(rng), 50 + 150 * u(rng), 50 + 150 * u(rng));
  if (cfg.seed % 3 == 0) pp.K_Npm(1) = 5.0;  // strongly non-isotropic
  pp.B_Nspm = Vec3(2 + 3 * u(rng), 2 + 3 * u(rng), 2 + 3 * u(rng));
  pp.Kf_Npm = (cfg.seed % 2) ? Vec3::Zero() : Vec3(10 * u(rng), 0.0, 10 * u(rng));
  pp.E0_J = 0.5;
  pp.E_max_J = 1.0;
  pp.zoh_compensation = cfg.zoh_compensation;
  Pspm pspm(pp);
  HapticDeviceParams dp;
  dp.force_limit_N = cfg.force_limit_N;
  HapticDeviceModel dev(dp);
  const int N = 4;
  HapticFeedbackParams fp;
  fp.num_agents = N;
  fp.stale_timeout_s = 0.3;
  HapticFeedbackAggregator agg(fp);
  AgentSets sets(N);

  dev.setState(rnd(rng, 0.04), rnd(rng, 0.2));
  pspm.reset(0.0, dev.q_m(), Vec3::Zero());
  Vec3 ybar_direct = Vec3::Zero();  // used when use_pspm == false

  LoopResult r;
  r.d2 = dev.kineticEnergy_J() + pspm.potential_J(dev.q_m()) + pp.E0_J;
  double W = 0.0;
  r.min_margin = r.d2;

  std::priority_queue<Packet> net;
  std::vector<std::uint64_t> seq(N, 0);
  std::vector<Vec3> vel(N, Vec3::Zero());
  Vec3 target = rnd(rng, 0.05);
  Vec3 f_rand = rnd(rng, 6.0);
  const double k_h = 20 + 180 * u(rng), b_h = 0.5 + 4.5 * u(rng);
  const int steps = static_cast<int>(cfg.duration_s / dt);
  const Vec3 kkf = pp.K_Npm + pp.Kf_Npm;
  for (int j = 0; j < steps; ++j) {
    const double t = j * dt;
    const Vec3 q = dev.q_m(), qd = dev.qdot_mps();
    // UAV side: each UAV sends at 50 Hz, staggered.
    if (!cfg.adversarial_y && j % 50 == 0) {
      for (int i = 0; i < N; ++i) {
        vel[i] += rnd(rng, 0.5);
        if (u(rng) < 0.05) vel[i] = rnd(rng, 90.0);  // huge jumps (y up to ~4.5 m)
        vel[i] = vel[i].cwiseMax(-99.0).cwiseMin(99.0);
        HapticFeedbackSample s{i + 1, ++seq[i], vel[i], rnd(rng, 2.0)};
        if (u(rng) < 0.2) continue;  // lost
        const int copies = u(rng) < 0.1 ? 2 : 1;
        for (int c = 0; c < copies; ++c) net.push({t + 0.005 + 0.075 * u(rng), s});
      }
    }
    bool have_y = false;
    Vec3 y = Vec3::Zero();
    if (cfg.adversarial_y) {
      if (j % 25 == 0) {  // 100 Hz: y(k) crafted to pump energy into the device
        for (int i = 0; i < 3; ++i) y(i) = q(i) + 0.05 * (qd(i) >= 0.0 ? 1.0 : -1.0);
        have_y = true;
      }
    } else {
      while (!net.empty() && net.top().t_arrive <= t) {
        if (agg.receive(t, net.top().s) != ReceiveResult::kAccepted) ++r.dropped;
        net.pop();
      }
      if (agg.hasNewData()) have_y = agg.compute(t, sets, &y);
    }
    if (have_y) {
      if (cfg.use_pspm) {
        const PspmUpdate res = pspm.update(t, q, y);
        ++r.updates;
        if (res == PspmUpdate::kModulated) ++r.modulated;
      } else {
        ybar_direct = y;
      }
    }
    pspm.sample(t, q);
    r.min_E = std::min(r.min_E, pspm.E_J());
    Vec3 tau;
    if (cfg.use_pspm) {
      tau = pspm.force_N(q, qd);  // eq. (16), held over the step (ZOH)
    } else {
      tau = -(pp.B_Nspm.cwiseProduct(qd)) - pp.Kf_Npm.cwiseProduct(q) -
            pp.K_Npm.cwiseProduct(q - ybar_direct);
    }
    // Human force.
    Vec3 f;
    switch (cfg.human) {
      case Human::kSpringDamperMovingTarget:
        if (u(rng) < dt / 0.4) target = rnd(rng, 0.05);
        f = k_h * (target - q) - b_h * qd;
        break;
      case Human::kRandomForce:
        if (u(rng) < dt / 0.05) f_rand = rnd(rng, 6.0);
        f = f_rand;
        break;
      case Human::kAbsorbing:
        f = -k_h * 0.2 * q - b_h * qd;  // passive: spring-damper to a fixed point
        break;
    }
    dev.step(tau, f);
    const Vec3 dq = dev.q_m() - q;
    W += f.dot(dq);  // exact: f is held over the step
    r.zoh_gen += 0.5 * (kkf.array() * dq.array().square()).sum();
    r.min_margin = std::min(r.min_margin, W + r.d2);
  }
  r.work = W;
  r.saturations = dev.saturationCount();
  return r;
}
}  // namespace

// Discretisation tolerance on (17) [J]. The theory is continuous-time; the sampled (ZOH)
// controller leaks at most G = sum ||dq||^2_{K+K_f}/2 (computed and printed; up to ~0.3 J in
// these runs), but the conservatism of D_min (Cauchy-Schwarz) covered it in every run: the
// measured worst margin is POSITIVE (printed). 2 mJ (~0.4 % of d^2) is kept as a documented
// allowance for the sampled-data effect; PspmParams::zoh_compensation removes G exactly.
constexpr double kTol17 = 2e-3;

// Eq. (17): int_0^T f^T q_dot dt >= -d^2, d^2 = kappa(0) + P(0) + E(0), for the sampled
// (2.5 kHz, ZOH) closed loop with random y(k) over an imperfect network and random humans.
TEST(Pspm, MasterPassivityEq17InClosedLoopOverImperfectNetwork) {
  double worst_rel = 1e300, worst_rel_comp = 1e300, max_g = 0.0, worst_violation = 0.0;
  std::uint64_t mods = 0, ups = 0, dropped = 0;
  int runs = 0;
  for (unsigned seed = 1; seed <= 8; ++seed) {
    for (Human h : {Human::kSpringDamperMovingTarget, Human::kRandomForce, Human::kAbsorbing}) {
      for (bool comp : {false, true}) {
        LoopConfig cfg;
        cfg.seed = seed * 7 + static_cast<unsigned>(h);
        cfg.human = h;
        cfg.zoh_compensation = comp;
        cfg.adversarial_y = (seed % 4 == 0);
        cfg.duration_s = 5.0;
        const LoopResult r = runMasterLoop(cfg);
        ++runs;
        ASSERT_EQ(r.saturations, 0u);
        ASSERT_GE(r.min_E, 0.0);
        mods += r.modulated;
        ups += r.updates;
        dropped += r.dropped;
        max_g = std::max(max_g, r.zoh_gen);
        worst_violation = std::max(worst_violation, -r.min_margin);
        if (comp) {
          worst_rel_comp = std::min(worst_rel_comp, r.min_margin / r.d2);
          ASSERT_GE(r.min_margin, -kTol17) << "seed " << cfg.seed;
        } else {
          worst_rel = std::min(worst_rel, r.min_margin / r.d2);
          ASSERT_GE(r.min_margin, -kTol17) << "seed " << cfg.seed;
        }
      }
    }
  }
  EXPECT_GT(mods, 100u);  // the PSPM really had to act
  EXPECT_GT(dropped, 100u);
  std::printf("[pspm] (17) over %d closed-loop runs (%llu y(k), %llu modulated, %llu packets "
              "dropped as dup/old): min (W+d^2)/d^2 = %.4f (paper PSPM), %.4f (ZOH-compensated); "
              "worst violation %.3g J; largest sampled-data leak G = %.3g J\n",
              runs, static_cast<unsigned long long>(ups), static_cast<unsigned long long>(mods),
              static_cast<unsigned long long>(dropped), worst_rel, worst_rel_comp,
              worst_violation, max_g);
}

// The bound is not vacuous: an absorbing (passive) human holding the device while y(k) is
// crafted to pump energy: fed DIRECTLY into (16) it extracts unbounded energy from the master
// (violating (17) by a large factor); through PSPM the bound holds.
TEST(Pspm, Eq17IsViolatedWithoutPspmInACraftedCase) {
  for (unsigned seed : {3u, 11u, 19u}) {
    LoopConfig cfg;
    cfg.seed = seed;
    cfg.human = Human::kAbsorbing;
    cfg.adversarial_y = true;
    cfg.duration_s = 5.0;
    cfg.use_pspm = false;
    const LoopResult direct = runMasterLoop(cfg);
    cfg.use_pspm = true;
    const LoopResult pspm = runMasterLoop(cfg);
    std::printf("[pspm] crafted y(k), seed %u: d^2 = %.3f J; int f^T q_dot = %.3f J without "
                "PSPM, %.3f J with PSPM (%llu of %llu y(k) modulated)\n",
                seed, direct.d2, direct.work, pspm.work,
                static_cast<unsigned long long>(pspm.modulated),
                static_cast<unsigned long long>(pspm.updates));
    EXPECT_LT(direct.min_margin, -5.0 * direct.d2);  // violated, by far
    EXPECT_GE(pspm.min_margin, -kTol17);
    EXPECT_GT(pspm.modulated, pspm.updates / 2);
  }
}

// With the real 10 N force limit, (17) is outside the theory (saturation); measured only.
TEST(Pspm, SaturatedDeviceIsReported) {
  LoopConfig cfg;
  cfg.seed = 5;
  cfg.human = Human::kRandomForce;
  cfg.force_limit_N = 10.0;
  const LoopResult r = runMasterLoop(cfg);
  std::printf("[pspm] with the 10 N limit: %llu saturated steps, min (W+d^2) = %.4f J (d^2 = "
              "%.3f J)\n",
              static_cast<unsigned long long>(r.saturations), r.min_margin, r.d2);
  EXPECT_GT(r.saturations, 0u);
  EXPECT_GE(r.min_E, 0.0);
}

// ------------------------------------------------------------------ Theorem 1, point 2

// Constant y and constant human force f: q -> equilibrium of tau + f = 0 with (16):
// q* = (K + K_f)^-1 (K y + f), ybar = y exactly (E > 0), q_dot -> 0.
TEST(Pspm, SteadyStateWithConstantYIsTheEquilibriumOf16) {
  std::mt19937 rng(53);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  double worst = 0.0;
  for (int n = 0; n < 12; ++n) {
    PspmParams pp;
    pp.K_Npm = Vec3(50 + 100 * u(rng), 50 + 100 * u(rng), 50 + 100 * u(rng));
    pp.Kf_Npm = (n % 2) ? Vec3::Zero() : Vec3(30 * u(rng), 30 * u(rng), 30 * u(rng));
    Pspm pspm(pp);
    HapticDeviceModel dev(HapticDeviceParams{});
    const Vec3 y = rnd(rng, 0.03);
    const Vec3 q_star = rnd(rng, 0.04);
    const Vec3 f = (pp.K_Npm + pp.Kf_Npm).cwiseProduct(q_star) - pp.K_Npm.cwiseProduct(y);
    dev.setState(Vec3::Zero(), Vec3::Zero());
    pspm.reset(0.0, dev.q_m(), Vec3::Zero());
    const double dt = dev.params().dt_s;
    for (int j = 0; j < 2500 * 6; ++j) {
      const double t = j * dt;
      if (j % 50 == 0) pspm.update(t, dev.q_m(), y);  // y(k) at 50 Hz
      pspm.sample(t, dev.q_m());
      dev.step(pspm.force_N(dev.q_m(), dev.qdot_mps()), f);
    }
    const Vec3 q_eq = (pp.K_Npm.cwiseProduct(y) + f).cwiseQuotient(pp.K_Npm + pp.Kf_Npm);
    worst = std::max(worst, (dev.q_m() - q_eq).norm());
    ASSERT_LT((dev.q_m() - q_eq).norm(), 1e-6);
    ASSERT_LT(dev.qdot_mps().norm(), 1e-5);
    ASSERT_EQ(pspm.ybar_m(), y);
    ASSERT_GT(pspm.E_J(), 0.0);
    ASSERT_LT((pspm.force_N(dev.q_m(), dev.qdot_mps()) + f).norm(), 1e-3);
  }
  std::printf("[pspm] constant y: worst |q - (K+K_f)^-1 (K y + f)| = %.2g m\n", worst);
}

// Eqs. (19)-(22) closed through the slaves: N UAVs with N_s = all, random N_t; slave steady
// state of a rigid formation (a) moving (u^o = 0): x_dot_i = (1/N) sum_{j in N_t} u^t_j, or
// (b) stopped by obstacles: x_dot_i = 0, u^o_i = -(1/N) sum_{j in N_t} u^t_j (VP balance
// (10) with sum u^c = 0). The human holds a constant force f0; the loop runs (14) -> (15) ->
// PSPM -> (16) -> (3); at steady state q and f0 must satisfy (19)/(20) resp. (21)/(22).
TEST(Pspm, Theorem1Point2SteadyStatesEq19To22) {
  std::mt19937 rng(54);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  double worst_q = 0.0, worst_f = 0.0;
  for (int n = 0; n < 8; ++n) {
    const bool obstacle_case = (n % 2 == 1);
    const int N = 3 + static_cast<int>(rng() % 4);
    AgentSets sets(N);
    std::vector<int> ctrl;
    for (int id = 1; id <= N; ++id) ctrl.push_back(id);
    std::shuffle(ctrl.begin(), ctrl.end(), rng);
    const int Nt = 1 + static_cast<int>(rng() % static_cast<unsigned>(N - 1));  // 1..N-1
    ctrl.resize(static_cast<std::size_t>(Nt));
    sets.setControlSet(ctrl);
    PspmParams pp;
    pp.K_Npm = Vec3(60 + 80 * u(rng), 60 + 80 * u(rng), 60 + 80 * u(rng));
    pp.Kf_Npm = (n % 4 < 2) ? Vec3::Zero() : Vec3(5 + 20 * u(rng), 5 + 20 * u(rng), 5 + 20 * u(rng));
    Pspm pspm(pp);
    HapticDeviceModel dev(HapticDeviceParams{});
    VelocityCommandParams vp;
    vp.filter.dt_s = 16.0 / 2500.0;  // UAV loop at 156.25 Hz
    const double lambda = vp.lambda;
    std::vector<VelocityCommand> vcs(static_cast<std::size_t>(N), VelocityCommand(vp));
    HapticFeedbackParams fp;
    fp.num_agents = N;
    fp.lambda = lambda;
    HapticFeedbackAggregator agg(fp);
    const Vec3 q_star = rnd(rng, 0.03);
    const double ns = N, nt = Nt;
    // f0 from (20) resp. (22) with sum x_dot = lambda N_t q* resp. sum u^o = -lambda N_t q*.
    const Vec3 gain = obstacle_case ? Vec3(pp.Kf_Npm + pp.K_Npm * (ns + nt) / ns)
                                    : Vec3(pp.Kf_Npm + pp.K_Npm * (ns - nt) / ns);
    const Vec3 f0 = gain.cwiseProduct(q_star);
    pspm.reset(0.0, dev.q_m(), Vec3::Zero());
    const double dt = dev.params().dt_s;
    std::uint64_t seq = 0;
    Vec3 sum_xd = Vec3::Zero(), sum_uo = Vec3::Zero();
    for (int j = 0; j < 2500 * 10; ++j) {
      const double t = j * dt;
      if (j % 16 == 0) {  // UAV side
        Vec3 sum_ut = Vec3::Zero();
        for (int id = 1; id <= N; ++id) {
          auto& vc = vcs[static_cast<std::size_t>(id - 1)];
          vc.receive(t, dev.q_m());
          vc.step(t, sets.inControl(id));
          sum_ut += vc.command_mps();
        }
        ++seq;
        sum_xd.setZero();
        sum_uo.setZero();
        for (int id = 1; id <= N; ++id) {
          const Vec3 xd = obstacle_case ? Vec3::Zero() : Vec3(sum_ut / ns);
          const Vec3 uo = obstacle_case ? Vec3(-sum_ut / ns) : Vec3::Zero();
          sum_xd += xd;
          sum_uo += uo;
          agg.receive(t, HapticFeedbackSample{id, seq, xd, uo});
        }
      }
      Vec3 y;
      if (agg.hasNewData() && agg.compute(t, sets, &y)) pspm.update(t, dev.q_m(), y);
      pspm.sample(t, dev.q_m());
      dev.step(pspm.force_N(dev.q_m(), dev.qdot_mps()), f0);
    }
    ASSERT_GT(pspm.E_J(), 0.0);  // hypothesis of point 2
    Vec3 q_pred, f_pred;
    if (!obstacle_case) {
      q_pred = sum_xd / (lambda * nt);                                          // (19)
      f_pred = (pp.Kf_Npm / (lambda * nt) + pp.K_Npm / lambda * (ns - nt) / (nt * ns))
                   .cwiseProduct(sum_xd);                                       // (20)
    } else {
      q_pred = -sum_uo / (lambda * nt);                                         // (21)
      f_pred = -(pp.Kf_Npm / (lambda * nt) + pp.K_Npm / lambda * (ns + nt) / (nt * ns))
                    .cwiseProduct(sum_uo);                                      // (22)
    }
    worst_q = std::max(worst_q, (dev.q_m() - q_pred).norm());
    worst_f = std::max(worst_f, (f0 - f_pred).norm());
    ASSERT_LT((dev.q_m() - q_pred).norm(), 1e-6) << "n=" << n;
    ASSERT_LT((f0 - f_pred).norm(), 1e-4) << "n=" << n;
    ASSERT_LT((dev.q_m() - q_star).norm(), 1e-6);
  }
  std::printf("[pspm] Theorem 1 pt 2: worst |q - (19)/(21)| = %.2g m, |f - (20)/(22)| = %.2g N\n",
              worst_q, worst_f);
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
