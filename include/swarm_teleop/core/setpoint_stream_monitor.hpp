// The Safe Module's monitor of the attitude-setpoint stream (Section III-C, Fig. 5: the module
// takes over "in the case of detection of some malfunctioning (e.g., erroneous frequencies,
// excessive jitter, etc.)"): the stream from the position controller (eqs. (7)-(8), ~120 Hz) is
// judged on its own, by the content of each setpoint and by the timing of their receptions.
// core::SafeModule (core/safe_module.hpp) composes it, maps SafeModuleParams onto
// SetpointStreamParams and turns these verdicts into takeovers.
//
// Inputs (times t_s [s] on ONE clock, the Safe Module's internal monotonic clock, the time of
// reception):
//   observe(t, sp)           every AttitudeSetpoint received; returns how it was taken;
//   verdicts(t, t_start)     the stream's verdicts at t (the Safe Module calls it once per
//                            update(), t_start being its first update()).
//
// Content of each setpoint (observe(); the bad value is never stored, so it can never be held
// or passed on):
//   kNonFinite   a NaN/Inf field;
//   kOutOfRange  thrust [N] outside [min_thrust_N, max_thrust_N] or tilt acos(cos(roll)
//                cos(pitch)) > max_tilt_rad (roll, pitch: ZYX angles of the body FRD frame in
//                NED [rad]; +1e-6 rounding slack). The position controller clamps to exactly
//                these limits (its PositionControlParams), so a healthy controller can never
//                produce such a value.
// Bad times: a non-finite time, or one older than the previous reception (good or bad), is
// ignored (kTimeNonFinite / kTimeBackward, counted in timeHealth()).
//
// Verdicts on the good setpoints (verdicts()):
//   stale     t - (last good setpoint reception) > setpoint_timeout_s; before the first setpoint:
//             t - t_start > startup_grace_s;
//   rate_low  fewer than min_rate_fraction * rate_window_s * setpoint_nominal_rate_hz setpoints
//             received in (t_end - rate_window_s, t_end], with t_end = min(t, last good
//             reception + 1/setpoint_nominal_rate_hz): the window slides while the next setpoint
//             is merely due and then stops, so a stream that stops altogether is "stale" (its own
//             timeout), not "rate low" after a few periods;
//   jitter    p99 over the last jitter_window_samples inter-arrival times of
//             (gap - 1/setpoint_nominal_rate_hz) > max_jitter_s. Evaluated exactly and in O(1)
//             by counting exceedances: with n gaps, r = ceil(0.99 n), the r-th smallest exceeds
//             the threshold iff at least n - r + 1 gaps do (n = 120: 2 gaps, so one isolated late
//             message is tolerated, sustained jitter not).
// Rate and jitter give no verdict before startup_grace_s (and rate_window_s) after the first
// good setpoint: the windows must be full of real data first.
// Each verdict carries its fault-time estimate (for the Safe Module's detection latency): the
// last good reception (stale; t_start before any), t_end - rate_window_s (rate: the onset inside
// the window is not observable, so an upper bound of the latency), the reception that opened the
// oldest over-threshold gap in the window (jitter).
//
// reset() clears the stream (windows, last setpoint); the health counters are cumulative.
// Memory: fixed-size rings (kMaxRing entries), no allocation after construction.
#pragma once

#include <cstddef>
#include <cstdint>

#include "swarm_teleop/core/attitude_control.hpp"
#include "swarm_teleop/core/common.hpp"
#include "swarm_teleop/core/position_control.hpp"
#include "swarm_teleop/core/ring_buffer.hpp"

namespace swarm_teleop {
namespace core {

/// The stream's parameters: the setpoint fields of SafeModuleParams (which documents them and
/// takes its defaults from here) and the hover controller's setpoint limits.
struct SetpointStreamParams {
  double setpoint_timeout_s = 0.05;         ///< max age of the last good setpoint [s]
  double setpoint_nominal_rate_hz = 120.0;  ///< expected rate [Hz]
  double min_rate_fraction = 0.8;           ///< of the nominal rate over the rate window [-]
  double rate_window_s = 0.2;               ///< rate window [s]
  double max_jitter_s = 0.02;               ///< p99 threshold of (gap - nominal period) [s]
  int jitter_window_samples = 120;          ///< gaps in the jitter window [-]
  double startup_grace_s = 1.0;             ///< see the header comment [s]
  double min_thrust_N = PositionControlParams{}.min_thrust_N;  ///< setpoint limits [N]
  double max_thrust_N = PositionControlParams{}.max_thrust_N;
  double max_tilt_rad = PositionControlParams{}.max_tilt_rad;  ///< [rad]

