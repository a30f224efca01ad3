// Physical parameters of the MK-Quadro used in the paper's experiments (Section III-A) and the
// '+' rotor geometry shared by the mixer, the attitude controller and the rigid-body model.
//
// Rotor layout ('+' configuration, body NED-like frame: x forward, y right, z down):
//   rotor 1: front, at (+L, 0, 0), spins clockwise seen from above
//   rotor 2: right, at (0, +L, 0), spins counter-clockwise seen from above
//   rotor 3: back,  at (-L, 0, 0), spins clockwise seen from above
//   rotor 4: left,  at (0, -L, 0), spins counter-clockwise seen from above
// (MikroKopter's convention: front/back clockwise, left/right counter-clockwise.)
// Every rotor pushes along -z_body with force f_i >= 0; its drag reaction torque about +z_body
// (Down) is -c f_i for a clockwise rotor and +c f_i for a counter-clockwise one, so
//   thrust rho = f1 + f2 + f3 + f4                 (input of eq. (1))
//   gamma_x    = L (f4 - f2)     (roll, right side down positive)
//   gamma_y    = L (f1 - f3)     (pitch, nose up positive)
//   gamma_z    = c (-f1 + f2 - f3 + f4)   (yaw, nose right positive)     (input of eq. (2))
#pragma once

#include "swarm_teleop/core/common.hpp"

namespace swarm_teleop {
namespace core {

struct QuadrotorParams {
  /// Total mass m of eq. (1) [kg], valid (0, 100].
  /// Assumption: the paper's 0.12 kg is the bare frame (rods + plates, Section III-A); the four
  /// Roxxy 2827-35 motors (~0.07 kg each), 0.254 m propellers, the LiPo battery, the Q7 board,
  /// the microcontroller board, the brushless controllers and the camera bring a MK-Quadro to
  /// about 1.2 kg take-off mass, i.e. a thrust-to-weight ratio of 36 N / 11.8 N ~ 3.
  double mass_kg = 1.20;

  /// Diagonal of the body inertia J of eq. (2) [kg m^2], each in (0, 10].
  /// Rough derivation: 4 motor+prop masses 0.07 kg at L = 0.25 m give 2*0.07*0.25^2 = 0.0088 about
  /// x and y and 4*0.07*0.25^2 = 0.0175 about z; the central body (~0.9 kg box 0.15x0.15x0.08 m)
  /// adds 0.9/12*(0.15^2+0.08^2) = 0.0022 (x, y) and 0.9/12*(2*0.15^2) = 0.0034 (z); the four
  /// aluminium rods (0.02 kg, 0.25 m each, m L^2/3) add ~0.0008 (x, y) and ~0.0017 (z).
  /// Sum ~ (0.0118, 0.0118, 0.0226), rounded to (0.0115, 0.0115, 0.021).
  Vec3 inertia_diag_kgm2 = Vec3(0.0115, 0.0115, 0.021);

  /// Distance rotor axis - centre of mass L [m] (0.5 m total span, Section III-A), (0, 5].
  double arm_length_m = 0.25;

  /// Rotor force range [N]: each f_i is in [rotor_force_min_N, rotor_force_max_N].
  /// The paper identified a maximum of 9.0 N per rotor (Section III-A); rotors cannot pull.
  double rotor_force_min_N = 0.0;
  double rotor_force_max_N = 9.0;

  /// Yaw-torque coefficient c [m]: drag torque = c * f_i. From the identified maximum torque
  /// 0.141 N m at the maximum force 9.0 N (quadratic laws share the speed^2 factor).
  double yaw_torque_coeff_m = 0.141 / 9.0;

  /// Propeller diameter [m] (Section III-A); used by the simulator for drawing / drag, (0, 2].
  double propeller_diameter_m = 0.254;

  /// First-order time constant of the speed command -> propeller speed response [s]
  /// (Section III-A), [0, 1]; 0 means an ideal rotor.
  double motor_time_constant_s = 0.047;

  /// Inertia matrix J = diag(inertia_diag_kgm2) [kg m^2].
  Mat3 inertia() const { return inertia_diag_kgm2.asDiagonal(); }
  /// Largest total thrust 4 * rotor_force_max_N [N].
  double maxTotalThrust_N() const { return 4.0 * rotor_force_max_N; }
  /// Thrust balancing gravity, m g [N].
  double hoverThrust_N() const { return mass_kg * kGravity_mps2; }

  /// Throws ParamError naming the key ("quadrotor.<field>") when a value is out of range,
  /// or when the rotors cannot lift the vehicle (4 * rotor_force_max_N <= m g).
  void validate() const;
};

}  // namespace core
}  // namespace swarm_teleop
