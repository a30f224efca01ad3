#include "swarm_teleop/sim/wind_model.hpp"

#include <cmath>
#include <limits>
#include <string>

namespace swarm_teleop {
namespace sim {

void WindParams::validate() const {
  core::requireAllInRange("wind.mean_force_ned_N", mean_force_ned_N, -50.0, 50.0);
  core::requireInRange("wind.turbulence_std_N", turbulence_std_N, 0.0, 20.0);
  core::requireAbove("wind.turbulence_tau_s", turbulence_tau_s, 0.0, 100.0);
  for (std::size_t i = 0; i < gusts.size(); ++i) {
    const std::string key = "wind.gusts[" + std::to_string(i) + "].";
    const DiscreteGust& g = gusts[i];
    core::requireInRange(key + "start_s", g.start_s, 0.0, std::numeric_limits<double>::max());
    core::requireAbove(key + "duration_s", g.duration_s, 0.0, 100.0);
    core::requireAllInRange(key + "amplitude_ned_N", g.amplitude_ned_N, -50.0, 50.0);
  }
}

namespace {
const WindParams& validated(const WindParams& p) {
  p.validate();
  return p;
}
}  // namespace

WindModel::WindModel(const WindParams& params, std::uint64_t seed)
    : p_(validated(params)), rng_(seed) {
  force_ = deterministicForce_ned_N(0.0);  // turbulence starts at 0
}

core::Vec3 WindModel::deterministicForce_ned_N(double t_s) const {
  core::Vec3 f = p_.mean_force_ned_N;
  // A NaN time fails both comparisons, so it yields the mean force alone (never NaN).
  for (const DiscreteGust& g : p_.gusts) {
    if (t_s >= g.start_s && t_s <= g.start_s + g.duration_s) {
      const double phase = 2.0 * core::kPi * (t_s - g.start_s) / g.duration_s;
      f += g.amplitude_ned_N * (0.5 * (1.0 - std::cos(phase)));
    }
  }
  return f;
}

const core::Vec3& WindModel::step(double dt_s) {
  if (!std::isfinite(dt_s)) {
    health_.count(core::Rejection::kNonFinite);
    return force_;  // safe hold: time and turbulence frozen, last force returned
  }
  if (dt_s <= 0.0 || dt_s > 1.0) {
    health_.count(core::Rejection::kOutOfRange);
    return force_;
  }
  health_.count(core::Rejection::kNone);
  t_ += dt_s;
  if (p_.turbulence_std_N > 0.0) {
    // Exact discretisation of dg = -g/tau dt + std sqrt(2/tau) dW over dt: the transition is
    // Gaussian with mean a g and variance (1 - a^2) std^2, so the stationary law N(0, std^2)
    // and the autocorrelation exp(-|lag|/tau) are the same at any dt (no Euler bias).
    // The coefficients are cached for the last dt (the physics step is constant), and
    // 1 - a^2 is computed as -expm1(-2 dt/tau), which keeps full precision when dt << tau.
    if (dt_s != cached_dt_s_) {
      cached_dt_s_ = dt_s;
      cached_a_ = std::exp(-dt_s / p_.turbulence_tau_s);
      cached_b_ = p_.turbulence_std_N * std::sqrt(-std::expm1(-2.0 * dt_s / p_.turbulence_tau_s));
    }
    for (int i = 0; i < 3; ++i) turb_(i) = cached_a_ * turb_(i) + cached_b_ * gauss_(rng_);
  }
  force_ = deterministicForce_ned_N(t_) + turb_;
  return force_;
}

}  // namespace sim
}  // namespace swarm_teleop
