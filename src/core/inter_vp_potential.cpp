#include "swarm_teleop/core/inter_vp_potential.hpp"

#include <algorithm>
#include <sstream>

namespace swarm_teleop {
namespace core {

void InterVpParams::validate() const {
  requireAbove("inter_vp.collision_distance_m", collision_distance_m, 0.0, 100.0);
  requireAbove("inter_vp.separation_distance_m", separation_distance_m, 0.0, 1000.0);
  requireAbove("inter_vp.stiffness_ps", stiffness_ps, 0.0, 1e3);
  requireAbove("inter_vp.max_gradient_mps", max_gradient_mps, 0.0, 1e3);
  if (!(collision_distance_m < separation_distance_m)) {
    std::ostringstream os;
    os << "inter_vp.separation_distance_m = " << separation_distance_m
       << " must be > inter_vp.collision_distance_m = " << collision_distance_m;
    throw ParamError(os.str());
  }
}

InterVpPotential::InterVpPotential() : InterVpPotential(InterVpParams{}, 2.0) {}

InterVpPotential::InterVpPotential(const InterVpParams& params, double desired_m) {
  params.validate();
  d_col_ = params.collision_distance_m;
  d_sep_ = params.separation_distance_m;
  g_max_ = params.max_gradient_mps;
  if (!std::isfinite(desired_m) || desired_m <= d_col_ || desired_m >= d_sep_) {
    std::ostringstream os;
    os << "inter_vp.desired_m = " << desired_m << " is out of range (" << d_col_ << ", "
       << d_sep_ << ") = (inter_vp.collision_distance_m, inter_vp.separation_distance_m)";
    throw ParamError(os.str());
  }
  d_des_ = desired_m;
  // psi''(d) = 2k / ((d - a)(b - d))  =>  k = stiffness (d - a)(b - d) / 2.
  k_ = params.stiffness_ps * (d_des_ - d_col_) * (d_sep_ - d_des_) / 2.0;

  // Saturation points: walk outward from d on a geometric grid of the gap to the barrier and
  // take the first point where |psi'| >= g_max, then bisect. Walking from d (not bisecting
  // the whole interval) gives the crossing nearest d even if |psi'| were not monotone.
  auto findCrossing = [this](double barrier, double sign) {
    const double gap = std::abs(barrier - d_des_);
    double prev = d_des_;
    double cur = d_des_;
    bool found = false;
    for (int m = 1; m <= 4000; ++m) {
      cur = barrier - sign * gap * std::pow(0.99, m);  // approaches the barrier
      if (std::abs(analyticDerivative(cur)) >= g_max_) { found = true; break; }
      prev = cur;
    }
    if (!found) return cur;  // g_max unreachable on the grid: saturate at the last point
    double lo = prev, hi = cur;  // |psi'(lo)| < g_max <= |psi'(hi)|
    for (int it = 0; it < 200; ++it) {
      const double mid = 0.5 * (lo + hi);
      if (mid == lo || mid == hi) break;
      if (std::abs(analyticDerivative(mid)) >= g_max_) hi = mid; else lo = mid;
    }
    return lo;
  };
  r_lo_ = findCrossing(d_col_, -1.0);
  r_hi_ = findCrossing(d_sep_, +1.0);
  v_lo_ = analyticValue(r_lo_);
  v_hi_ = analyticValue(r_hi_);
}

double InterVpPotential::analyticValue(double r) const {
  const double e = r - d_des_;
  return k_ * e * e / ((r - d_col_) * (d_sep_ - r));
}

double InterVpPotential::analyticDerivative(double r) const {
  const double a = d_col_, b = d_sep_, d = d_des_;
  const double g = (a + b - 2.0 * d) * r - 2.0 * a * b + d * (a + b);
  const double ra = r - a, br = b - r;
  return k_ * (r - d) * g / (ra * ra * br * br);
}

double InterVpPotential::valueOfDistance(double r) const {
  if (!(r > 0.0)) r = 0.0;
  if (r <= r_lo_) return v_lo_ + g_max_ * (r_lo_ - r);
  if (r >= r_hi_) return v_hi_ + g_max_ * (r - r_hi_);
  return analyticValue(r);
}

double InterVpPotential::derivativeOfDistance(double r) const {
  if (!(r > 0.0)) r = 0.0;
  if (r <= r_lo_) return -g_max_;
  if (r >= r_hi_) return g_max_;
  // Clamp as a guard; with monotone |psi'| (the default shapes) it is never active.
  return std::clamp(analyticDerivative(r), -g_max_, g_max_);
}

Vec3 InterVpPotential::gradient(const Vec3& x, const Vec3& tie_direction) const {
  const double r = x.norm();
  // d psi(||x||)/dx = psi'(r) x / r  (chain rule of eq. 11 through s = ||x||^2:
  // d phi/d p_i = phi'(s) 2 x, with phi'(s) = psi'(r) / (2 r)).
  if (r < 1e-9) return derivativeOfDistance(0.0) * tie_direction;
  return (derivativeOfDistance(r) / r) * x;
}

}  // namespace core
}  // namespace swarm_teleop
