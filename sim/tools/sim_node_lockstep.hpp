// sim_node's lockstep waits (docs/realtime.md, "Lockstep"): the registration of every
// participant before the first step, and the wait for every participant due at an event, with
// the dropping of one silent past its wall-clock grace period. Private to the sim_node executable.
#pragma once

#include <csignal>
#include <cstdint>
#include <string>
#include <vector>

#include "sim_node_options.hpp"
#include "swarm_teleop/sim/lcm/real_time_pacer.hpp"
#include "swarm_teleop/sim/lcm/sim_bridge.hpp"

namespace swarm_teleop {
namespace sim_node {

/// Set by sim_node's SIGINT / SIGTERM handler: every wait returns when it is non-zero.
extern volatile std::sig_atomic_t g_stop_signal;

/// Monotonic wall time [s] (the lockstep's grace periods and statistics are wall time).
double wallNow_s();

/// Lockstep statistics of the run (wall seconds).
struct LockstepWaits {
  std::uint64_t waits = 0;      ///< events that had to wait for a participant
  double total_s = 0.0, longest_s = 0.0, longest_at_s = 0.0;
  std::string longest_by;       ///< the last participant of the longest wait
};

/// Waits up to timeout_ms for data on any of the bridge's LCM instances, then dispatches it all.
/// False on an LCM error (not on a signal).
bool serviceBlocking(sim::SimBridge& b, const std::vector<int>& fds, int timeout_ms);
/// Prints the lockstep coordinator's new log lines (joins, leaves, drops).
void printLockstepLog(sim::SimBridge& b);
/// Registration: waits until opt.lockstep participants have said HELLO. 0 when complete, 4 on
/// the join timeout, -1 on a stop signal, 1 on an LCM error.
int waitForParticipants(sim::SimBridge& b, const std::vector<int>& fds, const Options& opt);
/// The lockstep wait of one begun event: returns when every participant clocked at it is done
/// (true), on a stop signal or an LCM error (false). Overdue participants are dropped.
bool waitForAcks(sim::SimBridge& b, const std::vector<int>& fds, LockstepWaits* w);

}  // namespace sim_node
}  // namespace swarm_teleop
