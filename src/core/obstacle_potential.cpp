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

ObstaclePotential::ObstaclePotential(const ObstacleParams& p) {
  p.validate();
  d_ = p.influence_distance_m;
  r_c_ = p.collision_margin_m;
  k_ = p.gain_m4ps;
  g_max_ = p.max_gradient_mps;
  // |psi'| is strictly decreasing in delta on (r_c, d) (d/dx [(1/x - 1/D)/x^2] =
  // (2x - 3D)/(D x^4) < 0), from +inf to 0: bisect for |psi'(delta_sat)| = g_max.
  double lo = r_c_, hi = d_;  // |psi'(lo)| = inf >= g_max > |psi'(hi)| = 0
  for (int it = 0; it < 200; ++it) {
    const double mid = 0.5 * (lo + hi);
    if (mid == lo || mid == hi) break;
    if (-analyticDerivative(mid) >= g_max_) lo = mid; else hi = mid;
  }
  delta_sat_ = hi;  // |psi'(hi)| < g_max: the analytic part never exceeds the cap
  v_sat_ = analyticValue(delta_sat_);
}

double ObstaclePotential::analyticValue(double delta) const {
  const double e = 1.0 / (delta - r_c_) - 1.0 / (d_ - r_c_);
  return k_ * e * e;
}

double ObstaclePotential::analyticDerivative(double delta) const {
  const double x = delta - r_c_;
  const double e = 1.0 / x - 1.0 / (d_ - r_c_);
  return -2.0 * k_ * e / (x * x);
}

double ObstaclePotential::value(double delta) const {
  if (!(delta < d_)) return 0.0;  // also maps NaN to 0 (callers never pass NaN)
  if (delta <= delta_sat_) return v_sat_ + g_max_ * (delta_sat_ - delta);
  return analyticValue(delta);
}

double ObstaclePotential::derivative(double delta) const {
  if (!(delta < d_)) return 0.0;
  if (delta <= delta_sat_) return -g_max_;
  return analyticDerivative(delta);
}

}  // namespace core
}  // namespace swarm_teleop
