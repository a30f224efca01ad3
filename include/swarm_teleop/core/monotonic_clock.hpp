// A monotonic view of a clock that may jump backwards (simulated time restarted or looped, a
// host clock stepped): internal time = input time + offset_s(). A backward step larger than
// tolerance_s is a jump: the offset grows by it, so the internal time goes on from the latest
// time seen and every timer built on it keeps running. Smaller backward steps (threads racing
// on one clock) pass through unchanged for the caller to ignore as "older than the last".
// Forward jumps are not corrected: to the timers they are what they are, time that passed.
//
// Units: seconds. Used by the Safe Module (core/safe_module.hpp) and the per-UAV stack
// (stack/uav_stack.hpp) for every time they are handed.
#pragma once

#include <cmath>
#include <cstdint>

namespace swarm_teleop {
namespace core {

class MonotonicClock {
 public:
  /// tolerance_s > 0: the largest backward step that is not a jump.
  explicit MonotonicClock(double tolerance_s = 0.02) : tolerance_s_(tolerance_s) {}

  /// The internal time of input time t_s (non-finite: returned unchanged, nothing recorded).
  double toInternal(double t_s) {
    if (!std::isfinite(t_s)) return t_s;
    const double t = t_s + offset_s_;
    if (have_ && t < latest_s_ - tolerance_s_) {
      offset_s_ += latest_s_ - t;
      ++jumps_;
      last_jump_at_s_ = latest_s_;
      return latest_s_;
    }
    if (!have_ || t > latest_s_) latest_s_ = t;
    have_ = true;
    return t;
  }
  /// A time on the same clock that is not "now" (a sensor stamp): shifted by the offset, and
  /// never later than the latest internal time. Across a jump a stamp is ambiguous (both
  /// timelines hold it): a sample stamped before the jump and received after it would otherwise
  /// look up to a jump's length in the future; it is taken as "now" instead.
  double shift(double t_s) const {
    const double t = t_s + offset_s_;
    return have_ && t > latest_s_ ? latest_s_ : t;
  }

  double offset_s() const { return offset_s_; }
  std::uint64_t jumps() const { return jumps_; }
  /// Internal time at which the last jump was seen.
  double lastJumpAt_s() const { return last_jump_at_s_; }
  double tolerance_s() const { return tolerance_s_; }

 private:
  double tolerance_s_;
  bool have_ = false;
  double latest_s_ = 0.0, offset_s_ = 0.0, last_jump_at_s_ = 0.0;
  std::uint64_t jumps_ = 0;
};

}  // namespace core
}  // namespace swarm_teleop
