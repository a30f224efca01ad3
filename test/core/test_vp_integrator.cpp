// VP layer, eq. (10)-(12) and Proposition 1: the exact sum identity, long random runs with no
// collision / separation / obstacle penetration, experiment 1's passage, convergence of the
// square, robust integration at barriers, smooth bounded p_ddot, bad input, no allocation.
#include "swarm_teleop/core/vp_integrator.hpp"
#include "swarm_teleop/core/vp_team.hpp"

#include <gtest/gtest.h>

#include <atomic>
#include <cstdio>
#include <cstdlib>
#include <functional>
#include <new>
#include <random>

// Allocation counter for the "allocation-free step" test (replaces global operator new;
// new/delete both map to malloc/free, which GCC cannot see through at inlined call sites).
#if defined(__GNUC__) && !defined(__clang__)
#pragma GCC diagnostic ignored "-Wmismatched-new-delete"
#endif
static std::atomic<long> g_allocations{0};
void* operator new(std::size_t n) {
  ++g_allocations;
  if (void* p = std::malloc(n ? n : 1)) return p;
  throw std::bad_alloc();
}
void operator delete(void* p) noexcept { std::free(p); }
void operator delete(void* p, std::size_t) noexcept { std::free(p); }

using namespace swarm_teleop::core;

namespace {

constexpr double kDt = 1.0 / 150.0;

double uni(std::mt19937& rng, double lo, double hi) {
  return std::uniform_real_distribution<double>(lo, hi)(rng);
}

Vec3 randomUnit(std::mt19937& rng) {
  std::normal_distribution<double> n(0.0, 1.0);
  Vec3 v;
  do { v = Vec3(n(rng), n(rng), n(rng)); } while (v.norm() < 1e-3);
  return v.normalized();
}

Vec3 randomBall(std::mt19937& rng, double r) { return randomUnit(rng) * r * std::cbrt(uni(rng, 0, 1)); }

std::vector<unsigned char> randomControlSet(std::mt19937& rng, int n) {
  std::vector<unsigned char> s(static_cast<std::size_t>(n), 0);
  while (true) {
    int count = 0;
    for (auto& b : s) { b = (rng() & 1u) ? 1 : 0; count += b; }
    if (count > 0) return s;
  }
}

std::vector<Vec3> placed(const Formation& f, const Mat3& R, const Vec3& c) {
  std::vector<Vec3> p;
  for (const Vec3& q : f.nominal_positions_ned_m) p.push_back(R * q + c);
  return p;
}

Mat3 randomRotation(std::mt19937& rng) {
  return Eigen::AngleAxisd(uni(rng, -kPi, kPi), randomUnit(rng)).toRotationMatrix();
}

std::string errorOf(const std::function<void()>& f) {
  try { f(); } catch (const ParamError& e) { return e.what(); }
  return "";
}

}  // namespace

// Proposition 1, last claim: no obstacles and the same u^t on N_t => sum_i p_dot_i = N_t u^t.
TEST(VpTeam, PropositionOneSumIdentityAtEveryStep) {
  std::mt19937 rng(1001);
  const VpParams prm;
  const std::vector<Formation> forms = {Formation::square(2.0), Formation::tetrahedron(2.0),
                                        Formation::ring(6, 1.5), Formation::grid(9, 2.0)};
  long steps = 0, euler_steps = 0;
  double worst_field = 0.0, worst_dp = 0.0;
  for (int run = 0; run < 40; ++run) {
    const Formation& f = forms[static_cast<std::size_t>(run) % forms.size()];
    std::vector<Vec3> p0 = placed(f, randomRotation(rng), Vec3(0, 0, -2));
    for (auto& p : p0) p += randomBall(rng, 0.3);
    VpTeam team(prm, f, p0);
    const std::vector<Obstacle> none;
    Vec3 ut = Vec3::Zero();
    std::vector<unsigned char> set;
    double next_switch = 0.0;
    for (int k = 0; k < 150 * 15; ++k) {
      const double t = k * kDt;
      if (t >= next_switch) {
        ut = randomBall(rng, 1.0);
        set = randomControlSet(rng, f.num_agents);
        next_switch = t + uni(rng, 0.1, 2.0);
      }
      team.stepControlSet(kDt, ut, set, none);
      int nt = 0;
      Vec3 sum_field = Vec3::Zero(), sum_dp = Vec3::Zero();
      double scale = 0.0;
      bool all_euler = true;
      for (int i = 0; i < team.size(); ++i) {
        const VpState& s = team.state(i);
        nt += set[static_cast<std::size_t>(i)];
        sum_field += s.ut_ned_mps + s.uc_ned_mps + s.uo_ned_mps;
        sum_dp += s.dp_ned_mps;
        scale += s.ut_ned_mps.norm() + s.uc_ned_mps.norm() + s.uo_ned_mps.norm();
        all_euler = all_euler && s.substeps == 1 && !s.speed_capped;
        ASSERT_EQ(s.uo_ned_mps, Vec3::Zero());
      }
      const Vec3 expect = nt * ut;
      const double e_field = (sum_field - expect).norm() / (1.0 + scale);
      worst_field = std::max(worst_field, e_field);
      ASSERT_LT(e_field, 1e-9) << "run " << run << " step " << k;
      if (all_euler) {
        const double e_dp = (sum_dp - expect).norm() / (1.0 + scale);
        worst_dp = std::max(worst_dp, e_dp);
        ASSERT_LT(e_dp, 1e-9);
        ++euler_steps;
      }
      ++steps;
    }
  }
  std::printf("Prop. 1 sum: %ld steps, worst relative error of sum(ut+uc+uo) - N_t ut: %.3g; "
              "%ld steps (%.1f%%) were single Euler steps for all VPs, worst sum(dp) error %.3g\n",
              steps, worst_field, euler_steps, 100.0 * euler_steps / steps, worst_dp);
  EXPECT_GT(euler_steps, steps * 9 / 10);
}

