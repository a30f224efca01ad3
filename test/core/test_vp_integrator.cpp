// One virtual point, eq. (10)-(12): robust integration at barriers, the obstacle braking curve,
// smooth bounded p_ddot, bad input and bad parameters. The team's properties (Proposition 1, the
// exchange, the proximity term (10')) are in test/stack/test_team.cpp.
#include "swarm_teleop/core/vp_integrator.hpp"

#include <gtest/gtest.h>

#include <cstdio>
#include <cstdlib>
#include <functional>
#include <random>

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

std::string errorOf(const std::function<void()>& f) {
  try { f(); } catch (const ParamError& e) { return e.what(); }
  return "";
}

}  // namespace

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
  vp.step(kDt, Vec3::Zero(), VirtualPoint::Surroundings{nb.data(), 1, nullptr, 0, obs.data(), obs.size()});  // one neighbour missing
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
}
