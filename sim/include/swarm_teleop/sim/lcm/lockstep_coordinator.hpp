// Lockstep simulated time, the simulator's side (docs/realtime.md, "Lockstep"): who takes part,
// how far each one is, and whether the simulation may step on. Pure bookkeeping: no LCM, no
// clock of its own (the caller passes wall-clock seconds), so it is tested with plain calls.
//
// The pattern is PX4's SITL lockstep, extended to every loop of the stack:
//   1. sim_node publishes the sensors of simulation time t, then LOCKSTEP_CLOCK(t) on the link
//      groups whose participants are clocked at t (the UAV groups at physics steps, the device
//      group at device steps);
//   2. every participant (one periodic loop: an attitude, position, Safe Module or VP loop, the
//      master, the link emulator) runs all its iterations due by t, publishes their outputs,
//      and then acks with its next deadline next_due > t;
//   3. sim_node steps on only when ready(t, ...): every participant of a clocked group has
//      next_due > t. It then applies the commands received (sent before the acks, on the same
//      socket) and steps the world to the next event.
// So no loop can fall behind in simulated time, and a process that stalls stalls the clock.
//
// Registration: a participant sends HELLO until its first clock. sim_node waits at t = 0 until
// `expected` participants have registered (joined()); a HELLO later (a restarted node) joins
// at once, due at the current time. A restart of a name (new instance) replaces the old entry.
// A HELLO of a registered instance is a keep-alive: it counts as a report for overdue().
// Leaving: BYE drops the participant at once. A participant that stays due for more than
// grace_s of wall time while sim_node waits for it is dropped (overdue()), so that a killed or
// hung process cannot hang the clock; its silence is then seen in simulated time, as on the
// real system. The grace period is seconds, far above any host stall (a 300 ms SIGSTOP of the
// whole flight does not drop anyone: sim_node stops too, and sees 300 ms).
//
// Groups: 0 = the device group (the master; the device port), i >= 1 = UAV i's group (its nodes;
// UAV i's port), kSharedGroup = one LCM instance for everything (memq://), clocked at every event.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "swarm_teleop/core/common.hpp"
#include "swarm_teleop/links/lcm_conversions.hpp"

namespace swarm_teleop {
namespace sim {

struct LockstepParams {
  /// Participants to wait for before simulation time 0, [1, 100000].
  int expected = 1;
  /// Wall seconds a due participant may stay silent before it is dropped, [0.5, 600]. Default 5.
  double grace_s = 5.0;
  /// Throws core::ParamError naming the key ("lockstep.<field>").
  void validate() const;
};

struct LockstepParticipant {
  std::string name;
  std::int64_t instance = 0;
  int group = 0;
  std::int64_t next_due_ns = -1;  ///< -1: due now (registered, no ack yet)
  std::int64_t clock_ns = -1;     ///< newest clock it reported
  std::uint64_t last_seq = 0;
  std::uint64_t acks = 0;
  double last_report_wall_s = 0.0;
};

/// What a report changed (for the caller's log).
enum class LockstepChange { kNone, kJoined, kRestarted, kLeft };

class LockstepCoordinator {
 public:
  static constexpr int kSharedGroup = -1;

  explicit LockstepCoordinator(const LockstepParams& params);  ///< validates

  /// Handles a validated report received on `group` at wall time wall_s. A report of an
  /// unknown participant other than HELLO is counted in strays() and ignored (a participant of
  /// an earlier flight, or one dropped as overdue that comes back: it must HELLO again).
  /// Reports of an old instance of a name, or with a seq not after the last one, are ignored.
  LockstepChange onReport(const links::LockstepReport& report, int group, double wall_s);

  /// True when every participant of a clocked group has next_due_ns > t_ns. A participant of
  /// kSharedGroup is clocked at every event; one of group 0 when device_clocked; one of a UAV
  /// group when uavs_clocked.
  bool ready(std::int64_t t_ns, bool device_clocked, bool uavs_clocked) const;
  /// The participants ready() waits for (names, at most `max` of them).
  std::vector<std::string> blockers(std::int64_t t_ns, bool device_clocked, bool uavs_clocked,
                                    std::size_t max = 8) const;

  /// Marks the start of a wait for time t_ns at wall time wall_s (for overdue()).
  void beginWait(std::int64_t t_ns, double wall_s);
  /// Drops every blocker of the current wait that has sent nothing for grace_s since the wait
  /// began (or since its last report, whichever is later); returns their names.
  std::vector<std::string> dropOverdue(std::int64_t t_ns, bool device_clocked, bool uavs_clocked,
                                       double wall_s);

  /// Participants registered so far (HELLO or ack), minus those that left or were dropped.
  int active() const { return static_cast<int>(participants_.size()); }
  /// True once `expected` participants have registered (stays true).
  bool joined() const { return joined_; }
  const std::vector<LockstepParticipant>& participants() const { return participants_; }
  const LockstepParams& params() const { return p_; }

  std::uint64_t joins() const { return joins_; }
  std::uint64_t restarts() const { return restarts_; }
  std::uint64_t leaves() const { return leaves_; }
  std::uint64_t dropped() const { return dropped_; }
  std::uint64_t strays() const { return strays_; }
  std::uint64_t ignored() const { return ignored_; }

 private:
  bool clocked(int group, bool device_clocked, bool uavs_clocked) const;
  int find(const std::string& name) const;

  LockstepParams p_;
  std::vector<LockstepParticipant> participants_;
  bool joined_ = false;
  std::int64_t wait_t_ns_ = -1;
  double wait_start_wall_s_ = 0.0;
  std::uint64_t joins_ = 0, restarts_ = 0, leaves_ = 0, dropped_ = 0, strays_ = 0, ignored_ = 0;
};

}  // namespace sim
}  // namespace swarm_teleop
