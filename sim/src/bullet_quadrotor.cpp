#ifndef BT_USE_DOUBLE_PRECISION
#error "sim/src must be compiled with -DBT_USE_DOUBLE_PRECISION (pkg-config bullet-float64)"
#endif

#include "swarm_teleop/sim/bullet_quadrotor.hpp"

#include <btBulletDynamicsCommon.h>

#include <algorithm>
#include <array>

namespace swarm_teleop {
namespace sim {

namespace {

using core::Mat3;
using core::Vec3;
using core::Vec4;

btVector3 toBt(const Vec3& v) { return btVector3(v.x(), v.y(), v.z()); }
Vec3 toEigen(const btVector3& v) { return Vec3(v.x(), v.y(), v.z()); }
Mat3 toEigen(const btMatrix3x3& B) {
  Mat3 R;
  for (int r = 0; r < 3; ++r) {
    for (int c = 0; c < 3; ++c) R(r, c) = B[r][c];
  }
  return R;
}

void requireValidState(const core::RigidBodyState& s) {
  const bool finite = core::allFinite(s.pos_ned_m) && core::allFinite(s.vel_ned_mps) &&
                      core::allFinite(s.R_body_to_ned) && core::allFinite(s.rate_body_rps);
  const double orth_err =
      finite ? (s.R_body_to_ned.transpose() * s.R_body_to_ned - Mat3::Identity()).norm() : 1.0;
  if (!finite || orth_err > 1e-6 || s.R_body_to_ned.determinant() < 0.0) {
    throw core::ParamError("bullet_quadrotor.state is not finite or R is not a rotation");
  }
}

}  // namespace

void BulletQuadrotorParams::validate() const {
  vehicle.validate();
  core::requireAbove("bullet_quadrotor.collision_radius_m", collision_radius_m, 0.0, 5.0);
  core::requireAbove("bullet_quadrotor.collision_height_m", collision_height_m, 0.0, 2.0);
  core::requireInRange("bullet_quadrotor.drag_coeff_Nspm", drag_coeff_Nspm, 0.0, 100.0);
  core::requireInRange("bullet_quadrotor.friction", friction, 0.0, 10.0);
  core::requireInRange("bullet_quadrotor.restitution", restitution, 0.0, 1.0);
}

struct BulletQuadrotor::Impl {
  btCylinderShapeZ shape;
  std::unique_ptr<btRigidBody> body;
  core::RotorModel rotor;
  Vec4 command_N;
  Vec3 wind_ned_N = Vec3::Zero();
  std::array<Vec3, 4> rotor_pos_body_m;
  // Accelerometer bookkeeping: velocity before the step the forces were applied for.
  Vec3 vel_before_ned_mps = Vec3::Zero();
  Mat3 R_before = Mat3::Identity();  // attitude the step's forces were applied with
  double applied_dt_s = 0.0;
  std::uint64_t applied_at_world_step = 0;
  bool applied = false;

