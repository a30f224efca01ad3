// The main of a one-layer node (attitude_node, position_node, safe_module_node, vp_node): the
// layer's body (nodes/uav_layers.hpp) as its own process. Built once per layer with
// SWARM_TELEOP_NODE_NAME (the default node name) and SWARM_TELEOP_NODE_BODY (its body).
#include "swarm_teleop/ros/node_support.hpp"
#include "uav_layers.hpp"

int main(int argc, char** argv) {
  return swarm_teleop::ros_util::runNode(SWARM_TELEOP_NODE_NAME, swarm_teleop::nodes::SWARM_TELEOP_NODE_BODY, argc, argv);
}
