// What every swarm_teleop node does the same way: read its scenario (the one YAML file that the
// scenario runner, sim_node and all nodes share, loaded and validated once), its UAV id and its
// loop's priority, service its inputs without blocking, and run as a process of its own or as a
// layer of a stack. The include of the nodes: it also brings the LCM of a node (node_lcm.hpp:
// the ports it reads and writes, with the preflight and the count of foreign traffic) and the
// lockstep clock (lockstep_clock.hpp).
//
// Private parameters common to the nodes:
//   ~scenario   (string, required)  path of config/scenarios/<name>.yaml
//   ~set        (list of strings)   overrides "key=value", as scenario_runner --set
//   ~id         (int, per-UAV nodes) the UAV's id in [1, N] (core::UavId)
//   ~lcm_url    (string)            LCM base URL (default: $LCM_DEFAULT_URL or udpm ttl=0);
//                                   each node opens the ports it reads (openLcm) and writes (openLcmTx)
//   ~realtime   (bool, default true) try SCHED_FIFO + mlockall for the loop thread
//   ~lockstep   (bool, default false) the loop runs on sim_node's lockstep clock (LockstepClock)
// Unknown private parameters are refused (typo protection), as are missing or out-of-range ones.
#pragma once

#include <ros/ros.h>

#include <cstdint>
#include <string>
#include <vector>

#include "swarm_teleop/config/system_config.hpp"
#include "swarm_teleop/core/uav_id.hpp"
#include "swarm_teleop/links/lcm_conversions.hpp"
#include "swarm_teleop/links/lcm_link.hpp"
#include "swarm_teleop/links/lcm_reader.hpp"
#include "swarm_teleop/ros/lockstep_clock.hpp"
#include "swarm_teleop/ros/node_lcm.hpp"
#include "swarm_teleop/ros/periodic_loop.hpp"
#include "swarm_teleop/ros/priorities.hpp"

namespace swarm_teleop {
namespace ros_util {

/// Loads the system configuration of ~scenario (a system-only file or a full scenario: the
/// simulator's sections are skipped) with ~set overrides. Throws (ParamLoadError /
/// config::ScenarioError) naming the key.
config::SystemConfig loadNodeSystem(const ros::NodeHandle& pnh);
/// ~id in [1, N].
core::UavId loadUavId(const ros::NodeHandle& pnh, int num_uavs);

/// What every per-UAV node reads the same way, in this order: its system configuration, its
/// id, ~realtime (default true), its loop's SCHED_FIFO priority, and the check that no private
/// parameter is unknown (the common ones and `extra_params`). Construct it first: before a
/// dynamic_reconfigure server adds parameters of its own.
struct UavNodeContext {
  UavNodeContext(const ros::NodeHandle& nh, const ros::NodeHandle& pnh, RtLoop loop,
                 const std::vector<std::string>& extra_params = {});
  ros::NodeHandle nh, pnh;
  config::SystemConfig sc;
  core::UavId id;
  bool realtime;
  int priority;
  /// "uav<id>".
  std::string uavName() const { return "uav" + core::to_string(id); }
};

/// The SCHED_FIFO priority of `loop` (priorities.hpp's table): kLockstepLoopPriority when
/// ~lockstep is true, else its wall-clock priority.
int loopPriority(const ros::NodeHandle& pnh, RtLoop loop);

/// Calls every ROS callback already queued on `nh`'s callback queue (the global one unless set;
/// runNode and runStack give each body its own), never waits.
void drainRos(const ros::NodeHandle& nh);

/// Outgoing queue of the topics that the recorder takes (states, setpoints, q(k), y_i): a
/// subscriber that stalls for a moment (rosbag record on a loaded machine) loses nothing. The
/// control layers' own subscriptions keep only the newest message anyway.
constexpr std::uint32_t kRecordedTopicQueue = 100;

/// tf broadcasts of the per-UAV frames (uav<i>/base_link, uav<i>/vp) run at about 30 Hz, not at
/// the loop rate: rviz needs no more, and 1080 transforms/s (4 x (120 + 150) Hz) cost every tf
/// subscriber and the recording CPU on a 2-core machine. Full-rate states are on odom / vp.
constexpr double kTfRate_hz = 30.0;
/// Every how many iterations of a loop at loop_hz a tf broadcast is due (>= 1).
inline int tfDivider(double loop_hz) { return loop_hz <= kTfRate_hz ? 1 : static_cast<int>(loop_hz / kTfRate_hz + 0.5); }
/// Seconds of ROS time since `t0` (the loops' time base: small numbers keep full precision).
inline double since(const ros::Time& t, const ros::Time& t0) { return (t - t0).toSec(); }
/// The private parameters every node accepts, plus `extra`, for rejectUnknownParams.
std::vector<std::string> commonParams(std::vector<std::string> extra);

/// A node's body: reads ~parameters from pnh, talks on nh, runs until ROS shuts down.
using NodeBody = int (*)(ros::NodeHandle& nh, ros::NodeHandle& pnh);

/// The body as its own process: ros::init(name), the process at SCHED_FIFO 50 when permitted
/// (SWARM_TELEOP_NO_RT=1: not), nh = the node's namespace and pnh = "~" on one callback queue of
/// their own; any exception becomes a ROS_FATAL naming the node and exit code 2.
int runNode(const char* name, NodeBody main_body, int argc, char** argv);

/// One layer of a stack process (runStack): its body, and the name it would have as a node of
/// its own: its private namespace (parameters, services, diagnostics) is <namespace>/<name>.
struct StackLayer {
  const char* name;
  NodeBody body;
};
/// Several bodies in one process (e.g. one UAV's four layers, nodes/uav_stack_node.cpp): as
/// runNode, with each body in a thread of its own and its own callback queue, nh = the
/// process's namespace and pnh = <namespace>/<layer name>, so that every topic, parameter and
/// service is where it would be with one process per layer. Messages between the layers stay in
/// the process (roscpp's intra-process link: no socket, no transport thread). A body that fails
/// shuts the whole process down (a stack is one unit). Returns the first non-zero exit status.
int runStack(const char* name, const std::vector<StackLayer>& layers, int argc, char** argv);

}  // namespace ros_util
}  // namespace swarm_teleop
