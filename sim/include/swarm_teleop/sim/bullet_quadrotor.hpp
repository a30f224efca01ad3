// A MK-Quadro as a Bullet rigid body: the simulated plant of eqs. (1)-(2).
//
//   m x_ddot = -rho R e3 + m g e3 + delta                    (1)
//   J w_dot + S(w) J w = gamma + zeta,   R_dot = R S(w)      (2)
//
// Bullet integrates the body (semi-implicit Euler, the gyroscopic term S(w)Jw by Bullet's
// implicit body-frame step, BT_ENABLE_GYROSCOPIC_FORCE_IMPLICIT_BODY) and resolves its contacts.
// This class only applies the forces: each rotor force f_i along -z_body at the rotor position
// r_i of the '+' layout (quadrotor_params.hpp), which gives rho and gamma_x, gamma_y of the mixer
// exactly, plus the yaw reaction torque c (-f1 + f2 - f3 + f4) about +z_body; the rotor forces
// follow the commands through core::RotorModel (first-order lag, 0.047 s); delta is an
// aerodynamic drag -c_d v plus an optional wind force set by the scenario.
//
// Body frame = the Bullet body's principal frame, centred at the centre of mass: x forward,
// y right, z down; world = NED (bullet_world.hpp). The inertia is QuadrotorParams' diagonal, not
// the collision shape's.
//
// Collision shape (a choice): a flat vertical cylinder about z_body, radius 0.25 m (the 0.5 m
// rotor-to-rotor span) and height 0.10 m by default. A cylinder is yaw-symmetric like the rotor
// disc envelope and gives one smooth convex shape for GJK; a '+' compound would leave gaps
// between the arms that propellers fill in reality. Set collision_radius_m to 0.377 m
// (L + propeller radius) for the propeller-tip envelope.
//
// Use: each physics step, setRotorCommands() (any time), applyForcesForStep(dt), then
// BulletWorld::step(dt) with the same dt. The world must outlive the quadrotor.
#pragma once

#include "swarm_teleop/core/common.hpp"
#include "swarm_teleop/core/quadrotor_params.hpp"
#include "swarm_teleop/core/rigid_body_model.hpp"
#include "swarm_teleop/sim/bullet_world.hpp"

#include <memory>

namespace swarm_teleop {
namespace sim {

struct BulletQuadrotorParams {
  /// Mass, inertia, geometry, rotor limits, yaw coefficient, motor lag (validated by its own
  /// validate(), keys "quadrotor.<field>").
  core::QuadrotorParams vehicle;
  /// Collision cylinder radius [m], (0, 5]; default half the 0.5 m span.
  double collision_radius_m = 0.25;
  /// Collision cylinder height along z_body [m], (0, 2].
  double collision_height_m = 0.10;
  /// Linear drag coefficient c_d of delta = -c_d v [N s/m], [0, 100]; 0 = no drag (eq. (1)
  /// without the disturbance). Default 0.05, the scenarios' (plant.vehicle.drag_coeff_Nspm).
  double drag_coeff_Nspm = 0.05;
  /// Surface friction [0, 10] and restitution [0, 1] (Bullet multiplies the pair's values).
  /// Restitution defaults to 0 on purpose: with Bullet 3.24's speculative contacts a nonzero
  /// pair restitution is erratic (measured head-on at 0.4 m/s: pair value 0.04 -> effective
  /// ~0.7, pair value 1.0 -> ~0), while 0 gives a clean perfectly inelastic impact.
  double friction = 0.5;
  double restitution = 0.0;

  /// Throws core::ParamError naming the key ("bullet_quadrotor.<field>" or "quadrotor.<field>").
  void validate() const;
};

class BulletQuadrotor {
 public:
  /// Validates params and the state (throws core::ParamError), creates the body at `initial`
  /// and adds it to `world` as a UAV (never deactivated). The rotors start at
  /// `initial_rotor_force_N` [N] (clamped to the rotor range), commanded to the same value.
  BulletQuadrotor(BulletWorld& world, const BulletQuadrotorParams& params,
                  const core::RigidBodyState& initial, const core::Vec4& initial_rotor_force_N);
  /// As above with the rotors at hover, m g / 4 each.
  BulletQuadrotor(BulletWorld& world, const BulletQuadrotorParams& params,
                  const core::RigidBodyState& initial = core::RigidBodyState{});
  ~BulletQuadrotor();  // removes the body from the world
  BulletQuadrotor(const BulletQuadrotor&) = delete;
  BulletQuadrotor& operator=(const BulletQuadrotor&) = delete;

  /// Commanded rotor forces f_1..f_4 [N] (rotor numbering of quadrotor_params.hpp). Finite
  /// values outside [rotor_force_min_N, rotor_force_max_N] are clamped (counted in
  /// saturatedCommands()); a command with any NaN/Inf is rejected and counted, the last good
  /// command is kept, so nothing non-finite ever reaches Bullet. Returns false when rejected.
  bool setRotorCommands(const core::Vec4& command_N);

  /// Steps the motor lag by dt_s in (0, 0.1] [s] and applies, for the coming world step, the
  /// rotor forces, the yaw reaction torque, drag and wind. Call once before each
  /// BulletWorld::step(dt_s). A bad dt is refused (nothing applied, counted); returns false.
  bool applyForcesForStep(double dt_s);

  /// Wind force [N, NED] added to delta from the next applyForcesForStep on (finite; a
  /// non-finite value is rejected, counted and the force kept). Default zero.
  bool setWindForceNed_N(const core::Vec3& force_ned_N);

  /// Current state from Bullet: position of the centre of mass [m, NED], velocity [m/s, NED],
  /// R body -> NED, body rate [rad/s, body] (Bullet's world-frame angular velocity rotated
  /// into the body frame).
  core::RigidBodyState state() const;
  /// The parts of state() alone, computed the same way (bit-identical), for callers that need
  /// only one: R body -> NED, and the body rate [rad/s, body].
  core::Mat3 attitude() const;
  core::Vec3 rateBody_rps() const;
  /// Teleports the body (finite, R a rotation within 1e-6, else core::ParamError): sets pose,
  /// velocities, clears pending forces and the accelerometer history. Rotor forces unchanged.
  void setState(const core::RigidBodyState& s);

  /// Ideal accelerometer: the specific force (non-gravitational acceleration) in the body frame
  /// [m/s^2] over the last world step, measured from Bullet's velocity change, so it includes
  /// contact forces: R0^T ((v_after - v_before) / dt - g e3), R0 the attitude the step's rotor
  /// forces were applied with (so free flight gives exactly (-rho e3 + R0^T delta) / m).
  /// Hover: (0, 0, -g); free fall: 0.
  /// Valid after applyForcesForStep + world step; (0, 0, -rho/m) before the first step.
  core::Vec3 specificForceBody_mps2() const;

  /// Rotor forces actually applied in the last step [N] (after the motor lag).
  const core::Vec4& rotorForces_N() const;
  /// Rejected rotor commands (non-finite) and refused applyForcesForStep calls.
  const core::InputHealth& health() const { return health_; }
  std::uint64_t saturatedCommands() const { return saturated_commands_; }
  /// This UAV's id in the world's contact events.
  int uavId() const { return uav_id_; }
  const BulletQuadrotorParams& params() const { return p_; }

 private:
  struct Impl;
  BulletWorld& world_;
  BulletQuadrotorParams p_;
  std::unique_ptr<Impl> impl_;
  int uav_id_ = -1;
  core::InputHealth health_;
  std::uint64_t saturated_commands_ = 0;
};

}  // namespace sim
}  // namespace swarm_teleop
