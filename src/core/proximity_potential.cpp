#include "swarm_teleop/core/proximity_potential.hpp"

#include <sstream>

namespace swarm_teleop {
namespace core {

void ProximityParams::validate() const {
  requireAbove("vp.proximity_range_m", range_m, 0.0, kMaxRange_m);
  requireInRange("vp.proximity_distance_m", distance_m, 0.0, kMaxRange_m);
  requireAbove("vp.proximity_gain", gain_m4ps, 0.0, kMaxGain_m4ps);
  requireAbove("vp.max_proximity_action_mps", max_gradient_mps, 0.0, kMaxGradient_mps);
  if (!(distance_m < range_m)) {
    std::ostringstream os;
    os << "vp.proximity_distance_m = " << distance_m << " must be < vp.proximity_range_m = " << range_m;
    throw ParamError(os.str());
  }
}

ProximityPotential::ProximityPotential() : ProximityPotential(ProximityParams{}) {}

ProximityPotential::ProximityPotential(const ProximityParams& p)
    : barrier_((p.validate(), p.distance_m), p.range_m, p.gain_m4ps, p.max_gradient_mps), enabled_(p.enabled) {}

Vec3 ProximityPotential::gradient(const Vec3& x, const Vec3& tie_direction) const {
  const double r = x.norm();
  // d psi(||x||)/dx = psi'(r) x / r; the same r for x and -x, so the pair's two gradients are
  // exact negatives of each other.
  if (r < 1e-9) return barrier_.derivative(0.0) * tie_direction;
  return (barrier_.derivative(r) / r) * x;
}

}  // namespace core
}  // namespace swarm_teleop
