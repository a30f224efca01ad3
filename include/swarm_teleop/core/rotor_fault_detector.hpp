// Detection of a lost rotor (motor, ESC or propeller) from the attitude loop's own signals: the
// body torque the gyro sees against the torque the commanded rotor forces should produce.
//
// Model (eq. (2) of the paper): J w_dot = tau - w x (J w), with tau the '+' mixer's torque of the
// rotor forces (Mixer::wrenchFromRotorForces) and each rotor force following its command through
// the first-order motor lag tau_m (QuadrotorParams::motor_time_constant_s). Per attitude step:
//   measured  tau_meas = J (w_k - w_{k-1}) / dt + w_m x (J w_m),  w_m = (w_k + w_{k-1}) / 2
//   expected  tau_exp  = torque of the modelled rotor forces, their exact mean over the step
//   residual  r = lowpass(tau_meas) - lowpass(tau_exp)   (the same first-order filter)
// A residual about roll or pitch above torque_threshold_Nm for persistence_s is a rotor fault
// (latched). A dead rotor leaves its whole torque arm L f_i in the residual (about 0.74 N m for
// the MK-Quadro at hover), against ~0.02 N m of quantised-gyro noise after the filter.
//
// Judged only while the motors run and the IMU is fresh (step()'s `judge`), and from three motor
// time constants after a (re)start (the rotors' real state is unknown until the model has
// converged); otherwise the detector follows the commands without judging, so that a landing, a
// start or an IMU gap never reads as a fault. Times in seconds, body FRD, SI. No allocation.
#pragma once

#include <cstdint>

#include "swarm_teleop/core/common.hpp"
#include "swarm_teleop/core/mixer.hpp"
#include "swarm_teleop/core/quadrotor_params.hpp"

namespace swarm_teleop {
namespace core {

struct RotorFaultParams {
  /// |residual| about body x or y above which a rotor counts as lost [N m], (0, 10]. 0.25:
  /// a third of a dead rotor's torque at hover, ten times the filtered noise.
  double torque_threshold_Nm = 0.25;
  /// How long the residual must stay above the threshold [s], [0, 1]. 0.02 = 10 attitude steps.
  double persistence_s = 0.02;
  /// Time constant of the residual's low-pass [s], (0, 1].
  double filter_tau_s = 0.01;
  /// false: never reports a fault (a vehicle whose model is not trusted).
  bool enabled = true;
  /// Throws ParamError naming the key ("rotor_fault.<field>").
  void validate() const;
};

class RotorFaultDetector {
 public:
  /// Throws ParamError on bad parameters.
  RotorFaultDetector(const RotorFaultParams& params, const QuadrotorParams& vehicle);

  /// One attitude step at t_s: the gyro sample now, and the rotor forces commanded for the step
  /// that begins (they act from now on). judge: the motors run and the IMU is fresh. Returns
  /// faulted().
  bool step(double t_s, const Vec3& gyro_body_rps, const Vec4& commanded_N, bool judge);

  bool faulted() const { return faulted_; }
  double faultTime_s() const { return t_fault_s_; }  ///< when it latched (valid when faulted())
  const Vec3& residual_Nm() const { return r_; }     ///< the last residual
  double maxResidual_Nm() const { return max_r_; }   ///< largest |r_x|, |r_y| judged so far
  void reset();

 private:
  RotorFaultParams p_;
  QuadrotorParams q_;
  Mixer mixer_;
  Mat3 J_;
  bool have_ = false;
  double t_prev_s_ = 0.0;
  Vec3 w_prev_ = Vec3::Zero();
  Vec4 f_exp_ = Vec4::Zero();   // modelled rotor forces now
  Vec4 f_cmd_ = Vec4::Zero();   // the command acting since the previous step
  Vec3 meas_f_ = Vec3::Zero(), exp_f_ = Vec3::Zero(), r_ = Vec3::Zero();
  double above_since_s_ = -1.0;  // < 0: below the threshold
  double judge_from_s_ = 0.0;    // 3 motor time constants after a (re)start
  bool faulted_ = false;
  double t_fault_s_ = 0.0;
  double max_r_ = 0.0;
  double dt_cached_ = -1.0, decay_ = 0.0, mean_gain_ = 0.0, filter_a_ = 0.0;  // factors of the last step length
};

}  // namespace core
}  // namespace swarm_teleop
