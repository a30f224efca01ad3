// The UAVs' clocks behind simulated time under clock_jump faults (clock_jumps.hpp).
#include "swarm_teleop/sim/clock_jumps.hpp"

#include <cmath>
#include <utility>

#include "swarm_teleop/sim/stack_faults.hpp"

namespace swarm_teleop {
namespace sim {

ClockJumps::ClockJumps(std::vector<FaultSpec> faults) : faults_(std::move(faults)) {
  for (const FaultSpec& f : faults_) any_ = any_ || f.kind == FaultKind::kClockJump;
}

std::int64_t ClockJumps::lag_ns(core::UavId uav, std::int64_t t_ns) const {
  return std::llround(1e9 * clockLag_s(faults_, uav, 1e-9 * static_cast<double>(t_ns)));
}

}  // namespace sim
}  // namespace swarm_teleop
