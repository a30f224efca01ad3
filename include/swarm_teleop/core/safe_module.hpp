// Safe Module of Section III-C (Fig. 5): a small, well-tested process that sits between the
// position controller (eqs. (7)-(8), ~120 Hz, on-board computer) and the attitude controller
// (eq. (9), 500 Hz, microcontroller), forwards the attitude setpoints while everything is healthy
// and "takes full control of the UAV in the case of detection of some malfunctioning (e.g.,
// erroneous frequencies, excessive jitter, etc.)". This is the ROS-free logic; the node feeds it
// time-stamped receptions and calls update() at safe_module.rate_hz (stack::SafeLayerParams,
// default 250 Hz; the attitude loop reads the latest output).
//
// Inputs (all times t_s [s] on ONE clock, the time of reception, not necessarily from 0; a
// backward jump of that clock is kClockJump below):
//   observeSetpoint(t, sp)   every AttitudeSetpoint coming from the position controller;
//   observeMocap(t, state)   every motion-capture sample (NED position/velocity, roll/pitch/yaw);
//   observeImuHeartbeat(t, age)  the attitude side reporting that its IMU/filter loop is alive,
//                            its newest IMU sample age [s] old (0: just now);
//   trigger(t, reason)       an operator / service request to take over (kManual);
//   update(t) -> SafeOutput  at safe_module.rate_hz (default 250 Hz): what the attitude
//                            controller gets.
//
// Verdicts (each counted on its rising edge in verdictCount(); every bad setpoint is one count).
// The five setpoint rules judge the stream itself and are core::SetpointStreamMonitor's
// (core/setpoint_stream_monitor.hpp gives them exactly, with the hover_controller's limits and
// the first update() as the start of the grace period):
//   kSetpointNonFinite   a setpoint with a NaN/Inf field;
//   kSetpointOutOfRange  thrust or tilt outside the hover_controller's setpoint limits;
//   kSetpointStale       the last good setpoint older than setpoint_timeout_s (none within
//                        startup_grace_s of the first update());
//   kSetpointRateLow     fewer than min_rate_fraction of the nominal count in the rate window;
//   kSetpointJitter      p99 of (inter-arrival - nominal period) > max_jitter_s;
//   kMocapStale          t - (last valid mocap reception) > mocap_timeout_s (never received:
//                        startup_grace_s after the first update());
//   kMocapFrozen         the last received sample has exactly (bitwise) the same position as the
//                        previous ones and t - (reception of the first sample with that value)
//                        >= mocap_frozen_s: the tracker keeps sending a dead value;
//   kImuStale            t - (last heartbeat) > imu_timeout_s (never: startup_grace_s after the
//                        first update());
//   kMocapJump           a valid mocap sample lies more than mocap_max_jump_m from where the previous
//                        one and its velocity put the UAV at the new sample's time (stamp
//                        difference, else reception difference; only when the previous sample is
//                        younger than mocap_timeout_s). A tracker that swapped markers or
//                        re-identified a body: the position is no longer trusted (latched), so a
//                        takeover flies the blind descent;
//   kAttitudeMismatch    the attitude loop's roll/pitch estimate (observeAttitudeEstimate) and the
//                        attitude the mocap measures differ, low-passed over attitude_error_tau_s,
//                        by more than max_attitude_error_rad in roll or pitch: the estimate is
//                        wrong (a gyro bias step, a broken filter), so the attitude loop holds a
//                        wrong attitude. Judged on each mocap sample while the motors run and the
//                        estimate is younger than imu_timeout_s;
//   kClockJump           an input or update time earlier than the latest time seen by more than
//                        clock_jump_tolerance_s: the clock went backwards (simulated time restarted
//                        or looped). The module keeps its own monotonic clock (MonotonicClock:
//                        internal time = input time + clockOffset_s(); on a jump the offset grows
//                        by the jump, so every timer keeps running; status times are internal).
//                        Smaller backward steps (threads racing) are ignored and counted;
//   kManual              trigger().
//
// Modes (transitions only forward, takeover latched; there is no automatic return):
//   kWaitingForSetpoints  from construction / reset() until the first valid setpoint. The sim
//                         (and a hand-launched vehicle) starts hovering in the air, so the module
//                         already flies it: hover_controller holding the position of the first
//                         valid mocap sample (zero velocity, yaw of that sample); without any mocap
//                         yet: level attitude, hover thrust m g, yaw 0. motors_enabled = true.
//   kPassThrough          the newest valid setpoint, unchanged (held between receptions).
//   kHover                takeover with healthy mocap: hover_controller tracks the mocap position
//                         captured at takeover with zero velocity/acceleration reference, yaw =
//                         the last valid setpoint yaw (else the mocap yaw), for hover_s; then
//   kLanding              the reference descends from the hover point at landing_speed_mps (NED z
//                         increasing, p_dot = (0, 0, v) as feed-forward), x/y held, until the
//                         mocap z >= -land_altitude_m, or until the descent has lasted
//                         (distance to -land_altitude_m)/landing_speed_mps + landing_extra_s (the
//                         vehicle is then resting on something that is higher than the expected
//                         ground and would otherwise push down at minimum thrust forever); then
//   kLanded               motors_enabled = false, thrust 0, level attitude. Terminal until reset().
//   kBlindDescent         takeover (or, from kHover/kLanding, a later mocap verdict) while the
//                         mocap is stale/frozen/absent or has jumped: no position feedback, so level attitude
//                         (roll = pitch = 0; the attitude side has its own roll/pitch estimate),
//                         the last known yaw, thrust = blind_descent_thrust_fraction m g, i.e. a
//                         constant (1 - fraction) g descent acceleration; after blind_descent_max_s
//                         -> kLanded. The vertical speed is thus bounded by
//                         (1 - fraction) g blind_descent_max_s (2.9 m/s with the defaults) plus the
//                         speed at takeover. Mocap coming back does not end it (latched).
//   kImuStale policy: the module cannot fix the attitude side; if that side is still running on
//   stale data a controlled hover + landing is the best it can do, so it is handled like a
//   setpoint fault (kHover/kLanding or kBlindDescent when mocap is also bad).
// When several verdicts fire in the same update(), the reported reason is the first in this
// priority: rotor fault, bad setpoint (non-finite, out of range; in order of reception), clock
// jump, mocap stale, mocap frozen, mocap jump, IMU stale, attitude mismatch, setpoint stale,
// rate, jitter, manual. Every one is still counted.
//
// Bad setpoints NEVER pass: observeSetpoint() validates and flags; the very next update() takes
// over and outputs the takeover command instead, so the attitude side never sees the bad value.
// Staleness latency = timeout + at most one update period. Detection latency is exposed:
// status().detection_latency_s = t_takeover - fault time estimate, where the estimate is: the last
// good setpoint reception (stale), the bad setpoint's reception (non-finite/out of range), the
// monitor's estimates for rate low and jitter (the rate window's start, an upper bound of the
// latency; the start of the oldest over-threshold gap in the window), the last mocap
// / heartbeat reception (stale), the reception of the first frozen-value sample (frozen), the
// trigger time (manual).
//
// Bad inputs (counted in setpointHealth() / mocapHealth() / timeHealth()): non-finite times,
// times going backwards (older than the previous reception of that source) and, for mocap,
// non-finite or implausible states (|pos| > hover_controller.max_position_m, |vel| >
// max_velocity_mps) are ignored (a missing sample; persistent loss becomes kMocapStale).
// update() with a non-finite or backward time returns the previous output unchanged.
// The output is always finite and inside the setpoint limits (a final check falls back to the
// level hover / blind-descent value if the controller ever produced a non-finite number).
//
// reset(): re-arms (back to kWaitingForSetpoints, all windows/timers cleared, the startup grace
// restarts at the next update(); verdict counters and health counters are cumulative) and is only
// accepted from kLanded (after an emergency landing, by an operator) and from
// kWaitingForSetpoints/kPassThrough (clears the statistics, e.g. after a planned restart of the
// position node). It is refused (returns false) in kHover/kLanding/kBlindDescent: the fault may
// persist and re-arming mid-emergency would hand the airborne vehicle back to a faulty source.
//
// Memory: the monitor's fixed-size rings (kMaxRing entries), no allocation after construction.
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>
#include <limits>

