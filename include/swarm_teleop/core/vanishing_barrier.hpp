// The one-dimensional shape shared by the obstacle potential phi^o of eq. (12) and the
// proximity potential phi^p between VPs (obstacle_potential.hpp, proximity_potential.hpp): a
// barrier that rises toward a margin and vanishes smoothly at an influence distance.
//
// On a distance s [m] with the margin a and the influence distance b > a, x = s - a,
// D = b - a:
//
//     psi(s) = k (1/x - 1/D)^2        for a < s < b,
//     psi(s) = 0                      for s >= b,
//
// * psi(b) = psi'(b) = 0 and psi == 0 beyond: the effect "smoothly converges to zero as the
//   distance reaches d and stays zero beyond" (eq. (12)'s text); psi is C^1 at b.
// * psi'(s) = -2k (1/x - 1/D) / x^2 < 0 (repulsive), |psi'| strictly decreasing in x, and
//   psi -> +inf as s -> a+ (the barrier).
// * Saturation: |psi'| is capped at g_max. s_sat in (a, b) solves |psi'| = g_max; for s <= s_sat
//   (down to s <= a and negative s) psi continues linearly, psi = psi(s_sat) + g_max (s_sat - s),
//   so the value is consistent with the saturated gradient and the push never vanishes.
//
// Units: s, a, b in metres; k in m^4/s; psi in m^2/s; psi' and g_max in m/s (a VP velocity).
// Immutable, allocation-free, thread-compatible. The owners validate the parameters under their
// own key names; the constructor only asserts 0 <= a < b, k > 0, g_max > 0 (ParamError).
#pragma once

namespace swarm_teleop {
namespace core {

class VanishingBarrier {
 public:
  VanishingBarrier() { init(); }  ///< a = 0.35, b = 1, k = 0.02, g_max = 10 (the obstacle defaults)
  VanishingBarrier(double margin_m, double influence_m, double gain_m4ps, double max_gradient_mps);

  /// psi(s) [m^2/s] for any finite s [m].
  double value(double s_m) const;
  /// d psi / d s [m/s], in [-g_max, 0]; exactly 0 for s >= b.
  double derivative(double s_m) const;

  double margin_m() const { return a_; }
  double influence_m() const { return b_; }
  double gain_m4ps() const { return k_; }
  double maxGradient_mps() const { return g_max_; }
  /// s_sat [m] in (a, b): at and below it the gradient is saturated at g_max.
  double saturationDistance_m() const { return s_sat_; }

 private:
  void init();
  double analyticValue(double s) const;
  double analyticDerivative(double s) const;

  double a_ = 0.35, b_ = 1.0, k_ = 0.02, g_max_ = 10.0;
  double s_sat_ = 0.5, v_sat_ = 0.0;
};

}  // namespace core
}  // namespace swarm_teleop
