// The simulator's command watchdogs (sim_bridge.hpp), on simulation time [s]: one per stream of
// commands (the rotor commands of each UAV; the device's HAPTIC_FORCE). A stream is fresh while
// its newest accepted command is at most timeout_s old (links::Inbox::fresh: age <= timeout_s),
// stale after that. What a stale stream means the caller does, as the real hardware would: the
// ESCs stop the motors (zero rotor force), the device applies zero force.
//   kNoCommand  nothing accepted yet (counted per stream-step in no_command_steps);
//   kFresh      the newest command applies (ends a trip);
//   kStale      counted per stream-step in stale_steps; the step that goes from fresh to stale
//               is a trip (counted once in trips until the stream is fresh again).
// Counts are summed over the streams.
#pragma once

#include <cstdint>
#include <vector>

#include "swarm_teleop/links/lcm_conversions.hpp"

namespace swarm_teleop {
namespace sim {

enum class WatchdogVerdict { kNoCommand, kFresh, kStale };

struct WatchdogCounts {
  std::uint64_t trips = 0;             ///< fresh -> stale transitions
  std::uint64_t stale_steps = 0;       ///< stream-steps stale
  std::uint64_t no_command_steps = 0;  ///< stream-steps before the stream's first command
};

class CommandWatchdogs {
 public:
  /// num_streams >= 0 streams (0-based), each stale after timeout_s [s] without a command.
  CommandWatchdogs(int num_streams, double timeout_s);

  /// The verdict of one step of `stream` at simulation time now_s [s], on its inbox.
  template <typename T>
  WatchdogVerdict check(int stream, const links::Inbox<T>& inbox, double now_s) {
    return check(stream, inbox.has(), inbox.fresh(now_s, timeout_s_));
  }
  /// The same from whether a command was ever accepted and whether the newest is fresh.
  WatchdogVerdict check(int stream, bool has_command, bool fresh);

  /// True from a trip of `stream` until it is fresh again.
  bool timedOut(int stream) const { return timed_out_[static_cast<std::size_t>(stream)] != 0; }
  const WatchdogCounts& counts() const { return counts_; }
  double timeout_s() const { return timeout_s_; }

 private:
  double timeout_s_;
  std::vector<char> timed_out_;
  WatchdogCounts counts_;
};

}  // namespace sim
}  // namespace swarm_teleop
