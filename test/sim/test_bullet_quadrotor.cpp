// The Bullet quadrotor against an independent integration of eqs. (1)-(2)
// (core::RigidBodyModel, RK4, driven through core::Mixer::wrenchFromRotorForces by the same
// core::RotorModel forces), plus free fall, hover, torque-free spin, contact counting and
// determinism. Figures are printed so that the tolerances can be checked against them.
#include "swarm_teleop/core/mixer.hpp"
#include "swarm_teleop/core/rigid_body_model.hpp"
#include "swarm_teleop/core/rotation.hpp"
#include "swarm_teleop/sim/bullet_quadrotor.hpp"
#include "swarm_teleop/sim/bullet_world.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <limits>
#include <random>

namespace {

using swarm_teleop::core::kGravity_mps2;
using swarm_teleop::core::Mat3;
using swarm_teleop::core::Mixer;
using swarm_teleop::core::Obstacle;
using swarm_teleop::core::ParamError;
using swarm_teleop::core::QuadrotorParams;
using swarm_teleop::core::RigidBodyModel;
using swarm_teleop::core::RigidBodyState;
using swarm_teleop::core::RotorModel;
using swarm_teleop::core::Vec2;
using swarm_teleop::core::Vec3;
using swarm_teleop::core::Vec4;
using swarm_teleop::sim::BulletQuadrotor;
using swarm_teleop::sim::BulletQuadrotorParams;
using swarm_teleop::sim::BulletWorld;

double rotationAngle(const Mat3& A, const Mat3& B) {  // angle of A^T B [rad]
  const double c = std::clamp(((A.transpose() * B).trace() - 1.0) / 2.0, -1.0, 1.0);
  return std::acos(c);
}

struct Errors {
  double pos_m = 0, vel_mps = 0, att_rad = 0, rate_rps = 0, accel_mps2 = 0;
  void maxWith(const Errors& o) {
    pos_m = std::max(pos_m, o.pos_m);
    vel_mps = std::max(vel_mps, o.vel_mps);
    att_rad = std::max(att_rad, o.att_rad);
    rate_rps = std::max(rate_rps, o.rate_rps);
    accel_mps2 = std::max(accel_mps2, o.accel_mps2);
  }
};

// One random open-loop flight: piecewise-constant rotor commands near hover (common part
// +-8 %, differential +-0.01 N per rotor, segments 0.1-0.5 s), random initial velocity,
// attitude and rate; optionally drag and a constant wind force. Returns the worst errors.
Errors compareRandomFlight(unsigned seed, double dt_s, double duration_s, bool with_air) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  BulletQuadrotorParams p;
  p.drag_coeff_Nspm = with_air ? 0.3 : 0.0;  // without air: eq. (1) alone
  const QuadrotorParams& v = p.vehicle;
  const double f_hover = v.hoverThrust_N() / 4.0;

  RigidBodyState s0;
  s0.pos_ned_m = Vec3(0.0, 0.0, -20.0);
  s0.vel_ned_mps = 0.5 * Vec3(u(rng), u(rng), u(rng));
  s0.R_body_to_ned =
      swarm_teleop::core::rotationFromEuler(Vec3(0.2 * u(rng), 0.2 * u(rng), 3.0 * u(rng)));
  s0.rate_body_rps = 0.3 * Vec3(u(rng), u(rng), u(rng));
  const Vec3 wind_N = with_air ? Vec3(0.5 * u(rng), 0.5 * u(rng), 0.2 * u(rng)) : Vec3::Zero();

  BulletWorld world;
  BulletQuadrotor quad(world, p, s0);
  quad.setWindForceNed_N(wind_N);
  RigidBodyModel ref(v, s0);
  RotorModel rotor(v, Vec4::Constant(f_hover));
  Mixer mixer(v);