  Impl(const BulletQuadrotorParams& p, const Vec4& f0)
      : shape(btVector3(p.collision_radius_m, p.collision_radius_m,
                        0.5 * p.collision_height_m)),
        rotor(p.vehicle, f0),
        command_N(rotor.force_N()) {
    const double L = p.vehicle.arm_length_m;
    rotor_pos_body_m = {Vec3(L, 0, 0), Vec3(0, L, 0), Vec3(-L, 0, 0), Vec3(0, -L, 0)};
    // Bullet keeps the cylinder's outer size and shrinks its core by the margin.
    shape.setMargin(std::min(0.01, 0.2 * std::min(p.collision_radius_m,
                                                  0.5 * p.collision_height_m)));
  }
};

BulletQuadrotor::BulletQuadrotor(BulletWorld& world, const BulletQuadrotorParams& params,
                                 const core::RigidBodyState& initial,
                                 const core::Vec4& initial_rotor_force_N)
    : world_(world), p_(params) {
  p_.validate();
  requireValidState(initial);
  if (!core::allFinite(initial_rotor_force_N)) {
    throw core::ParamError("bullet_quadrotor.initial_rotor_force_N is not finite");
  }
  impl_ = std::make_unique<Impl>(p_, initial_rotor_force_N);
  const Vec3& J = p_.vehicle.inertia_diag_kgm2;
  // The principal inertia of eq. (2) from QuadrotorParams, not the cylinder's own.
  btRigidBody::btRigidBodyConstructionInfo info(p_.vehicle.mass_kg, nullptr, &impl_->shape,
                                                toBt(J));
  info.m_friction = p_.friction;
  info.m_restitution = p_.restitution;
  info.m_linearDamping = 0.0;  // drag is modelled explicitly as delta = -c_d v
  info.m_angularDamping = 0.0;
  impl_->body = std::make_unique<btRigidBody>(info);
  btRigidBody& b = *impl_->body;
  // eq. (2)'s S(w) J w, integrated implicitly in the body frame (stable at 1 kHz).
  b.setFlags(b.getFlags() | BT_ENABLE_GYROSCOPIC_FORCE_IMPLICIT_BODY);
  b.setActivationState(DISABLE_DEACTIVATION);  // a hovering UAV must never fall asleep
  b.setSleepingThresholds(0.0, 0.0);
  uav_id_ = world_.addUavBody(&b);  // sets the world's gravity on the body
  setState(initial);
}

BulletQuadrotor::BulletQuadrotor(BulletWorld& world, const BulletQuadrotorParams& params,
                                 const core::RigidBodyState& initial)
    : BulletQuadrotor(world, params, initial,
                      Vec4::Constant(params.vehicle.hoverThrust_N() / 4.0)) {}

BulletQuadrotor::~BulletQuadrotor() { world_.removeUavBody(impl_->body.get()); }

bool BulletQuadrotor::setRotorCommands(const core::Vec4& command_N) {
  if (!core::allFinite(command_N)) {
    health_.count(core::Rejection::kNonFinite);
    return false;
  }
  health_.count(core::Rejection::kNone);
  const Vec4 clamped = command_N.cwiseMax(p_.vehicle.rotor_force_min_N)
                           .cwiseMin(p_.vehicle.rotor_force_max_N);
  if (clamped != command_N) ++saturated_commands_;
  impl_->command_N = clamped;
  return true;
}

bool BulletQuadrotor::setWindForceNed_N(const core::Vec3& force_ned_N) {
  if (!core::allFinite(force_ned_N)) {
    health_.count(core::Rejection::kNonFinite);
    return false;
  }
  impl_->wind_ned_N = force_ned_N;
  return true;
}

bool BulletQuadrotor::applyForcesForStep(double dt_s) {
  if (!std::isfinite(dt_s) || dt_s <= 0.0 || dt_s > 0.1) {
    health_.count(std::isfinite(dt_s) ? core::Rejection::kOutOfRange
                                      : core::Rejection::kNonFinite);
    return false;
  }
  Impl& m = *impl_;
  btRigidBody& b = *m.body;
  // Motor lag over this step; the resulting forces are held over the step (zero-order hold).
  const Vec4& f = m.rotor.step(dt_s, m.command_N);
  const btMatrix3x3& R = b.getWorldTransform().getBasis();
  const btVector3 z_body_ned = R.getColumn(2);
  for (int i = 0; i < 4; ++i) {
    // eq. (1)-(2): f_i along -z_body at r_i; Bullet adds r_i x F_i to the torque, which is
    // the mixer's gamma_x = L (f4 - f2), gamma_y = L (f1 - f3).
    b.applyForce(-f(i) * z_body_ned, R * toBt(m.rotor_pos_body_m[static_cast<std::size_t>(i)]));
  }
  // Rotor drag reaction about +z_body: clockwise rotors 1, 3 give -c f, ccw rotors 2, 4 +c f.
  const double yaw_Nm = p_.vehicle.yaw_torque_coeff_m * (-f(0) + f(1) - f(2) + f(3));
  b.applyTorque(yaw_Nm * z_body_ned);
  // delta of eq. (1): linear drag plus the scenario's wind force.
  const Vec3 v = toEigen(b.getLinearVelocity());
  const Vec3 delta = -p_.drag_coeff_Nspm * v + m.wind_ned_N;
  b.applyCentralForce(toBt(delta));

  m.vel_before_ned_mps = v;
  m.R_before = toEigen(R);
  m.applied_dt_s = dt_s;
  m.applied_at_world_step = world_.stepCount();
  m.applied = true;
  health_.count(core::Rejection::kNone);
  return true;
}

core::RigidBodyState BulletQuadrotor::state() const {
  const btRigidBody& b = *impl_->body;
  const btTransform& tf = b.getWorldTransform();
  core::RigidBodyState s;
  s.pos_ned_m = toEigen(tf.getOrigin());
  s.vel_ned_mps = toEigen(b.getLinearVelocity());
  s.R_body_to_ned = toEigen(tf.getBasis());
  // Bullet's angular velocity is in the world frame; eq. (2)'s w is in the body frame.
  s.rate_body_rps = s.R_body_to_ned.transpose() * toEigen(b.getAngularVelocity());
  return s;
}

core::Mat3 BulletQuadrotor::attitude() const { return toEigen(impl_->body->getWorldTransform().getBasis()); }

core::Vec3 BulletQuadrotor::rateBody_rps() const {
  const btRigidBody& b = *impl_->body;
  return toEigen(b.getWorldTransform().getBasis()).transpose() * toEigen(b.getAngularVelocity());
}

void BulletQuadrotor::setState(const core::RigidBodyState& s) {
  requireValidState(s);
  btRigidBody& b = *impl_->body;
  // Re-orthonormalise through a quaternion so Bullet gets a rotation to rounding.
  const Eigen::Quaterniond q = Eigen::Quaterniond(s.R_body_to_ned).normalized();
  btTransform tf;
  tf.setOrigin(toBt(s.pos_ned_m));
  tf.setRotation(btQuaternion(q.x(), q.y(), q.z(), q.w()));
  b.setCenterOfMassTransform(tf);  // also updates the world inertia tensor
  b.setLinearVelocity(toBt(s.vel_ned_mps));
  b.setAngularVelocity(tf.getBasis() * toBt(s.rate_body_rps));
  b.clearForces();
  impl_->applied = false;
}

core::Vec3 BulletQuadrotor::specificForceBody_mps2() const {
  const Impl& m = *impl_;
  const btRigidBody& b = *m.body;
  const Mat3 R = toEigen(b.getWorldTransform().getBasis());
  if (m.applied && world_.stepCount() == m.applied_at_world_step + 1) {
    // Expressed with the attitude the rotor forces were applied with, so that a free flight
    // gives exactly (-rho e3 + R^T delta) / m, like core::RigidBodyModel.
    const Vec3 a = (toEigen(b.getLinearVelocity()) - m.vel_before_ned_mps) / m.applied_dt_s;
    return m.R_before.transpose() * (a - Vec3(0.0, 0.0, core::kGravity_mps2));
  }
  // No completed step since the forces were applied: the model value, -rho e3 / m + R^T delta / m.
  const Vec3 delta = -p_.drag_coeff_Nspm * toEigen(b.getLinearVelocity()) + m.wind_ned_N;
  return (Vec3(0.0, 0.0, -m.rotor.force_N().sum()) + R.transpose() * delta) / p_.vehicle.mass_kg;
}

const core::Vec4& BulletQuadrotor::rotorForces_N() const { return impl_->rotor.force_N(); }

}  // namespace sim
}  // namespace swarm_teleop
