// Fresh / stale / trip of each command stream (command_watchdogs.hpp).
#include "swarm_teleop/sim/lcm/command_watchdogs.hpp"

namespace swarm_teleop {
namespace sim {

CommandWatchdogs::CommandWatchdogs(int num_streams, double timeout_s)
    : timeout_s_(timeout_s), timed_out_(static_cast<std::size_t>(num_streams), 0) {}

WatchdogVerdict CommandWatchdogs::check(int stream, bool has_command, bool fresh) {
  char& timed_out = timed_out_[static_cast<std::size_t>(stream)];
  if (!has_command) {
    ++counts_.no_command_steps;
    return WatchdogVerdict::kNoCommand;
  }
  if (fresh) {
    timed_out = 0;
    return WatchdogVerdict::kFresh;
  }
  if (!timed_out) {
    timed_out = 1;
    ++counts_.trips;
  }
  ++counts_.stale_steps;
  return WatchdogVerdict::kStale;
}

}  // namespace sim
}  // namespace swarm_teleop