  Errors worst;
  Vec4 cmd = Vec4::Constant(f_hover);
  double next_switch_s = 0.0;
  const long n = std::lround(duration_s / dt_s);
  for (long k = 0; k < n; ++k) {
    const double t = k * dt_s;
    if (t >= next_switch_s) {
      const double common = f_hover * (1.0 + 0.08 * u(rng));
      for (int i = 0; i < 4; ++i) cmd(i) = common + 0.01 * u(rng);
      next_switch_s = t + 0.1 + 0.4 * (0.5 * (u(rng) + 1.0));
    }
    quad.setRotorCommands(cmd);
    quad.applyForcesForStep(dt_s);
    world.step(dt_s);
    // Reference: same lag model, same zero-order hold; delta from the start-of-step velocity,
    // exactly what the Bullet quadrotor applies.
    const Vec4& f = rotor.step(dt_s, cmd);
    const auto w = mixer.wrenchFromRotorForces(f);
    const Vec3 delta = -p.drag_coeff_Nspm * ref.state().vel_ned_mps + wind_N;
    ref.step(dt_s, w.thrust_N, w.torque_body_Nm, delta);

    const RigidBodyState a = quad.state(), b = ref.state();
    Errors e;
    e.pos_m = (a.pos_ned_m - b.pos_ned_m).norm();
    e.vel_mps = (a.vel_ned_mps - b.vel_ned_mps).norm();
    e.att_rad = rotationAngle(a.R_body_to_ned, b.R_body_to_ned);
    e.rate_rps = (a.rate_body_rps - b.rate_body_rps).norm();
    e.accel_mps2 = (quad.specificForceBody_mps2() - ref.specificForceBody_mps2()).norm();
    worst.maxWith(e);
  }
  EXPECT_EQ(quad.health().rejected(), 0u);
  EXPECT_EQ(world.contacts().uav_obstacle_events + world.contacts().uav_uav_events, 0u);
  return worst;
}

void printErrors(const char* what, const Errors& e) {
  std::printf("[ figures  ] %s: pos %.3e m, vel %.3e m/s, att %.3e rad, rate %.3e rad/s, "
              "specific force %.3e m/s^2\n",
              what, e.pos_m, e.vel_mps, e.att_rad, e.rate_rps, e.accel_mps2);
}

TEST(BulletQuadrotor, AgreesWithIndependentRk4IntegrationOfEqs1And2) {
  // 48 flights of 3 s at 1 kHz; half with drag c_d = 0.3 N s/m and a random wind force.
  // Bullet integrates semi-implicit Euler (first order) and holds the thrust *direction* of the
  // start of the step, the reference is RK4 (fourth order) with R(t) rotating inside the step.
  // The leading velocity error is therefore ~ (rho/m) |w| dt / 2 per unit time, i.e. about
  // g |w| T dt / 2 = 9.8 * 0.5 * 3 * 1e-3 / 2 = 7e-3 m/s after T = 3 s at |w| ~ 0.5 rad/s,
  // and the position error is of the same order (measured: 6-7e-3). The next test shows the
  // gap is exactly first order in dt. Bounds: ~1.5-2.5x the worst figures over these seeds.
  Errors worst;
  for (unsigned seed = 1; seed <= 48; ++seed) {
    worst.maxWith(compareRandomFlight(seed, 1e-3, 3.0, seed % 2 == 0));
  }
  printErrors("48 random flights, 3 s at 1 kHz, worst", worst);
  EXPECT_LT(worst.pos_m, 1.2e-2);
  EXPECT_LT(worst.vel_mps, 1.2e-2);
  EXPECT_LT(worst.att_rad, 5e-4);
  EXPECT_LT(worst.rate_rps, 1e-4);
  EXPECT_LT(worst.accel_mps2, 3e-3);
}

