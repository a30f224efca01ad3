// The team unit (stack::Team): the VP layer of N UAVs with its exchange, eqs. (10)-(12) and the
// proximity term (10'), against Proposition 1: the internal forces cancel (the sum identity),
// V does not increase without input, long random runs with no collision, separation or
// penetration, experiment 1's passage, a ring folding against a wall (the case eq. (11) alone
// does not cover), the neighbour search against brute force, bad parameters, no allocation.
//
// The UAVs' u^t are set through their own eq. (14) (VpLayer: q(k) -> lambda H[q]) with H's time
// constant at its lower bound (0.1 ms), so that u^t follows lambda q(k) within one VP step, and
// without the leash: only the VP layer flies here, no UAV follows the VPs.
#include "swarm_teleop/stack/team.hpp"

#include <gtest/gtest.h>

#include "core/test_support.hpp"

#include <atomic>
#include <chrono>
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

namespace st = swarm_teleop;
using namespace swarm_teleop::core;
using swarm_teleop::core::testing::randomUnit;
using st::stack::Team;

namespace {

constexpr double kDt = 1.0 / 150.0;

double uni(std::mt19937& rng, double lo, double hi) { return std::uniform_real_distribution<double>(lo, hi)(rng); }

Vec3 randomBall(std::mt19937& rng, double r) { return randomUnit(rng) * r * std::cbrt(uni(rng, 0, 1)); }

std::vector<Vec3> placed(const Formation& f, const Mat3& R, const Vec3& c) {
  std::vector<Vec3> p;
  for (const Vec3& q : f.nominal_positions_ned_m) p.push_back(R * q + c);
  return p;
}

Mat3 randomRotation(std::mt19937& rng) { return Eigen::AngleAxisd(uni(rng, -kPi, kPi), randomUnit(rng)).toRotationMatrix(); }

std::string errorOf(const std::function<void()>& f) {
  try { f(); } catch (const ParamError& e) { return e.what(); }
  return "";
}

/// The stack's defaults with H fast enough that u^t = lambda q(k) after one step, and no leash
/// (the VPs fly alone here: no UAV follows them).
st::stack::UavStackParams fastParams(const VpParams& vp = VpParams{}) {
  st::stack::UavStackParams p;
  p.vp.vp = vp;
  p.vp.teleop.filter.time_constant_s = 1e-4;
  p.vp.leash.enabled = false;
  return p;
}

/// A team and the u^t of each of its UAVs.
struct Driven {
  Driven(const st::stack::UavStackParams& p, const Formation& f, const std::vector<Vec3>& start)
      : team(p, f, start), lambda(p.vp.teleop.lambda), ut(start.size(), Vec3::Zero()), in_set(start.size(), 1) {}
  /// One VP step of all at time t with the current ut / in_set.
  void step(double t, const std::vector<Obstacle>& obstacles) {
    for (int i = 0; i < team.size(); ++i) {
      const std::size_t k = static_cast<std::size_t>(i);
      team.uav(i).vp.setSets(in_set[k] != 0, true);
      team.uav(i).vp.observeMasterCommand(t, ut[k] / lambda);
    }
    team.stepVps(t, obstacles);
  }
  const VpState& state(int i) const { return team.uav(i).vp.vp().state(); }
  Team team;
  double lambda;
  std::vector<Vec3> ut;
  std::vector<unsigned char> in_set;
};

/// The pairs of agents that are not edges of G.
std::vector<std::pair<int, int>> nonEdges(const Team& t) {
  std::vector<std::pair<int, int>> v;
  for (int i = 0; i < t.size(); ++i)
    for (int j = i + 1; j < t.size(); ++j)
      if (!t.inG(i, j)) v.emplace_back(i, j);
  return v;
}

}  // namespace

