// Control allocation for the '+' quadrotor (geometry in quadrotor_params.hpp): maps the thrust
// rho of eq. (1) and the torque gamma of eq. (2) to the four rotor forces f_i [N], and back.
//
//   rho     = f1 + f2 + f3 + f4            f1 = rho/4 + gy/(2L) - gz/(4c)
//   gamma_x = L (f4 - f2)          <=>     f2 = rho/4 - gx/(2L) + gz/(4c)
//   gamma_y = L (f1 - f3)                  f3 = rho/4 - gy/(2L) - gz/(4c)
//   gamma_z = c (-f1 + f2 - f3 + f4)       f4 = rho/4 + gx/(2L) + gz/(4c)
//
// Priority when the request is infeasible (each f_i must stay in [f_min, f_max]):
//   1. total thrust, clamped to [4 f_min, 4 f_max] (the position loop owns this channel);
//   2. roll/pitch torque: kept exactly if *some* yaw torque makes it feasible at that thrust;
//      otherwise scaled down *together* (direction kept, so the tilt correction keeps its axis)
//      by the largest factor for which some yaw torque makes it feasible;
//   3. yaw torque: the feasible value closest to the request (yaw is the slowest, least critical
//      axis; it may even be nonzero when zero was requested, if roll/pitch need it).
// A request whose unconstrained allocation is feasible is returned exactly (no flag set).
// The result always satisfies the limits exactly (a final clamp removes rounding).
#pragma once

#include "swarm_teleop/core/common.hpp"
#include "swarm_teleop/core/quadrotor_params.hpp"

namespace swarm_teleop {
namespace core {

/// Total thrust rho [N] (along -z_body) and torque gamma [N m] (body frame) of eqs. (1)-(2).
struct Wrench {
  double thrust_N = 0.0;
  Vec3 torque_body_Nm = Vec3::Zero();
};

struct MixerOutput {
  /// Rotor forces f_1..f_4 [N], each in [rotor_force_min_N, rotor_force_max_N].
  Vec4 rotor_force_N = Vec4::Zero();
  /// The wrench the forces actually produce (== the request when nothing saturated).
  Wrench achieved;
  bool thrust_saturated = false;
  bool roll_pitch_saturated = false;
  bool yaw_saturated = false;
  bool saturated() const { return thrust_saturated || roll_pitch_saturated || yaw_saturated; }
};

class Mixer {
 public:
  /// Validates params (throws ParamError).
  explicit Mixer(const QuadrotorParams& params);

  /// Allocates a wrench request. Non-finite request: rejected, counted, last good output held
  /// (initially: the hover forces m g / 4 each).
  MixerOutput mix(const Wrench& request);
  MixerOutput mix(double thrust_N, const Vec3& torque_body_Nm) {
    return mix(Wrench{thrust_N, torque_body_Nm});
  }

  /// Inverse map (exact, linear): rotor forces [N] -> thrust and body torque.
  Wrench wrenchFromRotorForces(const Vec4& rotor_force_N) const;

  /// Unconstrained inverse of wrenchFromRotorForces (may leave [f_min, f_max]).
  Vec4 rotorForcesUnconstrained(const Wrench& request) const;

  /// Largest torque [N m] on each axis alone that the rotors can deliver at the given thrust
  /// (thrust clamped to its range): roll/pitch 2 L min((f_max - f_min)/2, 2 h) (yaw left free),
  /// yaw 4 c h, with h = min(thrust/4 - f_min, f_max - thrust/4). Used by the attitude
  /// controller to saturate its request.
  Vec3 torqueCapacity(double thrust_N) const;

  const InputHealth& health() const { return health_; }
  const QuadrotorParams& params() const { return p_; }

 private:
  QuadrotorParams p_;
  MixerOutput last_;
  InputHealth health_;
};

}  // namespace core
}  // namespace swarm_teleop