TEST(BulletQuadrotor, DisagreementIsFirstOrderInTheStep) {
  // If the disagreement is Bullet's O(dt) truncation (and not a modelling error: a wrong sign,
  // a missing torque, a frame mix-up), halving dt halves it.
  Errors e1, e2;
  for (unsigned seed = 101; seed <= 104; ++seed) {
    e1.maxWith(compareRandomFlight(seed, 1e-3, 3.0, true));
    e2.maxWith(compareRandomFlight(seed, 5e-4, 3.0, true));
  }
  printErrors("dt = 1 ms  ", e1);
  printErrors("dt = 0.5 ms", e2);
  const double rp = e1.pos_m / e2.pos_m, rv = e1.vel_mps / e2.vel_mps;
  const double ra = e1.att_rad / e2.att_rad, rw = e1.rate_rps / e2.rate_rps;
  std::printf("[ figures  ] error ratio dt/(dt/2): pos %.2f vel %.2f att %.2f rate %.2f\n", rp,
              rv, ra, rw);
  for (double r : {rp, rv, ra, rw}) {
    EXPECT_GT(r, 1.7);
    EXPECT_LT(r, 2.3);
  }
}

TEST(BulletQuadrotor, FreeFallIsSemiImplicitEulerOfGravity) {
  BulletWorld world;
  BulletQuadrotorParams no_air;
  no_air.drag_coeff_Nspm = 0.0;  // gravity alone (the default plant has air drag)
  BulletQuadrotor quad(world, no_air, RigidBodyState{}, Vec4::Zero());
  quad.setRotorCommands(Vec4::Zero());
  const double dt = 1e-3;
  double worst_f = 0.0;
  for (int k = 0; k < 1000; ++k) {
    quad.applyForcesForStep(dt);
    world.step(dt);
    worst_f = std::max(worst_f, quad.specificForceBody_mps2().norm());
  }
  const RigidBodyState s = quad.state();
  const double n = 1000, t = 1.0;
  // Semi-implicit Euler: v_n = n g dt, x_n = g dt^2 n (n + 1) / 2 (exact recurrences).
  EXPECT_NEAR(s.vel_ned_mps.z(), n * kGravity_mps2 * dt, 1e-10);
  EXPECT_NEAR(s.pos_ned_m.z(), kGravity_mps2 * dt * dt * n * (n + 1) / 2, 1e-10);
  const double analytic_err = s.pos_ned_m.z() - 0.5 * kGravity_mps2 * t * t;
  std::printf("[ figures  ] free fall 1 s: z - g t^2/2 = %.3e m (g t dt / 2 = %.3e), "
              "|specific force| <= %.1e m/s^2\n",
              analytic_err, 0.5 * kGravity_mps2 * t * dt, worst_f);
  EXPECT_NEAR(analytic_err, 0.5 * kGravity_mps2 * t * dt, 1e-9);
  EXPECT_LT(s.vel_ned_mps.head<2>().norm() + s.pos_ned_m.head<2>().norm(), 1e-12);
  EXPECT_LT(s.rate_body_rps.norm(), 1e-12);
  EXPECT_LT(worst_f, 1e-9);  // an accelerometer in free fall reads zero
}

TEST(BulletQuadrotor, HoverIsAnEquilibrium) {
  BulletWorld world;
  RigidBodyState s0;
  s0.pos_ned_m = Vec3(1.0, -2.0, -3.0);
  s0.R_body_to_ned = swarm_teleop::core::rotZ(0.7);
  BulletQuadrotor quad(world, BulletQuadrotorParams{}, s0);  // rotors at m g / 4
  const double f_h = quad.params().vehicle.hoverThrust_N() / 4.0;
  double worst_f = 0.0;
  for (int k = 0; k < 5000; ++k) {
    quad.setRotorCommands(Vec4::Constant(f_h));
    quad.applyForcesForStep(1e-3);
    world.step(1e-3);
    worst_f = std::max(
        worst_f, (quad.specificForceBody_mps2() - Vec3(0, 0, -kGravity_mps2)).norm());
  }
  const RigidBodyState s = quad.state();
  std::printf("[ figures  ] hover 5 s: drift %.1e m, |v| %.1e m/s, |w| %.1e rad/s, "
              "accelerometer error %.1e m/s^2\n",
              (s.pos_ned_m - s0.pos_ned_m).norm(), s.vel_ned_mps.norm(),
              s.rate_body_rps.norm(), worst_f);
  EXPECT_LT((s.pos_ned_m - s0.pos_ned_m).norm(), 1e-9);
  EXPECT_LT(s.vel_ned_mps.norm(), 1e-9);
  EXPECT_LT(s.rate_body_rps.norm(), 1e-12);
  EXPECT_LT(rotationAngle(s.R_body_to_ned, s0.R_body_to_ned), 1e-12);
  EXPECT_LT(worst_f, 1e-9);
}

