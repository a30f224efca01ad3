# q(k): the master device position sent to the control set (eq. (14)), in the world frame ENU
# (the device frame is mapped x -> North, y -> East, z -> Down, then to ENU). 150 Hz.
std_msgs/Header header             # stamp = t_k on the master
uint64 seq
geometry_msgs/Vector3 q            # [m]
int32[] control                    # N_t: 1-based ids that apply u_t (eq. (14)); the others use q = 0
int32[] sensing                    # N_s: 1-based ids that send y_i