// Proposition 1, last claim, in its general form: the internal forces (11) and (10') cancel, so
// sum_i p_dot_i = sum_i u^t_i with no obstacle (= N_t u^t for one u^t on N_t). Also on rings and
// grids squeezed so that many pairs are within the proximity range.
TEST(Team, InternalForcesCancelAtEveryStep) {
  std::mt19937 rng(1001);
  const std::vector<Formation> forms = {Formation::square(2.0), Formation::tetrahedron(2.0), Formation::ring(8, 1.6),
                                        Formation::grid(9, 2.0), Formation::ring(12, 1.8)};
  long steps = 0, euler_steps = 0, proximity_steps = 0;
  double worst_field = 0.0, worst_dp = 0.0, worst_internal = 0.0;
  for (int run = 0; run < 40; ++run) {
    const Formation& f = forms[static_cast<std::size_t>(run) % forms.size()];
    Driven d(fastParams(), f, placed(f, randomRotation(rng), Vec3(0, 0, -2)));
    Vec3 ut = Vec3::Zero();
    double next_switch = 0.0;
    for (int k = 0; k < 150 * 15; ++k) {
      const double t = k * kDt;
      if (t >= next_switch) {
        ut = randomBall(rng, 1.0);
        for (auto& b : d.in_set) b = (rng() & 1u) ? 1 : 0;
        // Half the time everyone pushes toward the centroid: the team crowds, (10') acts.
        if (rng() % 2 == 0) ut = Vec3::Zero();
        next_switch = t + uni(rng, 0.1, 2.0);
      }
      Vec3 centroid = Vec3::Zero();
      for (int i = 0; i < d.team.size(); ++i) centroid += d.team.vpPosition(i) / d.team.size();
      for (int i = 0; i < d.team.size(); ++i) {
        const Vec3 in = centroid - d.team.vpPosition(i);
        d.ut[static_cast<std::size_t>(i)] = ut.isZero() ? Vec3(1.5 * in.normalized()) : ut;
      }
      d.step(t, {});
      Vec3 sum_field = Vec3::Zero(), sum_dp = Vec3::Zero(), sum_ut = Vec3::Zero(), sum_internal = Vec3::Zero();
      double scale = 0.0;
      bool all_euler = true;
      for (int i = 0; i < d.team.size(); ++i) {
        const VpState& s = d.state(i);
        sum_field += s.ut_ned_mps + s.uc_ned_mps + s.uo_ned_mps + s.up_ned_mps;
        sum_internal += s.uc_ned_mps + s.up_ned_mps;
        sum_dp += s.dp_ned_mps;
        sum_ut += s.ut_ned_mps;
        scale += s.ut_ned_mps.norm() + s.uc_ned_mps.norm() + s.up_ned_mps.norm();
        all_euler = all_euler && s.substeps == 1 && !s.speed_capped;
        ASSERT_EQ(s.uo_ned_mps, Vec3::Zero());
      }
      if (d.team.lastProximityPairs() > 0) ++proximity_steps;
      const double e_int = sum_internal.norm() / (1.0 + scale);
      worst_internal = std::max(worst_internal, e_int);
      ASSERT_LT(e_int, 1e-12) << "run " << run << " step " << k;
      const double e_field = (sum_field - sum_ut).norm() / (1.0 + scale);
      worst_field = std::max(worst_field, e_field);
      if (all_euler) {
        const double e_dp = (sum_dp - sum_ut).norm() / (1.0 + scale);
        worst_dp = std::max(worst_dp, e_dp);
        ASSERT_LT(e_dp, 1e-12);
        ++euler_steps;
      }
      ++steps;
    }
  }
  std::printf("internal forces: %ld team steps (%ld with pairs within the proximity range): worst |sum(uc + up)| "
              "%.3g relative, worst sum(dp) - sum(ut) %.3g over the %ld single-Euler steps\n",
              steps, proximity_steps, worst_internal, worst_dp, euler_steps);
  EXPECT_GT(proximity_steps, steps / 20) << "the runs must exercise the proximity term";
  EXPECT_GT(euler_steps, steps / 2);
}