namespace {

struct RunStats {
  double min_inter = 1e9, max_edge = 0.0, min_clear = 1e9, max_speed = 0.0, max_acc = 0.0;
  long caps = 0, substep_limits = 0, steps = 0;
};

/// One random run of `duration_s` with a wall with a 2.5 m gap, the ground, ground boxes and
/// sometimes a pole / sphere; random bounded u^t switching at random times on random control
/// sets (sometimes heterogeneous). Asserts no collision, separation, penetration, NaN.
void randomRun(std::uint32_t seed, double duration_s, RunStats* st, double u_bar = 1.0,
               int hetero_in_5 = 1) {
  std::mt19937 rng(seed);
  const VpParams prm;
  const Formation f = (seed % 3 == 2) ? Formation::tetrahedron(2.0) : Formation::square(2.0);
  const double wall_n = uni(rng, 3.0, 8.0), gap_e = uni(rng, -2.0, 2.0);
  std::vector<Obstacle> obs = makeWallWithGap(wall_n, uni(rng, 0.2, 0.5), 0.0, 15.0, 4.0, gap_e, 2.5);
  obs.push_back(Obstacle::plane(Vec3::Zero(), Vec3(0, 0, -1)));  // ground, NED up = -e3
  const int n_boxes = static_cast<int>(rng() % 4);
  for (int b = 0; b < n_boxes; ++b) {
    const double h = uni(rng, 0.3, 1.5);
    obs.push_back(Obstacle::box(Vec3(uni(rng, -10, 15), uni(rng, -8, 8), -h),
                                Vec3(uni(rng, 0.3, 1.5), uni(rng, 0.3, 1.5), h), uni(rng, -kPi, kPi)));
  }
  if (rng() % 2) obs.push_back(Obstacle::cylinder(Vec2(uni(rng, -8, 12), uni(rng, -6, 6)), uni(rng, 0.1, 0.4), -5.0, 0.0));
  if (rng() % 2) obs.push_back(Obstacle::sphere(Vec3(uni(rng, -8, 12), uni(rng, -6, 6), uni(rng, -3, -1)), uni(rng, 0.2, 1.0)));

  // Start clear of every obstacle by more than d (V(0) < M_bar, no obstacle term).
  std::vector<Vec3> p0;
  for (int attempt = 0;; ++attempt) {
    ASSERT_LT(attempt, 10000);
    const Mat3 R = Eigen::AngleAxisd(uni(rng, -kPi, kPi), Vec3::UnitZ()).toRotationMatrix();
    p0 = placed(f, R, Vec3(uni(rng, -6, 0), uni(rng, -4, 4), -uni(rng, 1.8, 2.5)));
    bool ok = true;
    for (const Vec3& p : p0) for (const Obstacle& o : obs) ok = ok && o.distance_m(p) > 1.05;
    if (ok) break;
  }
  VpTeam team(prm, f, p0);
  const int n = f.num_agents;
  std::vector<Vec3> ut(static_cast<std::size_t>(n), Vec3::Zero());
  const Vec3 gap_point(wall_n + 3.0, gap_e, -2.0);
  double next_switch = 0.0;
  const long steps = static_cast<long>(duration_s / kDt);
  for (long k = 0; k < steps; ++k) {
    const double t = k * kDt;
    if (t >= next_switch) {
      const auto set = randomControlSet(rng, n);
      Vec3 centroid = Vec3::Zero();
      for (int i = 0; i < n; ++i) centroid += team.position(i) / n;
      const bool hetero = static_cast<int>(rng() % 5) < hetero_in_5;
      Vec3 common = (rng() % 5 < 2)
                        ? Vec3((gap_point - centroid).normalized() * u_bar * uni(rng, 0.5, 1.0))
                        : randomBall(rng, u_bar);
      for (int i = 0; i < n; ++i) {
        ut[static_cast<std::size_t>(i)] =
            set[static_cast<std::size_t>(i)] ? (hetero ? randomBall(rng, u_bar) : common) : Vec3::Zero();
      }
      next_switch = t + uni(rng, 0.2, 3.0);
    }
    team.step(kDt, ut, obs);
    for (const Edge& e : f.edges) {
      const double d = (team.position(e.i) - team.position(e.j)).norm();
      st->min_inter = std::min(st->min_inter, d);
      st->max_edge = std::max(st->max_edge, d);
      ASSERT_GT(d, prm.inter_vp.collision_distance_m) << "collision, seed " << seed << " t " << t;
      ASSERT_LT(d, prm.inter_vp.separation_distance_m) << "separation, seed " << seed << " t " << t;
    }
    for (int i = 0; i < n; ++i) {
      const VpState& s = team.state(i);
      ASSERT_TRUE(s.p_ned_m.allFinite() && s.dp_ned_mps.allFinite() && s.ddp_ned_mps2.allFinite());
      for (const Obstacle& o : obs) {
        const double c = o.distance_m(s.p_ned_m);
        st->min_clear = std::min(st->min_clear, c);
        ASSERT_GT(c, prm.obstacle.collision_margin_m) << "penetration, seed " << seed << " t " << t
                                                      << " " << toString(o.kind());
      }
      st->max_speed = std::max(st->max_speed, s.dp_ned_mps.norm());
      st->max_acc = std::max(st->max_acc, s.ddp_ned_mps2.norm());
    }
    ++st->steps;
  }
  for (int i = 0; i < n; ++i) {
    st->caps += static_cast<long>(team.vp(i).speedCapCount());
    st->substep_limits += static_cast<long>(team.vp(i).substepLimitCount());
  }
}

}  // namespace

