#include "swarm_teleop/core/quadrotor_params.hpp"

namespace swarm_teleop {
namespace core {

void QuadrotorParams::validate() const {
  requireAbove("quadrotor.mass_kg", mass_kg, 0.0, 100.0);
  for (int i = 0; i < 3; ++i) {
    requireAbove("quadrotor.inertia_diag_kgm2[" + std::to_string(i) + "]", inertia_diag_kgm2(i),
                 0.0, 10.0);
  }
  requireAbove("quadrotor.arm_length_m", arm_length_m, 0.0, 5.0);
  requireInRange("quadrotor.rotor_force_min_N", rotor_force_min_N, 0.0, 1e3);
  requireAbove("quadrotor.rotor_force_max_N", rotor_force_max_N, rotor_force_min_N, 1e3);
  requireAbove("quadrotor.yaw_torque_coeff_m", yaw_torque_coeff_m, 0.0, 1.0);
  requireAbove("quadrotor.propeller_diameter_m", propeller_diameter_m, 0.0, 2.0);
  requireInRange("quadrotor.motor_time_constant_s", motor_time_constant_s, 0.0, 1.0);
  if (!(maxTotalThrust_N() > hoverThrust_N())) {
    std::ostringstream os;
    os << "quadrotor.rotor_force_max_N = " << rotor_force_max_N
       << " cannot lift quadrotor.mass_kg = " << mass_kg << " (need 4 * f_max > m g = "
       << hoverThrust_N() << " N)";
    throw ParamError(os.str());
  }
}

}  // namespace core
}  // namespace swarm_teleop