TEST(BulletQuadrotor, TorqueFreeSpinConservesAngularMomentumApproximately) {
  BulletWorld world;
  RigidBodyState s0;
  s0.R_body_to_ned = swarm_teleop::core::rotationFromEuler(Vec3(0.3, -0.2, 1.0));
  s0.rate_body_rps = Vec3(1.5, -1.0, 5.0);  // precesses: J = diag(0.0115, 0.0115, 0.021)
  BulletQuadrotor quad(world, BulletQuadrotorParams{}, s0, Vec4::Zero());
  quad.setRotorCommands(Vec4::Zero());
  RigidBodyModel ref(quad.params().vehicle, s0);
  const Mat3 J = quad.params().vehicle.inertia();
  const Vec3 L0 = s0.R_body_to_ned * J * s0.rate_body_rps;
  const double E0 = 0.5 * s0.rate_body_rps.dot(J * s0.rate_body_rps);
  double worst_L = 0.0, worst_E = 0.0, worst_ref_L = 0.0, worst_att = 0.0;
  for (int k = 0; k < 5000; ++k) {
    quad.applyForcesForStep(1e-3);
    world.step(1e-3);
    ref.step(1e-3, 0.0, Vec3::Zero());
    const RigidBodyState s = quad.state();
    const Vec3 L = s.R_body_to_ned * J * s.rate_body_rps;
    worst_L = std::max(worst_L, (L - L0).norm() / L0.norm());
    worst_E = std::max(worst_E, std::abs(0.5 * s.rate_body_rps.dot(J * s.rate_body_rps) - E0) / E0);
    const RigidBodyState r = ref.state();
    worst_ref_L = std::max(worst_ref_L, (r.R_body_to_ned * J * r.rate_body_rps - L0).norm() /
                                            L0.norm());
    worst_att = std::max(worst_att, rotationAngle(s.R_body_to_ned, r.R_body_to_ned));
  }
  std::printf("[ figures  ] torque-free spin 5 s: Bullet |dL|/|L| %.2e, |dE|/E %.2e; RK4 "
              "|dL|/|L| %.2e; attitude gap %.2e rad\n",
              worst_L, worst_E, worst_ref_L, worst_att);
  // Bullet's implicit (backward Euler) gyroscopic step damps the precessing part of w by about
  // (Omega dt)^2 / 2 per step, Omega = (Jz - Jx) / Jx w_z ~ 4 rad/s here: ~0.4 % over 5 s.
  EXPECT_LT(worst_L, 1e-2);
  EXPECT_LT(worst_E, 1e-2);
  EXPECT_LT(worst_ref_L, 1e-9);
  // Precession phase: 26 rad of rotation in 5 s, a 0.15 % first-order phase lag -> 0.04 rad.
  EXPECT_LT(worst_att, 7.5e-2);
}

RigidBodyState at(const Vec3& pos_ned_m, const Vec3& vel_ned_mps = Vec3::Zero()) {
  RigidBodyState s;
  s.pos_ned_m = pos_ned_m;
  s.vel_ned_mps = vel_ned_mps;
  return s;
}

