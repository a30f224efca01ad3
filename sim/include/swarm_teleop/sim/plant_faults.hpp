// The faults of the simulated hardware (scenario key `faults`, docs/scenarios.md "Faults"),
// applied where the hardware meets the flight software: to each mocap sample and IMU sample on
// its way out and to the rotor forces on their way in. One unit for the scenario runner and for
// sim_node (which serves the ROS flight over LCM), so both fly the same faults.
//
// The kinds it applies (the others belong to the flight software's side and are ignored here):
//   mocap_freeze   the pose stops changing (the last one before the onset is repeated);
//   mocap_dropout  no sample;
//   mocap_jump     the position is offset by magnitude [m] north;
//   imu_loss       no sample;
//   imu_saturation the gyro's x axis reads +gyro_range_rps, flagged saturated;
//   imu_bias       a gyro bias of magnitude [rad/s] about body x;
//   rotor_loss     rotor 1 gives no thrust;
//   rotor_degrade  rotor 1 loses the fraction magnitude of its thrust.
// A fault is active at simulated time t when FaultSpec::activeAt(t).
//
// Frames and units: NED world, body FRD, SI. Deterministic: no randomness of its own.
#pragma once

#include <vector>

#include "swarm_teleop/core/common.hpp"
#include "swarm_teleop/wire/samples.hpp"
#include "swarm_teleop/sim/scenario.hpp"

namespace swarm_teleop {
namespace sim {

/// True for the kinds PlantFaults applies.
bool isPlantFault(FaultKind kind);

class PlantFaults {
 public:
  /// faults: any list (the non-plant kinds are skipped); UAV ids 1..num_uavs.
  PlantFaults(const std::vector<FaultSpec>& faults, int num_uavs, double gyro_range_rps);

  /// UAV index i (0-based) at time t_s: false = the sample is lost; else it may be changed.
  bool mocap(int i, double t_s, wire::MocapSample* s);
  bool imu(int i, double t_s, wire::ImuSample* s) const;
  /// The rotor forces commanded to UAV i, as the rotors give them.
  void rotors(int i, double t_s, core::Vec4* f_N) const;

  bool any() const { return !faults_.empty(); }

 private:
  const FaultSpec* active(int i, FaultKind k, double t_s) const;
  std::vector<std::vector<FaultSpec>> faults_;  // per UAV, plant kinds only; empty when none at all
  std::vector<wire::MocapSample> last_;         // the last pose before a freeze
  std::vector<bool> have_last_;
  double gyro_range_rps_;
};

}  // namespace sim
}  // namespace swarm_teleop
