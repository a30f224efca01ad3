// uav_stack_node (per UAV): the UAV's four layers (nodes/uav_layers.hpp) in one process, each in
// a thread of its own at its own priority, as on the real system's on-board computer:
//   vp_node (150 Hz) -> position_node (120 Hz) -> safe_module_node (250 Hz) -> attitude_node (500 Hz).
// Every topic, parameter, service and diagnostic is where it is with one process per layer
// (uav<i>/vp_node/..., uav<i>/position_node/..., uav<i>/safe_module_node/..., uav<i>/attitude_node/...),
// so launch/uav.launch switches between the two with one argument (uav_stack:=true). What changes is
// the cost: the layers' messages to each other stay in the process (no socket, no transport
// thread) and one roscpp runtime serves the four loops. docs/realtime.md has the figures.
// A layer that fails stops the whole stack (one unit, like the on-board computer); a fault
// injection that kills one layer's process (rosnode kill .../position_node) needs the
// one-process-per-layer form.
#include "swarm_teleop/ros/node_support.hpp"
#include "uav_layers.hpp"

int main(int argc, char** argv) {
  namespace sn = swarm_teleop::nodes;
  return swarm_teleop::ros_util::runStack(
      "stack", {{"vp_node", sn::vpMain}, {"position_node", sn::positionMain}, {"safe_module_node", sn::safeMain},
                {"attitude_node", sn::attitudeMain}},
      argc, argv);
}