// Proposition 1, first claims, over long random runs (100 runs x 60 s at 150 Hz).
TEST(VpTeam, LongRandomRunsNoCollisionNoSeparationNoPenetration) {
  RunStats st;
  for (std::uint32_t run = 0; run < 100; ++run) {
    randomRun(9000u + run, 60.0, &st);
    if (HasFatalFailure()) return;
  }
  const VpParams prm;
  std::printf("100 runs x 60 s (%ld team steps): min inter-VP distance %.3f m (d_col %.2f), "
              "max edge distance %.3f m (d_sep %.2f), min obstacle clearance %.3f m (r_c %.2f); "
              "max |dp| %.2f m/s, max |ddp| %.2f m/s^2, speed caps %ld, sub-step limits %ld\n",
              st.steps, st.min_inter, prm.inter_vp.collision_distance_m, st.max_edge,
              prm.inter_vp.separation_distance_m, st.min_clear, prm.obstacle.collision_margin_m,
              st.max_speed, st.max_acc, st.caps, st.substep_limits);
  EXPECT_LE(st.max_speed, prm.max_speed_mps + 1e-9);
  EXPECT_LE(st.max_acc, prm.max_accel_mps2 + 1e-9);
}

// Stress beyond experiment 1: |u^t| <= 2.5 m/s, mostly heterogeneous (VPs driven apart and
// into each other and into obstacles): barriers saturate and sub-steps act; still no
// collision, separation or penetration (g_max = 10 m/s >= N_t u_bar).
TEST(VpTeam, StressRunsWithLargeHeterogeneousCommands) {
  RunStats st;
  for (std::uint32_t run = 0; run < 20; ++run) {
    randomRun(5000u + run, 60.0, &st, 2.5, 4);
    if (HasFatalFailure()) return;
  }
  std::printf("stress 20 runs x 60 s, |u_t| <= 2.5 m/s: min inter-VP %.3f m, max edge %.3f m, "
              "min clearance %.3f m, max |dp| %.2f m/s, speed caps %ld, sub-step limits %ld\n",
              st.min_inter, st.max_edge, st.min_clear, st.max_speed, st.caps, st.substep_limits);
}