namespace {

struct RunStats {
  double min_inter = 1e9, min_non_g = 1e9, max_edge = 0.0, min_clear = 1e9, max_speed = 0.0, max_acc = 0.0;
  long caps = 0, substep_limits = 0, steps = 0;
};

/// One random run of `duration_s` with a wall with a 2.5 m gap, the ground, ground boxes and
/// sometimes a pole / sphere; random bounded u^t switching at random times on random control
/// sets (sometimes heterogeneous). Asserts no collision, separation, penetration, NaN, and that
/// every pair (G or not) stays apart by more than the proximity barrier.
void randomRun(std::uint32_t seed, double duration_s, RunStats* st, double u_bar = 1.0, int hetero_in_5 = 1) {
  std::mt19937 rng(seed);
  const VpParams prm;
  const Formation f = (seed % 4 == 3)   ? Formation::ring(8, 1.8)
                      : (seed % 4 == 2) ? Formation::tetrahedron(2.0)
                                        : Formation::square(2.0);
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
  Driven d(fastParams(prm), f, p0);
  const int n = f.num_agents;
  const Vec3 gap_point(wall_n + 3.0, gap_e, -2.0);
  const double barrier = d.team.uav(0).vp.vp().proximityPotential().distance_m();
  double next_switch = 0.0;
  const long steps = static_cast<long>(duration_s / kDt);
  for (long k = 0; k < steps; ++k) {
    const double t = k * kDt;
    if (t >= next_switch) {
      for (auto& b : d.in_set) b = (rng() & 1u) ? 1 : 0;
      Vec3 centroid = Vec3::Zero();
      for (int i = 0; i < n; ++i) centroid += d.team.vpPosition(i) / n;
      const bool hetero = static_cast<int>(rng() % 5) < hetero_in_5;
      const Vec3 common = (rng() % 5 < 2) ? Vec3((gap_point - centroid).normalized() * u_bar * uni(rng, 0.5, 1.0))
                                          : randomBall(rng, u_bar);
      for (int i = 0; i < n; ++i) d.ut[static_cast<std::size_t>(i)] = hetero ? randomBall(rng, u_bar) : common;
      next_switch = t + uni(rng, 0.2, 3.0);
    }
    d.step(t, obs);
    for (const Edge& e : f.edges) {
      const double dist = (d.team.vpPosition(e.i) - d.team.vpPosition(e.j)).norm();
      st->max_edge = std::max(st->max_edge, dist);
      ASSERT_GT(dist, prm.inter_vp.collision_distance_m) << "collision, seed " << seed << " t " << t;
      ASSERT_LT(dist, prm.inter_vp.separation_distance_m) << "separation, seed " << seed << " t " << t;
    }
    for (int i = 0; i < n; ++i) {
      for (int j = i + 1; j < n; ++j) {
        const double dist = (d.team.vpPosition(i) - d.team.vpPosition(j)).norm();
        st->min_inter = std::min(st->min_inter, dist);
        if (!d.team.inG(i, j)) st->min_non_g = std::min(st->min_non_g, dist);
        ASSERT_GT(dist, barrier) << "pair " << i << "-" << j << " inside the proximity barrier, seed " << seed;
      }
      const VpState& s = d.state(i);
      ASSERT_TRUE(s.p_ned_m.allFinite() && s.dp_ned_mps.allFinite() && s.ddp_ned_mps2.allFinite());
      for (const Obstacle& o : obs) {
        const double c = o.distance_m(s.p_ned_m);
        st->min_clear = std::min(st->min_clear, c);
        ASSERT_GT(c, prm.obstacle.collision_margin_m) << "penetration, seed " << seed << " t " << t << " "
                                                      << toString(o.kind());
      }
      st->max_speed = std::max(st->max_speed, s.dp_ned_mps.norm());
      st->max_acc = std::max(st->max_acc, s.ddp_ned_mps2.norm());
    }
    ++st->steps;
  }
  for (int i = 0; i < n; ++i) {
    st->caps += static_cast<long>(d.team.uav(i).vp.vp().speedCapCount());
    st->substep_limits += static_cast<long>(d.team.uav(i).vp.vp().substepLimitCount());
  }
}

}  // namespace

// Proposition 1, first claims, over long random runs (100 runs x 60 s at 150 Hz).
TEST(Team, LongRandomRunsNoCollisionNoSeparationNoPenetration) {
  RunStats st;
  for (std::uint32_t run = 0; run < 100; ++run) {
    randomRun(9000u + run, 60.0, &st);
    if (HasFatalFailure()) return;
  }
  const VpParams prm;
  std::printf("100 runs x 60 s (%ld team steps): min inter-VP distance %.3f m (non-G pairs %.3f m), "
              "max edge distance %.3f m (d_sep %.2f), min obstacle clearance %.3f m (r_c %.2f); "
              "max |dp| %.2f m/s, max |ddp| %.2f m/s^2, speed caps %ld, sub-step limits %ld\n",
              st.steps, st.min_inter, st.min_non_g, st.max_edge, prm.inter_vp.separation_distance_m, st.min_clear,
              prm.obstacle.collision_margin_m, st.max_speed, st.max_acc, st.caps, st.substep_limits);
  EXPECT_LE(st.max_speed, prm.max_speed_mps + 1e-9);
  EXPECT_LE(st.max_acc, prm.max_accel_mps2 + 1e-9);
}

