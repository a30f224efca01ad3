// Lockstep simulated time, the participant's side (docs/realtime.md "Lockstep"; the
// coordinator, sim_node's side: sim/include/swarm_teleop/sim/lcm/lockstep_coordinator.hpp).
// ROS-free: a node's LoopClock (ros_util::LockstepClock) is a thin adapter over it that sets ROS
// time from on_time and logs the warnings through ROS.
//
// The participant reads LOCKSTEP_CLOCK on the node's own link-group instance (a downlink port)
// and reports on LOCKSTEP_ACK (the group's uplink port, lockstep_ack_t):
// - Before the first clock it sends HELLO every 0.2 s (wall), so sim_node can count it in.
// - Each clock of a newer seq sets its time (now_ns, on_time). Datagrams are ordered by their
//   seq: an older seq (reordered, duplicated) is rejected and counted. A newer seq with an older
//   time is simulated time stepping back (sim_node's clock_jump fault): taken and counted
//   (jumpsBack()), its last ack void, and a wait in progress returns, so that the loop
//   re-anchors its grid.
// - reportDone(next_due) sends an ACK vouching for everything before next_due (only when
//   next_due is after the clock). A repeated clock (sim_node re-sends while it waits) is answered
//   with the last ack again, which heals a lost datagram.
// - No clock for warn_after_s of wall time: a warning every warn_after_s (sim_node missing,
//   stopped, or waiting for a participant that never came).
// - At destruction: BYE, so sim_node drops it at once.
#pragma once

#include <cstdint>
#include <functional>
#include <memory>
#include <string>

#include "swarm_teleop/links/lcm_conversions.hpp"
#include "swarm_teleop/links/lcm_reader.hpp"  // LcmReader, and lcm::LCM declared

namespace swarm_teleop {
namespace links {

/// What a participant tells its owner. Unset: on_time does nothing, warn and error go to stderr.
struct LockstepHooks {
  /// Simulated time taken [ns] (an advance or a step back), after the participant's own state.
  std::function<void(std::int64_t now_ns)> on_time;
  /// One line worth a warning: simulated time stepped back, or no clock for a while.
  std::function<void(const std::string& line)> warn;
  /// A receive error of the clock's instance, each time (the owner may throttle).
  std::function<void(const std::string& line)> error;
};

class LockstepParticipant {
 public:
  /// Subscribes LOCKSTEP_CLOCK on `rx` (not owned; outlives this; the loop thread's instance on
  /// a downlink port of its group, which waitUntil also dispatches) and sends HELLO / ACK / BYE
  /// on `tx` (the group's uplink port; may be `rx`'s instance on memq://). `name` identifies the
  /// participant in sim_node's logs; warn_after_s [s] of wall time without a clock is warned of.
  LockstepParticipant(LcmReader& rx, lcm::LCM& tx, std::string name, double warn_after_s = 10.0,
                      LockstepHooks hooks = {});
  /// As above, owning `tx`.
  LockstepParticipant(LcmReader& rx, std::unique_ptr<lcm::LCM> tx, std::string name, double warn_after_s = 10.0,
                      LockstepHooks hooks = {});
  ~LockstepParticipant();  ///< BYE
  LockstepParticipant(const LockstepParticipant&) = delete;
  LockstepParticipant& operator=(const LockstepParticipant&) = delete;

  /// Dispatches `rx` until the clock has reached deadline_ns [ns] or stepped back (true), or
  /// until stop() is true (false; checked at least every 100 ms of wall time). HELLO every 0.2 s
  /// until the first clock.
  bool waitUntil(std::int64_t deadline_ns, const std::function<bool()>& stop);
  /// Everything before next_due_ns [ns] is done: an ACK, when next_due_ns is after the clock.
  void reportDone(std::int64_t next_due_ns);
  /// Simulated time [ns]; -1 before the first clock of a started simulation.
  std::int64_t now_ns() const { return now_ns_; }
  /// For a participant that is due and needs longer than sim_node's grace period (seconds of
  /// wall time) on purpose: a HELLO, which keeps it from being dropped as overdue.
  void keepAlive() { send(LockstepKind::kHello); }

  const std::string& name() const { return name_; }
  std::uint64_t clocks() const { return clocks_; }          ///< clock advances
  std::uint64_t repeats() const { return repeats_; }        ///< repeated clocks (re-acked when done)
  std::uint64_t rejected() const { return rejected_; }      ///< bad, reordered or duplicated clocks
  std::uint64_t jumpsBack() const { return jumps_back_; }   ///< steps back of simulated time
  std::uint64_t acks() const { return acks_; }
  double longestWait_s() const { return longest_wait_s_; }  ///< wall, between two clocks while waiting

 private:
  void onClock(const lcm::ReceiveBuffer* rb);
  void send(LockstepKind kind);
  std::unique_ptr<lcm::LCM> owned_tx_;
  LcmReader& rx_;
  lcm::LCM& tx_;
  std::string name_, ack_channel_;
  double warn_after_s_;
  LockstepHooks hooks_;
  std::int64_t instance_ = 0;
  std::int64_t now_ns_ = -1, next_due_ns_ = -1;
  std::uint64_t seq_ = 0, clocks_ = 0, repeats_ = 0, rejected_ = 0, acks_ = 0, jumps_back_ = 0;
  std::uint64_t last_clock_seq_ = 0;  // seq of the newest clock taken
  bool sim_seen_ = false;
  double longest_wait_s_ = 0.0;
  std::function<void(const lcm::ReceiveBuffer*)> handler_;
};

}  // namespace links
}  // namespace swarm_teleop
