// Outer-loop position tracking of Section II-B, eqs. (7)-(8), run at ~120 Hz in the paper:
//   a   = p_ddot + k_dp (p_dot - x_dot) + k_pp (p - x)                  (desired accel, NED)
//   rho = -m / (cos(phi) cos(theta)) (-g + a_3)                          (7)
//   (sin(theta_d), sin(phi_d)) = m Q^{-1}(phi, psi) / (-rho) (a_1, a_2)   (8)
//   Q(phi, psi) = [cos(phi)cos(psi)  sin(psi); cos(phi)sin(psi)  -cos(psi)],
//   Q^{-1}      = [cos(psi)/cos(phi)  sin(psi)/cos(phi); sin(psi)  -cos(psi)]   (det Q = -cos(phi))
// phi, theta, psi are the measured attitude (motion capture), as the paper does ("assuming Q be a
// function of (phi, psi)").
//
// Guards (all documented, all keep the output finite and limited):
//   * reference-error saturation: ||p - x|| clamped to max_pos_error_m and ||p_dot - x_dot|| to
//     max_vel_error_mps before the gains, so a far reference gives a bounded approach speed
//     (about kp*max_pos_error/kd) instead of a maximal-tilt dash and overshoot;
//   * eq. (7): cos(phi)cos(theta) clamped from below to min_cos_tilt (default 0.5, i.e. a tilt of
//     60 deg); beyond that the vehicle is far outside the small-angle regime and thrust
//     compensation would explode (and is meaningless when inverted);
//   * eq. (8): cos(phi) in Q^{-1} clamped from below to min_cos_tilt for the same reason;
//   * the vector (sin(theta_d), sin(phi_d)) is clamped in norm to sin(max_tilt_rad), which bounds
//     each asin argument and the total tilt acos(cos(phi_d)cos(theta_d)) <= max_tilt_rad;
//   * rho clamped to [min_thrust_N, max_thrust_N] (min > 0 keeps (8) well defined).
//
// Bad input policy (counted in health()):
//   * rejected reference (non-finite, or beyond max_position_m / max_velocity_mps /
//     max_accel_mps2): the last good reference is reused; if there is none yet, the vehicle
//     holds the position it has at that moment (zero velocity/acceleration reference);
//   * rejected yaw setpoint: the last good one is reused (initially 0);
//   * rejected state (no feedback possible): the safe hover value, thrust m g, level attitude,
//     last good yaw setpoint. The Safe Module is expected to take over on a persistent fault.
#pragma once

#include "swarm_teleop/core/attitude_control.hpp"
#include "swarm_teleop/core/common.hpp"
#include "swarm_teleop/core/quadrotor_params.hpp"

namespace swarm_teleop {
namespace core {

/// VP reference trajectory (Section II-C), inertial NED frame.
struct PositionReference {
  Vec3 p_ned_m = Vec3::Zero();        ///< p [m], ||.|| <= max_position_m
  Vec3 dp_ned_mps = Vec3::Zero();     ///< p_dot [m/s], ||.|| <= max_velocity_mps
  Vec3 ddp_ned_mps2 = Vec3::Zero();   ///< p_ddot [m/s^2], ||.|| <= max_accel_mps2
};

/// Measured UAV state (motion capture), inertial NED frame.
struct UavState {
  Vec3 pos_ned_m = Vec3::Zero();    ///< x [m], ||.|| <= max_position_m
  Vec3 vel_ned_mps = Vec3::Zero();  ///< x_dot [m/s], ||.|| <= max_velocity_mps
  double roll_rad = 0.0;            ///< phi [rad], any finite value
  double pitch_rad = 0.0;           ///< theta [rad], any finite value
  double yaw_rad = 0.0;             ///< psi [rad], any finite value
};

struct PositionControlParams {
  /// k_pp of eqs. (7)-(8) per NED axis [1/s^2], each in (0, 1000]. Default 8: the VPs accelerate
  /// sharply when they leave the gap of experiment 1, and the paper's tracking figure (< 0.1 m)
  /// needs the stiffer loop (the flight's, the runner's and core_demo's default).
  Vec3 kp_p = Vec3(8.0, 8.0, 8.0);
  /// k_dp of eqs. (7)-(8) per NED axis [1/s], each in (0, 1000]. Default 5.5 (damping ratio ~1).
  Vec3 kd_p = Vec3(5.5, 5.5, 5.5);
  /// Largest commanded tilt acos(cos(phi_d) cos(theta_d)) [rad], (0, 1.2]. Default 30 deg.
  double max_tilt_rad = 30.0 * kPi / 180.0;
  /// Thrust range [N]: 0 < min_thrust_N < max_thrust_N <= 4 * rotor_force_max_N.
  double min_thrust_N = 1.0;
  double max_thrust_N = 36.0;
  /// Lower clamp of cos(phi)cos(theta) in (7) and cos(phi) in Q^{-1} of (8), [0.05, 1].
  double min_cos_tilt = 0.5;
  /// Reference-error saturations [m], [m/s], each in (0, 1e6].
  double max_pos_error_m = 2.0;
  double max_vel_error_mps = 3.0;
  /// Plausibility limits on inputs [m], [m/s], [m/s^2], each in (0, 1e9].
  double max_position_m = 1e4;
  double max_velocity_mps = 100.0;
  double max_accel_mps2 = 100.0;
  /// Vehicle (mass, rotor limits).
  QuadrotorParams quad;

  /// Throws ParamError naming the key ("position.<field>", "quadrotor.<field>").
  void validate() const;
};

/// What the last update() had to limit.
struct PositionControlStatus {
  bool error_saturated = false;
  bool tilt_saturated = false;
  bool thrust_saturated = false;
  bool hover_fallback = false;  ///< true when the state was rejected
};

class PositionController {
 public:
  /// Validates params (throws ParamError).
  explicit PositionController(const PositionControlParams& params);

  /// One step of eqs. (7)-(8). yaw_setpoint_rad: psi_d [rad], any finite value.
  /// Never returns NaN/Inf; see the bad-input policy above.
  AttitudeSetpoint update(const PositionReference& ref, const UavState& state,
                          double yaw_setpoint_rad);

  /// Desired acceleration a [m/s^2, NED] (with the error saturation), no input checks.
  Vec3 desiredAcceleration(const PositionReference& ref, const UavState& state,
                           bool* saturated = nullptr) const;

  /// Runtime retuning of eqs. (7)-(8) (dynamic_reconfigure): k_pp and k_dp per NED axis, each in
  /// (0, 1000]. Validated first; on a bad value throws ParamError naming the key
  /// ("position.kp_p[0] = ...") and keeps the gains it had. The controller state is kept.
  void setGains(const Vec3& kp_p, const Vec3& kd_p);

  const PositionControlStatus& status() const { return status_; }
  const InputHealth& health() const { return health_; }
  const PositionControlParams& params() const { return p_; }

 private:
  Rejection checkReference(const PositionReference& r) const;
  Rejection checkState(const UavState& s) const;
  AttitudeSetpoint control(const PositionReference& ref, const UavState& state, double yaw_d);

  PositionControlParams p_;
  PositionReference last_ref_;
  bool have_ref_ = false;
  double last_yaw_sp_ = 0.0;
  PositionControlStatus status_;
  InputHealth health_;
};

}  // namespace core
}  // namespace swarm_teleop
