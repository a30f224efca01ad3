// PSPM (16) in closed loop with the device model (3) over an imperfect network: master
// passivity eq. (17), its violation without PSPM, device saturation reporting.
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

using swarm_teleop::core::UavId;

using namespace swarm_teleop::core;
using swarm_teleop::core::testing::randomVec3;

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

  dev.setState(randomVec3(rng, 0.04), randomVec3(rng, 0.2));
  pspm.reset(0.0, dev.q_m(), Vec3::Zero());
  Vec3 ybar_direct = Vec3::Zero();  // used when use_pspm == false

  LoopResult r;
  r.d2 = dev.kineticEnergy_J() + pspm.potential_J(dev.q_m()) + pp.E0_J;
  double W = 0.0;
  r.min_margin = r.d2;

  std::priority_queue<Packet> net;
  std::vector<std::uint64_t> seq(N, 0);
  std::vector<Vec3> vel(N, Vec3::Zero());
  Vec3 target = randomVec3(rng, 0.05);
  Vec3 f_rand = randomVec3(rng, 6.0);
  const double k_h = 20 + 180 * u(rng), b_h = 0.5 + 4.5 * u(rng);
  const int steps = static_cast<int>(cfg.duration_s / dt);
  const Vec3 kkf = pp.K_Npm + pp.Kf_Npm;
  for (int j = 0; j < steps; ++j) {
    const double t = j * dt;
    const Vec3 q = dev.q_m(), qd = dev.qdot_mps();
    // UAV side: each UAV sends at 50 Hz, staggered.
    if (!cfg.adversarial_y && j % 50 == 0) {
      for (int i = 0; i < N; ++i) {
        vel[i] += randomVec3(rng, 0.5);
        if (u(rng) < 0.05) vel[i] = randomVec3(rng, 90.0);  // huge jumps (y up to ~4.5 m)
        vel[i] = vel[i].cwiseMax(-99.0).cwiseMin(99.0);
        HapticFeedbackSample s{UavId::ofIndex(i), ++seq[i], vel[i], randomVec3(rng, 2.0)};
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
        if (u(rng) < dt / 0.4) target = randomVec3(rng, 0.05);
        f = k_h * (target - q) - b_h * qd;
        break;
      case Human::kRandomForce:
        if (u(rng) < dt / 0.05) f_rand = randomVec3(rng, 6.0);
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