// Experiment 1: the 2 m square pushed at 0.5-1 m/s through the 2.5 m gap passes, deforming.
TEST(VpTeam, SquarePassesTheGapOfExperimentOne) {
  std::mt19937 rng(61);
  const VpParams prm;
  const Formation f = Formation::square(2.0);
  double min_inter = 1e9, min_clear = 1e9, max_edge = 0.0;
  for (int c = 0; c < 20; ++c) {
    const double yaw = uni(rng, -0.3, 0.3), gap_e = uni(rng, -0.5, 0.5), speed = uni(rng, 0.5, 1.0);
    std::vector<Obstacle> obs = makeWallWithGap(0.0, 0.3, 0.0, 10.0, 4.0, gap_e, 2.5);
    obs.push_back(Obstacle::plane(Vec3::Zero(), Vec3(0, 0, -1)));
    VpTeam team(prm, f, placed(f, Eigen::AngleAxisd(yaw, Vec3::UnitZ()).toRotationMatrix(),
                                Vec3(-5.0, 0.0, -1.5)));
    std::vector<unsigned char> all(4, 1);
    for (int k = 0; k < 150 * 40; ++k) {
      team.stepControlSet(kDt, Vec3(speed, 0.0, 0.0), all, obs);
      for (const Edge& e : f.edges) {
        const double d = (team.position(e.i) - team.position(e.j)).norm();
        min_inter = std::min(min_inter, d);
        max_edge = std::max(max_edge, d);
      }
      for (int i = 0; i < 4; ++i) for (const Obstacle& o : obs) min_clear = std::min(min_clear, o.distance_m(team.position(i)));
    }
    for (int i = 0; i < 4; ++i) {
      EXPECT_GT(team.position(i).x(), 2.0) << "case " << c << ": VP " << i << " did not pass";
    }
  }
  std::printf("gap passage (20 cases): min inter-VP %.3f m, max edge %.3f m, min clearance %.3f m\n",
              min_inter, max_edge, min_clear);
  EXPECT_GT(min_inter, prm.inter_vp.collision_distance_m);
  EXPECT_LT(max_edge, prm.inter_vp.separation_distance_m);
  EXPECT_GT(min_clear, prm.obstacle.collision_margin_m);
}

