// VP-obstacle artificial potential phi^o_ir of eq. (12) (paper Section II-C, Fig. 2).
//
// eq. (12): u^o_i = - sum_{r in O_i} d phi^o_ir(||p_i - p^o_r||) / d p_i,
// with p^o_r the closest point of obstacle r to the VP (Obstacle::closestPoint) and
// delta = ||p_i - p^o_r|| its distance (signed: negative inside the obstacle).
//
// With the collision margin r_c (UAV radius) and the influence distance d > r_c, phi^o is the
// vanishing barrier of vanishing_barrier.hpp on delta, with margin r_c and influence d:
//
//     psi(delta) = k (1/(delta - r_c) - 1/(d - r_c))^2     for r_c < delta < d,   0 beyond d,
//
// saturated at g_max below delta_sat (linear continuation, down to delta <= r_c and inside the
// obstacle, delta < 0), so the outward push never vanishes.
// Interaction with Proposition 1 / (13): a penetration past delta_sat needs a net inward push
// > g_max at that VP; keeping g_max >= N_t u_bar (static worst case: the whole control set
// pressing one VP against the obstacle through the inter-VP edges) preserves the "no VP-obstacle
// collision" claim with guaranteed clearance delta_sat (not r_c), and implies (13) whenever the
// obstacle term is saturated.
#pragma once

#include "swarm_teleop/core/common.hpp"
#include "swarm_teleop/core/vanishing_barrier.hpp"

namespace swarm_teleop {
namespace core {

/// Parameters of phi^o (eq. 12). Defaults tuned for the paper's experiment 1.
struct ObstacleParams {
  /// d [m], (0, 100]: influence distance; phi^o and its gradient are exactly 0 at and beyond.
  /// Default 1.0 m: a VP centred in the 2.5 m gap of experiment 1 feels no force.
  double influence_distance_m = 1.0;
  /// r_c [m], (0, influence_distance_m): collision margin (UAV radius); default 0.35 m.
  double collision_margin_m = 0.35;
  /// k [m^4/s], (0, 1e3]: gain. Default 0.02: |grad| = 0.8 m/s at 0.3 m beyond the margin,
  /// 3.5 m/s at 0.2 m, g_max reached at about 0.145 m.
  double gain_m4ps = 0.02;
  /// g_max [m/s], (0, 1e3]: saturation of |d phi^o / d p_i|; keep >= N_t * u_bar.
  double max_gradient_mps = 10.0;

  /// Throws ParamError naming "obstacle_potential.<key>" (also checks r_c < d).
  void validate() const;
};

/// phi^o on the signed distance delta. Immutable; no allocation; thread-compatible.
class ObstaclePotential {
 public:
  ObstaclePotential();  ///< default params
  explicit ObstaclePotential(const ObstacleParams& params);  ///< validates

  /// psi(delta) [m^2/s] for signed distance delta [m] (any finite value; < 0 inside).
  double value(double delta_m) const { return barrier_.value(delta_m); }
  /// d psi / d delta [m/s], in [-g_max, 0]; exactly 0 for delta >= d.
  double derivative(double delta_m) const { return barrier_.derivative(delta_m); }
  /// d phi^o(||p_i - p^o||) / d p_i [m/s], NED = psi'(delta) * n, with n the unit outward
  /// normal of the obstacle at the closest point (= (p_i - p^o)/delta outside). eq. (12):
  /// u^o_i is minus the sum of these.
  Vec3 gradient(double delta_m, const Vec3& outward_normal_ned) const {
    return derivative(delta_m) * outward_normal_ned;
  }

  double influence_m() const { return barrier_.influence_m(); }
  double margin_m() const { return barrier_.margin_m(); }
  double maxGradient_mps() const { return barrier_.maxGradient_mps(); }
  /// delta_sat [m] in (r_c, d): below it the gradient is saturated at g_max.
  double saturationDistance_m() const { return barrier_.saturationDistance_m(); }

 private:
  VanishingBarrier barrier_;
};

}  // namespace core
}  // namespace swarm_teleop
