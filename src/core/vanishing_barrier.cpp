#include "swarm_teleop/core/vanishing_barrier.hpp"

#include <cmath>
#include <sstream>

#include "swarm_teleop/core/common.hpp"

namespace swarm_teleop {
namespace core {

VanishingBarrier::VanishingBarrier(double margin_m, double influence_m, double gain_m4ps,
                                   double max_gradient_mps)
    : a_(margin_m), b_(influence_m), k_(gain_m4ps), g_max_(max_gradient_mps) {
  if (!(std::isfinite(a_) && std::isfinite(b_) && a_ >= 0.0 && a_ < b_ && k_ > 0.0 &&
        std::isfinite(k_) && g_max_ > 0.0 && std::isfinite(g_max_))) {
    std::ostringstream os;
    os << "vanishing barrier: need 0 <= margin < influence, gain > 0, cap > 0; got margin " << a_
       << " m, influence " << b_ << " m, gain " << k_ << ", cap " << g_max_ << " m/s";
    throw ParamError(os.str());
  }
  init();
}

void VanishingBarrier::init() {
  // |psi'| is strictly decreasing in s on (a, b) (d/dx [(1/x - 1/D)/x^2] = (2x - 3D)/(D x^4) < 0),
  // from +inf to 0: bisect for |psi'(s_sat)| = g_max.
  double lo = a_, hi = b_;  // |psi'(lo)| = inf >= g_max > |psi'(hi)| = 0
  for (int it = 0; it < 200; ++it) {
    const double mid = 0.5 * (lo + hi);
    if (mid == lo || mid == hi) break;
    if (-analyticDerivative(mid) >= g_max_) lo = mid; else hi = mid;
  }
  s_sat_ = hi;  // |psi'(hi)| < g_max: the analytic part never exceeds the cap
  v_sat_ = analyticValue(s_sat_);
}

double VanishingBarrier::analyticValue(double s) const {
  const double e = 1.0 / (s - a_) - 1.0 / (b_ - a_);
  return k_ * e * e;
}

double VanishingBarrier::analyticDerivative(double s) const {
  const double x = s - a_;
  const double e = 1.0 / x - 1.0 / (b_ - a_);
  return -2.0 * k_ * e / (x * x);
}

double VanishingBarrier::value(double s) const {
  if (!(s < b_)) return 0.0;  // also maps NaN to 0 (callers never pass NaN)
  if (s <= s_sat_) return v_sat_ + g_max_ * (s_sat_ - s);
  return analyticValue(s);
}

double VanishingBarrier::derivative(double s) const {
  if (!(s < b_)) return 0.0;
  if (s <= s_sat_) return -g_max_;
  return analyticDerivative(s);
}

}  // namespace core
}  // namespace swarm_teleop
