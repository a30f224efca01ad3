// The Bullet physics world of the simulator: a btDiscreteDynamicsWorld (default collision
// configuration, dbvt broadphase, sequential impulse solver) in the paper's NED frame, with the
// scenario's static obstacles and a counter of physics contacts.
//
// Frame: Bullet's world frame *is* the core's inertial NED frame (x North, y East, z Down), so
// gravity is +kGravity_mps2 along +z and no conversion happens anywhere in sim/. Units: SI.
//
// Precision: the simulator links Bullet's double-precision build (pkg-config bullet-float64,
// -DBT_USE_DOUBLE_PRECISION). This header includes no Bullet header (pimpl); Bullet types appear
// only as forward declarations, so a user of this header cannot get the precision wrong. A
// translation unit that includes Bullet itself must define BT_USE_DOUBLE_PRECISION (checked below
// when Bullet was included first, and unconditionally in sim/src/*.cpp).
//
// Determinism: step() calls stepSimulation(dt, 0): exactly one internal step of exactly dt, no
// Bullet sub-stepping and no interpolation, so the caller owns the schedule. Same inputs in the
// same order give bit-identical results.
//
// Free-flight shortcut (BulletWorldParams::free_flight_shortcut, on by default): while every
// UAV is provably farther than a safety margin from every other body, no contact point can
// exist, and Bullet's step reduces to integrating each body on its own. step() then does that
// integration itself, with Bullet's own per-body functions in the order stepSimulation calls
// them (gravity, damping, the solver's external impulses and implicit gyroscopic term, the
// write-back, the exponential-map transform update), skipping the broadphase, the narrowphase,
// the islands and the solver setup. The bodies' states are bit-identical to Bullet's step
// (test_bullet_world_shortcut); after a contact the shortcut resumes once the clearance holds
// again. "Provably clear" is checked on bounding spheres: a spatial hash gives each UAV a
// distance budget it may drift from its anchor, half its clearance less the margin, and the
// hash is rebuilt only when some UAV has used its budget.
#pragma once

#if defined(BT_BULLET_VERSION) && !defined(BT_USE_DOUBLE_PRECISION)
#error "swarm_teleop::sim uses double-precision Bullet: compile with -DBT_USE_DOUBLE_PRECISION"
#endif

#include "swarm_teleop/core/common.hpp"
#include "swarm_teleop/core/obstacles.hpp"

#include <cstdint>
#include <memory>
#include <vector>

class btDiscreteDynamicsWorld;
class btRigidBody;

namespace swarm_teleop {
namespace sim {

/// Kind of a body, stored in btCollisionObject::userIndex (the body id is in userIndex2).
enum class BodyTag : int { kUnknown = 0, kUav = 1, kObstacle = 2 };

struct BulletWorldParams {
  /// A touching episode of a pair starts when some contact point of the pair received a normal
  /// impulse in the step or has a signed distance <= contact_touch_distance_m [m], [0, 0.01],
  /// and ends when no contact point of the
  /// pair is closer than contact_release_distance_m [m], [touch, 0.1]. The touch threshold is
  /// positive because Bullet's solver treats contact points of positive distance as speculative
  /// and stops the approach there: a glancing or soft contact can end at d = +1e-6 m without
  /// ever penetrating. The gap between the two thresholds is a hysteresis so that a resting or
  /// sliding contact (distance jittering) is one episode, not many.
  double contact_touch_distance_m = 1e-3;
  double contact_release_distance_m = 5e-3;
  /// Sequential impulse solver iterations per step, [1, 1000] (Bullet's default 10).
  int solver_iterations = 10;
  /// Friction and restitution of static obstacles, [0, 10] and [0, 1]. Bullet combines a pair
  /// as friction_a * friction_b and restitution_a * restitution_b.
  double obstacle_friction = 0.8;
  double obstacle_restitution = 0.0;
  /// Integrate the bodies directly, without Bullet's collision pipeline and solver, while no
  /// UAV is within shortcut_clearance_m [m], [0.05, 10], of another body (see the header).
  bool free_flight_shortcut = true;
  double shortcut_clearance_m = 0.1;

  /// Throws core::ParamError naming the key ("bullet_world.<field>").
  void validate() const;
};

/// One new touching episode, reported in the step it started.
struct ContactEvent {
  BodyTag tag_a = BodyTag::kUnknown;  ///< tag_a <= tag_b (a UAV comes first)
  int id_a = -1;                       ///< the UAV's or the obstacle's 0-based index (per kind)
  BodyTag tag_b = BodyTag::kUnknown;
  int id_b = -1;
  double time_s = 0.0;                 ///< world time at the end of the step [s]
};

/// Contact statistics since construction. An *event* is the start of a touching episode of a
/// pair of bodies (see BulletWorldParams::contact_release_distance_m); a pair that stays in
/// contact for many steps counts once.
struct ContactCounts {
  std::uint64_t uav_uav_events = 0;
  std::uint64_t uav_obstacle_events = 0;
  std::uint32_t uav_uav_touching = 0;       ///< pairs touching after the last step
  std::uint32_t uav_obstacle_touching = 0;  ///< pairs touching after the last step
};

class BulletWorld {
 public:
  /// Validates params (throws core::ParamError) and builds the world with gravity
  /// (0, 0, +kGravity_mps2) [m/s^2, NED].
  explicit BulletWorld(const BulletWorldParams& params = BulletWorldParams{});
  ~BulletWorld();  // removes and frees the obstacles; UAV bodies must be gone already
  BulletWorld(const BulletWorld&) = delete;
  BulletWorld& operator=(const BulletWorld&) = delete;

  /// Adds `obstacle` as a static collision body (plane -> btStaticPlaneShape, box with yaw ->
  /// btBoxShape rotated about +z, sphere -> btSphereShape, vertical cylinder ->
  /// btCylinderShapeZ). Returns its obstacle id (0, 1, ... in insertion order).
  int addObstacle(const core::Obstacle& obstacle);
  /// Adds every obstacle of the list, in order.
  void addObstacles(const std::vector<core::Obstacle>& obstacles);
  int obstacleCount() const;

  /// Advances the world by exactly dt_s in (0, 0.1] [s] (one Bullet step, no sub-stepping) and
  /// updates the contact counts. Forces applied since the previous step (e.g. by
  /// BulletQuadrotor::applyForcesForStep) act over this step and are then cleared by Bullet.
  /// A non-finite or out-of-range dt is refused (nothing happens, counted); returns false.
  bool step(double dt_s);

  double time_s() const;
  std::uint64_t stepCount() const;
  const ContactCounts& contacts() const;
  /// The events that started in the last step (empty when none).
  const std::vector<ContactEvent>& newContactEventsLastStep() const;
  /// Refused step() calls (bad dt).
  const core::InputHealth& health() const;
  /// Steps taken by the free-flight shortcut (the rest went through stepSimulation), and the
  /// clearance checks (spatial-hash rebuilds) made for it.
  std::uint64_t shortcutStepCount() const;
  std::uint64_t clearanceCheckCount() const;

  // --- for sim-internal code (bullet_quadrotor.cpp); users need no Bullet header ---------
  /// Adds a dynamic UAV body (tags it kUav with a fresh UAV id, which is returned).
  int addUavBody(btRigidBody* body);
  /// Removes a UAV body added with addUavBody (its touching pairs end with it).
  void removeUavBody(btRigidBody* body);
  btDiscreteDynamicsWorld& dynamicsWorld();

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace sim
}  // namespace swarm_teleop
