#include "swarm_teleop/core/rotor_fault_detector.hpp"

#include <algorithm>
#include <cmath>

namespace swarm_teleop {
namespace core {

void RotorFaultParams::validate() const {
  requireAbove("rotor_fault.torque_threshold_Nm", torque_threshold_Nm, 0.0, 10.0);
  requireInRange("rotor_fault.persistence_s", persistence_s, 0.0, 1.0);
  requireAbove("rotor_fault.filter_tau_s", filter_tau_s, 0.0, 1.0);
}

RotorFaultDetector::RotorFaultDetector(const RotorFaultParams& params, const QuadrotorParams& vehicle)
    : p_((params.validate(), params)), q_((vehicle.validate(), vehicle)), mixer_(q_), J_(q_.inertia()) {}

void RotorFaultDetector::reset() {
  have_ = false;
  meas_f_.setZero();
  exp_f_.setZero();
  r_.setZero();
  above_since_s_ = -1.0;
  faulted_ = false;
}

bool RotorFaultDetector::step(double t_s, const Vec3& gyro_body_rps, const Vec4& commanded_N, bool judge) {
  if (!std::isfinite(t_s) || !gyro_body_rps.allFinite() || !commanded_N.allFinite()) return faulted_;
  const double dt = t_s - t_prev_s_;
  if (have_ && dt == 0.0) {  // the same sample again (the loop ran before a new one): newest command only
    f_cmd_ = commanded_N;
    return faulted_;
  }
  if (!have_ || !(dt > 0.0) || dt > 0.1) {  // (re)start: nothing to differentiate yet
    have_ = true;
    f_exp_ = commanded_N;  // the motors' real state is unknown: judge only once the model has converged
    judge_from_s_ = t_s + 3.0 * q_.motor_time_constant_s;
    meas_f_.setZero();
    exp_f_.setZero();
    above_since_s_ = -1.0;
  } else {
    // The rotor forces over the step that ended now: the motor lag driven by the command.
    // Exact mean of the first-order response over the step: c + (f0 - c) tau/dt (1 - e^(-dt/tau)).
    if (dt != dt_cached_) {  // the same step as last time (the usual case): the factors are known
      dt_cached_ = dt;
      decay_ = std::exp(-dt / q_.motor_time_constant_s);
      mean_gain_ = (q_.motor_time_constant_s / dt) * (1.0 - decay_);
      filter_a_ = 1.0 - std::exp(-dt / p_.filter_tau_s);
    }
    const double decay = decay_;
    const Vec4 f_mean = f_cmd_ + (f_exp_ - f_cmd_) * mean_gain_;
    f_exp_ = f_cmd_ + (f_exp_ - f_cmd_) * decay;
    const Vec3 tau_exp = mixer_.wrenchFromRotorForces(f_mean).torque_body_Nm;
    const Vec3 w_mid = 0.5 * (gyro_body_rps + w_prev_);
    const Vec3 tau_meas = J_ * ((gyro_body_rps - w_prev_) / dt) + w_mid.cross(J_ * w_mid);
    const double a = filter_a_;
    meas_f_ += a * (tau_meas - meas_f_);
    exp_f_ += a * (tau_exp - exp_f_);
    r_ = meas_f_ - exp_f_;
    const double r_xy = std::max(std::abs(r_.x()), std::abs(r_.y()));
    if (judge && p_.enabled && !faulted_ && t_s >= judge_from_s_) {
      max_r_ = std::max(max_r_, r_xy);
      if (r_xy > p_.torque_threshold_Nm) {
        if (above_since_s_ < 0.0) above_since_s_ = t_s;
        if (t_s - above_since_s_ >= p_.persistence_s) {
          faulted_ = true;
          t_fault_s_ = t_s;
        }
      } else {
        above_since_s_ = -1.0;
      }
    } else if (!faulted_) {
      above_since_s_ = -1.0;
    }
  }
  t_prev_s_ = t_s;
  w_prev_ = gyro_body_rps;
  f_cmd_ = commanded_N;
  return faulted_;
}

}  // namespace core
}  // namespace swarm_teleop
