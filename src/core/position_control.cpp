#include "swarm_teleop/core/position_control.hpp"

#include <algorithm>

#include "swarm_teleop/core/rotation.hpp"

namespace swarm_teleop {
namespace core {

void PositionControlParams::validate() const {
  quad.validate();
  for (int i = 0; i < 3; ++i) {
    const std::string idx = "[" + std::to_string(i) + "]";
    requireAbove("position.kp_p" + idx, kp_p(i), 0.0, 1000.0);
    requireAbove("position.kd_p" + idx, kd_p(i), 0.0, 1000.0);
  }
  requireAbove("position.max_tilt_rad", max_tilt_rad, 0.0, 1.2);
  requireAbove("position.max_thrust_N", max_thrust_N, 0.0, quad.maxTotalThrust_N());
  requireAbove("position.min_thrust_N", min_thrust_N, 0.0, max_thrust_N - 1e-9);
  requireInRange("position.min_cos_tilt", min_cos_tilt, 0.05, 1.0);
  requireAbove("position.max_pos_error_m", max_pos_error_m, 0.0, 1e6);
  requireAbove("position.max_vel_error_mps", max_vel_error_mps, 0.0, 1e6);
  requireAbove("position.max_position_m", max_position_m, 0.0, 1e9);
  requireAbove("position.max_velocity_mps", max_velocity_mps, 0.0, 1e9);
  requireAbove("position.max_accel_mps2", max_accel_mps2, 0.0, 1e9);
}

PositionController::PositionController(const PositionControlParams& params) : p_(params) {
  p_.validate();
}

void PositionController::setGains(const Vec3& kp_p, const Vec3& kd_p) {
  PositionControlParams next = p_;  // validate the whole set before touching the running gains
  next.kp_p = kp_p;
  next.kd_p = kd_p;
  next.validate();
  p_ = next;
}

Rejection PositionController::checkReference(const PositionReference& r) const {
  if (!allFinite(r.p_ned_m) || !allFinite(r.dp_ned_mps) || !allFinite(r.ddp_ned_mps2)) {
    return Rejection::kNonFinite;
  }
  if (r.p_ned_m.norm() > p_.max_position_m || r.dp_ned_mps.norm() > p_.max_velocity_mps ||
      r.ddp_ned_mps2.norm() > p_.max_accel_mps2) {
    return Rejection::kOutOfRange;
  }
  return Rejection::kNone;
}

Rejection PositionController::checkState(const UavState& s) const {
  if (!allFinite(s.pos_ned_m) || !allFinite(s.vel_ned_mps) || !std::isfinite(s.roll_rad) ||
      !std::isfinite(s.pitch_rad) || !std::isfinite(s.yaw_rad)) {
    return Rejection::kNonFinite;
  }
  if (s.pos_ned_m.norm() > p_.max_position_m || s.vel_ned_mps.norm() > p_.max_velocity_mps) {
    return Rejection::kOutOfRange;
  }
  return Rejection::kNone;
}

Vec3 PositionController::desiredAcceleration(const PositionReference& ref, const UavState& s,
                                             bool* saturated) const {
  const Vec3 e_p = ref.p_ned_m - s.pos_ned_m;
  const Vec3 e_v = ref.dp_ned_mps - s.vel_ned_mps;
  const Vec3 e_p_sat = clampNorm(e_p, p_.max_pos_error_m);
  const Vec3 e_v_sat = clampNorm(e_v, p_.max_vel_error_mps);
  if (saturated) *saturated = (e_p_sat != e_p) || (e_v_sat != e_v);
  return ref.ddp_ned_mps2 + p_.kd_p.cwiseProduct(e_v_sat) + p_.kp_p.cwiseProduct(e_p_sat);
}

AttitudeSetpoint PositionController::control(const PositionReference& ref, const UavState& s,
                                             double yaw_d) {
  const double m = p_.quad.mass_kg;
  const Vec3 a = desiredAcceleration(ref, s, &status_.error_saturated);

  // eq. (7), with cos(phi)cos(theta) clamped from below (singularity guard).
  const double c_phi = std::cos(s.roll_rad);
  const double c_tilt = std::max(c_phi * std::cos(s.pitch_rad), p_.min_cos_tilt);
  const double rho_raw = -m / c_tilt * (-kGravity_mps2 + a.z());
  const double rho = std::clamp(rho_raw, p_.min_thrust_N, p_.max_thrust_N);
  status_.thrust_saturated = (rho != rho_raw);

  // eq. (8), with the analytic Q^{-1}(phi, psi) and cos(phi) clamped from below.
  const double cp = std::max(c_phi, p_.min_cos_tilt);
  const double c_psi = std::cos(s.yaw_rad), s_psi = std::sin(s.yaw_rad);
  Mat2 Q_inv;
  Q_inv << c_psi / cp, s_psi / cp,  //
      s_psi, -c_psi;
  const Vec2 sines_raw = (m / -rho) * (Q_inv * Vec2(a.x(), a.y()));  // (sin theta_d, sin phi_d)
  // Tilt limit: ||(sin theta_d, sin phi_d)|| <= sin(max_tilt) implies both asin arguments are
  // bounded and cos(phi_d)cos(theta_d) >= cos(max_tilt).
  const double s_max = std::sin(p_.max_tilt_rad);
  const double n = sines_raw.norm();
  const Vec2 sines = (n > s_max) ? Vec2(sines_raw * (s_max / n)) : sines_raw;
  status_.tilt_saturated = (n > s_max);

  AttitudeSetpoint sp;
  sp.thrust_N = rho;
  sp.pitch_rad = std::asin(std::clamp(sines(0), -s_max, s_max));
  sp.roll_rad = std::asin(std::clamp(sines(1), -s_max, s_max));
  sp.yaw_rad = wrapAngle(yaw_d);
  return sp;
}

AttitudeSetpoint PositionController::update(const PositionReference& ref, const UavState& state,
                                            double yaw_setpoint_rad) {
  status_ = PositionControlStatus{};
  bool all_good = true;
  if (std::isfinite(yaw_setpoint_rad)) {
    last_yaw_sp_ = wrapAngle(yaw_setpoint_rad);
  } else {
    health_.count(Rejection::kNonFinite);
    all_good = false;
  }

  const Rejection state_why = checkState(state);
  if (state_why != Rejection::kNone) {
    health_.count(state_why);
    status_.hover_fallback = true;
    AttitudeSetpoint hover;
    hover.thrust_N = std::clamp(p_.quad.hoverThrust_N(), p_.min_thrust_N, p_.max_thrust_N);
    hover.yaw_rad = last_yaw_sp_;
    return hover;
  }

  const Rejection ref_why = checkReference(ref);
  if (ref_why == Rejection::kNone) {
    last_ref_ = ref;
    have_ref_ = true;
  } else {
    health_.count(ref_why);
    all_good = false;
    if (!have_ref_) {  // hold the current position
      last_ref_ = PositionReference{};
      last_ref_.p_ned_m = state.pos_ned_m;
      have_ref_ = true;
    }
  }
  if (all_good) health_.count(Rejection::kNone);
  return control(last_ref_, state, last_yaw_sp_);
}

}  // namespace core
}  // namespace swarm_teleop