  /// Throws ParamError naming the key ("safe_module.<field>") of the timeout, rate and jitter
  /// fields. startup_grace_s and the limits are validated with their owners
  /// (SafeModuleParams::validate, PositionControlParams::validate).
  void validate() const;
};

/// How observe() took a setpoint.
enum class SetpointInput : std::uint8_t {
  kAccepted = 0,  ///< a good setpoint: held as the newest, counted in the windows
  kNonFinite,     ///< a NaN/Inf field (not stored)
  kOutOfRange,    ///< outside the thrust or tilt limits (not stored)
  kTimeNonFinite, ///< non-finite reception time (ignored)
  kTimeBackward   ///< older than the previous reception (ignored)
};

/// The stream's verdicts at one time; the *_since_s are the fault-time estimates [s], meaningful
/// only when their verdict is true.
struct SetpointVerdicts {
  bool stale = false;
  bool rate_low = false;
  bool jitter = false;
  double stale_since_s = 0.0;
  double rate_low_since_s = 0.0;
  double jitter_since_s = 0.0;
};

class SetpointStreamMonitor {
 public:
  static constexpr std::size_t kMaxRing = 512;

  /// Validates params (throws ParamError).
  explicit SetpointStreamMonitor(const SetpointStreamParams& params);

  /// A setpoint received at t_s [s].
  SetpointInput observe(double t_s, const AttitudeSetpoint& sp);
  /// The verdicts at t_s [s], the judging having started at t_start_s [s] (the "never received"
  /// staleness); updates setpointsInRateWindow().
  SetpointVerdicts verdicts(double t_s, double t_start_s);
  /// Clears the stream; the health counters stay.
  void reset();

  bool haveSetpoint() const { return have_sp_; }
  /// The newest good setpoint (zero before any).
  const AttitudeSetpoint& lastSetpoint() const { return last_sp_; }
  /// Its reception time [s] (0 before any).
  double lastSetpoint_s() const { return t_last_sp_; }
  /// p99 of (gap - nominal period) over the jitter window [s] (0 with < 1 gap). Sorts a copy:
  /// diagnostics only, not for the hot path.
  double jitterP99_s() const;
  /// Setpoints in the rate window at the last verdicts() that judged the rate.
  int setpointsInRateWindow() const { return last_rate_count_; }
  /// Accepted / non-finite / out-of-range setpoints.
  const InputHealth& health() const { return health_; }
  /// Rejected reception times: non_finite, malformed (backward).
  const InputHealth& timeHealth() const { return time_health_; }
  const SetpointStreamParams& params() const { return p_; }

 private:
  SetpointInput classify(const AttitudeSetpoint& sp) const;
  void pushGap(double t_s);
  bool rateLow(double t_end_s);
  double jitterFaultStart() const;

  SetpointStreamParams p_;
  double period_s_;        // 1 / setpoint_nominal_rate_hz [s]
  double rate_threshold_;  // min_rate_fraction * rate_window_s * nominal rate [setpoints]

  bool have_sp_ = false;
  AttitudeSetpoint last_sp_;
  double t_first_sp_ = 0.0, t_last_sp_ = 0.0, t_last_rx_any_sp_ = 0.0;
  bool have_rx_any_sp_ = false;
  RingBuffer<double, kMaxRing> arrivals_;  // reception times of good setpoints
  struct Gap {
    double excess_s;  // gap - nominal period
    double start_s;   // reception time that opened the gap
  };
  RingBuffer<Gap, kMaxRing> gaps_;  // the jitter window (at most jitter_window_samples)
  std::size_t gap_exceed_ = 0;      // gaps in the window above max_jitter_s
  int last_rate_count_ = 0;
  InputHealth health_, time_health_;
};

}  // namespace core
}  // namespace swarm_teleop
