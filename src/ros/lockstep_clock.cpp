// Lockstep simulated time in a node: the ROS adapter over the participant (lockstep_clock.hpp).
#include "swarm_teleop/ros/lockstep_clock.hpp"

#include <lcm/lcm-cpp.hpp>

#include <utility>

#include "swarm_teleop/links/channels.hpp"
#include "swarm_teleop/ros/node_lcm.hpp"
#include "swarm_teleop/ros/params.hpp"

namespace swarm_teleop {
namespace ros_util {

namespace {

// ROS time follows the participant's simulated time; its warnings and errors are ROS's.
links::LockstepHooks rosHooks() {
  links::LockstepHooks h;
  h.on_time = [](std::int64_t now_ns) { ros::Time::setNow(ros::Time().fromNSec(static_cast<std::uint64_t>(now_ns))); };
  h.warn = [](const std::string& line) { ROS_WARN("%s", line.c_str()); };
  h.error = [](const std::string& line) { ROS_ERROR_THROTTLE(1.0, "%s", line.c_str()); };
  return h;
}

}  // namespace

LockstepClock::LockstepClock(links::LcmReader& rx, lcm::LCM& tx, std::string name, double warn_after_s)
    : participant_(rx, tx, std::move(name), warn_after_s, rosHooks()) {}

LockstepClock::LockstepClock(links::LcmReader& rx, std::unique_ptr<lcm::LCM> tx, std::string name, double warn_after_s)
    : participant_(rx, std::move(tx), std::move(name), warn_after_s, rosHooks()) {}

std::unique_ptr<LockstepClock> makeLockstepClock(const ros::NodeHandle& pnh, links::LcmReader& rx, core::UavId uav_id,
                                                 const std::string& loop_name) {
  if (!optionalBoolParam(pnh, "lockstep", false)) return nullptr;
  bool use_sim_time = false;
  ros::param::get("/use_sim_time", use_sim_time);
  if (use_sim_time && ros::names::resolve("/clock") == "/clock") {
    throw ParamLoadError(pnh.resolveName("lockstep") +
                         " = true, but this node also subscribes /clock (use_sim_time): remap it away "
                         "(<remap from=\"/clock\" to=\"/lockstep/unused_clock\"/>, as launch/sim_flight.launch "
                         "does); the lockstep clock comes from LCM");
  }
  return std::make_unique<LockstepClock>(rx, openLcmTx(pnh, links::uplinkOf(uav_id), uav_id),
                                         pnh.getNamespace() + ":" + loop_name);
}

}  // namespace ros_util
}  // namespace swarm_teleop
