// LOCKSTEP_CLOCK out, LOCKSTEP_ACK in (lockstep_publisher.hpp).
#include "swarm_teleop/sim/lcm/lockstep_publisher.hpp"

#include <lcm/lcm-cpp.hpp>

#include "swarm_teleop/core/uav_id.hpp"
#include "swarm_teleop/links/lcm_link.hpp"
#include "swarm_teleop/sim/lcm/bridge_traffic.hpp"
#include "swarm_teleop/sim/lcm/real_time_pacer.hpp"

namespace swarm_teleop {
namespace sim {

namespace msg = swarm_teleop_lcm;

LockstepPublisher::LockstepPublisher(links::LcmLinks& links, int num_uavs, const MultiRateScheduler& schedule,
                                     const ClockJumps& clocks, const LockstepParams& params)
    : links_(links), schedule_(schedule), clocks_(clocks), num_uavs_(num_uavs), coordinator_(params) {
  device_down_ = &links_.port(links::Port::kDeviceDown);
  for (int i = 0; i < num_uavs_; ++i) {
    imu_.push_back(&links_.port(links::Port::kUavImu, core::UavId::ofIndex(i)));
    mocap_.push_back(&links_.port(links::Port::kUavMocap, core::UavId::ofIndex(i)));
  }
  channel_ = links::channelName(links::Link::kLockstepClock);
}

void LockstepPublisher::beginEvent() {
  coordinator_.beginWait(schedule_.eventTime_ns(), monotonicNow_ns() * 1e-9);
  publish(schedule_.deviceClocked(), schedule_.physicsClocked());
}

bool LockstepPublisher::ready() const {
  return coordinator_.ready(schedule_.eventTime_ns(), schedule_.deviceClocked(), schedule_.physicsClocked());
}

void LockstepPublisher::republish() {
  if (!schedule_.begun()) {
    publish(true, true);  // time -1: "sim_node is here", before the first event
  } else {
    publish(schedule_.deviceClocked(), schedule_.physicsClocked());
  }
}

void LockstepPublisher::publish(bool device, bool uavs) {
  const std::int64_t t_ns = schedule_.eventTime_ns();
  const auto send = [&](lcm::LCM* l, std::int64_t lag_ns = 0) {
    msg::sim_clock_t m{};
    m.sim_time_ns = t_ns >= 0 ? t_ns - lag_ns : t_ns;
    m.seq = static_cast<std::int64_t>(++seq_);
    publishCounted(l, channel_, m, &counts_.clock_out, &counts_.publish_errors);
  };
  if (links_.shared()) {
    send(device_down_);  // one instance: every participant hears every clock
    return;
  }
  // On every downlink port of the group: each participant hears it where it reads its sensors.
  if (device) send(device_down_);
  if (uavs) {
    for (int i = 0; i < num_uavs_; ++i) {
      const std::int64_t lag_ns = clocks_.any() ? clocks_.lag_ns(core::UavId::ofIndex(i), t_ns) : 0;
      send(imu_[static_cast<std::size_t>(i)], lag_ns);
      send(mocap_[static_cast<std::size_t>(i)], lag_ns);
    }
  }
}

void LockstepPublisher::receiveAck(const lcm::ReceiveBuffer* rbuf, int group) {
  msg::lockstep_ack_t m;
  links::LockstepReport r;
  if (!links::decodeLcm(rbuf->data, rbuf->data_size, &m) || links::fromLcm(m, &r) != core::Rejection::kNone) {
    ++counts_.rejected;
    return;
  }
  ++counts_.reports;
  const core::UavId uav(group);  // a UAV's group is its id
  if (clocks_.any() && uav.inTeam(num_uavs_)) {  // the group's clock -> simulated time
    const std::int64_t lag_ns = clocks_.lag_ns(uav, schedule_.eventTime_ns());
    if (r.clock_ns >= 0) r.clock_ns += lag_ns;
    if (r.next_due_ns >= 0) r.next_due_ns += lag_ns;
  }
  const LockstepChange change = coordinator_.onReport(r, group, monotonicNow_ns() * 1e-9);
  switch (change) {
    case LockstepChange::kJoined:
      log_.push_back(r.name + ": joined");
      break;
    case LockstepChange::kRestarted:
      log_.push_back(r.name + ": restarted (a new instance)");
      break;
    case LockstepChange::kLeft:
      log_.push_back(r.name + ": left");
      break;
    case LockstepChange::kNone:
      break;
  }
  // A participant that joins while the simulation runs needs the current clock at once.
  if (schedule_.begun() && (change == LockstepChange::kJoined || change == LockstepChange::kRestarted)) republish();
}

std::vector<std::string> LockstepPublisher::takeLog() {
  std::vector<std::string> out;
  out.swap(log_);
  return out;
}

}  // namespace sim
}  // namespace swarm_teleop
