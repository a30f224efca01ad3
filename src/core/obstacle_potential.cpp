#include "swarm_teleop/core/obstacle_potential.hpp"

#include <sstream>

namespace swarm_teleop {
namespace core {

void ObstacleParams::validate() const {
  requireAbove("obstacle_potential.influence_distance_m", influence_distance_m, 0.0, 100.0);
  requireAbove("obstacle_potential.collision_margin_m", collision_margin_m, 0.0, 100.0);
  requireAbove("obstacle_potential.gain_m4ps", gain_m4ps, 0.0, 1e3);
  requireAbove("obstacle_potential.max_gradient_mps", max_gradient_mps, 0.0, 1e3);
  if (!(collision_margin_m < influence_distance_m)) {
    std::ostringstream os;
    os << "obstacle_potential.collision_margin_m = " << collision_margin_m
       << " must be < obstacle_potential.influence_distance_m = " << influence_distance_m;
    throw ParamError(os.str());
  }
}

ObstaclePotential::ObstaclePotential() : ObstaclePotential(ObstacleParams{}) {}

ObstaclePotential::ObstaclePotential(const ObstacleParams& p)
    : barrier_((p.validate(), p.collision_margin_m), p.influence_distance_m, p.gain_m4ps, p.max_gradient_mps) {}

}  // namespace core
}  // namespace swarm_teleop