#include "swarm_teleop/core/attitude_control.hpp"
#include "swarm_teleop/core/blind_descent.hpp"
#include "swarm_teleop/core/common.hpp"
#include "swarm_teleop/core/estimate_checks.hpp"
#include "swarm_teleop/core/monotonic_clock.hpp"
#include "swarm_teleop/core/position_control.hpp"
#include "swarm_teleop/core/setpoint_stream_monitor.hpp"

namespace swarm_teleop {
namespace core {

enum class SafeMode : std::uint8_t {
  kWaitingForSetpoints = 0,
  kPassThrough,
  kHover,
  kLanding,
  kBlindDescent,
  kLanded
};

enum class SafeReason : std::uint8_t {
  kNone = 0,
  kSetpointStale,
  kSetpointNonFinite,
  kSetpointOutOfRange,
  kSetpointRateLow,
  kSetpointJitter,
  kMocapStale,
  kMocapFrozen,
  kImuStale,
  kManual,
  kRotorFault,  ///< the attitude loop reports a lost rotor: motors off at once (kLanded)
  kMocapJump,
  kAttitudeMismatch,
  kClockJump
};
constexpr std::size_t kNumSafeReasons = 14;

const char* toString(SafeMode m);
const char* toString(SafeReason r);

/// The Safe Module's parameters (YAML section safe_module); the setpoint-stream fields take their
/// defaults from SetpointStreamParams, the monitor's view of them.
struct SafeModuleParams {
  /// Max age of the last good setpoint [s], (0, 10]. 0.05 = 6 periods of the 120 Hz position loop.
  double setpoint_timeout_s = SetpointStreamParams{}.setpoint_timeout_s;
  /// Expected setpoint rate [Hz], (0, 10000].
  double setpoint_nominal_rate_hz = SetpointStreamParams{}.setpoint_nominal_rate_hz;
  /// Minimum fraction of the nominal rate over rate_window_s, (0, 1].
  double min_rate_fraction = SetpointStreamParams{}.min_rate_fraction;
  /// Rate window [s], (0, 10]; rate_window_s * setpoint_nominal_rate_hz must be in [4, kMaxRing/2].
  /// Default 0.2 s (refined from 0.5 s): 24 periods, so the rate verdict needs >= 5 missing
  /// setpoints in the window, which a single hole only reaches at 6 periods = the 50 ms timeout
  /// (consistent with it), and a 60 Hz stream is caught ~70-80 ms after it starts (a 0.5 s
  /// window would take ~0.2 s, beyond the 100 ms reaction budget).
  double rate_window_s = SetpointStreamParams{}.rate_window_s;
  /// p99 threshold of (inter-arrival - nominal period) [s], (0, 10].
  double max_jitter_s = SetpointStreamParams{}.max_jitter_s;
  /// Number of inter-arrival gaps in the jitter window, [16, kMaxRing]. 120 = 1 s at 120 Hz.
  int jitter_window_samples = SetpointStreamParams{}.jitter_window_samples;
  /// Max age of the last valid mocap sample [s], (0, 10].
  double mocap_timeout_s = 0.06;
  /// Identical positions for this long = frozen tracker [s], (0, 10]. Default 0.08 s (refined
  /// from 0.1 s: ~10 samples at 120 Hz) so that frozen_s + one update period stays within the
  /// 100 ms reaction budget.
  double mocap_frozen_s = 0.08;
  /// Max age of the attitude side's IMU heartbeat [s], (0, 10]. 0.02 = 10 periods of a 500 Hz
  /// heartbeat; the flight stack (stack::SafeLayerParams::flightDefaults) sends it at 100 Hz
  /// (config::kHeartbeatHz) and allows 0.08 s, 8 periods.
  double imu_timeout_s = 0.02;
  /// Largest distance of a mocap sample from its prediction [m], (0, 100]. Default 0.1: a
  /// healthy track's prediction error is millimetres (noise 0.5 mm; 7 m/s^2 over a 60 ms gap:
  /// 13 mm), a swapped marker or a re-identified body is decimetres to metres.
  double mocap_max_jump_m = 0.1;
  /// Largest low-passed roll or pitch difference between the attitude loop's estimate and the
  /// mocap's attitude [rad], (0, pi]. docs/reliability.md gives the clean flights' largest value
  /// and a gyro bias step's steady error (bias / the filter gain k).
  double max_attitude_error_rad = 10.0 * kPi / 180.0;
  /// Time constant of that low-pass [s], (0, 10]. Default 0.2: the mocap's latency during fast
  /// rotations averages out, a steady offset does not.
  double attitude_error_tau_s = 0.2;
  /// Backward time steps up to this are ignored (counted); larger ones are kClockJump [s],
  /// (0, 10]. Default 0.02.
  double clock_jump_tolerance_s = 0.02;
  /// No rate/jitter verdicts before this long after the first setpoint; no "never received"
  /// verdicts (setpoint, mocap, IMU) before this long after the first update() [s], [0, 60].
  double startup_grace_s = SetpointStreamParams{}.startup_grace_s;
  /// Hover time after a takeover before landing [s], [0, 600].
  double hover_s = 2.0;
  /// Descent speed of the landing reference [m/s], (0, 5].
  double landing_speed_mps = 0.3;
  /// NED z >= -land_altitude_m is "landed" (motors off) [m], [0, 10].
  double land_altitude_m = 0.1;
  /// Extra landing time beyond the nominal descent before motors off anyway [s], (0, 600].
  double landing_extra_s = 3.0;
  /// Blind descent thrust as a fraction of m g, [0.5, 1). Default: BlindDescentParams's, which
  /// the attitude loop's own fallback uses too.
  double blind_descent_thrust_fraction = BlindDescentParams{}.thrust_fraction;
  /// Blind descent duration before motors off [s], (0, 60].
  double blind_descent_max_s = BlindDescentParams{}.max_s;
  /// Controller used to hover / land, and the setpoint limits (max_tilt_rad, min/max_thrust_N,
  /// plausibility limits of mocap states); vehicle parameters in hover_controller.quad.
  PositionControlParams hover_controller;