void run(BulletWorld& world, std::initializer_list<BulletQuadrotor*> quads, double t_s) {
  for (long k = 0; k < std::lround(t_s / 1e-3); ++k) {
    for (auto* q : quads) q->applyForcesForStep(1e-3);
    world.step(1e-3);
  }
}

TEST(BulletWorldContacts, TwoQuadrotorsPushedTogetherCountOneUavUavEvent) {
  BulletWorld world;
  BulletQuadrotorParams p;
  // Hovering (gravity balanced), 1.2 m apart (0.7 m gap), closing at 0.6 m/s, then pressed
  // together by a 0.5 N "wind" each: one touching episode that lasts, bounce included.
  BulletQuadrotor a(world, p, at(Vec3(0, -0.6, -2), Vec3(0, 0.3, 0)));
  BulletQuadrotor b(world, p, at(Vec3(0, 0.6, -2), Vec3(0, -0.3, 0)));
  a.setWindForceNed_N(Vec3(0, 0.5, 0));
  b.setWindForceNed_N(Vec3(0, -0.5, 0));
  run(world, {&a, &b}, 3.0);
  const auto& c = world.contacts();
  const double gap = (b.state().pos_ned_m - a.state().pos_ned_m).norm() - 2 * p.collision_radius_m;
  std::printf("[ figures  ] pushed pair: %llu UAV-UAV events, touching %u, centre gap - 2 r = "
              "%.2e m\n", static_cast<unsigned long long>(c.uav_uav_events), c.uav_uav_touching,
              gap);
  EXPECT_EQ(c.uav_uav_events, 1u);
  EXPECT_EQ(c.uav_uav_touching, 1u);
  EXPECT_EQ(c.uav_obstacle_events, 0u);
  EXPECT_LT(std::abs(gap), 5e-3);
}

TEST(BulletWorldContacts, GlancingBumpWithoutPenetrationCountsOneEvent) {
  // Bullet's speculative contacts stop an approach at d ~ +1e-5 m, so a soft bump never
  // penetrates: the counter must still see it (normal impulse or d <= 1 mm), exactly once.
  BulletWorld world;
  BulletQuadrotorParams p;
  BulletQuadrotor a(world, p, at(Vec3(0, -0.35, -2), Vec3(0, 0.4, 0)));
  BulletQuadrotor b(world, p, at(Vec3(0.1, 0.35, -2)));
  run(world, {&a, &b}, 1.5);
  const double closing = (b.state().vel_ned_mps - a.state().vel_ned_mps).y();
  std::printf("[ figures  ] glancing bump: %llu UAV-UAV events, separating at %.3f m/s\n",
              static_cast<unsigned long long>(world.contacts().uav_uav_events), closing);
  EXPECT_EQ(world.contacts().uav_uav_events, 1u);
  EXPECT_EQ(world.contacts().uav_uav_touching, 0u);  // they bounced apart
  EXPECT_GT(closing, 0.0);
}

TEST(BulletWorldContacts, DropOntoGroundBoxCountsOneEventPerLanding) {
  BulletWorld world;
  world.addObstacle(Obstacle::box(Vec3(0, 0, 0.5), Vec3(3, 3, 0.5)));  // top face at z = 0
  BulletQuadrotorParams p;
  BulletQuadrotor q(world, p, at(Vec3(0, 0, -0.5)), Vec4::Zero());
  q.setRotorCommands(Vec4::Zero());
  run(world, {&q}, 2.0);
  const double z_rest = q.state().pos_ned_m.z();
  EXPECT_EQ(world.contacts().uav_obstacle_events, 1u);
  EXPECT_EQ(world.contacts().uav_obstacle_touching, 1u);
  EXPECT_NEAR(z_rest, -0.5 * p.collision_height_m, 2e-3);
  // Take off at full thrust for 0.3 s, cut the motors, land again: a second episode.
  q.setRotorCommands(Vec4::Constant(p.vehicle.rotor_force_max_N));
  run(world, {&q}, 0.3);
  EXPECT_EQ(world.contacts().uav_obstacle_touching, 0u);
  q.setRotorCommands(Vec4::Zero());
  run(world, {&q}, 3.0);
  std::printf("[ figures  ] ground box: rest z %.4f m (expected %.4f), %llu events after 2 "
              "landings\n", z_rest, -0.5 * p.collision_height_m,
              static_cast<unsigned long long>(world.contacts().uav_obstacle_events));
  EXPECT_EQ(world.contacts().uav_obstacle_events, 2u);
  EXPECT_EQ(world.contacts().uav_uav_events, 0u);
}

