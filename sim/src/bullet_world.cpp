#ifndef BT_USE_DOUBLE_PRECISION
#error "sim/src must be compiled with -DBT_USE_DOUBLE_PRECISION (pkg-config bullet-float64)"
#endif

#include "swarm_teleop/sim/bullet_world.hpp"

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

  explicit Impl(const BulletWorldParams& params) : p(params) {
    world.setGravity(btVector3(0.0, 0.0, core::kGravity_mps2));  // NED: gravity along +z
    world.getSolverInfo().m_numIterations = p.solver_iterations;
  }
  ~Impl() {
    for (auto& b : obstacle_bodies) world.removeRigidBody(b.get());
  }

  void updateContacts();
};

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
  // maxSubSteps = 0: Bullet's "variable step" mode, exactly one internal step of dt_s.
  impl_->world.stepSimulation(dt_s, 0);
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

int BulletWorld::addUavBody(btRigidBody* body) {
  const int id = impl_->next_uav_id++;  // never reused, so an old pair key cannot come back
  body->setUserIndex(static_cast<int>(BodyTag::kUav));
  body->setUserIndex2(id);
  impl_->world.addRigidBody(body);
  return id;
}

void BulletWorld::removeUavBody(btRigidBody* body) {
  impl_->world.removeRigidBody(body);
}

btDiscreteDynamicsWorld& BulletWorld::dynamicsWorld() { return impl_->world; }

}  // namespace sim
}  // namespace swarm_teleop