// The square and the tetrahedron converge to their nominal shapes from perturbed starts with
// no input: V non-increasing (V_dot = -sum ||W_i||^2), centroid fixed (sum p_dot = 0).
// The flat square (K4 in a plane) is infinitesimally flexible out of its plane in 3-D: an
// out-of-plane offset z changes edge lengths only by O(z^2), so that mode decays like 1/sqrt(t)
// instead of exponentially. The square is therefore perturbed by up to 0.5 m in its plane
// (the UAVs of experiment 1 fly at one altitude) plus up to 0.1 m out of it; the tetrahedron
// by up to 0.5 m in 3-D. A fully 3-D perturbed square is run too and its slow decay printed.
TEST(VpTeam, FormationsConvergeToNominalShapeFromPerturbedStarts) {
  std::mt19937 rng(2718);
  const VpParams prm;
  const std::vector<Formation> forms = {Formation::square(2.0), Formation::tetrahedron(2.0),
                                        Formation::square(2.0)};
  const char* names[] = {"square 2 m (in-plane +-0.5, out-of-plane +-0.1)",
                         "tetrahedron 2 m (3-D +-0.5)", "square 2 m (3-D +-0.5, slow mode)"};
  for (int fi = 0; fi < 3; ++fi) {
    const Formation& f = forms[static_cast<std::size_t>(fi)];
    double worst_err = 0.0, worst_drift = 0.0, worst_v_increase = 0.0, worst_err0 = 0.0;
    const double settle_s = 30.0;
    for (int c = 0; c < 30; ++c) {
      const Mat3 R = fi == 0 ? Mat3(Eigen::AngleAxisd(uni(rng, -kPi, kPi), Vec3::UnitZ()))
                             : randomRotation(rng);
      std::vector<Vec3> p0 = placed(f, R, Vec3(uni(rng, -5, 5), uni(rng, -5, 5), -2));
      for (auto& p : p0) {
        if (fi == 0) {
          const double a = uni(rng, -kPi, kPi), r = 0.5 * std::sqrt(uni(rng, 0, 1));
          p += Vec3(r * std::cos(a), r * std::sin(a), uni(rng, -0.1, 0.1));
        } else {
          p += randomBall(rng, 0.5);
        }
      }
      VpTeam team(prm, f, p0);
      Vec3 c0 = Vec3::Zero();
      for (const Vec3& p : p0) c0 += p / 4.0;
      const std::vector<Obstacle> none;
      const std::vector<Vec3> zero(4, Vec3::Zero());
      for (const Edge& e : f.edges) {
        worst_err0 = std::max(worst_err0, std::abs((p0[static_cast<std::size_t>(e.i)] -
                                                    p0[static_cast<std::size_t>(e.j)]).norm() -
                                                   e.desired_m));
      }
      double v_prev = team.totalPotential(none);
      for (int k = 0; k < static_cast<int>(settle_s * 150); ++k) {
        team.step(kDt, zero, none);
        const double v = team.totalPotential(none);
        worst_v_increase = std::max(worst_v_increase, v - v_prev);
        ASSERT_LE(v, v_prev + 1e-12) << "V increased at step " << k;
        v_prev = v;
        for (int i = 0; i < 4; ++i) ASSERT_LT((team.position(i) - c0).norm(), 5.0);  // bounded
      }
      Vec3 c1 = Vec3::Zero();
      for (int i = 0; i < 4; ++i) c1 += team.position(i) / 4.0;
      worst_drift = std::max(worst_drift, (c1 - c0).norm());
      for (const Edge& e : f.edges) {
        const double err = std::abs((team.position(e.i) - team.position(e.j)).norm() - e.desired_m);
        worst_err = std::max(worst_err, err);
      }
    }
    std::printf("%s: initial worst edge error %.3f m, after %.0f s %.2e m; centroid drift "
                "%.2e m, max V increase per step %.2e\n",
                names[fi], worst_err0, settle_s, worst_err, worst_drift, worst_v_increase);
    if (fi < 2) {
      EXPECT_LT(worst_err, 0.01) << names[fi];
    } else {
      EXPECT_LT(worst_err, 0.5 * worst_err0);  // still converging, only slowly
    }
    // sum_i p_dot_i = 0 (Prop. 1 with N_t = 0): the centroid stays put exactly for single
    // Euler steps, to ~1e-4 m if sub-steps act in barrier-near first steps.
    EXPECT_LT(worst_drift, 1e-3);
  }
}

// Robust integration at a barrier: a lone VP driven hard at an obstacle stops at the force
// balance without overshoot (< 1 mm); plain explicit Euler at 150 Hz is printed for contrast.
TEST(VirtualPoint, NoOvershootIntoObstacleBarrier) {
  std::mt19937 rng(404);
  const VpParams prm;
  const ObstaclePotential pot(prm.obstacle);
  double worst_overshoot = 0.0, euler_overshoot = 0.0;
  for (int c = 0; c < 200; ++c) {
    const double speed = uni(rng, 0.5, 9.5);
    // Equilibrium clearance: |psi'(delta*)| = speed (bisection on the monotone slope).
    double lo = pot.saturationDistance_m(), hi = pot.influence_m();
    for (int it = 0; it < 100; ++it) {
      const double mid = 0.5 * (lo + hi);
      if (-pot.derivative(mid) > speed) lo = mid; else hi = mid;
    }
    const double eq = hi;
    const Vec3 n = randomUnit(rng);
    const Obstacle wall = Obstacle::plane(Vec3::Zero(), n);
    const Vec3 start = 3.0 * n + 0.5 * n.unitOrthogonal();
    VirtualPoint vp(prm, 0, start, {});
    VpParams plain = prm;
    plain.max_substeps = 1;
    plain.max_substep_m = 1.0;
    plain.max_speed_mps = 100.0;
    plain.max_ut_mps = 100.0;
    plain.obstacle_braking_mps2 = 0.0;  // the paper's eq. (10), one Euler step
    VirtualPoint vp_euler(plain, 0, start, {});
    std::vector<Obstacle> obs = {wall};
    double min_d = 1e9, min_d_euler = 1e9;
    for (int k = 0; k < 150 * 8; ++k) {
      vp.step(kDt, -speed * n, {}, obs);
      vp_euler.step(kDt, -speed * n, {}, obs);
      min_d = std::min(min_d, wall.distance_m(vp.state().p_ned_m));
      min_d_euler = std::min(min_d_euler, wall.distance_m(vp_euler.state().p_ned_m));
    }
    worst_overshoot = std::max(worst_overshoot, eq - min_d);
    euler_overshoot = std::max(euler_overshoot, eq - min_d_euler);
    EXPECT_GT(min_d, eq - 1e-3) << "speed " << speed;
    EXPECT_NEAR(wall.distance_m(vp.state().p_ned_m), eq, 1e-3) << "speed " << speed;
    EXPECT_GT(min_d, prm.obstacle.collision_margin_m);
  }
  std::printf("barrier approach: worst overshoot past equilibrium %.2e m (sub-stepped) vs "
              "%.3f m (plain explicit Euler at 150 Hz)\n", worst_overshoot, euler_overshoot);
}

