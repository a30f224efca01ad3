// The blind descent: what a quadrotor does when it can no longer control its position (no
// motion capture, no position loop): a level attitude at a thrust a little below m g, i.e. a
// constant (1 - thrust_fraction) g descent, for a bounded time, then motors off. With the
// defaults it reaches (1 - 0.9) g 3 s = 2.9 m/s after 4.4 m. Used by the Safe Module
// (safe_module.hpp, kBlindDescent) and by the attitude loop's own fallback
// (attitude_fallback.hpp), so that both have one default.
#pragma once

#include <string>

namespace swarm_teleop {
namespace core {

struct BlindDescentParams {
  /// Thrust as a fraction of m g, [0.5, 1).
  double thrust_fraction = 0.9;
  /// Longest descent before the motors stop [s], (0, 60].
  double max_s = 3.0;
  /// Throws ParamError naming "<prefix>thrust_fraction" / "<prefix>max_s".
  void validate(const std::string& prefix) const;
};

}  // namespace core
}  // namespace swarm_teleop
