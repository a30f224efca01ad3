// Lockstep simulated time in a node: the loop's LoopClock, a thin ROS adapter over the ROS-free
// participant (links/lockstep_participant.hpp: HELLO, clock, acks, repeats, steps back, BYE).
//
// The clock comes from LOCKSTEP_CLOCK on the node's own link-group instance and also sets ROS
// time (ros::Time::setNow), so every stamp, timeout and watchdog of the node is in simulated
// time and nothing of it reads the wall clock; the participant's warnings are ROS warnings. The
// loop reports each next deadline as LOCKSTEP_ACK after its outputs: sim_node steps on only when
// every participant is done. The node must not also receive /clock (roscpp would set ROS time
// from it, later and behind): with /use_sim_time true, /clock must be remapped away (the launch
// files do; else makeLockstepClock throws naming the fix).
#pragma once

#include <ros/ros.h>

#include <cstdint>
#include <functional>
#include <memory>
#include <string>

#include "swarm_teleop/core/uav_id.hpp"
#include "swarm_teleop/links/lcm_reader.hpp"
#include "swarm_teleop/links/lockstep_participant.hpp"
#include "swarm_teleop/ros/periodic_loop.hpp"

namespace swarm_teleop {
namespace ros_util {

/// Lockstep simulated time, the participant's side, as a LoopClock whose time is ROS time
/// (sim/include/swarm_teleop/sim/lcm/lockstep_coordinator.hpp for sim_node's side).
class LockstepClock : public LoopClock {
 public:
  /// Subscribes LOCKSTEP_CLOCK on `rx` (not owned; outlives this; the loop thread's instance on
  /// a downlink port of its group, which the clock's waits also dispatch) and sends HELLO / ACK /
  /// BYE on `tx` (the group's uplink port; may be `rx` on memq://). `name` identifies the
  /// participant in sim_node's logs.
  LockstepClock(links::LcmReader& rx, lcm::LCM& tx, std::string name, double warn_after_s = 10.0);
  /// As above, owning `tx`.
  LockstepClock(links::LcmReader& rx, std::unique_ptr<lcm::LCM> tx, std::string name, double warn_after_s = 10.0);
  ~LockstepClock() override = default;  ///< BYE (the participant's)
  LockstepClock(const LockstepClock&) = delete;
  LockstepClock& operator=(const LockstepClock&) = delete;

  bool waitUntil(std::int64_t deadline_ns, const std::function<bool()>& stop) override {
    return participant_.waitUntil(deadline_ns, stop);
  }
  void reportDone(std::int64_t next_due_ns) override { participant_.reportDone(next_due_ns); }
  std::int64_t now_ns() const override { return participant_.now_ns(); }
  /// links::LockstepParticipant::keepAlive: a HELLO while due for longer than sim_node's grace.
  void keepAlive() { participant_.keepAlive(); }

  const std::string& name() const { return participant_.name(); }
  std::uint64_t clocks() const { return participant_.clocks(); }
  std::uint64_t repeats() const { return participant_.repeats(); }
  std::uint64_t rejected() const { return participant_.rejected(); }
  std::uint64_t jumpsBack() const { return participant_.jumpsBack(); }
  std::uint64_t acks() const { return participant_.acks(); }
  double longestWait_s() const { return participant_.longestWait_s(); }
  /// The ROS-free participant underneath (its counters, documented there).
  const links::LockstepParticipant& participant() const { return participant_; }

 private:
  links::LockstepParticipant participant_;
};

/// When ~lockstep is true: a LockstepClock reading the clock on `rx` (the node's downlink
/// instance) and answering on its own instance on the uplink port of group `uav_id` (no UAV: the
/// device's), named "<node name>:<loop_name>"; else nullptr. Throws ParamLoadError when
/// /use_sim_time is true and /clock is not remapped away.
std::unique_ptr<LockstepClock> makeLockstepClock(const ros::NodeHandle& pnh, links::LcmReader& rx, core::UavId uav_id,
                                                 const std::string& loop_name);

}  // namespace ros_util
}  // namespace swarm_teleop
