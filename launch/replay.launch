<!-- Replay of a recorded flight (scripts/flight.sh -\-record, sim_flight.launch record:=true) into
     rviz: rosbag play -\-clock BAG with /use_sim_time, rviz with config/swarm_teleop.rviz.
     The markers (/viz/markers) and tf are in the bag, so no viz_node (nor any flight node) runs.
       roslaunch swarm_teleop replay.launch [bag:=out/flight/flight.bag] [rviz:=true] [loop:=false]
         [rate:=1.0] [start:=0] [delay:=2]
     rviz ends the replay when it is closed; without rviz the replay ends with the bag (loop:=false). -->
<launch>
  <arg name="bag" default="$(env PWD)/out/flight/flight.bag"/>
  <arg name="rviz" default="true"/>
  <arg name="loop" default="false"/>
  <arg name="rate" default="1.0"/>
  <!-- seconds into the bag to start from -->
  <arg name="start" default="0"/>
  <!-- seconds between advertising and playing, so that rviz has subscribed -->
  <arg name="delay" default="2"/>

  <!-- Every node of the replay (rviz) runs on the bag's /clock. -->
  <param name="/use_sim_time" value="true"/>

  <node if="$(arg loop)" pkg="rosbag" type="play" name="play" output="screen"
        args="--clock --loop -d $(arg delay) -r $(arg rate) -s $(arg start) $(arg bag)"/>
  <node unless="$(arg loop)" pkg="rosbag" type="play" name="play" output="screen"
        required="$(eval not arg('rviz'))"
        args="--clock -d $(arg delay) -r $(arg rate) -s $(arg start) $(arg bag)"/>

  <node if="$(arg rviz)" pkg="rviz" type="rviz" name="rviz" required="true"
        args="-d $(find swarm_teleop)/config/swarm_teleop.rviz"/>
</launch>