  /// Throws ParamError naming the key ("safe_module.<field>", or "position.<field>" /
  /// "quadrotor.<field>" for hover_controller).
  void validate() const;
};

struct SafeOutput {
  SafeMode mode = SafeMode::kWaitingForSetpoints;
  AttitudeSetpoint setpoint;    ///< always finite; thrust 0 when motors are disabled
  bool motors_enabled = true;   ///< false only in kLanded
  SafeReason reason = SafeReason::kNone;  ///< the latched takeover reason (kNone before)
};

struct SafeStatus {
  SafeMode mode = SafeMode::kWaitingForSetpoints;
  SafeReason takeover_reason = SafeReason::kNone;
  bool taken_over = false;
  double t_takeover_s = 0.0;         ///< update() time of the takeover
  double t_fault_estimate_s = 0.0;   ///< see header comment
  double detection_latency_s = 0.0;  ///< t_takeover_s - t_fault_estimate_s
  double t_mode_entered_s = 0.0;     ///< when the current mode was entered
  SafeReason blind_reason = SafeReason::kNone;  ///< mocap verdict that caused kBlindDescent
  Vec3 hover_point_ned_m = Vec3::Zero();        ///< captured at takeover (kHover/kLanding)
};

class SafeModule {
 public:
  static constexpr std::size_t kMaxRing = SetpointStreamMonitor::kMaxRing;

