#include "swarm_teleop/core/rigid_body_model.hpp"

#include "swarm_teleop/core/rotation.hpp"

namespace swarm_teleop {
namespace core {

namespace {
Mat3 rotationFromQuat(const Eigen::Vector4d& q) {
  return Eigen::Quaterniond(q(0), q(1), q(2), q(3)).normalized().toRotationMatrix();
}
}  // namespace

RigidBodyModel::RigidBodyModel(const QuadrotorParams& params, const RigidBodyState& initial)
    : p_(params) {
  p_.validate();
  J_ = p_.inertia();
  J_inv_ = J_.inverse();
  setState(initial);
}

void RigidBodyModel::setState(const RigidBodyState& s) {
  const bool finite = allFinite(s.pos_ned_m) && allFinite(s.vel_ned_mps) &&
                      allFinite(s.R_body_to_ned) && allFinite(s.rate_body_rps);
  const double orth_err =
      finite ? (s.R_body_to_ned.transpose() * s.R_body_to_ned - Mat3::Identity()).norm() : 1.0;
  if (!finite || orth_err > 1e-6 || s.R_body_to_ned.determinant() < 0.0) {
    throw ParamError("rigid_body.initial_state is not finite or R is not a rotation");
  }
  const Eigen::Quaterniond q(s.R_body_to_ned);
  x_.x = s.pos_ned_m;
  x_.v = s.vel_ned_mps;
  x_.q = Eigen::Vector4d(q.w(), q.x(), q.y(), q.z()).normalized();
  x_.w = s.rate_body_rps;
  state_ = s;
  state_.R_body_to_ned = rotationFromQuat(x_.q);
}

RigidBodyModel::X RigidBodyModel::derivative(const X& s) const {
  X d;
  const Mat3 R = rotationFromQuat(s.q);
  const Vec3 e3(0.0, 0.0, 1.0);
  d.x = s.v;
  // eq. (1): m x_ddot = -rho R e3 + m g e3 + delta.
  d.v = (-thrust_N_ * (R * e3) + delta_) / p_.mass_kg + kGravity_mps2 * e3;
  // R_dot = R S(w)  <=>  q_dot = 1/2 q (x) (0, w).
  const double qw = s.q(0), qx = s.q(1), qy = s.q(2), qz = s.q(3);
  const double wx = s.w.x(), wy = s.w.y(), wz = s.w.z();
  d.q = 0.5 * Eigen::Vector4d(-qx * wx - qy * wy - qz * wz, qw * wx + qy * wz - qz * wy,
                              qw * wy - qx * wz + qz * wx, qw * wz + qx * wy - qy * wx);
  // eq. (2): J w_dot = -S(w) J w + gamma + zeta.
  d.w = J_inv_ * (-s.w.cross(J_ * s.w) + torque_ + zeta_);
  return d;
}

RigidBodyModel::X RigidBodyModel::axpy(const X& s, const X& d, double h) {
  X r;
  r.x = s.x + h * d.x;
  r.v = s.v + h * d.v;
  r.q = s.q + h * d.q;
  r.w = s.w + h * d.w;
  return r;
}

bool RigidBodyModel::step(double dt, double thrust_N, const Vec3& torque, const Vec3& delta,
                          const Vec3& zeta) {
  if (!std::isfinite(dt) || !std::isfinite(thrust_N) || !allFinite(torque) ||
      !allFinite(delta) || !allFinite(zeta)) {
    health_.count(Rejection::kNonFinite);
    return false;
  }
  if (dt <= 0.0 || dt > 0.1) {
    health_.count(Rejection::kOutOfRange);
    return false;
  }
  health_.count(Rejection::kNone);
  thrust_N_ = thrust_N;
  torque_ = torque;
  delta_ = delta;
  zeta_ = zeta;

  const X k1 = derivative(x_);
  const X k2 = derivative(axpy(x_, k1, 0.5 * dt));
  const X k3 = derivative(axpy(x_, k2, 0.5 * dt));
  const X k4 = derivative(axpy(x_, k3, dt));
  X next;
  next.x = x_.x + dt / 6.0 * (k1.x + 2.0 * k2.x + 2.0 * k3.x + k4.x);
  next.v = x_.v + dt / 6.0 * (k1.v + 2.0 * k2.v + 2.0 * k3.v + k4.v);
  next.q = (x_.q + dt / 6.0 * (k1.q + 2.0 * k2.q + 2.0 * k3.q + k4.q)).normalized();
  next.w = x_.w + dt / 6.0 * (k1.w + 2.0 * k2.w + 2.0 * k3.w + k4.w);
  if (!allFinite(next.x) || !allFinite(next.v) || !allFinite(next.q) || !allFinite(next.w)) {
    health_.count(Rejection::kOutOfRange);  // diverged (absurd inputs): keep the old state
    return false;
  }
  x_ = next;
  state_.pos_ned_m = x_.x;
  state_.vel_ned_mps = x_.v;
  state_.R_body_to_ned = rotationFromQuat(x_.q);
  state_.rate_body_rps = x_.w;
  return true;
}

Vec3 RigidBodyModel::euler() const { return eulerFromRotation(state_.R_body_to_ned); }

Vec3 RigidBodyModel::specificForceBody_mps2() const {
  return (Vec3(0.0, 0.0, -thrust_N_) + state_.R_body_to_ned.transpose() * delta_) / p_.mass_kg;
}

double RigidBodyModel::kineticEnergy_J() const {
  return 0.5 * p_.mass_kg * state_.vel_ned_mps.squaredNorm() +
         0.5 * state_.rate_body_rps.dot(J_ * state_.rate_body_rps);
}

RotorModel::RotorModel(const QuadrotorParams& params, const Vec4& initial_force_N) : p_(params) {
  p_.validate();
  if (!allFinite(initial_force_N)) throw ParamError("rotor_model.initial_force_N is not finite");
  force_ = initial_force_N.cwiseMax(p_.rotor_force_min_N).cwiseMin(p_.rotor_force_max_N);
  command_ = force_;
}

const Vec4& RotorModel::step(double dt, const Vec4& command_N) {
  if (!std::isfinite(dt) || dt <= 0.0 || dt > 0.1) {
    health_.count(std::isfinite(dt) ? Rejection::kOutOfRange : Rejection::kNonFinite);
    return force_;
  }
  if (allFinite(command_N)) {
    command_ = command_N.cwiseMax(p_.rotor_force_min_N).cwiseMin(p_.rotor_force_max_N);
    health_.count(Rejection::kNone);
  } else {
    health_.count(Rejection::kNonFinite);  // keep the last good command
  }
  const double tau = p_.motor_time_constant_s;
  const double blend = (tau > 0.0) ? -std::expm1(-dt / tau) : 1.0;
  force_ += blend * (command_ - force_);
  return force_;
}

}  // namespace core
}  // namespace swarm_teleop
