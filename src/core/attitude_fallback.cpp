// The attitude loop's last resort (attitude_fallback.hpp).
#include "swarm_teleop/core/attitude_fallback.hpp"

#include <cmath>
#include <limits>
#include <string>

#include "swarm_teleop/core/common.hpp"

namespace swarm_teleop {
namespace core {

void AttitudeFallbackParams::validate() const {
  requireAbove("attitude_fallback.setpoint_timeout_s", setpoint_timeout_s, 0.0, 10.0);
  requireAbove("attitude_fallback.imu_timeout_s", imu_timeout_s, 0.0, 1.0);
  blind.validate("attitude_fallback.blind.");
}

const char* toString(AttitudeFallbackMode m) {
  switch (m) {
    case AttitudeFallbackMode::kNormal: return "normal";
    case AttitudeFallbackMode::kBlindDescent: return "blind_descent";
    case AttitudeFallbackMode::kOpenLoop: return "open_loop";
    case AttitudeFallbackMode::kStopped: return "stopped";
    case AttitudeFallbackMode::kDisarmed: return "disarmed";
  }
  return "?";
}

AttitudeFallback::AttitudeFallback(const AttitudeFallbackParams& params, double hover_thrust_N)
    : p_(params), hover_thrust_N_(hover_thrust_N), armed_(params.start_armed) {
  p_.validate();
  requireAbove("attitude_fallback: hover thrust m g [N]", hover_thrust_N, 0.0);
  sp_.thrust_N = hover_thrust_N;
}

void AttitudeFallback::observeSetpoint(double t_s, const AttitudeSetpoint& sp, bool motors_enabled) {
  sp_ = sp;
  armed_ = motors_enabled;
  sp_rx_s_ = t_s;
}

AttitudeFallbackCommand AttitudeFallback::step(double t_s, double imu_age_s, double yaw_rad) {
  AttitudeFallbackCommand c;
  const bool imu_fresh = imu_age_s <= p_.imu_timeout_s;  // false for NaN too
  const bool sp_fresh = t_s - sp_rx_s_ <= p_.setpoint_timeout_s;
  if (imu_fresh && sp_fresh) {
    degraded_since_s_ = std::numeric_limits<double>::quiet_NaN();  // the spell (if any) is over
  } else if (std::isnan(degraded_since_s_)) {
    degraded_since_s_ = t_s;
  }
  const double blind_thrust_N = p_.blind.thrust_fraction * hover_thrust_N_;
  if (!armed_) {
    c.mode = AttitudeFallbackMode::kDisarmed;  // whatever the IMU and the setpoint's age
  } else if (imu_fresh && sp_fresh) {
    c.mode = AttitudeFallbackMode::kNormal;
    c.motors_enabled = true;
    c.stabilise = true;
    c.setpoint = sp_;
  } else if (t_s - degraded_since_s_ > p_.blind.max_s) {
    c.mode = AttitudeFallbackMode::kStopped;
  } else if (imu_fresh) {  // no setpoint: level, at the blind-descent thrust, keeping the yaw
    c.mode = AttitudeFallbackMode::kBlindDescent;
    c.motors_enabled = true;
    c.stabilise = true;
    c.setpoint = AttitudeSetpoint{blind_thrust_N, 0.0, 0.0, yaw_rad};
  } else {  // no IMU: nothing to stabilise with; equal rotor forces
    c.mode = AttitudeFallbackMode::kOpenLoop;
    c.motors_enabled = true;
    c.open_loop_thrust_N = blind_thrust_N;
  }
  mode_ = c.mode;
  ++steps_[static_cast<int>(c.mode)];
  return c;
}

}  // namespace core
}  // namespace swarm_teleop