  /// Validates params (throws ParamError).
  explicit SafeModule(const SafeModuleParams& params);

  void observeSetpoint(double t_s, const AttitudeSetpoint& sp);
  /// stamp_s: the sample's time on the mocap clock (NaN: use t_s), for the jump rule.
  void observeMocap(double t_s, const UavState& state, double stamp_s = std::numeric_limits<double>::quiet_NaN());
  /// imu_age_s >= 0: the age of the attitude loop's newest IMU sample at t_s (the IMU rule
  /// judges that sample's age). An age of kImuAgeNoneYet_s or more (+inf in the stack, 1e9 on
  /// the wire) says the loop has no sample yet: no news, not counted. A negative age is
  /// kMalformed, NaN or -inf kNonFinite. The in-process stack and safe_module_node pass every
  /// heartbeat here, so both follow these rules.
  void observeImuHeartbeat(double t_s, double imu_age_s = 0.0);
  /// The smallest IMU age [s] that means "no IMU sample yet".
  static constexpr double kImuAgeNoneYet_s = 60.0;
  /// The attitude loop's complementary-filter estimate at t_s [rad] (ZYX, NED/FRD), for
  /// kAttitudeMismatch. Non-finite values are counted and ignored.
  void observeAttitudeEstimate(double t_s, double roll_rad, double pitch_rad);
  /// Requests a takeover at the next update() (reason != kNone, normally kManual). Returns false
  /// (and does nothing) for kNone or a non-finite time.
  bool trigger(double t_s, SafeReason reason = SafeReason::kManual);
  /// The attitude loop reports at t_s that a rotor is lost (core::RotorFaultDetector). A
  /// quadrotor cannot fly on three rotors: the next update() takes over and stops the motors
  /// (kLanded) rather than let it tumble under thrust. First of the takeover priorities; during a
  /// takeover for another reason it ends the hover, landing or blind descent the same way.
  void observeRotorFault(double t_s);
  /// One attitude-rate step. Never returns non-finite values.
  SafeOutput update(double t_s);
  /// Re-arm; see header comment. Returns false when refused.
  bool reset();

