// Proximity potential phi^p between every pair of VPs within range: the project's addition to
// the paper's VP layer (docs/equations.md, "Proximity between every pair").
//
//     u^p_i = - sum_{j != i, ||p_i - p_j|| < R} d phi^p(||p_i - p_j||) / d p_i           (10')
//
// Why: eq. (11) acts on the edges of G only. On a sparse G (a ring, a grid) two VPs that are not
// neighbours on G can be pushed together, for example when the team folds against a wall, and
// nothing keeps them apart. phi^p acts on every pair closer than its range R, edges of G
// included, so every pair has a barrier.
//
// Shape: the vanishing barrier of eq. (12) (vanishing_barrier.hpp) on the pair's distance
// r = ||p_i - p_j||, with the barrier distance d_p as its margin and the range R as its
// influence distance:
//
//     psi(r) = k (1/(r - d_p) - 1/(R - d_p))^2      for d_p < r < R,   0 for r >= R,
//
// saturated at g_p below r_sat (linear continuation, so the push never vanishes, even for
// coincident VPs).
// * Symmetric: the same psi for every pair, a function of the distance only, so
//   d phi^p / d p_j = - d phi^p / d p_i exactly: the pair's forces cancel in the team's sum,
//   which keeps Proposition 1's sum identity and Theorem 1's (19)-(22) (docs/equations.md).
// * Conservative: u^p is minus the gradient of V^p = sum over pairs of psi(r_ij), a function of
//   the positions alone, so no work is created over a closed path.
// * Idle in free flight: exactly zero while every pair is at least R apart; the team unit
//   requires R below every pairwise distance of the formation's nominal shape.
// * Saturated: |d phi^p / d p_i| <= g_p. Proposition 1 then keeps a pair at least r_sat apart
//   while nothing pushes it together harder than g_p; g_p >= N_t u_bar (the whole control set
//   pushing through one pair) is the cap condition, as for (11) and (12).
//
// Margin: what the UAVs add to their VPs must fit between the UAVs' contact distance and r_sat:
//   2 x body radius (contact) + 2 x the tracking error ||p_i - x_i|| + the relative motion over the
//   exchange's age (the peers' positions are those of the previous VP step in the team unit, the
//   last received over the network in the nodes, and the mocap latency is in the tracking error).
// With the defaults d_p = 0.8 m, R = 1.25 m, k = 0.02 m^4/s, g_p = 10 m/s: r_sat = 0.94 m, so two
// UAVs of 0.25 m radius keep 0.44 m of room for their tracking errors and the exchange's age.
//
// Frames and units: NED world, SI; psi in m^2/s, gradients in m/s (VP velocities).
#pragma once

#include "swarm_teleop/core/common.hpp"
#include "swarm_teleop/core/vanishing_barrier.hpp"

namespace swarm_teleop {
namespace core {

/// Parameters of phi^p, the same for every pair. Validated and defaulted here alone: the
/// configuration loader reads the keys with these defaults and accepted ranges.
struct ProximityParams {
  /// Whether the term acts at all. false = the paper's VP layer, eqs. (10)-(12) alone.
  bool enabled = true;
  /// R [m], (0, 100]: range; phi^p and its gradient are exactly 0 at and beyond. Must exceed
  /// distance_m and stay below every pairwise distance of the nominal formation (the team
  /// unit checks that). Default 1.25 m: the closest pair in experiment 1 is 1.31 m apart.
  double range_m = 1.25;
  /// d_p [m], [0, range_m): the barrier distance (psi -> inf as r -> d_p before saturation).
  /// Default 0.8 m: two UAVs of 0.25 m radius touch at 0.5 m.
  double distance_m = 0.8;
  /// k [m^4/s], (0, 1e3]: strength. Default 0.02 (as phi^o): 1.1 m/s at 1.05 m, 2.8 m/s at
  /// 1.0 m, 5.1 m/s at 0.97 m, g_p reached at r_sat = 0.94 m.
  double gain_m4ps = 0.02;
  /// g_p [m/s], (0, 1e3]: saturation of |d phi^p / d p_i|; keep >= N_t * u_bar.
  double max_gradient_mps = 10.0;

  static constexpr double kMaxRange_m = 100.0;
  static constexpr double kMaxGain_m4ps = 1e3;
  static constexpr double kMaxGradient_mps = 1e3;

  /// Throws ParamError naming "vp.proximity_<key>" (also checks distance_m < range_m).
  void validate() const;
};

/// phi^p for one pair. Immutable after construction; no allocation; thread-compatible.
class ProximityPotential {
 public:
  ProximityPotential();  ///< default params
  explicit ProximityPotential(const ProximityParams& params);  ///< validates

  /// psi(r) [m^2/s] for the pair's distance r >= 0 [m].
  double valueOfDistance(double r_m) const { return barrier_.value(r_m); }
  /// d psi / d r [m/s], in [-g_p, 0]; exactly 0 for r >= R.
  double derivativeOfDistance(double r_m) const { return barrier_.derivative(r_m); }
  /// d phi^p(||p_i - p_j||) / d p_i [m/s], NED, given x = p_i - p_j [m]; u^p_i is minus the sum
  /// of these over the VPs within range. Exactly antisymmetric: gradient(-x, -tie) ==
  /// -gradient(x, tie). When ||x|| < 1e-9 m (coincident VPs) the direction `tie_direction`
  /// (unit, chosen antisymmetrically by the caller from the ids) is used.
  Vec3 gradient(const Vec3& pi_minus_pj_m, const Vec3& tie_direction = Vec3::UnitX()) const;

  bool enabled() const { return enabled_; }
  double range_m() const { return barrier_.influence_m(); }
  double distance_m() const { return barrier_.margin_m(); }
  double maxGradient_mps() const { return barrier_.maxGradient_mps(); }
  /// r_sat [m] in (d_p, R): at and below it the gradient is saturated at g_p; the distance
  /// Proposition 1 keeps while the cap condition holds.
  double saturationDistance_m() const { return barrier_.saturationDistance_m(); }

 private:
  VanishingBarrier barrier_;
  bool enabled_ = true;
};

}  // namespace core
}  // namespace swarm_teleop
