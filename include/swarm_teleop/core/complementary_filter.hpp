// Complementary filter for roll and pitch (Section III-B):
//   phi_hat_dot   = w_phi   + k (a_phi   - phi_hat)
//   theta_hat_dot = w_theta + k (a_theta - theta_hat)
// w_phi, w_theta: roll/pitch Euler rates from the gyro through the first two rows of T(eta_hat)
// (eq. (4)); a_phi, a_theta: roll/pitch read off the accelerometer assuming it measures only
// gravity (valid "for small angles and accelerations", as the paper says):
//   a_phi = atan2(-a_y, -a_z),  a_theta = atan2(a_x, sqrt(a_y^2 + a_z^2)),
// with a the specific force in the body NED-like frame (at hover a ~ (0, 0, -g)).
//
// Discretisation: gyro rate and accelerometer angle are held constant over one sample (zero-order
// hold); the linear ODE x' = -k x + (k a + w) then has the exact step
//   x+ = x + (1 - e^{-k dt}) (a - x) + ((1 - e^{-k dt}) / k) w,
// which is stable for every k dt > 0 and tends to x + w dt as k -> 0. (a - x) is wrapped to
// (-pi, pi] so roll near +-pi does not jump.
//
// Accelerometer trust: the gravity-only assumption fails when the vehicle accelerates or the
// sensor clips at its range (+-2 g on the LIS344alh). The effective gain is k * trust, with
// trust = 1 while | ||a|| / g - 1 | <= accel_trust_full_dev, decreasing linearly to 0 at
// accel_trust_zero_dev, and 0 whenever a component is within 0.5 % of accel_saturation_mps2
// (a clipped axis gives a wrong direction). With trust 0 the filter integrates the gyro only.
//
// Extension beyond the paper (optional, updateCompensated()): a thrust-only vehicle's accelerometer
// measures f = R^T (x_ddot - g e3), so in accelerating flight a_phi, a_theta are the angles of
// the *specific force*, not of gravity; for a drag-free quadrotor f ~ (0, 0, -rho/m) whatever
// the tilt, and the filter pulls the estimate towards level at rate k. In closed loop this acts
// like an extra integrator on the tilt (measured: overshoot 1.5 m for 5 m steps at k = 1/s, and
// instability at k = 3/s, see test_uav_closed_loop). When the vehicle's kinematic acceleration
// x_ddot [NED] is known (motion capture), updateCompensated() removes it first,
// f_g = f - R(phi_hat, theta_hat, psi)^T x_ddot = -g R^T e3, and reads the angles from f_g.
//
// Bad samples: a sample with a non-finite gyro or accelerometer value, or beyond the plausibility
// limits max_rate_rps / max_accel_mps2, is rejected as a whole, counted in health(), and the
// estimate is simply held (not propagated with an old rate: a held rate integrated over a long
// outage would drift without bound, a held angle is bounded and recovers at rate k).
#pragma once

#include "swarm_teleop/core/common.hpp"
#include "swarm_teleop/core/rotation.hpp"

namespace swarm_teleop {
namespace core {

struct ComplementaryFilterParams {
  /// Filter gain k [1/s], (0, 100]. Crossover frequency between gyro and accelerometer; a
  /// constant gyro bias b gives a steady angle error b / k.
  double gain_k_per_s = 1.0;
  /// Sample period dt [s], (0, 0.1]; the paper's attitude loop runs at 500 Hz (0.002 s).
  double dt_s = 0.002;
  /// Accelerometer trust band, as a fraction of g: full trust below accel_trust_full_dev
  /// [0, 1), zero trust above accel_trust_zero_dev (> full_dev, <= 10).
  double accel_trust_full_dev = 0.1;
  double accel_trust_zero_dev = 0.5;
  /// Accelerometer range [m/s^2] (paper: +-2 g), (0, 1000]; readings at the range are clipped.
  double accel_saturation_mps2 = 2.0 * kGravity_mps2;
  /// Plausibility limits: larger readings are glitches and are rejected. [rad/s], (0, 1000];
  /// [m/s^2], (0, 1e4].
  double max_rate_rps = 20.0;
  double max_accel_mps2 = 16.0 * kGravity_mps2;
  /// When true, the first accepted sample with full accelerometer trust sets the estimate to
  /// the accelerometer angles (no start-up transient); otherwise the estimate starts at 0.
  bool init_from_accel = true;

  /// Throws ParamError naming the key ("complementary_filter.<field>").
  void validate() const;
};

/// Roll / pitch estimate [rad]: roll in (-pi, pi], pitch in [-pi/2, pi/2] (guaranteed finite).
struct RollPitchEstimate {
  double roll_rad = 0.0;
  double pitch_rad = 0.0;
};

class ComplementaryFilter {
 public:
  /// Validates params (throws ParamError).
  explicit ComplementaryFilter(const ComplementaryFilterParams& params);

  /// One filter step of dt_s.
  /// rate_body_rps: gyro body angular rate w [rad/s], body frame.
  /// accel_body_mps2: accelerometer specific force [m/s^2], body NED-like frame (hover ~ (0,0,-g)).
  /// Returns the updated (or, on a rejected sample, the held) estimate.
  RollPitchEstimate update(const Vec3& rate_body_rps, const Vec3& accel_body_mps2);

  /// As update(), with the vehicle's kinematic acceleration removed from the accelerometer
  /// reading first (see the header comment). accel_ned_mps2: x_ddot [m/s^2], NED, norm <=
  /// max_accel_mps2; yaw_rad: current yaw psi [rad], finite. Non-finite/out-of-range
  /// compensation inputs reject the sample like a bad IMU reading.
  RollPitchEstimate updateCompensated(const Vec3& rate_body_rps, const Vec3& accel_body_mps2,
                                      const Vec3& accel_ned_mps2, double yaw_rad);

  /// Sets the estimate [rad] (finite values; non-finite ones are ignored and counted).
  void reset(double roll_rad, double pitch_rad);

  const RollPitchEstimate& estimate() const { return est_; }
  /// Accelerometer trust used in the last accepted step, in [0, 1].
  double lastAccelTrust() const { return last_trust_; }
  const InputHealth& health() const { return health_; }
  const ComplementaryFilterParams& params() const { return p_; }

  /// Accelerometer roll a_phi = atan2(-a_y, -a_z) and pitch a_theta = atan2(a_x, |a_yz|) [rad].
  static double accelRoll(const Vec3& accel_body_mps2);
  static double accelPitch(const Vec3& accel_body_mps2);
  /// Trust weight in [0, 1] for one accelerometer reading (see the header comment).
  double accelTrust(const Vec3& accel_body_mps2) const;

 private:
  bool accept(const Vec3& w, const Vec3& a);
  /// rp: the sines and cosines of the current estimate (shared with updateCompensated's R_hat).
  RollPitchEstimate step(const Vec3& w, const Vec3& a_gravity, double trust, const RollPitchTrig& rp);

  ComplementaryFilterParams p_;
  RollPitchEstimate est_;
  InputHealth health_;
  double last_trust_ = 0.0;
  bool initialised_ = false;
};

}  // namespace core
}  // namespace swarm_teleop