  const SafeStatus& status() const { return status_; }
  std::uint64_t verdictCount(SafeReason r) const { return verdicts_[static_cast<std::size_t>(r)]; }
  /// p99 of (gap - nominal period) over the jitter window [s] (0 with < 1 gap). Sorts a copy:
  /// diagnostics only, not for the hot path.
  double jitterP99_s() const { return setpoints_.jitterP99_s(); }
  /// Setpoints received in the rate window ending at the last update().
  int setpointsInRateWindow() const { return setpoints_.setpointsInRateWindow(); }
  const InputHealth& setpointHealth() const { return setpoints_.health(); }
  const InputHealth& mocapHealth() const { return mocap_health_; }
  const InputHealth& timeHealth() const { return time_health_; }
  const SafeModuleParams& params() const { return p_; }
  /// Internal time - input time [s]: the backward clock jumps absorbed so far (0 without any).
  double clockOffset_s() const { return clock_.offset_s(); }
  /// The caller's own clock guard (stack/uav_stack.hpp) saw a backward jump and hands this
  /// module times already made monotonic: the same verdict as a jump seen here.
  void observeClockJump(double t_s);
  /// Largest mocap prediction error [m] and low-passed attitude error [rad] seen so far (the
  /// margins of the jump and mismatch rules in a clean flight).
  double maxMocapInnovation_m() const { return checks_.maxInnovation_m(); }
  double maxAttitudeError_rad() const { return checks_.maxAttitudeError_rad(); }

 private:
  /// Maps an input time to the internal monotonic clock; detects a backward jump.
  double clockIn(double t_s);
  SafeReason blindReason() const;
  void clearRuntime();
  /// A takeover requested by an input (a bad setpoint, trigger()) for the next update(): counted;
  /// the first one before the takeover is kept.
  void request(SafeReason r, double t);
  bool mocapHealthy(double t) const;
  void edge(SafeReason r, bool active);
  void takeOver(double t, SafeReason r, double t_fault);
  void enterMode(SafeMode m, double t);
  AttitudeSetpoint hoverCommand(const Vec3& p, const Vec3& dp, double yaw_rad);
  AttitudeSetpoint levelCommand(double thrust_N) const;
  AttitudeSetpoint sanitize(const AttitudeSetpoint& sp, double fallback_thrust_N) const;
  /// This update's verdicts (the setpoint stream's included).
  struct Verdicts {
    bool mocap_stale, mocap_frozen, mocap_jump, imu_stale, attitude_mismatch;
    SetpointVerdicts setpoint;
  };
  Verdicts evaluate(double t);
  void latchTakeover(double t, const Verdicts& v);
  void advanceModes(double t, bool mocap_ok);
  SafeOutput output(double t, bool mocap_ok);

  SafeModuleParams p_;
  PositionController ctrl_;

  // Timing.
  bool started_ = false;
  double t0_ = 0.0, t_last_update_ = 0.0;
  // Setpoints: the stream's state and rules (its rings, last good setpoint, health counters).
  SetpointStreamMonitor setpoints_;
  // Pending verdicts from observe*/trigger (bad setpoints, manual): first one wins.
  bool pending_ = false;
  SafeReason pending_reason_ = SafeReason::kNone;
  bool rotor_fault_ = false;
  double t_rotor_fault_ = 0.0;
  double pending_t_ = 0.0;
  // Mocap.
  bool have_mocap_ = false;
  UavState mocap_;
  double t_mocap_ = 0.0, t_mocap_change_ = 0.0;
  bool mocap_repeated_ = false;
  EstimateChecks checks_;  // the mocap jump (latched) and attitude mismatch rules
  // Clock (kept across reset(): the internal clock never goes back).
  MonotonicClock clock_;
  bool clock_jumped_ = false;
  double t_clock_jump_ = 0.0;
  // IMU heartbeat.
  bool have_imu_ = false;
  double t_imu_ = 0.0;
  // Waiting-mode hold point.
  bool have_wait_point_ = false;
  Vec3 wait_point_ = Vec3::Zero();
  double wait_yaw_ = 0.0;
  // Takeover state.
  double hold_yaw_ = 0.0;
  double landing_deadline_s_ = 0.0;
  SafeStatus status_;
  SafeOutput out_;
  std::array<bool, kNumSafeReasons> active_{};
  std::array<std::uint64_t, kNumSafeReasons> verdicts_{};
  InputHealth mocap_health_, time_health_;
};

}  // namespace core
}  // namespace swarm_teleop