TEST(BulletWorldContacts, ObstacleShapesMatchTheCoreGeometry) {
  // Drop a quadrotor (motors off) above / beside each kind of obstacle: Bullet must report a
  // landing exactly where core::Obstacle puts the surface, and nothing where it puts none.
  struct Case {
    const char* name;
    Obstacle o;
    Vec3 start;
    bool hits;
  };
  const double kYaw = 0.7;  // a long thin box along (cos 0.7, sin 0.7): checks the yaw sign
  const Vec2 along(std::cos(kYaw), std::sin(kYaw)), across(-std::sin(kYaw), std::cos(kYaw));
  const Case cases[] = {
      {"ground plane", Obstacle::plane(Vec3::Zero(), Vec3(0, 0, -1)), Vec3(3, 4, -0.5), true},
      {"yawed box on axis", Obstacle::box(Vec3(0, 0, 0.5), Vec3(2, 0.1, 0.5), kYaw),
       Vec3(1.5 * along.x(), 1.5 * along.y(), -0.4), true},
      {"yawed box across", Obstacle::box(Vec3(0, 0, 0.5), Vec3(2, 0.1, 0.5), kYaw),
       Vec3(1.5 * across.x(), 1.5 * across.y(), -0.4), false},
      {"pole on top", Obstacle::cylinder(Vec2(1, 1), 0.3, -2.0, 0.0), Vec3(1, 1, -2.4), true},
      {"beside pole", Obstacle::cylinder(Vec2(1, 1), 0.3, -2.0, 0.0), Vec3(1, 1.6, -2.4), false},
      {"sphere", Obstacle::sphere(Vec3(0, 0, 0), 1.0), Vec3(0, 0, -1.4), true},
      {"beside sphere", Obstacle::sphere(Vec3(0, 0, 0), 1.0), Vec3(1.3, 0, -1.4), false},
  };
  for (const Case& c : cases) {
    BulletWorld world;
    world.addObstacle(c.o);
    BulletQuadrotorParams p;
    BulletQuadrotor q(world, p, at(c.start), Vec4::Zero());
    q.setRotorCommands(Vec4::Zero());
    run(world, {&q}, 0.6);
    EXPECT_EQ(world.contacts().uav_obstacle_events, c.hits ? 1u : 0u) << c.name;
    if (c.hits) {
      // The bottom centre of the resting cylinder lies on the core's surface.
      const double d = c.o.distance_m(q.state().pos_ned_m + Vec3(0, 0, 0.5 * p.collision_height_m));
      std::printf("[ figures  ] %s: core distance of the landed bottom %.2e m\n", c.name, d);
      EXPECT_LT(std::abs(d), 3e-3) << c.name;
    }
  }
}

