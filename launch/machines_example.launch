<!-- An example of the <machine> tags of a real team (docs/deployment.md): the ground station
     runs roscore, the master and the viewers; each UAV's on-board computer runs that UAV's
     nodes, started by roslaunch over SSH. Copy it, put in your addresses and user, and pass it:
       roslaunch swarm_teleop sim_flight.launch machines_file:=/path/my_machines.launch uav_machine_prefix:=uav ...
     env-loader: a script on the UAV that sources the install's setup.sh and sets ROS_IP and
     LCM_DEFAULT_URL (docs/deployment.md shows one), then runs its arguments. -->
<launch>
  <machine name="uav1" address="10.0.0.11" user="swarm" env-loader="/opt/swarm_teleop/env.sh" timeout="20"/>
  <machine name="uav2" address="10.0.0.12" user="swarm" env-loader="/opt/swarm_teleop/env.sh" timeout="20"/>
  <machine name="uav3" address="10.0.0.13" user="swarm" env-loader="/opt/swarm_teleop/env.sh" timeout="20"/>
  <machine name="uav4" address="10.0.0.14" user="swarm" env-loader="/opt/swarm_teleop/env.sh" timeout="20"/>
</launch>