// Stress beyond experiment 1: |u^t| <= 2.5 m/s, mostly heterogeneous (VPs driven apart and
// into each other and into obstacles): barriers saturate and sub-steps act; still no
// collision, separation or penetration (the caps 10 m/s >= N_t u_bar).
TEST(Team, StressRunsWithLargeHeterogeneousCommands) {
  RunStats st;
  for (std::uint32_t run = 0; run < 20; ++run) {
    randomRun(5000u + run, 60.0, &st, 2.5, 4);
    if (HasFatalFailure()) return;
  }
  std::printf("stress 20 runs x 60 s, |u_t| <= 2.5 m/s: min inter-VP %.3f m (non-G %.3f m), max edge %.3f m, "
              "min clearance %.3f m, max |dp| %.2f m/s, speed caps %ld, sub-step limits %ld\n",
              st.min_inter, st.min_non_g, st.max_edge, st.min_clear, st.max_speed, st.caps, st.substep_limits);
}

// Experiment 1: the 2 m square pushed at 0.5-1 m/s through the 2.5 m gap passes, deforming;
// the proximity term never acts (its range stays below the closest pair's distance).
TEST(Team, SquarePassesTheGapOfExperimentOne) {
  std::mt19937 rng(61);
  const VpParams prm;
  const Formation f = Formation::square(2.0);
  double min_inter = 1e9, min_clear = 1e9, max_edge = 0.0;
  std::uint64_t proximity_steps = 0;
  for (int c = 0; c < 20; ++c) {
    const double yaw = uni(rng, -0.3, 0.3), gap_e = uni(rng, -0.5, 0.5), speed = uni(rng, 0.5, 1.0);
    std::vector<Obstacle> obs = makeWallWithGap(0.0, 0.3, 0.0, 10.0, 4.0, gap_e, 2.5);
    obs.push_back(Obstacle::plane(Vec3::Zero(), Vec3(0, 0, -1)));
    Driven d(fastParams(prm), f, placed(f, Eigen::AngleAxisd(yaw, Vec3::UnitZ()).toRotationMatrix(), Vec3(-5.0, 0.0, -1.5)));
    for (auto& u : d.ut) u = Vec3(speed, 0.0, 0.0);
    for (int k = 0; k < 150 * 40; ++k) {
      d.step(k * kDt, obs);
      for (const Edge& e : f.edges) {
        const double dist = (d.team.vpPosition(e.i) - d.team.vpPosition(e.j)).norm();
        min_inter = std::min(min_inter, dist);
        max_edge = std::max(max_edge, dist);
      }
      for (int i = 0; i < 4; ++i) for (const Obstacle& o : obs) min_clear = std::min(min_clear, o.distance_m(d.team.vpPosition(i)));
    }
    proximity_steps += d.team.proximityActiveSteps();
    for (int i = 0; i < 4; ++i) EXPECT_GT(d.team.vpPosition(i).x(), 2.0) << "case " << c << ": VP " << i << " did not pass";
  }
  std::printf("gap passage (20 cases): min inter-VP %.3f m, max edge %.3f m, min clearance %.3f m, "
              "VP steps with a pair within the proximity range %llu\n",
              min_inter, max_edge, min_clear, static_cast<unsigned long long>(proximity_steps));
  EXPECT_GT(min_inter, prm.inter_vp.collision_distance_m);
  EXPECT_LT(max_edge, prm.inter_vp.separation_distance_m);
  EXPECT_GT(min_clear, prm.obstacle.collision_margin_m);
}