// The obstacle braking curve (vp.obstacle_braking_mps2): approaching a wall at 2 m/s, the VP's
// speed toward it never exceeds sqrt(2 a_b (delta - r_c)) (to one step of the curve), it stops
// at the same equilibrium as eq. (10), its velocity along the wall is untouched, and with a_b = 0
// nothing brakes.
TEST(VirtualPoint, ObstacleBrakingCurveBoundsTheApproach) {
  VpParams prm;
  prm.obstacle_braking_mps2 = 1.0;
  const Obstacle wall = Obstacle::plane(Vec3::Zero(), Vec3(-1.0, 0.0, 0.0));  // free space at x < 0
  const std::vector<Obstacle> obs = {wall};
  VirtualPoint braked(prm, 0, Vec3(-4.0, 0.0, -2.0), {});
  VpParams paper_prm;
  paper_prm.obstacle_braking_mps2 = 0.0;  // eq. (10) as it is
  VirtualPoint paper(paper_prm, 0, Vec3(-4.0, 0.0, -2.0), {});
  const Vec3 ut(2.0, 0.3, 0.0);  // toward the wall, and along it
  double worst_excess = -1e9, first_brake_delta = -1.0;
  for (int k = 0; k < 150 * 6; ++k) {
    const double delta = wall.distance_m(braked.state().p_ned_m);
    const VpState& s = braked.step(kDt, ut, {}, obs);
    paper.step(kDt, ut, {}, obs);
    if (s.braked && first_brake_delta < 0.0) first_brake_delta = delta;
    worst_excess = std::max(worst_excess, s.dp_ned_mps.x() - braked.brakingSpeed_mps(delta));
    if (s.braked) {
      EXPECT_NEAR(s.dp_ned_mps.y(), 0.3, 1e-9) << "the tangential velocity is kept";
    }
  }
  EXPECT_GT(braked.brakingCount(), 0u);
  EXPECT_EQ(paper.brakingCount(), 0u);
  // It starts braking where the curve meets 2 m/s: delta = r_c + v^2 / (2 a_b) = 2.35 m.
  EXPECT_NEAR(first_brake_delta, prm.obstacle.collision_margin_m + 2.0 * 2.0 / 2.0, 0.02);
  EXPECT_LT(worst_excess, 1e-9) << "faster toward the wall than the braking curve";
  EXPECT_NEAR(wall.distance_m(braked.state().p_ned_m), wall.distance_m(paper.state().p_ned_m), 1e-3);
  // More obstacles within braking reach than it keeps: 20 spheres 6-9 m away listed first, the
  // wall last. The wall is the nearest, so it is the one that brakes, the same way.
  std::vector<Obstacle> many;
  for (int k = 0; k < 20; ++k) many.push_back(Obstacle::sphere(Vec3(-10.0, -6.0 - 0.15 * k, -2.0), 0.5));
  many.push_back(wall);
  VirtualPoint crowded(prm, 0, Vec3(-4.0, 0.0, -2.0), {});
  VirtualPoint alone(prm, 0, Vec3(-4.0, 0.0, -2.0), {});
  for (int k = 0; k < 150 * 6; ++k) {
    crowded.step(kDt, ut, {}, many);
    alone.step(kDt, ut, {}, obs);
    ASSERT_NEAR(crowded.state().dp_ned_mps.x(), alone.state().dp_ned_mps.x(), 1e-9) << "step " << k;
  }
  std::printf("braking curve a_b = 1 m/s^2: braking from %.3f m, %llu of %d steps braked, final clearance %.4f m "
              "(eq. (10) alone: %.4f m)\n", first_brake_delta, static_cast<unsigned long long>(braked.brakingCount()),
              150 * 6, wall.distance_m(braked.state().p_ned_m), wall.distance_m(paper.state().p_ned_m));
  VpParams bad;
  bad.obstacle_braking_mps2 = -1.0;
  EXPECT_THROW(bad.validate(), ParamError);
}

