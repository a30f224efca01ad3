#include "swarm_teleop/stack/attitude_layer.hpp"

#include <cmath>

namespace swarm_teleop {
namespace stack {

void AttitudeLayerParams::validate() const {
  filter.validate();
  control.validate();
  fallback.validate();
  rotor_fault.validate();
  if (heartbeat_divider < 1)
    throw core::ParamError("attitude.heartbeat_divider: " + std::to_string(heartbeat_divider) + " must be >= 1");
}

AttitudeLayer::AttitudeLayer(const AttitudeLayerParams& params)
    : p_((params.validate(), params)),
      filter_(p_.filter),
      attitude_(p_.control),
      mixer_(p_.control.quad),
      fallback_(p_.fallback, p_.control.quad.hoverThrust_N()),
      rotor_fault_(p_.rotor_fault, p_.control.quad) {}

void AttitudeLayer::observeSetpoint(double t_s, const core::AttitudeSetpoint& sp, bool motors_enabled) {
  fallback_.observeSetpoint(t_s, sp, motors_enabled);
}

const AttitudeLayerOutput& AttitudeLayer::step(double t_s, const ImuReading& imu, double yaw_rad,
                                               const core::Vec3& accel_ned_mps2) {
  out_.imu_fresh = imu.age_s <= p_.fallback.imu_timeout_s;
  core::AttitudeEstimate est{0.0, 0.0, yaw_rad, core::Vec3::Zero()};
  if (out_.imu_fresh) {  // the filter follows the IMU whatever the mode
    out_.estimate = p_.filter_aided
                        ? filter_.updateCompensated(imu.gyro_body_rps, imu.accel_body_mps2, accel_ned_mps2, yaw_rad)
                        : filter_.update(imu.gyro_body_rps, imu.accel_body_mps2);
    est = {out_.estimate.roll_rad, out_.estimate.pitch_rad, yaw_rad, imu.gyro_body_rps};
  }
  const core::AttitudeFallbackCommand fc = fallback_.step(t_s, imu.age_s, yaw_rad);
  out_.mode = fc.mode;
  out_.rotor_force_N.setZero();
  if (fc.motors_enabled && fc.stabilise) {
    const core::AttitudeCommand c = attitude_.update(fc.setpoint, est);
    out_.rotor_force_N = mixer_.mix(c.thrust_N, c.torque_body_Nm).rotor_force_N;
  } else if (fc.motors_enabled) {
    out_.rotor_force_N = core::Vec4::Constant(fc.open_loop_thrust_N / 4.0);  // no IMU: cannot stabilise
  }
  // Judged on each new IMU sample (its time: t_s - age) while the loop stabilises with motors on.
  if (out_.imu_fresh) {
    const bool judge = fc.motors_enabled && fc.stabilise && !out_.rotor_fault;
    const double t_sample = std::isfinite(imu.stamp_s) ? imu.stamp_s : t_s - imu.age_s;
    out_.rotor_fault = rotor_fault_.step(t_sample, imu.gyro_body_rps, out_.rotor_force_N, judge);
  }
  if (out_.rotor_fault) out_.rotor_force_N.setZero();  // cannot fly on three rotors
  return out_;
}

}  // namespace stack
}  // namespace swarm_teleop