// Without input the team converges to its nominal shape and V (with the proximity term) does not
// increase: V_dot = -sum ||W_i||^2 <= 0 (Proposition 1's proof with u^t = 0); the centroid stays
// put (sum p_dot = 0, to the sub-steps' effect). The flat square (K4 in a plane) is infinitesimally flexible out of its
// plane in 3-D: an out-of-plane offset z changes edge lengths only by O(z^2), so that mode decays
// like 1/sqrt(t) instead of exponentially; it is perturbed by up to 0.5 m in its plane plus up to
// 0.1 m out of it, the tetrahedron by up to 0.5 m in 3-D. A ring of 8 starts squeezed to 55 % of
// its size, so that non-neighbours start within the proximity range: (10') acts and V still
// never increases.
TEST(Team, FormationsConvergeToNominalShapeFromPerturbedStarts) {
  std::mt19937 rng(2718);
  const std::vector<Formation> forms = {Formation::square(2.0), Formation::tetrahedron(2.0), Formation::ring(8, 1.8)};
  const char* names[] = {"square 2 m (in-plane +-0.5, out-of-plane +-0.1)", "tetrahedron 2 m (3-D +-0.5)",
                         "ring 8 x 1.8 m (squeezed to 55 %)"};
  for (int fi = 0; fi < 3; ++fi) {
    const Formation& f = forms[static_cast<std::size_t>(fi)];
    const int n = f.num_agents;
    double worst_err = 0.0, worst_drift = 0.0, worst_v_increase = 0.0, worst_err0 = 0.0;
    double v_prox0 = 0.0;
    const double settle_s = 30.0;
    for (int c = 0; c < 30; ++c) {
      const Mat3 R = fi != 1 ? Mat3(Eigen::AngleAxisd(uni(rng, -kPi, kPi), Vec3::UnitZ())) : randomRotation(rng);
      const Vec3 centre(uni(rng, -5, 5), uni(rng, -5, 5), -2);
      std::vector<Vec3> p0 = placed(f, R, centre);
      for (auto& p : p0) {
        if (fi == 0) {
          const double a = uni(rng, -kPi, kPi), r = 0.5 * std::sqrt(uni(rng, 0, 1));
          p += Vec3(r * std::cos(a), r * std::sin(a), uni(rng, -0.1, 0.1));
        } else if (fi == 1) {
          p += randomBall(rng, 0.5);
        } else {
          p = centre + 0.55 * (p - centre) + randomBall(rng, 0.05);
        }
      }
      Driven d(fastParams(), f, p0);  // the starts may be deformed: the range is checked on the nominal shape
      Vec3 c0 = Vec3::Zero();
      for (const Vec3& p : p0) c0 += p / n;
      for (const Edge& e : f.edges)
        worst_err0 = std::max(worst_err0, std::abs((p0[static_cast<std::size_t>(e.i)] - p0[static_cast<std::size_t>(e.j)]).norm() - e.desired_m));
      v_prox0 = std::max(v_prox0, d.team.proximityPotential());
      double v_prev = d.team.totalPotential({});
      for (int k = 0; k < static_cast<int>(settle_s * 150); ++k) {
        d.step(k * kDt, {});
        const double v = d.team.totalPotential({});
        worst_v_increase = std::max(worst_v_increase, v - v_prev);
        ASSERT_LE(v, v_prev + 1e-12) << names[fi] << ": V increased at step " << k;
        v_prev = v;
        for (int i = 0; i < n; ++i) ASSERT_LT((d.team.vpPosition(i) - c0).norm(), 8.0);  // bounded
      }
      Vec3 c1 = Vec3::Zero();
      for (int i = 0; i < n; ++i) c1 += d.team.vpPosition(i) / n;
      worst_drift = std::max(worst_drift, (c1 - c0).norm());
      for (const Edge& e : f.edges)
        worst_err = std::max(worst_err, std::abs((d.team.vpPosition(e.i) - d.team.vpPosition(e.j)).norm() - e.desired_m));
    }
    std::printf("%s: initial worst edge error %.3f m (proximity potential up to %.3f m^2/s), after %.0f s %.2e m; "
                "centroid drift %.2e m, max V increase per step %.2e\n",
                names[fi], worst_err0, v_prox0, settle_s, worst_err, worst_drift, worst_v_increase);
    // The squeezed ring starts deep in the barriers: its first steps are sub-stepped, which
    // breaks the exact sum identity by a little, and it converges more slowly.
    EXPECT_LT(worst_err, fi == 2 ? 0.03 : 0.01) << names[fi];
    EXPECT_LT(worst_drift, fi == 2 ? 1e-2 : 1e-3);
    if (fi == 2) {
      EXPECT_GT(v_prox0, 0.0) << "the squeezed ring must start with the proximity term acting";
    }
  }
}

