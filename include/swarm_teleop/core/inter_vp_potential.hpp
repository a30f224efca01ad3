// Inter-VP artificial potential phi^c_ij of eq. (11) (paper Section II-C, Fig. 2).
//
// eq. (11): u^c_i = - sum_{j in N_i} d phi^c_ij(||p_i - p_j||^2) / d p_i.
//
// The potential is a function of s = ||p_i - p_j||^2 (as eq. 11 writes it); internally it is
// built on the distance r = sqrt(s), psi(r) := phi^c(r^2), because the barrier shape is
// naturally expressed in metres. With a = d_col (collision distance), d = d_des (desired
// distance of the edge), b = d_sep (separation distance), 0 < a < d < b:
//
//     psi(r) = k (r - d)^2 / ((r - a)(b - r))          for r in (a, b)
//
// * psi >= 0, psi(d) = 0, psi'(d) = 0: minimal exactly at d_des (Fig. 2);
// * psi'(r) = k (r - d) g(r) / ((r - a)^2 (b - r)^2), g(r) = (a + b - 2d) r - 2ab + d(a + b)
//   is linear in r and positive on [a, b] (g(a) = (d-a)(b-a), g(b) = (b-d)(b-a)), so psi is
//   strictly decreasing on (a, d) (repulsive) and strictly increasing on (d, b) (attractive):
//   d_des is the only critical point;
// * psi -> +inf as r -> a+ (VP-VP collision) and as r -> b- (separation): barrier-like;
// * psi''(d) = 2k / ((d - a)(b - d)). The gain k [m^2/s] is set from the parameter
//   `stiffness_ps` = psi''(d_des) [1/s], so every edge has the same small-error stiffness
//   whatever its desired length.
//
// Saturation (numerical safety): |psi'| is capped at g_max = `max_gradient_mps`. The points
// r_lo < d < r_hi where k|f'| first reaches g_max (searched outward from d at construction)
// delimit the analytic part; outside it psi continues *linearly* with slope -+g_max, so the
// value stays consistent with the saturated gradient (psi is C^1 everywhere, defined on all
// r >= 0, and finite). Interaction with Proposition 1: the proof needs the potentials to grow
// without bound near collision/separation, so that V <= M_bar excludes them, and assumption
// (13) needs a VP whose potential-gradient sum reaches (sqrt(N_t) + delta_st) u_bar / 2.
// With saturation, a collision/separation is excluded only while the forces needed to push
// an edge past r_lo / r_hi exceed g_max; we therefore require (and document in the defaults)
// g_max >= N_t u_bar with margin (static worst case: the whole control set pushing through one
// edge), which also implies (13) whenever an edge is saturated, because
// N_t >= (sqrt(N_t) + 1)/2 for N_t >= 1. The guaranteed minimum/maximum inter-VP distance is
// then r_lo / r_hi (reported by saturationLow_m()/saturationHigh_m()), not d_col / d_sep.
#pragma once

#include "swarm_teleop/core/common.hpp"

namespace swarm_teleop {
namespace core {

/// Parameters of phi^c (eq. 11), shared by all edges; the desired distance is per edge.
/// Defaults are tuned for the paper's experiment 1 (2 m square, 2.5 m gap, |u_t| <= 1 m/s).
struct InterVpParams {
  /// d_col [m], (0, 100]: VP-VP collision distance (barrier); must be < every d_des.
  /// Default 0.7 m = UAV span 0.5 m plus margin.
  double collision_distance_m = 0.7;
  /// d_sep [m], (0, 1000]: VP-VP separation distance (barrier, e.g. communication range);
  /// must be > every d_des. Default 4 m (square: sides 2 m, diagonals 2.83 m).
  double separation_distance_m = 4.0;
  /// psi''(d_des) [1/s], (0, 1e3]: restoring speed per metre of edge error near d_des.
  /// Default 0.5: soft enough that the 2 m square squeezes through the 2.5 m gap of
  /// experiment 1 (1.5 got stuck at the gap mouth in more than half of the approaches tried).
  double stiffness_ps = 0.5;
  /// g_max [m/s], (0, 1e3]: saturation of |d phi^c / d p_i|; keep >= N_t * u_bar (see above).
  double max_gradient_mps = 10.0;

  /// Throws ParamError naming "inter_vp.<key>" (also checks d_col < d_sep).
  void validate() const;
};

/// phi^c for one edge with desired distance d_des. Immutable after construction; cheap to
/// evaluate (no allocation); thread-compatible.
class InterVpPotential {
 public:
  /// Validates `params` and requires d_col < desired_m < d_sep (ParamError naming
  /// "inter_vp.desired_m" otherwise). Default-constructed object: d_des = 2 m, default params.
  InterVpPotential();
  InterVpPotential(const InterVpParams& params, double desired_m);

  /// psi(r) = phi^c(r^2) [m^2/s] for distance r >= 0 [m] (negative r treated as 0).
  double valueOfDistance(double r_m) const;
  /// d psi / d r [m/s], |.| <= g_max; negative = repulsive, positive = attractive.
  double derivativeOfDistance(double r_m) const;

  /// phi^c(s) [m^2/s] of s = ||p_i - p_j||^2 [m^2] >= 0 (eq. 11's argument).
  double value(double s_m2) const { return valueOfDistance(std::sqrt(s_m2 > 0.0 ? s_m2 : 0.0)); }

  /// d phi^c(||p_i - p_j||^2) / d p_i [m/s], NED, given x = p_i - p_j [m] (eq. 11: u^c_i is
  /// minus the sum of these over N_i). Norm <= g_max. Exactly antisymmetric:
  /// gradient(-x, -dir) == -gradient(x, dir). When ||x|| < 1e-9 m (coincident VPs) the
  /// direction is undefined and `tie_direction` (unit, chosen antisymmetrically by the caller,
  /// e.g. from the agent ids) is used as the direction of x.
  Vec3 gradient(const Vec3& pi_minus_pj_m, const Vec3& tie_direction = Vec3::UnitX()) const;

  double desired_m() const { return d_des_; }
  double collision_m() const { return d_col_; }
  double separation_m() const { return d_sep_; }
  double gain_m2ps() const { return k_; }
  double maxGradient_mps() const { return g_max_; }
  /// r_lo [m] in (d_col, d_des): below it the gradient is saturated (repulsive side).
  double saturationLow_m() const { return r_lo_; }
  /// r_hi [m] in (d_des, d_sep): above it the gradient is saturated (attractive side).
  double saturationHigh_m() const { return r_hi_; }

 private:
  double analyticValue(double r) const;
  double analyticDerivative(double r) const;

  double d_col_ = 0.7, d_des_ = 2.0, d_sep_ = 4.0, k_ = 1.0, g_max_ = 10.0;
  double r_lo_ = 0.0, r_hi_ = 0.0, v_lo_ = 0.0, v_hi_ = 0.0;
};

}  // namespace core
}  // namespace swarm_teleop
