#ifndef BT_USE_DOUBLE_PRECISION
#error "sim/src must be compiled with -DBT_USE_DOUBLE_PRECISION (pkg-config bullet-float64)"
#endif

#include "swarm_teleop/sim/bullet_world.hpp"

#include "swarm_teleop/sim/free_flight_clearance.hpp"

#include <btBulletDynamicsCommon.h>

#include <algorithm>
#include <limits>
#include <utility>

namespace swarm_teleop {
namespace sim {

namespace {

// Pair key: the two bodies' (tag, id) packed into 32 bits each, smaller first, so a key is
// unique per pair and sorting keys gives a deterministic event order.
std::uint32_t bodyCode(const btCollisionObject* o) {
  return (static_cast<std::uint32_t>(o->getUserIndex()) << 28) |
         (static_cast<std::uint32_t>(o->getUserIndex2()) & 0x0FFFFFFFu);
}
BodyTag tagOf(std::uint32_t code) { return static_cast<BodyTag>(code >> 28); }
int idOf(std::uint32_t code) { return static_cast<int>(code & 0x0FFFFFFFu); }

// Collision margin of a convex shape: Bullet keeps the box/cylinder outer size and shrinks the
// inner shape by the margin, so the margin must stay well below the smallest half extent.
double marginFor(double smallest_half_extent_m) {
  return std::min(0.04, 0.2 * smallest_half_extent_m);
}

}  // namespace

void BulletWorldParams::validate() const {
  core::requireInRange("bullet_world.contact_touch_distance_m", contact_touch_distance_m, 0.0,
                       0.01);
  core::requireInRange("bullet_world.contact_release_distance_m", contact_release_distance_m,
                       contact_touch_distance_m, 0.1);
  core::requireInRange("bullet_world.solver_iterations", solver_iterations, 1, 1000);
  core::requireInRange("bullet_world.obstacle_friction", obstacle_friction, 0.0, 10.0);
  core::requireInRange("bullet_world.obstacle_restitution", obstacle_restitution, 0.0, 1.0);
  core::requireInRange("bullet_world.shortcut_clearance_m", shortcut_clearance_m, 0.05, 10.0);
}

struct BulletWorld::Impl {
  BulletWorldParams p;
  // Declaration order = construction order; destruction runs in reverse (world first).
  btDefaultCollisionConfiguration config;
  btCollisionDispatcher dispatcher{&config};
  btDbvtBroadphase broadphase;
  btSequentialImpulseConstraintSolver solver;
  btDiscreteDynamicsWorld world{&dispatcher, &broadphase, &solver, &config};

  std::vector<std::unique_ptr<btCollisionShape>> obstacle_shapes;
  std::vector<std::unique_ptr<btRigidBody>> obstacle_bodies;
  int next_uav_id = 0;

  double time_s = 0.0;
  std::uint64_t steps = 0;
  ContactCounts counts;
  std::vector<std::uint64_t> active;                      // sorted keys of touching pairs
  std::vector<std::pair<std::uint64_t, double>> scratch;  // (key, min distance) this step
  std::vector<std::uint64_t> next_active;
  std::vector<ContactEvent> new_events;
  core::InputHealth health;

  // The free-flight shortcut (header): the UAV bodies in insertion order, their bounding radii,
  // the static obstacles' geometry, and the positions gathered for the clearance test.
  std::vector<btRigidBody*> uavs;
  std::vector<double> uav_radius_m;
  std::vector<core::Obstacle> obstacles;
  std::vector<core::Vec3> uav_pos_m;
  FreeFlightClearance clearance;
  std::uint64_t shortcut_steps = 0;

  explicit Impl(const BulletWorldParams& params)
      : p(params), clearance(params.shortcut_clearance_m) {
    world.setGravity(btVector3(0.0, 0.0, core::kGravity_mps2));  // NED: gravity along +z
    world.getSolverInfo().m_numIterations = p.solver_iterations;
  }
  ~Impl() {
    for (auto& b : obstacle_bodies) world.removeRigidBody(b.get());
  }

