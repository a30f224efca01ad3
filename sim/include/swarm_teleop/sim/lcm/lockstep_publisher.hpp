// The simulator bridge's lockstep side (sim_bridge.hpp; docs/realtime.md): LOCKSTEP_CLOCK out,
// LOCKSTEP_ACK in, and the LockstepCoordinator that tells when every participant clocked at an
// event is done with it. Times in integer nanoseconds of simulated time [ns].
//   Clock  at each begun event (MultiRateScheduler::eventTime_ns(), -1 before the first: "the
//          simulator is here") on the downlink ports of the groups it clocks: the device
//          downlink for the device group, both downlinks (IMU, mocap) of every UAV for the UAV
//          groups; on one shared instance (memq://) once, on the device downlink. Seq 1, 2, ...
//          over every message sent. A UAV group under a clock_jump (ClockJumps) is sent its own
//          clock, lag_ns behind.
//   Acks   on each group's uplink port (group 0 the device, i the UAV i, kSharedGroup on one
//          shared instance); a UAV group's clock_ns and next_due_ns mapped back to simulated
//          time; a participant that joins or restarts while the simulation runs is sent the
//          current clock again at once. Joins, restarts and leaves are logged as "name: what".
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "swarm_teleop/sim/clock_jumps.hpp"
#include "swarm_teleop/sim/lcm/lockstep_coordinator.hpp"
#include "swarm_teleop/sim/lcm/multi_rate_scheduler.hpp"

namespace lcm {
class LCM;
struct ReceiveBuffer;
}  // namespace lcm

namespace swarm_teleop {
namespace links {
class LcmLinks;
}  // namespace links
namespace sim {

struct LockstepPublisherCounts {
  std::uint64_t clock_out = 0;       ///< LOCKSTEP_CLOCK messages published (all ports)
  std::uint64_t reports = 0;         ///< LOCKSTEP_ACK messages accepted
  std::uint64_t rejected = 0;        ///< LOCKSTEP_ACK messages rejected (bad encoding / values)
  std::uint64_t publish_errors = 0;  ///< LOCKSTEP_CLOCK publishes that failed
};

class LockstepPublisher {
 public:
  /// The downlink ports of `links` for num_uavs UAVs (std::out_of_range when it serves fewer);
  /// `links`, `schedule` and `clocks` must outlive this. Throws core::ParamError for bad params.
  LockstepPublisher(links::LcmLinks& links, int num_uavs, const MultiRateScheduler& schedule,
                    const ClockJumps& clocks, const LockstepParams& params);

  /// The schedule's event was just begun: the coordinator's wait starts (wall time now) and its
  /// clock goes out.
  void beginEvent();
  /// True when every participant clocked at the begun event is done with it.
  bool ready() const;
  /// The begun event's clock again (every group before the first event, with time -1).
  void republish();
  /// A LOCKSTEP_ACK payload received on `group`'s uplink.
  void receiveAck(const lcm::ReceiveBuffer* rbuf, int group);

  LockstepCoordinator& coordinator() { return coordinator_; }
  const LockstepCoordinator& coordinator() const { return coordinator_; }
  /// The changes since the last call, as "name: what" lines.
  std::vector<std::string> takeLog();
  const LockstepPublisherCounts& counts() const { return counts_; }

 private:
  void publish(bool device, bool uavs);

  links::LcmLinks& links_;
  const MultiRateScheduler& schedule_;
  const ClockJumps& clocks_;
  int num_uavs_;
  LockstepCoordinator coordinator_;
  lcm::LCM* device_down_ = nullptr;
  std::vector<lcm::LCM*> imu_, mocap_;  // by UavId::index()
  std::string channel_;
  std::uint64_t seq_ = 0;
  std::vector<std::string> log_;
  LockstepPublisherCounts counts_;
};

}  // namespace sim
}  // namespace swarm_teleop
