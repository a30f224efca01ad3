# State of one virtual point (VP), eq. (10), published by vp_node at 150 Hz.
# World frame ENU (header.frame_id = "world", REP-103); the core computes in NED and the
# adapter converts (src/adapters/ros_conversions.cpp, the one conversion place).
std_msgs/Header header
uint32 id                          # 1-based UAV id
uint64 seq                         # 1, 2, ... per VP step
geometry_msgs/Point position       # p_i [m]
geometry_msgs/Vector3 velocity     # p_dot_i [m/s]
geometry_msgs/Vector3 acceleration # smoothed p_ddot_i [m/s^2] (feed-forward of eq. (7))
geometry_msgs/Vector3 u_t          # teleoperation action, eq. (14) [m/s]
geometry_msgs/Vector3 u_c          # inter-VP action, eq. (11) [m/s]
geometry_msgs/Vector3 u_o          # obstacle action, eq. (12) [m/s]