// A busy run (two quadrotors, random commands, landings and a collision) for determinism.
std::vector<double> busyRun() {
  BulletWorld world;
  world.addObstacle(Obstacle::box(Vec3(0, 0, 0.5), Vec3(3, 3, 0.5), 0.3));
  BulletQuadrotorParams p;
  p.drag_coeff_Nspm = 0.2;
  BulletQuadrotor a(world, p, at(Vec3(0, -0.3, -1), Vec3(0, 0.5, 0)));
  BulletQuadrotor b(world, p, at(Vec3(0.1, 0.3, -1), Vec3(0, -0.5, 0)));
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> u(2.0, 3.5);
  for (int k = 0; k < 3000; ++k) {
    if (k % 100 == 0) {
      a.setRotorCommands(Vec4(u(rng), u(rng), u(rng), u(rng)));
      b.setRotorCommands(Vec4(u(rng), u(rng), u(rng), u(rng)));
    }
    a.applyForcesForStep(1e-3);
    b.applyForcesForStep(1e-3);
    world.step(1e-3);
  }
  std::vector<double> out;
  for (const auto* q : {&a, &b}) {
    const RigidBodyState s = q->state();
    out.insert(out.end(), s.pos_ned_m.data(), s.pos_ned_m.data() + 3);
    out.insert(out.end(), s.vel_ned_mps.data(), s.vel_ned_mps.data() + 3);
    out.insert(out.end(), s.R_body_to_ned.data(), s.R_body_to_ned.data() + 9);
    out.insert(out.end(), s.rate_body_rps.data(), s.rate_body_rps.data() + 3);
  }
  out.push_back(static_cast<double>(world.contacts().uav_uav_events));
  out.push_back(static_cast<double>(world.contacts().uav_obstacle_events));
  return out;
}

TEST(BulletWorld, IdenticalRunsAreBitIdentical) {
  const std::vector<double> r1 = busyRun(), r2 = busyRun();
  ASSERT_EQ(r1.size(), r2.size());
  std::printf("[ figures  ] busy run: %g UAV-UAV and %g UAV-obstacle events\n", r1[36], r1[37]);
  EXPECT_GT(r1[36], 0.0);  // the run does exercise both kinds of contact
  EXPECT_GT(r1[37], 0.0);
  EXPECT_EQ(std::memcmp(r1.data(), r2.data(), r1.size() * sizeof(double)), 0);
}

TEST(BulletQuadrotor, BadInputsNeverReachBullet) {
  BulletWorld world;
  BulletQuadrotor q(world, BulletQuadrotorParams{}, at(Vec3(0, 0, -5)));
  const double nan = std::numeric_limits<double>::quiet_NaN();
  EXPECT_FALSE(q.setRotorCommands(Vec4(1, nan, 1, 1)));
  EXPECT_FALSE(q.setWindForceNed_N(Vec3(0, std::numeric_limits<double>::infinity(), 0)));
  EXPECT_TRUE(q.setRotorCommands(Vec4(-1, 20, 3, 3)));  // clamped to [0, 9]
  EXPECT_EQ(q.saturatedCommands(), 1u);
  EXPECT_FALSE(q.applyForcesForStep(nan));
  EXPECT_FALSE(world.step(-1e-3));
  EXPECT_EQ(world.health().rejected(), 1u);
  run(world, {&q}, 0.1);
  EXPECT_EQ(q.health().non_finite, 3u);
  EXPECT_TRUE(q.state().pos_ned_m.allFinite() && q.state().R_body_to_ned.allFinite());
  EXPECT_LE(q.rotorForces_N().maxCoeff(), 9.0);
  EXPECT_GE(q.rotorForces_N().minCoeff(), 0.0);
  RigidBodyState bad = q.state();
  bad.vel_ned_mps.x() = nan;
  EXPECT_THROW(q.setState(bad), ParamError);
  BulletQuadrotorParams p;
  p.collision_radius_m = 0.0;
  try {
    BulletQuadrotor r(world, p);
    ADD_FAILURE() << "accepted a zero radius";
  } catch (const ParamError& e) {
    EXPECT_NE(std::string(e.what()).find("bullet_quadrotor.collision_radius_m"), std::string::npos);
  }
  swarm_teleop::sim::BulletWorldParams wp;
  wp.solver_iterations = 0;
  EXPECT_THROW(BulletWorld w(wp), ParamError);
}

}  // namespace
