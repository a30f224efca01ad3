// BulletWorld's free-flight shortcut: bit-identical to Bullet's own step, taken only while the
// team is provably clear, and FreeFlightClearance's answer against a brute-force check of every
// pair and obstacle. Figures are printed so that the share of shortcut steps can be read.
#include "swarm_teleop/sim/bullet_quadrotor.hpp"
#include "swarm_teleop/sim/bullet_world.hpp"
#include "swarm_teleop/sim/free_flight_clearance.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <limits>
#include <memory>
#include <random>
#include <vector>

namespace {

using swarm_teleop::core::Mat3;
using swarm_teleop::core::Obstacle;
using swarm_teleop::core::ParamError;
using swarm_teleop::core::RigidBodyState;
using swarm_teleop::core::Vec2;
using swarm_teleop::core::Vec3;
using swarm_teleop::core::Vec4;
using swarm_teleop::sim::BulletQuadrotor;
using swarm_teleop::sim::BulletQuadrotorParams;
using swarm_teleop::sim::BulletWorld;
using swarm_teleop::sim::BulletWorldParams;
using swarm_teleop::sim::FreeFlightClearance;

// Every double of every body's state, for an exact comparison (== treats -0 and +0 alike, which
// memcmp would not; Bullet's own write-back turns -0 into +0, and so does the shortcut).
std::vector<double> flatState(const std::vector<std::unique_ptr<BulletQuadrotor>>& quads) {
  std::vector<double> out;
  for (const auto& q : quads) {
    const RigidBodyState s = q->state();
    out.insert(out.end(), s.pos_ned_m.data(), s.pos_ned_m.data() + 3);
    out.insert(out.end(), s.vel_ned_mps.data(), s.vel_ned_mps.data() + 3);
    out.insert(out.end(), s.R_body_to_ned.data(), s.R_body_to_ned.data() + 9);
    out.insert(out.end(), s.rate_body_rps.data(), s.rate_body_rps.data() + 3);
    const Vec3 f = q->specificForceBody_mps2();
    out.insert(out.end(), f.data(), f.data() + 3);
  }
  return out;
}

// A team of `n` quadrotors in one world, driven by seeded random rotor commands and winds.
struct Team {
  BulletWorld world;
  std::vector<std::unique_ptr<BulletQuadrotor>> quads;
  std::mt19937 rng;

