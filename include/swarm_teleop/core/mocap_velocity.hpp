// Velocity (and acceleration) of a vehicle from the motion-tracking poses (Section III-A/C: the
// tracker "retrieves the current position/orientation", its data are "directly used by the
// position controller"; the controller (7)(8) needs x_dot, which the tracker does not give).
//
// Per accepted sample k (stamp t_k, position p_k [m, NED]), with dt = t_k - t_{k-1}:
//   v_raw = (p_k - p_{k-1}) / dt                       finite difference over the TRUE stamp gap,
//                                                      so a dropped sample only lengthens dt
//   v_k   = v_{k-1} + alpha (v_raw - v_{k-1}),          alpha = 1 - exp(-dt / tau_s)   (tau 0: 1)
//   a_raw = (v_k - v_{k-1}) / dt
//   a_k   = a_{k-1} + beta (a_raw - a_{k-1}),           beta  = 1 - exp(-dt / accel_tau_s)
// alpha = 1 - exp(-dt/tau) is the exact step of the continuous first-order low-pass
// tau y' = u - y for an input held over dt, so the filter's bandwidth does not depend on the
// sample rate or on missing samples.
// Start: the first sample (and the first after a reset or a gap) only stores p (v = a = 0,
// valid() false); the second sets v = v_raw directly (no start-up transient from 0) and a = 0;
// valid() is true from the second sample on. A gap dt > max_gap_s re-initialises with the new
// sample (counted in reinitialisations()), because a difference over a long gap is no longer a
// velocity "now" and a filter state from before the gap is stale.
//
// Delay: a finite difference is the mean velocity over [t_{k-1}, t_k], i.e. the velocity at the
// midpoint, and the low-pass lags a ramp by dt (1 - alpha) / alpha. So for a constant velocity
// the estimate is exact, and for a constant acceleration a it converges exactly to the truth
// DELAYED by delay_s() = dt/2 + dt (1 - alpha) / alpha (8.3 ms + 26.0 ms = 30.2 ms at 120 Hz,
// tau 0.03 s; error a * delay_s() against the undelayed truth), while a_k converges exactly
// to a. A caller that wants the undelayed velocity can use v + a * delay_s() at the price of
// the (much noisier) acceleration estimate's noise.
// Noise: white position noise sigma gives a velocity noise per axis of
//   sigma (alpha / dt) sqrt(2 / (2 - alpha))   (0.0155 m/s at sigma 0.5 mm, 120 Hz, tau 0.03 s).
//
// Limits: v is clamped in norm to max_speed_mps and a to max_accel_mps2 (the filter states
// themselves, so a glitch cannot wind them up); each clamp is counted in clamps().
// Bad input, rejected as a whole, counted in health(), state and outputs unchanged: non-finite
// stamp or position (kNonFinite), a stamp equal to the last accepted one (duplicate, kMalformed),
// a stamp before it (out of order, kStale). Outputs are always finite.
//
// Frame: NED world; units SI. No allocation, no randomness.
#pragma once

#include <cstdint>

#include "swarm_teleop/core/common.hpp"

namespace swarm_teleop {
namespace core {

struct MocapVelocityParams {
  /// Time constant of the velocity low-pass [s], [0, 1]; 0 = raw finite difference. Default 0.03.
  double tau_s = 0.03;
  /// Time constant of the acceleration low-pass [s], [0, 1]; 0 = raw difference. Default 0.03.
  double accel_tau_s = 0.03;
  /// A stamp gap longer than this re-initialises the estimator [s], (0, 10]. Default 0.1
  /// (12 samples at 120 Hz).
  double max_gap_s = 0.1;
  /// Norm limit of the velocity estimate [m/s], (0, 1000]. Default 50.
  double max_speed_mps = 50.0;
  /// Norm limit of the acceleration estimate [m/s^2], (0, 1e4]. Default 100.
  double max_accel_mps2 = 100.0;

  /// Throws ParamError naming the key ("mocap_velocity.<field>").
  void validate() const;
};

class MocapVelocityEstimator {
 public:
  /// Validates params (throws ParamError).
  explicit MocapVelocityEstimator(const MocapVelocityParams& params = MocapVelocityParams{});

  /// Feeds one tracker position sample [m, NED] stamped at its sampling time stamp_s [s].
  /// Returns true when the sample was accepted (including a first / re-initialising sample),
  /// false when it was rejected (see the header comment; nothing changes then).
  bool update(double stamp_s, const Vec3& pos_ned_m);

  /// Low-passed velocity [m/s, NED]; zero until valid().
  const Vec3& velocity_ned_mps() const { return v_; }
  /// Low-passed acceleration [m/s^2, NED]; zero until the third sample.
  const Vec3& acceleration_ned_mps2() const { return a_; }
  /// True once two consecutive accepted samples (no re-initialising gap between them) were seen.
  bool valid() const { return n_ >= 2; }
  /// Steady-state delay of velocity_ned_mps() on a ramp [s] for the last dt (see header); 0
  /// until valid().
  double delay_s() const { return delay_s_; }

  const InputHealth& health() const { return health_; }
  /// Number of times the velocity or the acceleration state was clamped.
  std::uint64_t clamps() const { return clamps_; }
  /// Number of re-initialisations caused by a gap > max_gap_s.
  std::uint64_t reinitialisations() const { return reinits_; }
  const MocapVelocityParams& params() const { return p_; }

  /// Forgets the state (next sample initialises). The counters are kept (diagnostics).
  void reset();

 private:
  void initialise(double stamp_s, const Vec3& pos_ned_m);
  static double lowPassGain(double dt_s, double tau_s);

  MocapVelocityParams p_;
  Vec3 last_pos_ = Vec3::Zero();
  double last_stamp_s_ = 0.0;
  Vec3 v_ = Vec3::Zero();
  Vec3 a_ = Vec3::Zero();
  double delay_s_ = 0.0;
  int n_ = 0;  // accepted samples since the last (re)initialisation, saturating at 3
  InputHealth health_;
  std::uint64_t clamps_ = 0;
  std::uint64_t reinits_ = 0;
};

}  // namespace core
}  // namespace swarm_teleop
