# Health heartbeat of a loop (attitude_node -> safe_module): 50 Hz.
std_msgs/Header header
uint32 id
bool imu_fresh                     # an IMU sample arrived within the IMU timeout
float64 imu_age_s                  # age of the newest IMU sample [s]
float64 loop_rate_hz               # achieved rate of the loop
bool rotor_fault                   # the lost-rotor detector fired (latched): the motors are off
float64 roll_rad                   # the attitude loop's estimate, ENU/FLU (REP-103), when imu_fresh
float64 pitch_rad                  #   (the Safe Module's attitude_mismatch rule compares it with the mocap)