// The case (11) alone does not cover: a ring of 10 pushed into a wall folds, and two VPs that are
// not neighbours on G close in. With (10') every pair stays beyond the saturation distance r_sat
// of the term; with it off (the paper's VP layer) a non-G pair comes closer than the UAVs' contact
// distance plus the tracking allowance.
TEST(Team, ARingPushedIntoAWallDoesNotFoldOntoItself) {
  const Formation f = Formation::ring(10, 1.8);
  std::vector<Obstacle> obs = {Obstacle::plane(Vec3(0, 0, 0), Vec3(-1, 0, 0))};  // a wall at North 0, free space South
  auto fold = [&](bool proximity) {
    VpParams vp;
    vp.proximity.enabled = proximity;
    Driven d(fastParams(vp), f, placed(f, Mat3::Identity(), Vec3(-5.0, 0.0, -2.0)));
    for (auto& u : d.ut) u = Vec3(1.0, 0.0, 0.0);
    // Half the ring is pushed North into the wall, and its two flanks toward each other.
    for (int i = 0; i < 10; ++i) {
      const Vec3 p = d.team.vpPosition(i);
      d.ut[static_cast<std::size_t>(i)] = Vec3(1.0, p.y() > 0 ? -0.6 : 0.6, 0.0);
    }
    double min_non_g = 1e9;
    for (int k = 0; k < 150 * 20; ++k) {
      d.step(k * kDt, obs);
      for (const auto& pr : nonEdges(d.team))
        min_non_g = std::min(min_non_g, (d.team.vpPosition(pr.first) - d.team.vpPosition(pr.second)).norm());
    }
    return min_non_g;
  };
  const double with_term = fold(true), paper = fold(false);
  const ProximityPotential pot{ProximityParams{}};  // the defaults the team flew
  std::printf("ring of 10 folded against a wall: closest non-G pair %.3f m with (10') (r_sat %.3f m), %.3f m without\n",
              with_term, pot.saturationDistance_m(), paper);
  EXPECT_GT(with_term, pot.saturationDistance_m() - 1e-3);
  EXPECT_LT(paper, pot.distance_m()) << "the fold must be a real test of the term";
}

// The neighbour search (spatial hash) finds every pair within range: the team's count of pairs
// within R equals brute force at every step of a crowding grid of 64, and the potential of those
// pairs is what the VPs feel.
TEST(Team, ProximitySearchFindsEveryPairWithinRange) {
  const Formation f = Formation::grid(64, 1.6);
  Driven d(fastParams(), f, placed(f, Mat3::Identity(), Vec3(0, 0, -2)));
  std::mt19937 rng(5);
  const double R = d.team.uav(0).vp.vp().proximityPotential().range_m();
  std::uint64_t total = 0;
  for (int k = 0; k < 600; ++k) {
    Vec3 centroid = Vec3::Zero();
    for (int i = 0; i < 64; ++i) centroid += d.team.vpPosition(i) / 64.0;
    for (int i = 0; i < 64; ++i)
      d.ut[static_cast<std::size_t>(i)] = 0.7 * (centroid - d.team.vpPosition(i)).normalized() + randomBall(rng, 0.5);
    std::uint64_t brute = 0;  // pairs within R in the snapshot the step reads
    for (int i = 0; i < 64; ++i)
      for (int j = i + 1; j < 64; ++j) brute += (d.team.vpPosition(i) - d.team.vpPosition(j)).norm() < R;
    d.step(k * kDt, {});
    ASSERT_EQ(d.team.lastProximityPairs(), brute) << "step " << k;
    total += brute;
  }
  std::printf("proximity search, grid of 64 crowding: %llu pair-steps within R, all found\n",
              static_cast<unsigned long long>(total));
  EXPECT_GT(total, 1000u);
}

