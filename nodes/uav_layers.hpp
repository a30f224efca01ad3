// One UAV's four layers (Section III-C, Fig. 5), each the body of a node: it reads its
// parameters from `pnh` (~scenario, ~id, ...), subscribes and advertises on `nh` (the UAV's
// namespace), runs its loop until ROS shuts down, and returns the exit status. `nh` and `pnh`
// must share one callback queue, which the body drains itself (ros_util::drainRos(nh)); that is
// what lets the same body run as its own process (nodes/node_main.cpp, ros_util::runNode) or
// as one thread of the UAV's stack process (nodes/uav_stack_node.cpp, ros_util::runStack).
#pragma once

#include <ros/ros.h>

namespace swarm_teleop {
namespace nodes {

int vpMain(ros::NodeHandle& nh, ros::NodeHandle& pnh);        ///< vp_node: the VP integrator, eqs. (10)-(14), 150 Hz
int positionMain(ros::NodeHandle& nh, ros::NodeHandle& pnh);  ///< position_node: eqs. (7)-(8), 120 Hz
int safeMain(ros::NodeHandle& nh, ros::NodeHandle& pnh);      ///< safe_module: the Safe Module, 250 Hz
int attitudeMain(ros::NodeHandle& nh, ros::NodeHandle& pnh);  ///< attitude_node: filter, eq. (9), mixer, 500 Hz

}  // namespace nodes
}  // namespace swarm_teleop
