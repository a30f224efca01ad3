<?xml version="1.0"?>
<package format="3">
  <name>swarm_teleop</name>
  <version>0.1.0</version>
  <description>
    Semiautonomous haptic teleoperation of a team of quadrotors (Lee, Franchi, Son, Ha,
    Buelthoff, Robuffo Giordano, IEEE/ASME T-Mech 2013): virtual points with artificial
    potentials, PSPM-passified haptic feedback, and the UAV inner/outer loop control,
    as ROS 1 nodes over a ROS-free core library, with a Bullet + LCM simulator.
  </description>
  <maintainer email="maintainers@swarm-teleop.org">swarm_teleop maintainers</maintainer>
  <license>BSD-3-Clause</license>

  <buildtool_depend>catkin</buildtool_depend>

  <depend>roscpp</depend>
  <depend>rospy</depend>
  <depend>std_msgs</depend>
  <depend>geometry_msgs</depend>
  <depend>nav_msgs</depend>
  <depend>sensor_msgs</depend>
  <depend>rosgraph_msgs</depend>
  <depend>visualization_msgs</depend>
  <depend>diagnostic_msgs</depend>
  <depend>diagnostic_updater</depend>
  <depend>dynamic_reconfigure</depend>
  <depend>tf2</depend>
  <depend>tf2_ros</depend>
  <depend>tf2_eigen</depend>
  <depend>eigen</depend>
  <depend>lcm</depend>
  <depend>bullet</depend>
  <depend>libosmesa6-dev</depend>
  <depend>libpng-dev</depend>
  <depend>rosbag_storage</depend>
  <depend>yaml-cpp</depend>
  <depend>glib</depend>
  <build_depend>message_generation</build_depend>
  <build_depend>pybind11-dev</build_depend>
  <build_depend>python3-dev</build_depend>
  <exec_depend>python3-numpy</exec_depend>
  <exec_depend>message_runtime</exec_depend>
  <exec_depend>rviz</exec_depend>
  <exec_depend>rosbag</exec_depend>
  <exec_depend>python3-matplotlib</exec_depend>
  <exec_depend>python3-yaml</exec_depend>

  <test_depend>gtest</test_depend>
  <test_depend>rostest</test_depend>
  <test_depend>xvfb</test_depend>
  <test_depend>rt-tests</test_depend>
  <test_depend>python3-pytest</test_depend>
</package>
