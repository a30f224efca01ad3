// Independent integrator of the vectored-thrust rigid body, eqs. (1)-(2):
//   m x_ddot = -rho R e3 + m g e3 + delta                          (1)
//   J w_dot + S(w) J w = gamma + zeta,   R_dot = R S(w)            (2)
// (x, x_dot in the inertial NED frame, R body -> NED, w body rate). It is the test oracle of the
// UAV control layer and later the reference the Bullet simulator is cross-checked against.
// Classic RK4 on (x, v, q, w) with inputs held over the step (zero-order hold); the attitude is
// integrated as a unit quaternion (q_dot = q (x) (0, w) / 2), normalised after every step, so R
// stays orthonormal to rounding. Fixed-size Eigen types only, no allocation in step().
//
// RotorModel: the first-order motor response of Section III-A (time constant 0.047 s) applied to
// the rotor forces, f_dot = (f_cmd - f) / tau, stepped exactly (f += (1 - e^{-dt/tau})(f_cmd - f)).
#pragma once

#include "swarm_teleop/core/common.hpp"
#include "swarm_teleop/core/quadrotor_params.hpp"

namespace swarm_teleop {
namespace core {

struct RigidBodyState {
  Vec3 pos_ned_m = Vec3::Zero();          ///< x [m], NED
  Vec3 vel_ned_mps = Vec3::Zero();        ///< x_dot [m/s], NED
  Mat3 R_body_to_ned = Mat3::Identity();  ///< R in SO(3), body -> NED
  Vec3 rate_body_rps = Vec3::Zero();      ///< w [rad/s], body
};

class RigidBodyModel {
 public:
  /// Validates params (throws ParamError). The initial state must be finite with R in SO(3)
  /// (it is re-orthonormalised); otherwise ParamError("rigid_body.initial_state ...").
  explicit RigidBodyModel(const QuadrotorParams& params,
                          const RigidBodyState& initial = RigidBodyState{});

  /// Advances by dt_s in (0, 0.1] [s] with thrust rho [N] (any finite value), body torque gamma
  /// [N m], optional disturbance force delta [N, NED] and torque zeta [N m, body].
  /// Non-finite inputs or a bad dt: the step is refused (state unchanged), counted; returns false.
  bool step(double dt_s, double thrust_N, const Vec3& torque_body_Nm,
            const Vec3& disturbance_force_ned_N = Vec3::Zero(),
            const Vec3& disturbance_torque_body_Nm = Vec3::Zero());

  const RigidBodyState& state() const { return state_; }
  /// Replaces the state (same checks as the constructor; throws ParamError).
  void setState(const RigidBodyState& s);

  /// Roll, pitch, yaw [rad] of the current R (rotation.hpp convention).
  Vec3 euler() const;
  /// Ideal accelerometer reading: specific force (non-gravitational force / m) in the body frame
  /// [m/s^2] for the inputs of the last accepted step: (-rho e3 + R^T delta) / m. Hover: (0,0,-g).
  Vec3 specificForceBody_mps2() const;
  /// Rotational + translational kinetic energy [J] (for conservation tests).
  double kineticEnergy_J() const;

  const InputHealth& health() const { return health_; }

 private:
  struct X {  // integration state
    Vec3 x, v;
    Eigen::Vector4d q;  // (w, x, y, z)
    Vec3 w;
  };
  X derivative(const X& s) const;
  static X axpy(const X& s, const X& d, double h);

  QuadrotorParams p_;
  Mat3 J_, J_inv_;
  RigidBodyState state_;
  X x_;
  double thrust_N_ = 0.0;
  Vec3 torque_ = Vec3::Zero(), delta_ = Vec3::Zero(), zeta_ = Vec3::Zero();
  InputHealth health_;
};

class RotorModel {
 public:
  /// Validates params (throws ParamError); rotors start at initial_force_N (clamped to limits).
  RotorModel(const QuadrotorParams& params, const Vec4& initial_force_N);

  /// Advances by dt_s in (0, 0.1] towards the commanded forces [N] (clamped to the rotor range).
  /// Non-finite command: rejected, counted, the last good command is kept. Returns the forces.
  const Vec4& step(double dt_s, const Vec4& command_N);

  const Vec4& force_N() const { return force_; }
  const InputHealth& health() const { return health_; }

 private:
  QuadrotorParams p_;
  Vec4 force_;
  Vec4 command_;
  InputHealth health_;
};

}  // namespace core
}  // namespace swarm_teleop
