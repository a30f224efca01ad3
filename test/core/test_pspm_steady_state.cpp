// PSPM (16): steady states with constant y and Theorem 1, point 2, eqs. (19)-(22).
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
    const Vec3 y = randomVec3(rng, 0.03);
    const Vec3 q_star = randomVec3(rng, 0.04);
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
    const Vec3 q_star = randomVec3(rng, 0.03);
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
          vc.step(t, sets.inControl(UavId(id)));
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
          agg.receive(t, HapticFeedbackSample{UavId(id), seq, xd, uo});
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

