# Safe Module state (safe_module node, 10 Hz and on every change).
std_msgs/Header header
uint32 id
string mode                        # waiting, pass_through, hover, landing, blind_descent, landed
string reason                      # none, setpoint_stale, setpoint_non_finite, ..., manual
bool motors_enabled
float64 takeover_time              # ROS time of the takeover [s], 0 if none
float64 reaction_time_s            # takeover time - estimated fault time [s]
