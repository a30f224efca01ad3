// One UAV's Safe Module layer, composed once and used alike by safe_module_node and the scenario
// runner: core::SafeModule between the position loop and the attitude loop, with its own mocap
// tracker (it must still see the UAV when the position loop is dead) and the publication policy
// of its output.
//
// Output policy (publish in SafeLayerOutput): in pass-through the safe setpoint goes out when a
// new setpoint came in since the last step (forwarded within one period of this loop); in every
// other mode (waiting, hover, landing, blind descent, landed) every output_divider-th step and
// at once on a mode change. The attitude loop only ever uses the newest one.
//
// A setpoint that failed validation on its way in is handed to the core as non-finite
// (observeInvalidSetpoint): the core takes over on it.
//
// Frames and units: NED world, SI; times in seconds on the loop's clock.
#pragma once

#include <cstdint>

#include "swarm_teleop/core/mocap_tracker.hpp"
#include "swarm_teleop/core/safe_module.hpp"

namespace swarm_teleop {
namespace stack {

struct SafeLayerParams {
  /// The thresholds. Defaults (flightDefaults()): the core's, with the IMU timeout, jitter and
  /// rate window the multi-process flight needs (docs/realtime.md): the IMU is watched through
  /// the attitude loop's 100 Hz heartbeat over TCPROS, which carries the IMU sample's age (80 ms:
  /// a heartbeat may be ~65 ms late before a healthy IMU reads stale), setpoints cross TCPROS between
  /// processes (p99 jitter above 20 ms on a loaded 2-core machine without anything wrong: 40 ms),
  /// and the rate is judged over 0.5 s (a single 40 ms transport stall reads as "rate low" over
  /// 0.2 s; a genuinely slow loop is still caught in 0.2-0.5 s, a stopped one by the 50 ms
  /// staleness timeout).
  core::SafeModuleParams module = flightDefaults();
  core::MocapTrackerParams tracker;  ///< velocity for the hover controller
  /// Loop rate [Hz], [50, 2000]. Default 250.
  double rate_hz = 250.0;
  /// Steps between outputs outside pass-through, >= 1 (rate_hz / the position loop's rate).
  int output_divider = 2;
  /// Throws core::ParamError naming the key.
  void validate() const;

  static core::SafeModuleParams flightDefaults();
};

struct SafeLayerOutput {
  core::SafeOutput out;
  bool publish = false;       ///< send out.setpoint / out.motors_enabled to the attitude loop now
  bool mode_changed = false;  ///< out.mode differs from the previous step's
};

class SafeLayer {
 public:
  /// Throws core::ParamError on bad parameters.
  explicit SafeLayer(const SafeLayerParams& params);

  void observeSetpoint(double t_s, const core::AttitudeSetpoint& sp);
  void observeInvalidSetpoint(double t_s);
  /// A valid pose sampled at stamp_s [s], received at t_s.
  void observeMocap(double t_s, double stamp_s, const core::Vec3& pos_ned_m, const core::Vec3& rpy_rad);
  /// The attitude loop reports at t_s that its newest IMU sample is imu_age_s old.
  void observeImuHeartbeat(double t_s, double imu_age_s) { safe_.observeImuHeartbeat(t_s, imu_age_s); }
  /// The attitude loop's roll/pitch estimate [rad] (NED/FRD).
  void observeAttitudeEstimate(double t_s, double roll_rad, double pitch_rad) {
    safe_.observeAttitudeEstimate(t_s, roll_rad, pitch_rad);
  }
  /// The attitude loop reports a lost rotor (motors off at the next step).
  void observeRotorFault(double t_s) { safe_.observeRotorFault(t_s); }
  /// The caller's clock guard saw the clock jump back (core::SafeReason::kClockJump).
  void observeClockJump(double t_s) { safe_.observeClockJump(t_s); }
  const SafeLayerOutput& step(double t_s);

  bool trigger(double t_s, core::SafeReason reason = core::SafeReason::kManual) { return safe_.trigger(t_s, reason); }
  bool reset() { return safe_.reset(); }

  const core::SafeModule& module() const { return safe_; }
  const core::SafeStatus& status() const { return safe_.status(); }
  const SafeLayerParams& params() const { return p_; }

 private:
  SafeLayerParams p_;
  core::SafeModule safe_;
  core::MocapTracker tracker_;
  bool setpoint_news_ = false;
  bool first_ = true;
  std::uint64_t iter_ = 0;
  SafeLayerOutput out_;
};

}  // namespace stack
}  // namespace swarm_teleop
