// H[.] of eq. (14): a continuous-time BIBO-stable second-order low-pass filter, discretised
// EXACTLY under a zero-order-hold (ZOH) input at a fixed step dt.
//
//   H(s) = wn^2 / (s^2 + 2 zeta wn s + wn^2),   wn = 1 / time_constant_s,   H(0) = 1.
//
// Why second order: eq. (14) feeds u^t_i = lambda H[q(k)] into the VP (10), and the position
// controller (7)(8) needs p_ddot, i.e. du/dt. With a ZOH (piecewise-constant) input the
// output u of a second-order filter is C^1 in continuous time and its derivative du/dt is a
// state of the filter, so it is available exactly (no numerical differentiation).
// With zeta >= 1 (default 1, critically damped) the impulse response is non-negative, so the
// step response is monotone and |u| <= max|input| (no overshoot); any zeta > 0 is BIBO stable.
//
// Discretisation: x = [u, du/dt], x' = A x + b r with A = [[0, 1], [-wn^2, -2 zeta wn]],
// b = [0, wn^2]. Then x(n+1) = Phi x(n) + Gamma r(n) with Phi = exp(A dt) (closed form) and
// Gamma = (I - Phi) [1, 0]^T (= A^-1 (Phi - I) b, since A^-1 b = [-1, 0]^T). This Gamma makes
// the DC gain exactly 1 by construction: x = [r, 0] is a fixed point for constant r.
//
// Three independent axes (Vec3) share the same scalar coefficients. No allocation per step.
#pragma once

#include "swarm_teleop/core/common.hpp"

namespace swarm_teleop {
namespace core {

/// Parameters of H[.] in eq. (14).
struct LowPassFilterParams {
  /// Time constant T = 1 / wn [s], range [1e-4, 100]. Default 0.05 s: a critically damped
  /// second-order filter reaches 90 % of a step after ~3.9 T ~ 0.2 s ("fast enough", eq. (14)).
  double time_constant_s = 0.05;
  /// Damping ratio zeta [-], range [0.05, 20]. 1 = critically damped (monotone step response).
  double damping = 1.0;
  /// Discretisation step dt [s], range (0, 10]. Default 1/150 s (the VP loop rate).
  double dt_s = 1.0 / 150.0;

  /// Throws ParamError naming the key ("lowpass.time_constant_s", ...).
  void validate(const std::string& prefix = "lowpass") const;
};

/// Exact-ZOH discrete second-order low-pass filter, 3 axes.
class LowPassFilter3 {
 public:
  explicit LowPassFilter3(const LowPassFilterParams& params);

  /// Sets the output to `value` with zero derivative (steady state at `value`). A non-finite
  /// value is rejected (counted in health()) and the state is reset to zero instead.
  void reset(const Vec3& value = Vec3::Zero());

  /// Advances one step dt with `input` held constant over the step (ZOH). A non-finite input
  /// is rejected (counted in health()) and the last good input is used instead.
  void step(const Vec3& input);

  /// Filter output u(t_n) (units of the input).
  const Vec3& output() const { return u_; }
  /// Exact time derivative du/dt at t_n (units of the input per second); continuous in t.
  const Vec3& derivative() const { return du_; }
  /// The input currently held (last good input).
  const Vec3& heldInput() const { return input_; }

  /// Discrete transition matrix Phi = exp(A dt) and input vector Gamma (for tests/analysis).
  const Mat2& phi() const { return phi_; }
  const Vec2& gamma() const { return gamma_; }
  const LowPassFilterParams& params() const { return params_; }
  const InputHealth& health() const { return health_; }

  /// exp(A t) for the filter matrix A(wn, zeta) in closed form (exposed for tests).
  static Mat2 transition(double wn_rps, double zeta, double t_s);

 private:
  LowPassFilterParams params_;
  Mat2 phi_;
  Vec2 gamma_;
  Vec3 u_ = Vec3::Zero();
  Vec3 du_ = Vec3::Zero();
  Vec3 input_ = Vec3::Zero();
  InputHealth health_;
};

}  // namespace core
}  // namespace swarm_teleop