TEST(VirtualPoint, SmoothBoundedAcceleration) {
  VpParams prm;
  prm.accel_filter_tau_s = 0.05;  // a slow filter, so that the peak stays below max_accel_mps2
  VirtualPoint vp(prm, 0, Vec3::Zero(), {});
  const std::vector<Vec3> none_n;
  const std::vector<Obstacle> none_o;
  double peak = 0.0, max_jump = 0.0;
  Vec3 prev = Vec3::Zero();
  for (int k = 0; k < 150; ++k) {
    vp.step(kDt, k < 10 ? Vec3::Zero() : Vec3(1, 0, 0), none_n, none_o);  // 1 m/s step at 10
    peak = std::max(peak, vp.state().ddp_ned_mps2.norm());
    max_jump = std::max(max_jump, (vp.state().ddp_ned_mps2 - prev).norm());
    prev = vp.state().ddp_ned_mps2;
    ASSERT_LE(vp.state().ddp_ned_mps2.norm(), prm.max_accel_mps2 + 1e-12);
  }
  // A velocity step of 1 m/s: the raw difference (150 m/s^2) is clamped to 50 then filtered
  // (tau 0.05 s): the peak is alpha * 50 = 5.85 m/s^2 and it decays within a second.
  const double alpha = kDt / (prm.accel_filter_tau_s + kDt);
  EXPECT_NEAR(peak, alpha * prm.max_raw_accel_mps2, 1e-9);
  EXPECT_LT(vp.state().ddp_ned_mps2.norm(), 1e-6);
  EXPECT_NEAR(vp.state().dp_ned_mps.x(), 1.0, 1e-12);
  // Smoothness: consecutive ddp differ by at most alpha * (raw clamp + max_accel).
  EXPECT_LE(max_jump, alpha * (prm.max_raw_accel_mps2 + prm.max_accel_mps2) + 1e-9);
}

TEST(VirtualPoint, BadInputIsRejectedCountedAndNeverNaN) {
  const VpParams prm;
  const double nan = std::nan(""), inf = std::numeric_limits<double>::infinity();
  VirtualPoint vp(prm, 0, Vec3(0, 0, -2), {{1, 2.0}, {2, 2.0}});
  const std::vector<Obstacle> obs = {Obstacle::plane(Vec3::Zero(), Vec3(0, 0, -1))};
  std::vector<Vec3> nb = {Vec3(2, 0, -2), Vec3(0, 2, -2)};
  vp.step(kDt, Vec3(nan, 0, 0), nb, obs);
  EXPECT_EQ(vp.health().non_finite, 1u);
  EXPECT_EQ(vp.state().ut_ned_mps, Vec3::Zero());
  vp.step(kDt, Vec3(100, 0, 0), nb, obs);
  EXPECT_EQ(vp.health().out_of_range, 1u);
  EXPECT_NEAR(vp.state().ut_ned_mps.norm(), prm.max_ut_mps, 1e-12);
  nb[1] = Vec3(inf, 0, 0);
  vp.step(kDt, Vec3::Zero(), nb, obs);
  EXPECT_EQ(vp.health().non_finite, 2u);
  EXPECT_TRUE(vp.state().uc_ned_mps.allFinite());
  const Vec3 held = vp.state().p_ned_m;
  vp.step(nan, Vec3::Zero(), nb, obs);
  vp.step(-1.0, Vec3::Zero(), nb, obs);
  vp.step(5.0, Vec3::Zero(), nb, obs);
  EXPECT_EQ(vp.state().p_ned_m, held);  // safe hold
  EXPECT_EQ(vp.health().non_finite, 3u);
  EXPECT_EQ(vp.health().out_of_range, 3u);
  vp.step(kDt, Vec3::Zero(), nb.data(), 1, obs.data(), obs.size());  // one neighbour missing
  EXPECT_EQ(vp.health().malformed, 1u);
  // Random garbage streams: the state stays finite.
  std::mt19937 rng(77);
  const double specials[] = {nan, inf, -inf, 1e300, -1e300, 0.0, 1.0};
  for (int k = 0; k < 20000; ++k) {
    auto pick = [&] { return (rng() % 4 == 0) ? specials[rng() % 7] : uni(rng, -5, 5); };
    const Vec3 ut(pick(), pick(), pick());
    std::vector<Vec3> n2 = {Vec3(pick(), pick(), pick()), Vec3(pick(), pick(), pick())};
    const double dt = (rng() % 10 == 0) ? specials[rng() % 7] : kDt;
    vp.step(dt, ut, n2, obs);
    ASSERT_TRUE(vp.state().p_ned_m.allFinite() && vp.state().dp_ned_mps.allFinite() &&
                vp.state().ddp_ned_mps2.allFinite() && vp.state().uc_ned_mps.allFinite());
  }
  EXPECT_GT(vp.health().rejected(), 1000u);
  EXPECT_GT(vp.health().accepted, 1000u);
}

