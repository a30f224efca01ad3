// One UAV's attitude layer (Section III-C, the microcontroller's 500 Hz loop), composed once and
// used alike by attitude_node (nodes/attitude_node.cpp) and the scenario runner: the
// complementary filter (Section III-B), eq. (9), the '+' mixer and the IMU / setpoint-loss
// fallback (core::AttitudeFallback) between the Safe Module and the motors.
//
// Per step: the filter follows the IMU while it is fresh (age <= fallback.imu_timeout_s), the
// fallback decides the mode from the newest setpoint and the IMU's age, and the rotor forces
// follow: eq. (9) on the setpoint (or the level attitude of a blind descent), equal forces when
// the IMU is gone (open loop), zero when stopped or disarmed. The rotor fault detector
// (core::RotorFaultDetector) compares the gyro's torque with the commanded one; once it has
// found a lost rotor the motors stay off (a quadrotor cannot fly on three), and rotor_fault
// tells the Safe Module.
//
// Frames and units: body FRD, NED world, SI; times in seconds on the loop's clock.
#pragma once

#include <cstdint>
#include <limits>

#include "swarm_teleop/core/attitude_control.hpp"
#include "swarm_teleop/core/attitude_fallback.hpp"
#include "swarm_teleop/core/complementary_filter.hpp"
#include "swarm_teleop/core/mixer.hpp"
#include "swarm_teleop/core/rotor_fault_detector.hpp"

namespace swarm_teleop {
namespace stack {

struct AttitudeLayerParams {
  core::ComplementaryFilterParams filter;
  /// true: ComplementaryFilter::updateCompensated with the mocap acceleration; false: the paper's.
  bool filter_aided = true;
  core::AttitudeControlParams control;  ///< eq. (9) gains and the vehicle (control.quad)
  core::AttitudeFallbackParams fallback;
  core::RotorFaultParams rotor_fault;
  /// The heartbeat to the Safe Module (the IMU's age, the attitude estimate, a lost rotor) goes
  /// out every heartbeat_divider-th step, >= 1. The flight's: attitude_hz / kHeartbeatHz, in
  /// the nodes and the runner alike (config::attitudeLayerParams); 1 = every step.
  int heartbeat_divider = 1;
  /// Throws core::ParamError naming the key.
  void validate() const;
};

/// The newest IMU sample as the loop sees it.
struct ImuReading {
  double age_s = 0.0;  ///< time since it was received [s]; +inf: none yet
  core::Vec3 gyro_body_rps = core::Vec3::Zero();
  core::Vec3 accel_body_mps2 = core::Vec3::Zero();
  /// Sample time on the sensor's own clock [s] (only differences are used: the rotor fault
  /// detector differentiates the gyro over it, free of delivery jitter). NaN: the reception time.
  double stamp_s = std::numeric_limits<double>::quiet_NaN();
};

struct AttitudeLayerOutput {
  core::Vec4 rotor_force_N = core::Vec4::Zero();  ///< f_1..f_4 [N]
  core::AttitudeFallbackMode mode = core::AttitudeFallbackMode::kDisarmed;
  bool imu_fresh = false;
  bool rotor_fault = false;          ///< a lost rotor was detected (latched): motors off
  core::RollPitchEstimate estimate;  ///< the filter's (the last one while the IMU is stale)
};

class AttitudeLayer {
 public:
  /// Throws core::ParamError on bad parameters.
  explicit AttitudeLayer(const AttitudeLayerParams& params);

  /// A valid setpoint (the Safe Module's) received at t_s, with its motors_enabled.
  void observeSetpoint(double t_s, const core::AttitudeSetpoint& sp, bool motors_enabled);
  /// One loop step at t_s. yaw_rad: the vehicle's yaw from the mocap; accel_ned_mps2: the
  /// mocap-differentiated acceleration (used when filter_aided).
  const AttitudeLayerOutput& step(double t_s, const ImuReading& imu, double yaw_rad,
                                  const core::Vec3& accel_ned_mps2);

  /// Runtime gains of eq. (9) (dynamic_reconfigure; AttitudeController::setGains validates).
  void setGains(const core::Vec3& kp_A, const core::Vec3& kd_A) { attitude_.setGains(kp_A, kd_A); }

  const AttitudeLayerParams& params() const { return p_; }
  const AttitudeLayerOutput& output() const { return out_; }
  const core::AttitudeFallback& fallback() const { return fallback_; }
  const core::ComplementaryFilter& filter() const { return filter_; }
  const core::AttitudeController& controller() const { return attitude_; }
  const core::RotorFaultDetector& rotorFault() const { return rotor_fault_; }

 private:
  AttitudeLayerParams p_;
  core::ComplementaryFilter filter_;
  core::AttitudeController attitude_;
  core::Mixer mixer_;
  core::AttitudeFallback fallback_;
  core::RotorFaultDetector rotor_fault_;
  AttitudeLayerOutput out_;
};

}  // namespace stack
}  // namespace swarm_teleop
