#include "swarm_teleop/ros/node_support.hpp"

#include <ros/callback_queue.h>

#include <lcm/lcm-cpp.hpp>

#include <cerrno>
#include <cstdlib>

#include <sched.h>
#include <stdexcept>

#include "swarm_teleop/ros/params.hpp"
#include "swarm_teleop/sim/lcm/lcm_link.hpp"

namespace swarm_teleop {
namespace ros_util {

sim::Scenario loadNodeScenario(const ros::NodeHandle& pnh) {
  const std::string file = requireStringParam(pnh, "scenario");
  std::vector<std::string> sets;
  if (pnh.hasParam("set") && !pnh.getParam("set", sets))
    throw ParamLoadError(pnh.resolveName("set") + ": expected a list of \"key=value\" strings");
  return sim::loadScenario(file, sets);
}

int loadUavId(const ros::NodeHandle& pnh, int num_uavs) { return requireIntParam(pnh, "id", 1, num_uavs); }

std::unique_ptr<lcm::LCM> openLcm(const ros::NodeHandle& pnh, sim::lcm_link::Link link, int uav_id,
                                  int recv_fifo_priority) {
  // An absent or empty ~lcm_url means: $LCM_DEFAULT_URL, else the ttl=0 default.
  std::string cli;
  if (pnh.hasParam("lcm_url") && !pnh.getParam("lcm_url", cli))
    throw ParamLoadError(pnh.resolveName("lcm_url") + ": expected a string (an LCM URL)");
  // The link group's own port: the node never sees the other UAVs' or the device's traffic.
  const std::string url = sim::lcm_link::linkUrl(sim::lcm_link::resolveLcmUrl(cli), link, uav_id);
  // The preflight's subscribe starts LCM's receive thread, which inherits this thread's policy.
  const ScopedFifoPriority rt(recv_fifo_priority);
  auto lcm = std::make_unique<lcm::LCM>(url);
  if (!lcm->good()) throw std::runtime_error("cannot open LCM on " + url);
  std::string err;
  if (!sim::lcm_link::lcmMulticastPreflight(*lcm, url, 1.0, &err)) throw std::runtime_error(err);
  return lcm;
}

ScopedFifoPriority::ScopedFifoPriority(int priority) {
  if (priority <= 0) return;
  sched_param old{};
  old_policy_ = sched_getscheduler(0);
  if (old_policy_ < 0 || sched_getparam(0, &old) != 0) return;
  old_priority_ = old.sched_priority;
  sched_param sp{};
  sp.sched_priority = priority;
  changed_ = sched_setscheduler(0, SCHED_FIFO, &sp) == 0;  // refused: nothing changes
}

ScopedFifoPriority::~ScopedFifoPriority() {
  if (!changed_) return;
  sched_param sp{};
  sp.sched_priority = old_priority_;
  (void)sched_setscheduler(0, old_policy_, &sp);
}

void subscribeLcm(lcm::LCM& lcm, const std::string& channel, LcmHandler* handler) {
  lcm.subscribeFunction(
      channel, +[](const lcm::ReceiveBuffer* rb, const std::string&, LcmHandler* h) { (*h)(rb); }, handler);
}

int drainLcm(lcm::LCM& lcm) {
  int n = 0;
  for (;;) {
    const int r = lcm.handleTimeout(0);
    if (r < 0) return errno == EINTR ? n : -1;
    if (r == 0) return n;
    ++n;
  }
}

void drainRos() { ros::getGlobalCallbackQueue()->callAvailable(ros::WallDuration(0)); }

std::vector<std::string> commonParams(std::vector<std::string> extra) {
  for (const char* k : {"scenario", "set", "id", "lcm_url", "realtime"}) extra.emplace_back(k);
  return extra;
}

int runNode(const char* name, int (*main_body)(ros::NodeHandle&, ros::NodeHandle&), int argc, char** argv) {
  // roscpp's own threads (TCPROS I/O, XML-RPC) are created by ros::init and the first
  // NodeHandle and inherit the creating thread's policy. As SCHED_OTHER they were starved for
  // > 50 ms by the SCHED_FIFO loops of the other nodes on 2 cores, delaying setpoints past the
  // Safe Module's timeout. So the whole process starts at SCHED_FIFO 50 when permitted (the loop
  // thread then raises itself to its own priority); SWARM_TELEOP_NO_RT=1 disables it.
  if (std::getenv("SWARM_TELEOP_NO_RT") == nullptr) {
    sched_param sp{};
    sp.sched_priority = 50;
    (void)sched_setscheduler(0, SCHED_FIFO, &sp);  // refused: PeriodicLoop warns once, runs on
  }
  ros::init(argc, argv, name);
  ros::NodeHandle nh, pnh("~");
  try {
    return main_body(nh, pnh);
  } catch (const std::exception& e) {
    ROS_FATAL("%s: %s", ros::this_node::getName().c_str(), e.what());
    return 2;
  }
}

}  // namespace ros_util
}  // namespace swarm_teleop
