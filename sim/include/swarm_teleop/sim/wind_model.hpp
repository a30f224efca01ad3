// Wind disturbance delta of eq. (1) (the aerodynamic part beyond linear drag), as a force on
// each UAV [N, NED]:
//   F(t) = mean_force_ned_N + g(t) + gust(t)
// g(t): a first-order Gauss-Markov (Ornstein-Uhlenbeck) turbulence per axis with correlation
// time turbulence_tau_s and stationary standard deviation turbulence_std_N, stepped exactly
// (g <- a g + sqrt(1 - a^2) std n, a = exp(-dt / tau)), so its statistics do not depend on dt.
// gust(t): optional discrete "1 - cos" gusts (the standard discrete gust shape),
//   gust(t) = A (1 - cos(2 pi (t - t0) / T)) / 2 for t0 <= t <= t0 + T, 0 otherwise,
// with amplitude vector A [N, NED], start t0 [s] and duration T [s].
// One WindModel per UAV (independent turbulence from its own seed; gusts are deterministic
// and identical for all UAVs of a scenario).
#pragma once

#include <cstdint>
#include <random>
#include <vector>

#include "swarm_teleop/core/common.hpp"
#include "swarm_teleop/sim/ziggurat_normal.hpp"

namespace swarm_teleop {
namespace sim {

struct DiscreteGust {
  double start_s = 0.0;                            ///< t0 [s], >= 0
  double duration_s = 1.0;                         ///< T [s], (0, 100]
  core::Vec3 amplitude_ned_N = core::Vec3::Zero(); ///< A [N, NED], each in [-50, 50]
};

struct WindParams {
  /// Constant force [N, NED], each in [-50, 50]. Default zero.
  core::Vec3 mean_force_ned_N = core::Vec3::Zero();
  /// Stationary standard deviation of the turbulence per axis [N], [0, 20]. Default 0 (off).
  double turbulence_std_N = 0.0;
  /// Turbulence correlation time [s], (0, 100]. Default 1.
  double turbulence_tau_s = 1.0;
  /// Discrete gusts (any number, may overlap: they add).
  std::vector<DiscreteGust> gusts;

  /// Throws core::ParamError naming the key ("wind.<field>", "wind.gusts[i].<field>").
  void validate() const;
};

class WindModel {
 public:
  /// Validates params (throws core::ParamError); the turbulence starts at 0.
  WindModel(const WindParams& params, std::uint64_t seed);

  /// Advances the turbulence by dt_s in (0, 1] and returns F at the new time [N, NED].
  /// A bad dt (NaN/Inf: Rejection::kNonFinite; <= 0 or > 1: kOutOfRange) is refused and
  /// counted in health(); time and turbulence are then held and the last force returned.
  /// Before the first step, force_ned_N() is the deterministic force at t = 0.
  const core::Vec3& step(double dt_s);

  double time_s() const { return t_; }
  const core::Vec3& force_ned_N() const { return force_; }
  /// The deterministic part mean + gusts at time t_s (for tests) [N, NED]; a NaN time gives
  /// the mean force.
  core::Vec3 deterministicForce_ned_N(double t_s) const;
  const core::InputHealth& health() const { return health_; }

 private:
  WindParams p_;
  std::mt19937_64 rng_;
  ZigguratNormal gauss_;  // N(0, 1), ziggurat_normal.hpp
  core::Vec3 turb_ = core::Vec3::Zero(), force_ = core::Vec3::Zero();
  double t_ = 0.0;
  // OU coefficients a and sqrt(1 - a^2) std for the last dt (dt is normally constant).
  double cached_dt_s_ = -1.0, cached_a_ = 0.0, cached_b_ = 0.0;
  core::InputHealth health_;
};

}  // namespace sim
}  // namespace swarm_teleop
