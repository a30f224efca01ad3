// The simulated operator: a passive spring-damper on the haptic device's tip towards a scripted
// target trajectory (the scenario's operator script), so that flights run unattended. It is the
// external force f of the device model (3); Theorem 1 assumes such a passive human, eq. (18).
//
//   f = clampNorm( K_h (q_target(t) - q) - B_h q_dot , max_force_N )     [N, device frame]
//
// Passivity (K_h, B_h >= 0; fixed target; F = max_force_N; e = q_target - q): the storage is
// the saturated spring potential
//   U(e) = K_h |e|^2 / 2                 for K_h |e| <= F,
//          F |e| - F^2 / (2 K_h)         beyond            (U = 0 when K_h = 0),
// (= K_h |e|^2 / 2 whenever the spring alone is within the limit), whose gradient is
// clampNorm(K_h e, F). With u = K_h e, a = u - B_h q_dot and x^ = x / |x|:
//   dU/dt + f^T q_dot = (clampNorm(a, F) - clampNorm(u, F))^T q_dot <= 0
// in all four cases: = -B_h |q_dot|^2 if neither saturates; = -(|a| + |u|)(1 - a^.u^) F / B_h
// if both do; <= 0 in the two mixed cases, using |a| > F > |u|, resp. |a| <= F < |u| (which
// forces u^.(u - a) >= |u| - F). So the energy the hand puts into the device comes only from
// the motion of the target, as with a real hand (Section II-B treats the human as an external
// force f). Sampled with a zero-order hold at the device step T, B_h > K_h T / 2 keeps it
// dissipative (Colgate); the defaults have B_h / (K_h T / 2) = 133 at 2.5 kHz.
// Note that K_h |e|^2 / 2 itself is NOT a storage once the spring saturates.
//
// q_target(t) is piecewise linear through the keyframes (t_i, q_i), held at q_0 before t_0 and
// at the last keyframe after the end; a keyframe with `hold = true` makes the segment that
// starts at it a step (q_i held until t_{i+1}). Also usable to model "letting go": a keyframe
// with `released = true` makes f = 0 from its time until the next keyframe (for ever if it is
// the last). Segments are half-open [t_i, t_{i+1}): at t_{i+1} keyframe i+1 applies.
//
// Live target (a person flying it, docs/operator.md): setTargetOverride(q) replaces the script's
// target by the constant q (and ignores the script's releases: the person holds the handle) until
// clearTargetOverride(); the spring-damper and its passivity are unchanged, only the target moves
// (now by the person's input instead of the script). SimBridge drives it from HAND_TARGET.
//
// Device frame: the Omega.3's x, y, z as mapped to NED by the master (x North, y East, z Down).
#pragma once

#include <cstddef>
#include <vector>

#include "swarm_teleop/core/common.hpp"

namespace swarm_teleop {
namespace sim {

struct OperatorKeyframe {
  double t_s = 0.0;                          ///< time [s], strictly increasing over the script
  core::Vec3 target_m = core::Vec3::Zero();  ///< target tip position [m], each |.| <= 0.2
  bool hold = false;                         ///< step to the next keyframe instead of a ramp
  bool released = false;                     ///< hand off the device until the next keyframe
};

struct HumanHandParams {
  /// Hand stiffness K_h [N/m], [0, 5000]. Default 150.
  double stiffness_Npm = 150.0;
  /// Hand damping B_h [N s/m], [0, 200]. Default 4.
  double damping_Nspm = 4.0;
  /// Force norm limit [N], (0, 100]. Default 20.
  double max_force_N = 20.0;
  /// The script; empty = the target stays at the origin.
  std::vector<OperatorKeyframe> script;

  /// Throws core::ParamError naming the key ("operator.<field>", "operator.script[i].<field>"):
  /// times must be finite, >= 0 and strictly increasing; targets finite, each component in
  /// [-0.2, 0.2] m.
  void validate() const;
};

class HumanHand {
 public:
  explicit HumanHand(const HumanHandParams& params);  ///< validates (throws core::ParamError)

  /// Target tip position at t_s [m] (a NaN time gives the first keyframe's target); the
  /// override while one is set.
  core::Vec3 target_m(double t_s) const;
  /// True when the hand is released at t_s (never while a target override is set).
  bool released(double t_s) const;

  /// Live target [m], device frame, each component in [-0.2, 0.2] (the script's range): used
  /// instead of the script from the next force_N() on. A non-finite or out-of-range target is
  /// refused (counted in health() as kNonFinite / kOutOfRange; returns false) and the previous
  /// target (override or script) stays.
  bool setTargetOverride(const core::Vec3& target_m);
  /// Back to the script.
  void clearTargetOverride() { overridden_ = false; }
  bool targetOverridden() const { return overridden_; }
  /// The hand's force on the device at t_s for tip state (q, q_dot) [N], |f| <= max_force_N;
  /// zero while released.
  /// Non-finite t_s or state: returns zero (counted in health() as kNonFinite).
  core::Vec3 force_N(double t_s, const core::Vec3& q_m, const core::Vec3& qdot_mps);

  const HumanHandParams& params() const { return p_; }
  const core::InputHealth& health() const { return health_; }

 private:
  /// Index of the last keyframe with t_i <= t_s (script non-empty, t_s >= t_0).
  std::size_t segment(double t_s) const;

  HumanHandParams p_;
  core::InputHealth health_;
  bool overridden_ = false;
  core::Vec3 override_m_ = core::Vec3::Zero();
};

}  // namespace sim
}  // namespace swarm_teleop