  Team(bool shortcut, int n, double spacing_m, const std::vector<Obstacle>& obstacles,
       unsigned seed)
      : world(params(shortcut)), rng(seed) {
    world.addObstacles(obstacles);
    BulletQuadrotorParams p;
    p.drag_coeff_Nspm = 0.1;
    std::uniform_real_distribution<double> u(-1.0, 1.0);
    for (int i = 0; i < n; ++i) {
      RigidBodyState s;
      s.pos_ned_m = Vec3(spacing_m * (i % 4), spacing_m * (i / 4), -2.0);
      s.vel_ned_mps = Vec3(0.1 * u(rng), 0.1 * u(rng), 0.05 * u(rng));
      s.rate_body_rps = Vec3(0.05 * u(rng), 0.05 * u(rng), 2.0 * u(rng));  // gyroscopic term busy
      quads.push_back(std::make_unique<BulletQuadrotor>(world, p, s));
    }
  }
  static BulletWorldParams params(bool shortcut) {
    BulletWorldParams wp;
    wp.free_flight_shortcut = shortcut;
    return wp;
  }
  // One physics step; every 50 steps new commands near hover (common part +-3 %, differential
  // +-1 mN, so that the open-loop team wanders but does not tumble) and a new wind per UAV.
  void step(int k) {
    std::uniform_real_distribution<double> common(2.85, 3.03), diff(-0.001, 0.001),
        wind(-0.4, 0.4);
    for (auto& q : quads) {
      if (k % 50 == 0) {
        const double c = common(rng);
        q->setRotorCommands(Vec4(c + diff(rng), c + diff(rng), c + diff(rng), c + diff(rng)));
        q->setWindForceNed_N(Vec3(wind(rng), wind(rng), wind(rng)));
      }
      q->applyForcesForStep(1e-3);
    }
    world.step(1e-3);
  }
};

TEST(FreeFlightShortcut, FreeFlightIsBitIdenticalToBulletsStep) {
  // Twelve UAVs 3 m apart over a ground plane, 4 s of random commands: no contact, so the
  // shortcut world must take (nearly) every step itself and match Bullet to the last bit.
  const std::vector<Obstacle> ground = {Obstacle::plane(Vec3::Zero(), Vec3(0, 0, -1))};
  Team bullet(false, 12, 3.0, ground, 11), shortcut(true, 12, 3.0, ground, 11);
  int first_mismatch = -1;
  double min_alt_m = 1e9, min_dist_m = 1e9;  // the team wanders: how close it came
  for (int k = 0; k < 4000; ++k) {
    bullet.step(k);
    shortcut.step(k);
    for (const auto& a : shortcut.quads) {
      min_alt_m = std::min(min_alt_m, -a->state().pos_ned_m.z());
      for (const auto& b : shortcut.quads) {
        if (a != b) min_dist_m = std::min(min_dist_m, (a->state().pos_ned_m - b->state().pos_ned_m).norm());
      }
    }
    if (first_mismatch < 0 && flatState(bullet.quads) != flatState(shortcut.quads)) {
      first_mismatch = k;
    }
  }
  std::printf("[ figures  ] free flight, 12 UAVs, 4000 steps: %llu by the shortcut, %llu "
              "clearance checks, first mismatch at step %d\n",
              static_cast<unsigned long long>(shortcut.world.shortcutStepCount()),
              static_cast<unsigned long long>(shortcut.world.clearanceCheckCount()),
              first_mismatch);
  std::printf("[ figures  ] lowest altitude %.2f m, closest pair %.2f m between centres\n",
              min_alt_m, min_dist_m);
  EXPECT_EQ(first_mismatch, -1);
  EXPECT_EQ(bullet.world.shortcutStepCount(), 0u);
  EXPECT_GT(shortcut.world.shortcutStepCount(), 3900u);
  EXPECT_LT(shortcut.world.clearanceCheckCount(), 200u);  // a hash rebuild is rare
  EXPECT_EQ(shortcut.world.contacts().uav_uav_events + shortcut.world.contacts().uav_obstacle_events,
            0u);
}

TEST(FreeFlightShortcut, ContactsGoThroughBulletAndTheOutcomeIsTheSame) {
  // Two UAVs thrown at each other and at a wall, then pressed together: Bullet must handle
  // every step near a contact, and the runs must stay identical, contacts included.
  const std::vector<Obstacle> wall = {Obstacle::box(Vec3(1.5, 0, -2), Vec3(0.1, 3, 2))};
  auto make = [&](bool shortcut) {
    auto t = std::make_unique<Team>(shortcut, 0, 1.0, wall, 5);
    BulletQuadrotorParams p;
    RigidBodyState a, b;
    a.pos_ned_m = Vec3(0, -1.5, -2);
    a.vel_ned_mps = Vec3(0.4, 0.8, 0);
    b.pos_ned_m = Vec3(0.1, 1.5, -2);
    b.vel_ned_mps = Vec3(0.2, -0.8, 0);
    t->quads.push_back(std::make_unique<BulletQuadrotor>(t->world, p, a));
    t->quads.push_back(std::make_unique<BulletQuadrotor>(t->world, p, b));
    return t;
  };
  auto bullet = make(false), shortcut = make(true);
  int first_mismatch = -1;
  std::uint64_t shortcut_while_touching = 0;
  for (int k = 0; k < 5000; ++k) {
    for (Team* t : {bullet.get(), shortcut.get()}) {
      for (auto& q : t->quads) {
        q->setRotorCommands(Vec4::Constant(1.2 * 9.80665 / 4.0));  // hover thrust
        q->applyForcesForStep(1e-3);
      }
      const std::uint64_t before = t->world.shortcutStepCount();
      t->world.step(1e-3);
      const auto& c = t->world.contacts();
      if (t == shortcut.get() && t->world.shortcutStepCount() > before &&
          c.uav_uav_touching + c.uav_obstacle_touching > 0) {
        ++shortcut_while_touching;
      }
    }
    if (first_mismatch < 0 && flatState(bullet->quads) != flatState(shortcut->quads)) {
      first_mismatch = k;
    }
  }
  const auto& cb = bullet->world.contacts();
  const auto& cs = shortcut->world.contacts();
  std::printf("[ figures  ] contact run: %llu UAV-UAV, %llu UAV-obstacle events (Bullet) vs "
              "%llu, %llu (shortcut); %llu of 5000 steps by the shortcut; first mismatch %d\n",
              static_cast<unsigned long long>(cb.uav_uav_events),
              static_cast<unsigned long long>(cb.uav_obstacle_events),
              static_cast<unsigned long long>(cs.uav_uav_events),
              static_cast<unsigned long long>(cs.uav_obstacle_events),
              static_cast<unsigned long long>(shortcut->world.shortcutStepCount()), first_mismatch);
  EXPECT_GT(cb.uav_uav_events, 0u);  // the run does exercise both kinds of contact
  EXPECT_GT(cb.uav_obstacle_events, 0u);
  EXPECT_EQ(cs.uav_uav_events, cb.uav_uav_events);
  EXPECT_EQ(cs.uav_obstacle_events, cb.uav_obstacle_events);
  EXPECT_EQ(shortcut_while_touching, 0u);
  EXPECT_GT(shortcut->world.shortcutStepCount(), 500u);  // the approach flights are free
  EXPECT_EQ(first_mismatch, -1);
}

TEST(FreeFlightShortcut, BadParametersNameTheKey) {
  BulletWorldParams wp;
  wp.shortcut_clearance_m = 0.01;
  try {
    BulletWorld w(wp);
    FAIL() << "a 1 cm clearance was accepted";
  } catch (const ParamError& e) {
    EXPECT_NE(std::string(e.what()).find("bullet_world.shortcut_clearance_m"), std::string::npos);
  }
}

// --- FreeFlightClearance against brute force --------------------------------------------------

// Smallest gap of the team: sphere to sphere and sphere to obstacle [m].
double bruteForceGap(const std::vector<Vec3>& pos, const std::vector<double>& r,
                     const std::vector<Obstacle>& obstacles) {
  double gap = std::numeric_limits<double>::infinity();
  for (std::size_t i = 0; i < pos.size(); ++i) {
    for (std::size_t j = i + 1; j < pos.size(); ++j) {
      gap = std::min(gap, (pos[i] - pos[j]).norm() - r[i] - r[j]);
    }
    for (const auto& o : obstacles) gap = std::min(gap, o.distance_m(pos[i]) - r[i]);
  }
  return gap;
}

TEST(FreeFlightClearance, FullCheckAgreesWithBruteForce) {
  std::mt19937 rng(3);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  const std::vector<Obstacle> obstacles = {
      Obstacle::plane(Vec3::Zero(), Vec3(0, 0, -1)),
      Obstacle::box(Vec3(4, 4, -1), Vec3(0.5, 2, 1), 0.4),
      Obstacle::cylinder(Vec2(-3, 2), 0.3, -3, 0),
      Obstacle::sphere(Vec3(2, -3, -2), 0.6)};
  int clear = 0, not_clear = 0;
  for (int trial = 0; trial < 400; ++trial) {
    const int n = 1 + static_cast<int>(u(rng) * 60);
    const double box = 2.0 + 12.0 * u(rng);  // dense to sparse
    std::vector<Vec3> pos;
    std::vector<double> r;
    for (int i = 0; i < n; ++i) {
      pos.emplace_back(box * (u(rng) - 0.5), box * (u(rng) - 0.5), -0.5 - 4.0 * u(rng));
      r.push_back(0.2 + 0.3 * u(rng));
    }
    FreeFlightClearance c(0.1);
    c.setObstacles(obstacles);
    const bool expected = bruteForceGap(pos, r, obstacles) > 0.1;
    ASSERT_EQ(c.clear(pos, r), expected) << "trial " << trial << ", " << n << " UAVs";
    (expected ? clear : not_clear) += 1;
  }
  std::printf("[ figures  ] 400 random teams: %d clear, %d not\n", clear, not_clear);
  EXPECT_GT(clear, 40);
  EXPECT_GT(not_clear, 40);
}

TEST(FreeFlightClearance, MovesWithinTheBudgetsKeepTheMargin) {
  // After a successful check, any motion of each UAV inside its budget keeps every gap above
  // the margin, so clear() may answer from the anchors; one step past a budget re-checks.
  std::mt19937 rng(8);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  const std::vector<Obstacle> obstacles = {Obstacle::plane(Vec3::Zero(), Vec3(0, 0, -1))};
  std::vector<Vec3> pos;
  std::vector<double> r;
  for (int i = 0; i < 64; ++i) {
    pos.emplace_back(1.2 * (i % 8), 1.2 * (i / 8), -1.5 + 0.2 * u(rng));
    r.push_back(0.36);
  }
  FreeFlightClearance c(0.1);
  c.setObstacles(obstacles);
  ASSERT_TRUE(c.clear(pos, r));
  ASSERT_EQ(c.fullChecks(), 1u);
  const std::vector<double> budgets = c.budgets_m();
  double worst_gap = std::numeric_limits<double>::infinity();
  for (int trial = 0; trial < 200; ++trial) {
    std::vector<Vec3> moved = pos;
    for (std::size_t i = 0; i < moved.size(); ++i) {
      const Vec3 dir = Vec3(u(rng), u(rng), u(rng)).normalized();
      moved[i] += dir * budgets[i] * std::abs(u(rng));  // inside the budget
    }
    worst_gap = std::min(worst_gap, bruteForceGap(moved, r, obstacles));
    ASSERT_TRUE(c.clear(moved, r));
  }
  EXPECT_EQ(c.fullChecks(), 1u);  // every answer came from the anchors
  EXPECT_GE(worst_gap, 0.1);
  // Push UAV 0 straight at UAV 1 past its budget: the anchors go, and the full check runs.
  std::vector<Vec3> pushed = pos;
  pushed[0] += (pos[1] - pos[0]).normalized() * (budgets[0] * 1.01);
  c.clear(pushed, r);
  EXPECT_EQ(c.fullChecks(), 2u);
  std::printf("[ figures  ] 64 UAVs 1.2 m apart: budgets %.3f-%.3f m, worst gap inside them "
              "%.3f m\n", *std::min_element(budgets.begin(), budgets.end()),
              *std::max_element(budgets.begin(), budgets.end()), worst_gap);
}

TEST(FreeFlightClearance, BadPositionsAreNeverClear) {
  FreeFlightClearance c(0.1);
  const std::vector<double> r = {0.3, 0.3};
  EXPECT_TRUE(c.clear({Vec3(0, 0, -2), Vec3(3, 0, -2)}, r));
  const double nan = std::numeric_limits<double>::quiet_NaN();
  EXPECT_FALSE(c.clear({Vec3(0, 0, -2), Vec3(nan, 0, -2)}, r));  // ends the anchoring too
  FreeFlightClearance fresh(0.1);
  EXPECT_FALSE(fresh.clear({Vec3(0, 0, -2), Vec3(nan, 0, -2)}, r));
  FreeFlightClearance far(0.1);
  EXPECT_FALSE(far.clear({Vec3(0, 0, -2), Vec3(2e6, 0, -2)}, r));
  FreeFlightClearance sizes(0.1);
  EXPECT_FALSE(sizes.clear({Vec3(0, 0, -2)}, r));  // one position, two radii
  EXPECT_THROW(FreeFlightClearance(0.0), ParamError);
}

}  // namespace
