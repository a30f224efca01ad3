# y_i(k): what UAV i sends to the master for eq. (15): its velocity and its VP's obstacle
# action. World frame ENU. Sent by vp_node at 150 Hz when i is in the sensing set.
std_msgs/Header header             # stamp = time of sampling on the UAV
uint32 id                          # 1-based UAV id
uint64 seq                         # per-sender sequence (duplicates / reordering detected)
geometry_msgs/Vector3 velocity     # x_dot_i [m/s]
geometry_msgs/Vector3 obstacle_action  # u^o_i [m/s]
