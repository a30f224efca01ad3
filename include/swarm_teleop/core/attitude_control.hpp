// Inner-loop attitude regulation of Section II-B, eq. (9):
//   gamma = J T^{-1}(eta) ( -k_dA eta_dot + k_pA (eta_d - eta) )
// with per-axis (roll, pitch, yaw) gains, run at 500 Hz in the paper (Section III-B).
//   * eta = (phi_hat, theta_hat, psi): roll/pitch from the complementary filter, yaw from the
//     motion-capture / heading source.
//   * eta_dot is computed from the measured body rate through eq. (4), eta_dot = T(eta) w
//     (the gyro is the only high-rate rate sensor; differentiating the estimate would amplify
//     noise). T is guarded at cos(theta) -> 0 (rotation.hpp, kMinCosPitch).
//   * The yaw error psi_d - psi is wrapped to (-pi, pi] so the vehicle turns the short way.
//   * The torque is saturated per axis to what the rotors can deliver at the commanded thrust
//     (Mixer::torqueCapacity), so the PD term does not wind the request far beyond the mixer.
//   * Tilt-rate guard (update(), not torqueLaw()): the roll and pitch errors are clamped to
//     +-max_tilt_rate_rps k_dA / k_pA, so a large swing of the setpoint is approached at no more
//     than max_tilt_rate_rps (where k_pA e = k_dA eta_dot) instead of as fast as the gains go.
//     The gyro clips at +-300 deg/s (ADXRS610, Section III-A), and a clipped sample is no use to
//     the complementary filter: the attitude loop drops it, and a swing that clipped for longer
//     than the Safe Module's IMU timeout read as a dead IMU (seen in a Monte Carlo run: a 2 s
//     outage ended with a 1.1 m/s step of every VP, and 15 of 16 UAVs took over on imu_stale).
//     Errors below the clamp (36 deg at the defaults) are untouched, so is normal flight. Like
//     PX4's MC_ROLLRATE_MAX / MC_PITCHRATE_MAX (220 deg/s).
//
// Bad input policy (counted in health()):
//   * rejected setpoint (non-finite, |roll|/|pitch| >= max_setpoint_tilt_rad, thrust outside
//     [0, 4 f_max]): the last good setpoint is kept and the controller keeps regulating with the
//     current estimate (initially: level, yaw 0, hover thrust m g). This is safer than zero
//     torque, which would let any disturbance tip the vehicle over.
//   * rejected estimate (non-finite, |pitch| > pi/2, ||w|| > max_rate_rps): no valid feedback,
//     so the last good command (thrust and torque) is held; zero torque + hover thrust is NOT a
//     safe choice in general (it freezes whatever rotation rate the vehicle has). A persistent
//     stream of rejections must be caught by the Safe Module watching health().
#pragma once

#include "swarm_teleop/core/common.hpp"
#include "swarm_teleop/core/mixer.hpp"
#include "swarm_teleop/core/quadrotor_params.hpp"

namespace swarm_teleop {
namespace core {

/// Output of the position controller (eqs. (7)-(8)) and input of the attitude controller.
struct AttitudeSetpoint {
  double thrust_N = 0.0;   ///< rho [N], along -z_body, in [0, 4 rotor_force_max_N]
  double roll_rad = 0.0;   ///< phi_d [rad], |.| < max_setpoint_tilt_rad
  double pitch_rad = 0.0;  ///< theta_d [rad], |.| < max_setpoint_tilt_rad
  double yaw_rad = 0.0;    ///< psi_d [rad], any finite value (wrapped)
};

/// Current attitude estimate used as feedback.
struct AttitudeEstimate {
  double roll_rad = 0.0;   ///< phi_hat [rad] (complementary filter), any finite value
  double pitch_rad = 0.0;  ///< theta_hat [rad] (complementary filter), [-pi/2, pi/2]
  double yaw_rad = 0.0;    ///< psi [rad], any finite value
  Vec3 rate_body_rps = Vec3::Zero();  ///< gyro body rate w [rad/s], ||w|| <= max_rate_rps
};

struct AttitudeControlParams {
  /// k_pA of eq. (9) per Euler axis (roll, pitch, yaw) [1/s^2], each in (0, 1e4]. Default
  /// roll/pitch 100 with k_dA 18: natural frequency 10 rad/s, damping ratio 0.9 (the paper gives no
  /// values). The inner loop's lag, with the 47 ms motor time constant, sets the VP-UAV tracking
  /// error where the VPs brake at the obstacles of experiment 1: with 64 / 14 (8 rad/s) the
  /// worst error over 40 noise seeds reached 0.1008 m (median 0.089), at the paper's bar of 5 % of
  /// the 2 m edge; with 100 / 18 it is 0.086 m (median 0.072). docs/results.md, "What it took".
  Vec3 kp_A = Vec3(100.0, 100.0, 16.0);
  /// k_dA of eq. (9) per Euler axis [1/s], each in (0, 1e3]. Default roll/pitch 18, yaw 8.
  Vec3 kd_A = Vec3(18.0, 18.0, 8.0);
  /// Setpoints with |roll| or |pitch| at or above this are rejected [rad], (0, pi/2).
  double max_setpoint_tilt_rad = 1.2;
  /// Body-rate plausibility limit [rad/s], (0, 1000].
  double max_rate_rps = 35.0;
  /// Tilt-rate guard [rad/s], (0, 1000]: the fastest a roll/pitch error is closed (see above).
  /// Default 3.5 (200 deg/s, two thirds of the gyro's 300 deg/s range).
  double max_tilt_rate_rps = 3.5;
  /// Vehicle (J, rotor limits for the torque saturation).
  QuadrotorParams quad;

  /// Throws ParamError naming the key ("attitude.<field>", "quadrotor.<field>").
  void validate() const;
};

/// Thrust [N] (passed through from the setpoint) and torque [N m, body] for the mixer.
struct AttitudeCommand {
  double thrust_N = 0.0;
  Vec3 torque_body_Nm = Vec3::Zero();
  bool torque_saturated = false;  ///< true when a component was cut to Mixer::torqueCapacity
};

class AttitudeController {
 public:
  /// Validates params (throws ParamError).
  explicit AttitudeController(const AttitudeControlParams& params);

  /// One step of eq. (9). Never returns NaN/Inf; see the bad-input policy above.
  AttitudeCommand update(const AttitudeSetpoint& setpoint, const AttitudeEstimate& estimate);

  /// Pure eq. (9) (no saturation, no input checks): gamma [N m] for eta, eta_d [rad], w [rad/s].
  Vec3 torqueLaw(const Vec3& eta_rad, const Vec3& eta_d_rad, const Vec3& rate_body_rps) const;

  /// Runtime retuning of eq. (9) (dynamic_reconfigure): k_pA in (0, 1e4] and k_dA in (0, 1e3] per
  /// Euler axis. Validated first; on a bad value throws ParamError naming the key
  /// ("attitude.kp_A[0] = ...") and keeps the gains it had. The controller state is kept.
  void setGains(const Vec3& kp_A, const Vec3& kd_A);

  const InputHealth& health() const { return health_; }
  const AttitudeControlParams& params() const { return p_; }

 private:
  bool setpointValid(const AttitudeSetpoint& s, Rejection* why) const;
  bool estimateValid(const AttitudeEstimate& e, Rejection* why) const;

  AttitudeControlParams p_;
  Mixer capacity_;  // only for torqueCapacity()
  Mat3 J_;
  AttitudeSetpoint last_setpoint_;
  AttitudeCommand last_cmd_;
  InputHealth health_;
};

}  // namespace core
}  // namespace swarm_teleop
