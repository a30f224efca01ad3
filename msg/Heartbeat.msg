# Health heartbeat of a loop (attitude_node -> safe_module): 50 Hz.
std_msgs/Header header
uint32 id
bool imu_fresh                     # an IMU sample arrived within the IMU timeout
float64 imu_age_s                  # age of the newest IMU sample [s]
float64 loop_rate_hz               # achieved rate of the loop
bool rotor_fault                   # the lost-rotor detector fired (latched): the motors are off
