# VP-UAV tracking error of one window, published by viz_node on /viz/tracking at its rate (the
# tracking probe, include/swarm_teleop/adapters/tracking_probe.hpp, docs/ros.md): each
# /uav<i>/odom is paired with the /uav<i>/vp of the nearest header stamp within 10 ms (the
# earlier on a tie), from 1 s after the first odometry of any UAV on. An observer takes the
# maximum over the windows it wants (flight_monitor.py: all, or those before a fault).
std_msgs/Header header     # stamp: when the window closed (ROS time)
time first_odom            # header stamp of the first odometry of any UAV (0: none yet)
float64[] max_error_m      # per UAV (index i - 1): largest |p_vp - p_odom| [m] of the window's pairs (0: none)
uint32[] pairs             # per UAV: pairs in the window
time[] last_odom           # per UAV: header stamp of the window's newest paired odometry (0: none)
uint64 odom_received       # all UAVs, since the start: odometry messages taken
uint64 vp_received         # all UAVs, since the start: VP messages taken
uint64 rejected            # all UAVs, since the start: odometry / VP refused (non-finite, wrong id)
