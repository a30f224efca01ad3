// The attitude loop's own last resort (Section III-C: the microcontroller's loop), below the
// Safe Module: what the 500 Hz loop does when its setpoint or its IMU goes missing. The Safe
// Module is the real watchdog (it lands a UAV whose position loop, mocap or IMU fails); this
// unit covers the two cases it cannot, because they are between it and the motors:
//
//   mode           when (armed: the last setpoint had motors enabled)      output
//   kNormal        setpoint and IMU fresh, armed                           eq. (9) on the setpoint
//   kBlindDescent  setpoint older than setpoint_timeout_s, IMU fresh,      eq. (9) on a level
//                  armed                                                   attitude at
//                                                                          blind.thrust_fraction m g
//   kOpenLoop      IMU older than imu_timeout_s (cannot stabilise), armed  equal rotor forces,
//                                                                          blind.thrust_fraction m g / 4
//   kStopped       kBlindDescent or kOpenLoop for blind.max_s [s]          motors off
//   kDisarmed      the last setpoint had motors disabled (landed,          motors off
//                  disarmed), whatever the IMU and the setpoint's age
//
// A degraded spell (kBlindDescent or kOpenLoop, in any order) is bounded in time: blind.max_s
// after it began the motors stop, and stay stopped until both inputs are fresh again (then the
// setpoint decides). A disarmed vehicle stays disarmed until a setpoint with motors enabled
// arrives: losing the IMU or the setpoint never spins its motors. Before the first setpoint the
// vehicle counts as armed when start_armed (the simulated flight starts in the air), else disarmed.
//
// Times are seconds on the loop's clock (wall or simulated), any origin. No allocation.
#pragma once

#include <cstdint>
#include <limits>

#include "swarm_teleop/core/attitude_control.hpp"
#include "swarm_teleop/core/blind_descent.hpp"

namespace swarm_teleop {
namespace core {

struct AttitudeFallbackParams {
  /// A setpoint older than this is missing [s], (0, 10]. 0.25 = 30 periods of the 120 Hz
  /// position loop, well beyond the Safe Module's own 50 ms timeout (it takes over first).
  double setpoint_timeout_s = 0.25;
  /// An IMU sample older than this is missing [s], (0, 1]. 0.02 = 10 periods at 500 Hz.
  double imu_timeout_s = 0.02;
  /// Before the first setpoint: armed (true: the blind descent, bounded; the simulated flight
  /// starts in the air) or disarmed (false: motors off until the Safe Module enables them; a
  /// vehicle that boots on the ground).
  bool start_armed = true;
  BlindDescentParams blind;
  /// Throws ParamError naming the key ("attitude_fallback.<field>").
  void validate() const;
};

enum class AttitudeFallbackMode : std::uint8_t { kNormal = 0, kBlindDescent, kOpenLoop, kStopped, kDisarmed };
const char* toString(AttitudeFallbackMode m);

/// What the attitude loop does in this step.
struct AttitudeFallbackCommand {
  AttitudeFallbackMode mode = AttitudeFallbackMode::kDisarmed;
  /// false: every rotor force 0.
  bool motors_enabled = false;
  /// true: run the filter and eq. (9) on `setpoint`; false: no feedback (no IMU): split
  /// `open_loop_thrust_N` equally over the rotors (when motors_enabled).
  bool stabilise = false;
  AttitudeSetpoint setpoint;
  double open_loop_thrust_N = 0.0;
};

class AttitudeFallback {
 public:
  /// hover_thrust_N = m g of the vehicle (> 0). Throws ParamError on bad parameters.
  AttitudeFallback(const AttitudeFallbackParams& params, double hover_thrust_N);

  /// A valid setpoint received at t_s, with the Safe Module's motors_enabled.
  void observeSetpoint(double t_s, const AttitudeSetpoint& sp, bool motors_enabled);
  /// The decision at t_s. imu_age_s: age of the newest valid IMU sample [s] (+inf: none yet).
  /// yaw_rad: the vehicle's last known yaw (the level attitude of a blind descent keeps it).
  AttitudeFallbackCommand step(double t_s, double imu_age_s, double yaw_rad);

  const AttitudeFallbackParams& params() const { return p_; }
  AttitudeFallbackMode mode() const { return mode_; }
  /// Steps per mode since construction (indexed by the enum).
  std::uint64_t steps(AttitudeFallbackMode m) const { return steps_[static_cast<int>(m)]; }

 private:
  AttitudeFallbackParams p_;
  double hover_thrust_N_;
  AttitudeSetpoint sp_;
  bool armed_;
  double sp_rx_s_ = -std::numeric_limits<double>::infinity();
  double degraded_since_s_ = std::numeric_limits<double>::quiet_NaN();  // NaN: not degraded
  AttitudeFallbackMode mode_ = AttitudeFallbackMode::kDisarmed;
  std::uint64_t steps_[5] = {0, 0, 0, 0, 0};
};

}  // namespace core
}  // namespace swarm_teleop
