# Thrust and attitude setpoint of eqs. (7)-(8) for the attitude loop (9), from position_node
# (topic "setpoint") and, after the Safe Module, on "safe_setpoint".
# Attitude of the body FLU frame in the world ENU frame (REP-103), as ZYX roll, pitch, yaw.
std_msgs/Header header
float64 thrust_N                   # collective thrust rho [N], >= 0
float64 roll_rad
float64 pitch_rad
float64 yaw_rad
bool motors_enabled                # false: the attitude loop commands zero rotor force
