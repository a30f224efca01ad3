// sim_node's lockstep waits (sim_node_lockstep.hpp).
#include "sim_node_lockstep.hpp"

#include <poll.h>

#include <cstdio>

namespace swarm_teleop {
namespace sim_node {

volatile std::sig_atomic_t g_stop_signal = 0;

double wallNow_s() { return static_cast<double>(sim::monotonicNow_ns()) * 1e-9; }

namespace {

std::string joinNames(const std::vector<std::string>& v, std::size_t max = 32) {
  if (v.empty()) return "none";
  std::string s;
  for (std::size_t k = 0; k < v.size() && k < max; ++k) s += (k ? ", " : "") + v[k];
  if (v.size() > max) s += ", ...";
  return s;
}

std::vector<std::string> participantNames(const sim::LockstepCoordinator& c) {
  std::vector<std::string> v;
  for (const auto& p : c.participants()) v.push_back(p.name);
  return v;
}

}  // namespace

// Waits up to timeout_ms for data on any of the bridge's LCM instances, then dispatches it all.
// False on an LCM error (not on a signal).
bool serviceBlocking(sim::SimBridge& b, const std::vector<int>& fds, int timeout_ms) {
  std::vector<pollfd> p;
  p.reserve(fds.size());
  for (const int fd : fds) p.push_back(pollfd{fd, POLLIN, 0});
  (void)poll(p.data(), p.size(), timeout_ms);  // EINTR: the caller checks its stop flag
  return b.service() >= 0 || g_stop_signal != 0;
}

void printLockstepLog(sim::SimBridge& b) {
  for (const std::string& line : b.takeLockstepLog()) {
    std::fprintf(stderr, "sim_node: t=%.3f s: lockstep: %s (%d participants)\n", b.time_s(), line.c_str(),
                 b.lockstep().active());
  }
}


// Registration: waits until opt.lockstep participants have said HELLO. 0 when complete, 4 on
// the join timeout, -1 on a stop signal.
int waitForParticipants(sim::SimBridge& b, const std::vector<int>& fds, const Options& opt) {
  std::fprintf(stderr, "sim_node: lockstep: waiting for %d participants (at most %.0f s wall)\n", opt.lockstep,
               opt.lockstep_join_timeout_s);
  const double t0 = wallNow_s();
  double last_clock = -1e9, last_progress = t0;
  while (!b.lockstep().joined()) {
    if (g_stop_signal != 0) return -1;
    const double now = wallNow_s();
    if (now - last_clock >= 0.2) {  // clock -1: "sim_node is here" for the participants' logs
      b.republishLockstepClock();
      last_clock = now;
    }
    if (now - t0 > opt.lockstep_join_timeout_s) {
      std::fprintf(stderr, "sim_node: error: lockstep: only %d of %d participants registered within %.0f s: %s\n",
                   b.lockstep().active(), opt.lockstep, opt.lockstep_join_timeout_s,
                   joinNames(participantNames(b.lockstep())).c_str());
      return 4;
    }
    if (now - last_progress >= 5.0) {
      std::fprintf(stderr, "sim_node: lockstep: %d of %d participants after %.0f s\n", b.lockstep().active(),
                   opt.lockstep, now - t0);
      last_progress = now;
    }
    if (!serviceBlocking(b, fds, 50)) return 1;
    (void)b.takeLockstepLog();
  }
  std::fprintf(stderr, "sim_node: lockstep: all %d participants registered after %.1f s: %s\n", opt.lockstep,
               wallNow_s() - t0, joinNames(participantNames(b.lockstep())).c_str());
  return 0;
}

// The lockstep wait of one begun event: returns when every participant clocked at it is done
// (true), on a stop signal or an LCM error (false). Overdue participants are dropped.
bool waitForAcks(sim::SimBridge& b, const std::vector<int>& fds, LockstepWaits* w) {
  if (b.lockstepReady()) return true;
  const double t0 = wallNow_s();
  double last_clock = t0;
  ++w->waits;
  while (!b.lockstepReady()) {
    if (g_stop_signal != 0) return false;
    if (!serviceBlocking(b, fds, 10)) return false;
    printLockstepLog(b);
    const double now = wallNow_s();
    if (now - last_clock >= 0.05) {  // a lost datagram, or a participant that has just joined
      b.republishLockstepClock();
      last_clock = now;
    }
    const std::vector<std::string> late = b.lockstep().blockers(b.eventTime_ns(), b.deviceClocked(), b.uavsClocked(), 1);
    for (const std::string& name :
         b.lockstep().dropOverdue(b.eventTime_ns(), b.deviceClocked(), b.uavsClocked(), now)) {
      std::fprintf(stderr,
                   "sim_node: t=%.3f s: lockstep: %s DROPPED: silent for %.1f s (wall) while due; from now on its "
                   "silence is seen in simulated time (%d participants left)\n",
                   b.time_s(), name.c_str(), now - t0, b.lockstep().active());
    }
    const double waited = now - t0;
    if (waited > w->longest_s && !late.empty()) {
      w->longest_s = waited;
      w->longest_at_s = b.time_s();
      w->longest_by = late.front();
    }
  }
  w->total_s += wallNow_s() - t0;
  return true;
}

}  // namespace sim_node
}  // namespace swarm_teleop
