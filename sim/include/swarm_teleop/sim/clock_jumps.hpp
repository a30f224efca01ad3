// The clock_jump faults of a lockstep flight, on the simulator's side (scenario key `faults`,
// kind clock_jump; docs/scenarios.md "Faults"): from at_s on, UAV uav's on-board clock is
// magnitude [s] behind simulated time (summed over its jumps). sim_node sends that UAV's link
// group a lockstep clock that far behind, stamps its sensor samples on that clock and maps its
// acks back to simulated time. Times in integer nanoseconds of simulated time [ns], UAVs by
// core::UavId.
#pragma once

#include <cstdint>
#include <vector>

#include "swarm_teleop/core/uav_id.hpp"
#include "swarm_teleop/sim/scenario.hpp"

namespace swarm_teleop {
namespace sim {

class ClockJumps {
 public:
  /// Every fault of the flight; only the clock_jump ones count.
  explicit ClockJumps(std::vector<FaultSpec> faults);

  /// True when the flight has a clock_jump fault.
  bool any() const { return any_; }
  /// How far UAV uav's clock is behind simulated time t_ns [ns], rounded to the ns.
  std::int64_t lag_ns(core::UavId uav, std::int64_t t_ns) const;
  /// A sensor stamp [s] of UAV uav taken at t_ns, on that UAV's clock [s].
  double onUavClock_s(core::UavId uav, double stamp_s, std::int64_t t_ns) const {
    return stamp_s - 1e-9 * static_cast<double>(lag_ns(uav, t_ns));
  }

 private:
  std::vector<FaultSpec> faults_;
  bool any_ = false;
};

}  // namespace sim
}  // namespace swarm_teleop