TEST(VirtualPoint, BadParametersNameTheKey) {
  auto msg = [](const std::function<void(VpParams&)>& edit) {
    VpParams p;
    edit(p);
    return errorOf([&] { VirtualPoint vp(p, 0, Vec3::Zero(), {}); });
  };
  EXPECT_NE(msg([](VpParams& p) { p.dt_s = 0.0; }).find("vp.dt_s"), std::string::npos);
  EXPECT_NE(msg([](VpParams& p) { p.max_speed_mps = std::nan(""); }).find("vp.max_speed_mps"), std::string::npos);
  EXPECT_NE(msg([](VpParams& p) { p.max_substeps = 0; }).find("vp.max_substeps"), std::string::npos);
  EXPECT_NE(msg([](VpParams& p) { p.accel_filter_tau_s = -1; }).find("vp.accel_filter_tau_s"), std::string::npos);
  EXPECT_NE(msg([](VpParams& p) { p.max_accel_mps2 = 0; }).find("vp.max_accel_mps2"), std::string::npos);
  EXPECT_NE(msg([](VpParams& p) { p.inter_vp.stiffness_ps = -1; }).find("inter_vp.stiffness_ps"), std::string::npos);
  EXPECT_NE(msg([](VpParams& p) { p.obstacle.gain_m4ps = 0; }).find("obstacle_potential.gain_m4ps"), std::string::npos);
  EXPECT_NE(errorOf([] { VirtualPoint vp(VpParams{}, 0, Vec3(std::nan(""), 0, 0), {}); }).find("vp.p0_ned_m[0]"),
            std::string::npos);
  EXPECT_NE(errorOf([] { VirtualPoint vp(VpParams{}, 0, Vec3::Zero(), {{1, 0.5}}); }).find("inter_vp.desired_m"),
            std::string::npos);
  EXPECT_NE(errorOf([] { VirtualPoint vp(VpParams{}, 3, Vec3::Zero(), {{3, 2.0}}); }).find("vp.neighbours[0].id"),
            std::string::npos);
  // A formation edge outside (d_col, d_sep) of the potential: named by edge.
  EXPECT_NE(errorOf([] { VpTeam t(VpParams{}, Formation::ring(40, 2.5), std::vector<Vec3>(40, Vec3::Zero())); })
                .find("formation.edges["),
            std::string::npos);
  EXPECT_NE(errorOf([] { VpTeam t(VpParams{}, Formation::square(2.0), std::vector<Vec3>(3, Vec3::Zero())); })
                .find("vp_team.initial_positions_ned_m"),
            std::string::npos);
}

// Per-step cost: no heap allocation in VpTeam::step (256-VP grid with obstacles).
TEST(VpTeam, StepIsAllocationFree) {
  const VpParams prm;
  const Formation f = Formation::grid(256, 2.0);
  VpTeam team(prm, f, placed(f, Mat3::Identity(), Vec3(0, 0, -2)));
  std::vector<Obstacle> obs = makeWallWithGap(20.0, 0.3, 0.0, 30.0, 4.0, 0.0, 2.5);
  obs.push_back(Obstacle::plane(Vec3::Zero(), Vec3(0, 0, -1)));
  std::vector<Vec3> ut(256, Vec3(0.5, 0, 0));
  std::vector<unsigned char> set(256, 1);
  team.step(kDt, ut, obs);
  const long before = g_allocations.load();
  for (int k = 0; k < 300; ++k) {
    team.step(kDt, ut, obs);
    team.stepControlSet(kDt, Vec3(0.3, 0.1, 0), set, obs);
  }
  EXPECT_EQ(g_allocations.load() - before, 0);
  for (int i = 0; i < 256; ++i) ASSERT_TRUE(team.position(i).allFinite());
}