  void updateContacts();
  bool shortcutApplies();
  void integrateFreeBodies(double dt_s);
};

// Everything stepSimulation would do beyond integrating each body on its own needs a contact
// point, a constraint or a body the shortcut does not model; rule each of them out, cheapest first.
bool BulletWorld::Impl::shortcutApplies() {
  if (!p.free_flight_shortcut || uavs.empty()) return false;
  if (world.getNumConstraints() != 0) return false;
  if (world.getNumCollisionObjects() !=
      static_cast<int>(uavs.size() + obstacle_bodies.size())) {
    return false;
  }
  const int n_manifolds = dispatcher.getNumManifolds();
  for (int i = 0; i < n_manifolds; ++i) {
    if (dispatcher.getManifoldByIndexInternal(i)->getNumContacts() > 0) return false;
  }
  uav_pos_m.resize(uavs.size());
  for (std::size_t i = 0; i < uavs.size(); ++i) {
    const btRigidBody& b = *uavs[i];
    // Bodies as BulletQuadrotor builds them: dynamic, never asleep, no CCD, gyroscopic term
    // implicit in the body frame only (the one the integration below reproduces).
    if (b.isStaticOrKinematicObject() || b.getActivationState() != DISABLE_DEACTIVATION ||
        b.getCcdSquareMotionThreshold() != 0.0 ||
        (b.getFlags() & (BT_ENABLE_GYROSCOPIC_FORCE_EXPLICIT |
                         BT_ENABLE_GYROSCOPIC_FORCE_IMPLICIT_WORLD |
                         BT_ENABLE_GYROSCOPIC_FORCE_IMPLICIT_BODY)) !=
            BT_ENABLE_GYROSCOPIC_FORCE_IMPLICIT_BODY) {
      return false;
    }
    const btVector3& o = b.getWorldTransform().getOrigin();
    uav_pos_m[i] = core::Vec3(o.x(), o.y(), o.z());
  }
  return clearance.clear(uav_pos_m, uav_radius_m);
}

// One body's share of stepSimulation(dt, 0) when it has no contact and no constraint, as Bullet
// 3.24 computes it, so that the result is bit-identical:
//  - applyGravity(): the total force gains m g;
//  - predictUnconstraintMotion: applyDamping (velocities are integrated by the solver), skipped
//    when it is the identity;
//  - the solver's body setup (initSolverBody, convertBodies): external impulses
//    F m^-1 dt and (tau^T I_w^-1) dt, plus the implicit body-frame gyroscopic impulse;
//  - its write-back: velocity + zero solver delta (kept: it turns -0 into +0 as Bullet does)
//    + the external impulse;
//  - integrateTransforms: hit fraction 1, the exponential-map transform (no CCD), which also
//    updates the world inertia tensor;
//  - clearForces().
// The islands, broadphase and narrowphase leave a body without contact points untouched.
void BulletWorld::Impl::integrateFreeBodies(double dt_s) {
  const btVector3 zero(0.0, 0.0, 0.0);
  for (btRigidBody* b : uavs) {
    b->applyGravity();
    // applyDamping scales the velocities by pow(1 - damping, dt): exactly 1 for zero damping
    // (pow(1, y) = 1 by the C standard), so it is skipped then (its pow was 2 % of a 512-UAV
    // run). BulletQuadrotor never turns on Bullet's "additional damping".
    if (b->getLinearDamping() != 0.0 || b->getAngularDamping() != 0.0) b->applyDamping(dt_s);
    const btVector3 force_impulse = b->getTotalForce() * b->getInvMass() * dt_s;
    btVector3 torque_impulse = b->getTotalTorque() * b->getInvInertiaTensorWorld() * dt_s;
    torque_impulse += b->computeGyroscopicImpulseImplicit_Body(dt_s);
    b->setLinearVelocity((b->getLinearVelocity() + zero) + force_impulse);
    b->setAngularVelocity((b->getAngularVelocity() + zero) + torque_impulse);
    b->setHitFraction(1.0);
    btTransform predicted;
    b->predictIntegratedTransform(dt_s, predicted);
    b->proceedToTransform(predicted);
    b->clearForces();
  }
}

void BulletWorld::Impl::updateContacts() {
  scratch.clear();
  const int n = dispatcher.getNumManifolds();
  for (int i = 0; i < n; ++i) {
    const btPersistentManifold* m = dispatcher.getManifoldByIndexInternal(i);
    if (m->getNumContacts() == 0) continue;
    const btCollisionObject* a = m->getBody0();
    const btCollisionObject* b = m->getBody1();
    const bool a_uav = a->getUserIndex() == static_cast<int>(BodyTag::kUav);
    const bool b_uav = b->getUserIndex() == static_cast<int>(BodyTag::kUav);
    if (!a_uav && !b_uav) continue;  // only contacts involving a UAV are counted
    // Distances are those of this step's collision detection (before the solver moved the
    // bodies); a point that received a normal impulse this step is touching whatever its
    // distance (a fast approach closed in one step by Bullet's speculative contact).
    double d_min = std::numeric_limits<double>::infinity();
    for (int k = 0; k < m->getNumContacts(); ++k) {
      const btManifoldPoint& pt = m->getContactPoint(k);
      const double d = pt.getAppliedImpulse() > 0.0 ? -1.0 : pt.getDistance();
      d_min = std::min(d_min, d);
    }
    std::uint64_t ca = bodyCode(a), cb = bodyCode(b);
    if (ca > cb) std::swap(ca, cb);
    scratch.emplace_back((ca << 32) | cb, d_min);
  }
  std::sort(scratch.begin(), scratch.end());  // (key, distance): the first of a key is its min

  next_active.clear();
  new_events.clear();
  counts.uav_uav_touching = 0;
  counts.uav_obstacle_touching = 0;
  for (std::size_t i = 0; i < scratch.size(); ++i) {
    const std::uint64_t key = scratch[i].first;
    if (i > 0 && scratch[i - 1].first == key) continue;  // several manifolds of one pair
    const double d = scratch[i].second;
    const bool was = std::binary_search(active.begin(), active.end(), key);
    const bool touching =
        d <= p.contact_touch_distance_m || (was && d < p.contact_release_distance_m);
    if (!touching) continue;
    next_active.push_back(key);
    const std::uint32_t ca = static_cast<std::uint32_t>(key >> 32);
    const std::uint32_t cb = static_cast<std::uint32_t>(key & 0xFFFFFFFFu);
    const bool uav_uav = tagOf(ca) == BodyTag::kUav && tagOf(cb) == BodyTag::kUav;
    if (uav_uav) {
      ++counts.uav_uav_touching;
    } else {
      ++counts.uav_obstacle_touching;
    }
    if (!was) {
      if (uav_uav) {
        ++counts.uav_uav_events;
      } else {
        ++counts.uav_obstacle_events;
      }
      new_events.push_back(ContactEvent{tagOf(ca), idOf(ca), tagOf(cb), idOf(cb), time_s});
    }
  }
  active.swap(next_active);  // already sorted: scratch was sorted by key
}

BulletWorld::BulletWorld(const BulletWorldParams& params) {
  params.validate();
  impl_ = std::make_unique<Impl>(params);
}

BulletWorld::~BulletWorld() = default;

int BulletWorld::addObstacle(const core::Obstacle& o) {
  std::unique_ptr<btCollisionShape> shape;
  btTransform tf;
  tf.setIdentity();
  const core::Vec3& c = o.center_ned_m();
  const core::Vec3& s = o.size_m();
  switch (o.kind()) {
    case core::ObstacleKind::kPlane:
      // Core: obstacle = {x : n.(x - c) <= 0}, n pointing into free space. Bullet's plane
      // {x : n.x = constant} is solid on the side opposite n: the same half-space.
      shape = std::make_unique<btStaticPlaneShape>(btVector3(s.x(), s.y(), s.z()), s.dot(c));
      break;
    case core::ObstacleKind::kBox: {
      auto box = std::make_unique<btBoxShape>(btVector3(s.x(), s.y(), s.z()));
      box->setMargin(marginFor(s.minCoeff()));
      shape = std::move(box);
      tf.setOrigin(btVector3(c.x(), c.y(), c.z()));
      // Same convention as core::Obstacle::query: world = c + Rz(yaw) local (North -> East).
      tf.setRotation(btQuaternion(btVector3(0.0, 0.0, 1.0), o.yaw_rad()));
      break;
    }
    case core::ObstacleKind::kSphere:
      shape = std::make_unique<btSphereShape>(s.x());
      tf.setOrigin(btVector3(c.x(), c.y(), c.z()));
      break;
    case core::ObstacleKind::kCylinder: {
      // size = (R, R, half height), axis along e3 (vertical in NED).
      auto cyl = std::make_unique<btCylinderShapeZ>(btVector3(s.x(), s.x(), s.z()));
      cyl->setMargin(marginFor(std::min(s.x(), s.z())));
      shape = std::move(cyl);
      tf.setOrigin(btVector3(c.x(), c.y(), c.z()));
      break;
    }
  }
  btRigidBody::btRigidBodyConstructionInfo info(0.0, nullptr, shape.get());
  info.m_startWorldTransform = tf;
  info.m_friction = impl_->p.obstacle_friction;
  info.m_restitution = impl_->p.obstacle_restitution;
  auto body = std::make_unique<btRigidBody>(info);
  const int id = static_cast<int>(impl_->obstacle_bodies.size());
  body->setUserIndex(static_cast<int>(BodyTag::kObstacle));
  body->setUserIndex2(id);
  impl_->world.addRigidBody(body.get());
  impl_->obstacles.push_back(o);
  impl_->clearance.setObstacles(impl_->obstacles);
  impl_->obstacle_shapes.push_back(std::move(shape));
  impl_->obstacle_bodies.push_back(std::move(body));
  return id;
}

void BulletWorld::addObstacles(const std::vector<core::Obstacle>& obstacles) {
  for (const auto& o : obstacles) addObstacle(o);
}

int BulletWorld::obstacleCount() const { return static_cast<int>(impl_->obstacle_bodies.size()); }

bool BulletWorld::step(double dt_s) {
  if (!std::isfinite(dt_s) || dt_s <= 0.0 || dt_s > 0.1) {
    impl_->health.count(std::isfinite(dt_s) ? core::Rejection::kOutOfRange
                                            : core::Rejection::kNonFinite);
    return false;
  }
  impl_->health.count(core::Rejection::kNone);
  if (impl_->shortcutApplies()) {
    impl_->integrateFreeBodies(dt_s);
    ++impl_->shortcut_steps;
  } else {
    // maxSubSteps = 0: Bullet's "variable step" mode, exactly one internal step of dt_s.
    impl_->world.stepSimulation(dt_s, 0);
  }
  impl_->time_s += dt_s;
  ++impl_->steps;
  impl_->updateContacts();
  return true;
}

double BulletWorld::time_s() const { return impl_->time_s; }
std::uint64_t BulletWorld::stepCount() const { return impl_->steps; }
const ContactCounts& BulletWorld::contacts() const { return impl_->counts; }
const std::vector<ContactEvent>& BulletWorld::newContactEventsLastStep() const {
  return impl_->new_events;
}
const core::InputHealth& BulletWorld::health() const { return impl_->health; }
std::uint64_t BulletWorld::shortcutStepCount() const { return impl_->shortcut_steps; }
std::uint64_t BulletWorld::clearanceCheckCount() const { return impl_->clearance.fullChecks(); }

int BulletWorld::addUavBody(btRigidBody* body) {
  const int id = impl_->next_uav_id++;  // never reused, so an old pair key cannot come back
  body->setUserIndex(static_cast<int>(BodyTag::kUav));
  body->setUserIndex2(id);
  impl_->world.addRigidBody(body);
  btVector3 center;
  btScalar radius = 0.0;
  body->getCollisionShape()->getBoundingSphere(center, radius);  // centre 0 for our shapes
  impl_->uavs.push_back(body);
  impl_->uav_radius_m.push_back(center.length() + radius);
  impl_->clearance.invalidate();
  return id;
}

void BulletWorld::removeUavBody(btRigidBody* body) {
  impl_->world.removeRigidBody(body);
  auto it = std::find(impl_->uavs.begin(), impl_->uavs.end(), body);
  if (it != impl_->uavs.end()) {
    impl_->uav_radius_m.erase(impl_->uav_radius_m.begin() + (it - impl_->uavs.begin()));
    impl_->uavs.erase(it);
  }
  impl_->clearance.invalidate();
}

btDiscreteDynamicsWorld& BulletWorld::dynamicsWorld() { return impl_->world; }

}  // namespace sim
}  // namespace swarm_teleop
