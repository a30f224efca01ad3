# The master side for recording and rviz (pspm_master_node, 150 Hz). Device frame mapped to the
# world and given in ENU like every topic.
std_msgs/Header header
geometry_msgs/Vector3 q            # device tip [m]
geometry_msgs/Vector3 q_dot        # [m/s]
geometry_msgs/Vector3 tau          # control force of eq. (16) [N]
geometry_msgs/Vector3 f_human      # human force (from the device driver; simulation truth) [N]
geometry_msgs/Vector3 y            # last y(k) received (eq. (15)) [m]
geometry_msgs/Vector3 ybar         # PSPM output ybar(k) [m]
float64 energy_J                   # reservoir E(k) [J]
float64 energy_in_J                # int f^T q_dot dt [J]
uint64 passthrough                 # PSPM updates passed through
uint64 modulated                   # PSPM updates modulated
