#include "swarm_teleop/core/attitude_control.hpp"

#include "swarm_teleop/core/rotation.hpp"

namespace swarm_teleop {
namespace core {

void AttitudeControlParams::validate() const {
  for (int i = 0; i < 3; ++i) {
    const std::string idx = "[" + std::to_string(i) + "]";
    requireAbove("attitude.kp_A" + idx, kp_A(i), 0.0, 1e4);
    requireAbove("attitude.kd_A" + idx, kd_A(i), 0.0, 1e3);
  }
  requireAbove("attitude.max_setpoint_tilt_rad", max_setpoint_tilt_rad, 0.0, kPi / 2.0 - 1e-6);
  requireAbove("attitude.max_rate_rps", max_rate_rps, 0.0, 1000.0);
  requireAbove("attitude.max_tilt_rate_rps", max_tilt_rate_rps, 0.0, 1000.0);
  quad.validate();
}

AttitudeController::AttitudeController(const AttitudeControlParams& params)
    : p_((params.validate(), params)), capacity_(params.quad), J_(params.quad.inertia()) {
  last_setpoint_.thrust_N = p_.quad.hoverThrust_N();
  last_cmd_.thrust_N = p_.quad.hoverThrust_N();
}

void AttitudeController::setGains(const Vec3& kp_A, const Vec3& kd_A) {
  AttitudeControlParams next = p_;  // validate the whole set before touching the running gains
  next.kp_A = kp_A;
  next.kd_A = kd_A;
  next.validate();
  p_ = next;
}

Vec3 AttitudeController::torqueLaw(const Vec3& eta, const Vec3& eta_d, const Vec3& w) const {
  // T(eta) and T^{-1}(eta) at the same angles: one sin/cos pair each for roll and pitch.
  const RollPitchTrig rp(eta(0), eta(1));
  // eq. (4): eta_dot = T(eta) w (T guarded near cos(theta) = 0).
  const Vec3 eta_dot = eulerRateMatrix(rp) * w;
  Vec3 e = eta_d - eta;
  e(0) = wrapAngle(e(0));
  e(2) = wrapAngle(e(2));  // yaw error the short way round
  const Vec3 v = -p_.kd_A.cwiseProduct(eta_dot) + p_.kp_A.cwiseProduct(e);
  // eq. (9): gamma = J T^{-1}(eta) v; T^{-1} is bounded everywhere.
  return J_ * (eulerRateMatrixInverse(rp) * v);
}

bool AttitudeController::setpointValid(const AttitudeSetpoint& s, Rejection* why) const {
  if (!std::isfinite(s.thrust_N) || !std::isfinite(s.roll_rad) || !std::isfinite(s.pitch_rad) ||
      !std::isfinite(s.yaw_rad)) {
    *why = Rejection::kNonFinite;
    return false;
  }
  if (std::abs(s.roll_rad) >= p_.max_setpoint_tilt_rad ||
      std::abs(s.pitch_rad) >= p_.max_setpoint_tilt_rad || s.thrust_N < 0.0 ||
      s.thrust_N > p_.quad.maxTotalThrust_N()) {
    *why = Rejection::kOutOfRange;
    return false;
  }
  return true;
}

bool AttitudeController::estimateValid(const AttitudeEstimate& e, Rejection* why) const {
  if (!std::isfinite(e.roll_rad) || !std::isfinite(e.pitch_rad) || !std::isfinite(e.yaw_rad) ||
      !allFinite(e.rate_body_rps)) {
    *why = Rejection::kNonFinite;
    return false;
  }
  if (std::abs(e.pitch_rad) > kPi / 2.0 || e.rate_body_rps.norm() > p_.max_rate_rps) {
    *why = Rejection::kOutOfRange;
    return false;
  }
  return true;
}

AttitudeCommand AttitudeController::update(const AttitudeSetpoint& setpoint,
                                           const AttitudeEstimate& estimate) {
  Rejection why = Rejection::kNone;
  if (!estimateValid(estimate, &why)) {
    health_.count(why);
    return last_cmd_;  // no feedback: hold the last good command
  }
  if (setpointValid(setpoint, &why)) {
    last_setpoint_ = setpoint;
  } else {
    health_.count(why);  // keep regulating towards the last good setpoint
  }
  if (why == Rejection::kNone) health_.count(Rejection::kNone);

  const AttitudeSetpoint& sp = last_setpoint_;
  const Vec3 eta(estimate.roll_rad, estimate.pitch_rad, estimate.yaw_rad);
  Vec3 eta_d(sp.roll_rad, sp.pitch_rad, sp.yaw_rad);
  // The tilt-rate guard: roll and pitch errors clamped to max_tilt_rate k_dA / k_pA, so that a
  // large swing approaches at most max_tilt_rate_rps (the rate at which k_pA e = k_dA eta_dot).
  for (int i = 0; i < 2; ++i) {
    const double e_max = p_.max_tilt_rate_rps * p_.kd_A(i) / p_.kp_A(i);
    const double e = wrapAngle(eta_d(i) - eta(i));
    if (std::abs(e) > e_max) eta_d(i) = eta(i) + std::copysign(e_max, e);
  }
  const Vec3 gamma = torqueLaw(eta, eta_d, estimate.rate_body_rps);

  AttitudeCommand cmd;
  cmd.thrust_N = sp.thrust_N;
  const Vec3 cap = capacity_.torqueCapacity(sp.thrust_N);
  cmd.torque_body_Nm = clampComponents(gamma, cap);
  cmd.torque_saturated = (cmd.torque_body_Nm != gamma);
  if (!allFinite(cmd.torque_body_Nm)) return last_cmd_;  // unreachable with finite inputs
  last_cmd_ = cmd;
  return cmd;
}

}  // namespace core
}  // namespace swarm_teleop