// The cost of one team VP step grows linearly with N: printed for N = 64 .. 4096 (a benchmark
// figure, not a timed assertion); in free flight the neighbour search is skipped on most steps.
TEST(Team, StepCostPerVpIsFlatInN) {
  constexpr int kSteps = 40;
  // Flies a grid of n VPs, `spacing_m` apart, together at 0.5 m/s for kSteps steps after the
  // first; prints the cost per VP step and returns the searches made in kSteps + 1 steps.
  const auto fly = [](int n, double spacing_m, const char* label) {
    const Formation f = Formation::grid(n, spacing_m);
    Driven d(fastParams(), f, placed(f, Mat3::Identity(), Vec3(0, 0, -2)));
    for (auto& u : d.ut) u = Vec3(0.5, 0, 0);
    d.step(0.0, {});
    const auto t0 = std::chrono::steady_clock::now();
    for (int k = 1; k <= kSteps; ++k) d.step(k * kDt, {});
    const double s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    std::printf("[ bench    ] team VP step, %s of %4d: %.2f us per VP (u^t and H included), %llu searches in %d steps\n",
                label, n, 1e6 * s / (kSteps * n), static_cast<unsigned long long>(d.team.proximitySearches()), kSteps + 1);
    return d.team.proximitySearches();
  };
  // In free flight (2 m apart, moving together) the search is skipped on most steps.
  for (int n : {64, 256, 1024, 4096}) EXPECT_LT(fly(n, 2.0, "grid"), static_cast<std::uint64_t>(kSteps) / 4);
  // Packed (1.28 m apart, just beyond the range R plus one step's motion, so no VP has a budget of
  // motion left): the search runs on every step, the worst case of the proximity term's cost.
  for (int n : {64, 1024}) EXPECT_EQ(fly(n, 1.28, "packed grid"), static_cast<std::uint64_t>(kSteps) + 1);
}

TEST(Team, BadParametersNameTheKey) {
  // A formation edge outside (d_col, d_sep) of the potential: named by edge.
  EXPECT_NE(errorOf([] { Team t(fastParams(), Formation::ring(40, 2.5), placed(Formation::ring(40, 2.5), Mat3::Identity(), Vec3::Zero())); })
                .find("formation.edges["),
            std::string::npos);
  EXPECT_NE(errorOf([] { Team t(fastParams(), Formation::square(2.0), std::vector<Vec3>(3, Vec3::Zero())); })
                .find("team.start_ned_m"),
            std::string::npos);
  // A proximity range reaching into the undeformed shape (pairs 1.2 m apart, range 1.25 m).
  EXPECT_NE(errorOf([] {
              const Formation f = Formation::grid(4, 1.2);
              Team t(fastParams(), f, placed(f, Mat3::Identity(), Vec3::Zero()));
            }).find("vp.proximity_range_m"),
            std::string::npos);
  VpParams off;
  off.proximity.enabled = false;  // the paper's layer: no such requirement
  EXPECT_EQ(errorOf([&] {
              const Formation f = Formation::grid(4, 1.2);
              Team t(fastParams(off), f, placed(f, Mat3::Identity(), Vec3::Zero()));
            }),
            "");
}

// Per-step cost: no heap allocation in Team::stepVps once warm (256-VP grid with obstacles,
// crowding so that the proximity term acts).
TEST(Team, StepIsAllocationFree) {
  const Formation f = Formation::grid(256, 2.0);
  Driven d(fastParams(), f, placed(f, Mat3::Identity(), Vec3(0, 0, -2)));
  std::vector<Obstacle> obs = makeWallWithGap(20.0, 0.3, 0.0, 30.0, 4.0, 0.0, 2.5);
  obs.push_back(Obstacle::plane(Vec3::Zero(), Vec3(0, 0, -1)));
  auto push = [&] {
    Vec3 centroid = Vec3::Zero();
    for (int i = 0; i < 256; ++i) centroid += d.team.vpPosition(i) / 256.0;
    for (int i = 0; i < 256; ++i) d.ut[static_cast<std::size_t>(i)] = (centroid - d.team.vpPosition(i)).normalized();
  };
  for (int k = 0; k < 150; ++k) {  // warm: the team crowds, every peer scratch reaches its size
    push();
    d.step(k * kDt, obs);
  }
  const long before = g_allocations.load();
  std::uint64_t pairs = 0;
  for (int k = 150; k < 450; ++k) {
    d.step(k * kDt, obs);
    pairs += d.team.lastProximityPairs();
  }
  EXPECT_EQ(g_allocations.load() - before, 0);
  EXPECT_GT(pairs, 0u);
  for (int i = 0; i < 256; ++i) ASSERT_TRUE(d.team.vpPosition(i).allFinite());
}
