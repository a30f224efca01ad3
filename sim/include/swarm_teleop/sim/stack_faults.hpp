// The faults of the flight software's side (scenario key `faults`, docs/scenarios.md "Faults"),
// which the scenario runner applies between the layers of one UAV's stack (stack/uav_stack.hpp);
// the hardware's are PlantFaults (plant_faults.hpp). In the ROS flight a test injects these:
// a killed node, a NaN setpoint and the master killed by flight_monitor, and the faults of the
// setpoint stream by setpoint_fault_relay_node, through wire::SetpointFaults, the code this
// class applies them with; never sim_node.
//   position_silent   the position loop's setpoints stop reaching the Safe Module;
//   nan_setpoint      they arrive as NaN;
//   setpoint_rate     only the fraction magnitude of them arrives, evenly spread;
//   setpoint_stall    every kStallEvery_s they are held back magnitude [s], then arrive at once;
//   setpoint_tilt     they arrive with roll = magnitude [rad] and pitch = 0: a tilt of magnitude
//   (these five: links/setpoint_faults.hpp);
//   position_restart  the position layer is dead; after duration_s a fresh one starts;
//   master_lost       no message between the master and this UAV, either way;
//   clock_jump        from at_s on this UAV's clock is magnitude [s] behind (summed over jumps).
// Times: simulated seconds t_s; the stack's own clock is t_s - clockLag_s(t_s) (it may jump back).
#pragma once

#include <vector>

#include "swarm_teleop/core/uav_id.hpp"
#include "swarm_teleop/wire/setpoint_faults.hpp"
#include "swarm_teleop/sim/scenario.hpp"
#include "swarm_teleop/stack/uav_stack.hpp"

namespace swarm_teleop {
namespace sim {

/// How far UAV uav's clock is behind simulated time at t_s [s]: the sum of the magnitudes of
/// its clock_jump faults with at_s <= t_s. (StackFaults::clockLag_s; sim_node's lockstep clock.)
double clockLag_s(const std::vector<FaultSpec>& faults, core::UavId uav, double t_s);

class StackFaults {
 public:
  static constexpr double kStallEvery_s = wire::SetpointFaults::kStallEvery_s;

  /// The faults of UAV uav in `faults`, of the flight software's kinds.
  StackFaults(const std::vector<FaultSpec>& faults, core::UavId uav);

  /// Whether a fault of `kind` (a restart, master_lost, clock_jump; not one of the setpoint
  /// stream's kinds, which deliverSetpoint applies) is active at t_s.
  bool active(FaultKind kind, double t_s) const { return find(kind, t_s) != nullptr; }
  /// How far the UAV's clock is behind simulated time at t_s [s] (clock_jump).
  double clockLag_s(double t_s) const;
  /// True once, at the first call after the first position_restart's dead time.
  bool restartDue(double t_s);
  /// The position loop's setpoint at t_s on its way to the Safe Module of `stack` (t_stack_s:
  /// the stack's clock): through wire::SetpointFaults (withheld, NaN, held back or delivered).
  void deliverSetpoint(double t_s, double t_stack_s, const core::AttitudeSetpoint& sp, stack::UavStack* stack);

 private:
  const FaultSpec* find(FaultKind kind, double t_s) const;
  core::UavId uav_;
  std::vector<FaultSpec> faults_;
  wire::SetpointFaults setpoint_;             // position_silent ... setpoint_tilt
  std::vector<core::AttitudeSetpoint> arriving_;  // deliverSetpoint's buffer
  bool restarted_ = false;                    // position_restart
};

}  // namespace sim
}  // namespace swarm_teleop
