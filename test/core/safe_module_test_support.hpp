// Shared by the Safe Module tests (Section III-C): test_safe_module_params (validation, garbage
// inputs), test_safe_module_detection (fault detection and reaction times) and
// test_safe_module_landing (mode sequence, closed-loop hover/landing and blind descent).
// Header-only; everything is inline or constexpr.
#pragma once

#include <algorithm>
#include <cmath>

#include "swarm_teleop/core/common.hpp"
#include "swarm_teleop/core/safe_module.hpp"

namespace swarm_teleop {
namespace core {
namespace testing {

/// SafeModule::update() period: the attitude-side rate, 500 Hz (Section III-C).
constexpr double kSafeUpdateDt_s = 1.0 / 500.0;

/// Tilt of the body z axis from the vertical, acos(cos(roll) cos(pitch)) [rad] (the quantity
/// the Safe Module limits with hover_controller.max_tilt_rad).
inline double tiltOf(const AttitudeSetpoint& s) {
  return std::acos(std::clamp(std::cos(s.roll_rad) * std::cos(s.pitch_rad), -1.0, 1.0));
}

/// All four fields finite.
inline bool finiteSp(const AttitudeSetpoint& s) {
  return std::isfinite(s.thrust_N) && std::isfinite(s.roll_rad) && std::isfinite(s.pitch_rad) &&
         std::isfinite(s.yaw_rad);
}

/// The Safe Module output contract: finite, thrust in [0, max_thrust_N], tilt <= max_tilt_rad
/// (1e-9 slack for rounding).
inline bool outputWithinLimits(const AttitudeSetpoint& s, const SafeModuleParams& prm) {
  return finiteSp(s) && s.thrust_N >= 0.0 &&
         s.thrust_N <= prm.hover_controller.max_thrust_N + 1e-9 &&
         tiltOf(s) <= prm.hover_controller.max_tilt_rad + 1e-9;
}

}  // namespace testing
}  // namespace core
}  // namespace swarm_teleop
