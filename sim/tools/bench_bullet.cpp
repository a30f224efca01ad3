// bench_bullet: the machine's own reference for the runner's physics (docs/benchmarks.md,
// make bench): raw Bullet stepping of N free bodies shaped and weighted as the runner's
// quadrotors (sim/src/bullet_quadrotor.cpp: a cylinder of the vehicle's arm radius, its mass and
// principal inertia, gyroscopic term implicit, never deactivated) over a floor plane, in the world
// the runner uses (sim/src/bullet_world.cpp: btDbvtBroadphase, the sequential-impulse solver),
// at the runner's 1 kHz. Each step every body gets its hover thrust as one central force, so the
// team floats in a 2 m grid, 3 m up, without contact: only Bullet's own stepping is measured,
// none of the stack, sensors or rotor model.
//
//   bench_bullet [--uavs N] [--seconds S]      (defaults 256, 5; N in [1, 100000])
// Prints one JSON line: uavs, steps, wall_s, body_steps_per_s, ns_per_body_step and
// uav_s_per_wall_s (N x simulated seconds / wall seconds, the runner's figure).
#ifndef BT_USE_DOUBLE_PRECISION
#error "bench_bullet must be compiled with -DBT_USE_DOUBLE_PRECISION (pkg-config bullet-float64)"
#endif

#include <btBulletDynamicsCommon.h>

#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <memory>
#include <string>
#include <vector>

namespace {

int usage(const char* prog) {
  std::fprintf(stderr, "usage: %s [--uavs N] [--seconds S]   (N in [1, 100000], S in (0, 600])\n", prog);
  return 2;
}

}  // namespace

int main(int argc, char** argv) {
  long n = 256;
  double seconds = 5.0;
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    if ((a == "--uavs" || a == "--seconds") && i + 1 < argc) {
      char* end = nullptr;
      const double v = std::strtod(argv[++i], &end);
      if (end == argv[i] || *end != '\0') return usage(argv[0]);
      if (a == "--uavs") n = static_cast<long>(v); else seconds = v;
    } else {
      return usage(argv[0]);
    }
  }
  if (n < 1 || n > 100000 || !(seconds > 0.0 && seconds <= 600.0)) return usage(argv[0]);

  const double mass_kg = 1.2, g = 9.80665, dt = 1e-3;  // the runner's vehicle and physics rate
  const btVector3 inertia(0.0115, 0.0115, 0.021);
  btDefaultCollisionConfiguration config;
  btCollisionDispatcher dispatcher(&config);
  btDbvtBroadphase broadphase;
  btSequentialImpulseConstraintSolver solver;
  btDiscreteDynamicsWorld world(&dispatcher, &broadphase, &solver, &config);
  world.setGravity(btVector3(0.0, 0.0, g));  // NED: down is +z
  world.getSolverInfo().m_numIterations = 10;

  btStaticPlaneShape floor_shape(btVector3(0.0, 0.0, -1.0), 0.0);
  btRigidBody floor_body(btRigidBody::btRigidBodyConstructionInfo(0.0, nullptr, &floor_shape));
  world.addRigidBody(&floor_body);

  btCylinderShapeZ shape(btVector3(0.25, 0.25, 0.05));
  std::vector<std::unique_ptr<btRigidBody>> bodies;
  bodies.reserve(static_cast<std::size_t>(n));
  const long side = static_cast<long>(std::ceil(std::sqrt(static_cast<double>(n))));
  for (long k = 0; k < n; ++k) {
    btRigidBody::btRigidBodyConstructionInfo info(mass_kg, nullptr, &shape, inertia);
    info.m_startWorldTransform.setIdentity();
    info.m_startWorldTransform.setOrigin(btVector3(2.0 * static_cast<double>(k % side), 2.0 * static_cast<double>(k / side), -3.0));
    auto b = std::make_unique<btRigidBody>(info);
    b->setFlags(b->getFlags() | BT_ENABLE_GYROSCOPIC_FORCE_IMPLICIT_BODY);
    b->setActivationState(DISABLE_DEACTIVATION);
    world.addRigidBody(b.get());
    bodies.push_back(std::move(b));
  }
  const long steps = static_cast<long>(std::lround(seconds / dt));
  const btVector3 hover(0.0, 0.0, -mass_kg * g);
  const auto t0 = std::chrono::steady_clock::now();
  for (long s = 0; s < steps; ++s) {
    for (auto& b : bodies) b->applyCentralForce(hover);
    world.stepSimulation(dt, 0);
  }
  const double wall = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  double drift = 0.0;  // a sanity figure: the team must still float where it started
  for (const auto& b : bodies) drift = std::max(drift, std::fabs(b->getWorldTransform().getOrigin().z() + 3.0));
  for (auto& b : bodies) world.removeRigidBody(b.get());
  world.removeRigidBody(&floor_body);
  const double body_steps = static_cast<double>(steps) * static_cast<double>(n);
  std::printf("{\"uavs\": %ld, \"steps\": %ld, \"wall_s\": %.6f, \"body_steps_per_s\": %.1f, \"ns_per_body_step\": %.2f, "
              "\"uav_s_per_wall_s\": %.1f, \"max_altitude_drift_m\": %.2e}\n",
              n, steps, wall, body_steps / wall, 1e9 * wall / body_steps, static_cast<double>(n) * seconds / wall, drift);
  return 0;
}
