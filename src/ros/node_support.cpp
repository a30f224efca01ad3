// What every node does the same way (node_support.hpp): its configuration and context, its
// inputs serviced without blocking, and running as a process or as a layer of a stack.
#include "swarm_teleop/ros/node_support.hpp"

#include <ros/callback_queue.h>

#include <sched.h>

#include <cstdio>
#include <cstdlib>
#include <stdexcept>
#include <thread>

#include "swarm_teleop/ros/params.hpp"

namespace swarm_teleop {
namespace ros_util {

config::SystemConfig loadNodeSystem(const ros::NodeHandle& pnh) {
  const std::string file = requireStringParam(pnh, "scenario");
  std::vector<std::string> sets;
  if (pnh.hasParam("set") && !pnh.getParam("set", sets))
    throw ParamLoadError(pnh.resolveName("set") + ": expected a list of \"key=value\" strings");
  return config::loadSystemConfig(file, sets);
}

core::UavId loadUavId(const ros::NodeHandle& pnh, int num_uavs) {
  return core::UavId(requireIntParam(pnh, "id", 1, num_uavs));
}

UavNodeContext::UavNodeContext(const ros::NodeHandle& nh_in, const ros::NodeHandle& pnh_in, RtLoop loop,
                               const std::vector<std::string>& extra_params)
    : nh(nh_in), pnh(pnh_in), sc(loadNodeSystem(pnh_in)), id(loadUavId(pnh_in, sc.formation.num_agents)),
      realtime(optionalBoolParam(pnh_in, "realtime", true)), priority(loopPriority(pnh_in, loop)) {
  rejectUnknownParams(pnh, commonParams(extra_params));
}

int loopPriority(const ros::NodeHandle& pnh, RtLoop loop) {
  return optionalBoolParam(pnh, "lockstep", false) ? kLockstepLoopPriority : wallClockPriority(loop);
}

void drainRos(const ros::NodeHandle& nh) {
  auto* q = dynamic_cast<ros::CallbackQueue*>(nh.getCallbackQueue());
  if (q == nullptr) q = ros::getGlobalCallbackQueue();
  q->callAvailable(ros::WallDuration(0));
}

std::vector<std::string> commonParams(std::vector<std::string> extra) {
  for (const char* k : {"scenario", "set", "id", "lcm_url", "realtime", "lockstep"}) extra.emplace_back(k);
  return extra;
}

namespace {

// roscpp's own threads (TCPROS I/O, XML-RPC) are created by ros::init and the first
// NodeHandle and inherit the creating thread's policy. As SCHED_OTHER they were starved for
// > 50 ms by the SCHED_FIFO loops of the other nodes on 2 cores, delaying setpoints past the
// Safe Module's timeout. So the whole process starts at SCHED_FIFO kProcessPriority (50) when permitted (each loop
// thread then raises itself to its own priority); SWARM_TELEOP_NO_RT=1 disables it.
void processPriority() {
  if (std::getenv("SWARM_TELEOP_NO_RT") != nullptr) return;
  sched_param sp{};
  sp.sched_priority = kProcessPriority;
  (void)sched_setscheduler(0, SCHED_FIFO, &sp);  // refused: PeriodicLoop warns once, runs on
}

// At exit, on stderr beside the nodes' own summaries: the foreign LCM traffic, if any.
void printForeignTraffic(const char* name) {
  const ForeignLcmTraffic t = foreignLcmTraffic();
  if (t.count == 0) return;
  std::fprintf(stderr, "%s: %llu LCM message(s) on channels foreign to their port were dropped (last: '%s' on %s)\n",
               name, static_cast<unsigned long long>(t.count), t.last_channel.c_str(), t.last_url.c_str());
}

// One body on its own queue; exceptions become a ROS_FATAL naming `who` and exit code 2.
int runBody(const std::string& who, NodeBody body, ros::NodeHandle nh, ros::NodeHandle pnh) {
  ros::CallbackQueue queue;
  nh.setCallbackQueue(&queue);
  pnh.setCallbackQueue(&queue);
  try {
    return body(nh, pnh);
  } catch (const std::exception& e) {
    ROS_FATAL("%s: %s", who.c_str(), e.what());
    return 2;
  }
}

}  // namespace

int runNode(const char* name, NodeBody main_body, int argc, char** argv) {
  processPriority();
  ros::init(argc, argv, name);
  const int rc = runBody(ros::this_node::getName(), main_body, ros::NodeHandle(), ros::NodeHandle("~"));
  printForeignTraffic(name);
  return rc;
}

int runStack(const char* name, const std::vector<StackLayer>& layers, int argc, char** argv) {
  processPriority();
  ros::init(argc, argv, name);
  ros::NodeHandle root;  // keeps the node up while the layers start
  std::vector<int> rc(layers.size(), 0);
  std::vector<std::thread> threads;
  for (std::size_t k = 0; k < layers.size(); ++k) {
    const std::string pns = ros::names::append(ros::this_node::getNamespace(), layers[k].name);
    threads.emplace_back([&, k, pns] {
      rc[k] = runBody(pns, layers[k].body, ros::NodeHandle(), ros::NodeHandle(pns));
      if (ros::ok()) {  // a layer ended on its own: the stack is one unit, stop the others
        ROS_FATAL("%s: layer %s ended (exit %d): shutting the stack down", ros::this_node::getName().c_str(),
                  layers[k].name, rc[k]);
        ros::requestShutdown();
      }
    });
  }
  for (std::thread& t : threads) t.join();
  printForeignTraffic(name);
  for (int r : rc) {
    if (r != 0) return r;
  }
  return 0;
}

}  // namespace ros_util
}  // namespace swarm_teleop
