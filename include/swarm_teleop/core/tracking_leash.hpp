// The leash between a VP and its UAV: the teleoperation command u^t of eq. (14) does not move a VP
// farther from its UAV than the UAV can follow. An addition of this project to the VP layer
// (docs/equations.md, "The leash").
//
// Why: the VP layer's guarantees (Proposition 1: no VP-VP or VP-obstacle collision, no
// separation) are on the VPs; a UAV is only as safe as it is close to its VP, and the margins
// (the obstacle margin r_c, the proximity barrier d_p, the separation distance's room beyond
// (11)'s saturation) allow it about 0.1 m. A command that changes faster than the position loop
// (7)-(8) can follow, e.g. a released haptic device swinging through its workspace under a
// delayed feedback loop, leaves the UAV metres behind.
//
// The law: with e = p_i - x_i (the VP relative to the UAV's tracked position, NED) and
// e_hat = e / |e|, the component of u^t that moves the VP away from its UAV is scaled by
//
//     sigma(|e|) = 1                                   for |e| <= e_0,
//                = smoothstep of (e_1 - |e|)/(e_1 - e_0)  for e_0 < |e| < e_1,
//                = 0                                   for |e| >= e_1,
//
//     u^t' = u^t - (1 - sigma) max(0, u^t . e_hat) e_hat.
//
// The rest of u^t (toward the UAV, and across) is kept, and the potentials (11), (12), (10') are
// untouched. So |u^t'| <= |u^t| <= u_bar: Proposition 1 holds (it holds for any bounded u^t, the
// same or not on every VP), and so does master passivity (the master side is not involved).
// Theorem 1's steady states (19)-(22) are unchanged: in a steady state |e| is far below e_0 and
// sigma = 1. The caller gives the UAV's latest known position: where it starts (where its VP
// starts) before the first estimate, and the last estimate when they stop, so that a VP whose UAV
// is no longer seen is held within e_1 of where the UAV was last seen.
//
// Frames and units: NED world, SI.
#pragma once

#include "swarm_teleop/core/common.hpp"

namespace swarm_teleop {
namespace core {

struct TrackingLeashParams {
  /// Whether the leash acts. false = eq. (14) as the paper has it.
  bool enabled = true;
  /// e_0 [m], (0, 10]: the tracking error below which u^t is untouched. Default 0.15 m: above
  /// the 0.06-0.1 m of the paper's experiments.
  double free_m = 0.15;
  /// e_1 [m], (e_0, 10]: the tracking error at which u^t no longer moves the VP away. Default 0.3 m.
  double stop_m = 0.3;
  /// Throws ParamError naming "vp.leash_<key>".
  void validate() const;
};

class TrackingLeash {
 public:
  TrackingLeash();
  explicit TrackingLeash(const TrackingLeashParams& params);  ///< validates

  /// sigma(|e|) in [0, 1] for a tracking error |e| [m] (NaN or negative: treated as unknown, 0).
  double sigma(double error_m) const;
  /// u^t' for the VP at p_ned_m and its UAV at x_ned_m (its latest known position).
  Vec3 apply(const Vec3& ut_ned_mps, const Vec3& p_ned_m, const Vec3& x_ned_m) const;

  const TrackingLeashParams& params() const { return p_; }

 private:
  TrackingLeashParams p_;
};

}  // namespace core
}  // namespace swarm_teleop
