<!-- One UAV's layers in namespace uav<id> (Section III-C, Fig. 5):
     vp_node (150 Hz) -> position_node (120 Hz) -> safe_module -> attitude_node (500 Hz). -->
<launch>
  <arg name="id"/>
  <arg name="scenario_file"/>
  <arg name="realtime" default="true"/>
  <arg name="lcm_url" default=""/>
  <arg name="required" default="true"/>
  <!-- link: the master <-> UAV traffic goes through link_emulator_node (sim_flight.launch link:=true):
       q(k) comes from /uav<id>/link/q, y_i goes out on feedback_tx. -->
  <arg name="link" default="false"/>
  <!-- lockstep: every loop on sim_node's lockstep clock (LCM), not on /clock (remapped away). -->
  <arg name="lockstep" default="false"/>
  <group ns="uav$(arg id)">
    <remap if="$(arg lockstep)" from="/clock" to="/lockstep/unused_clock"/>
    <param name="vp_node/lockstep" value="$(arg lockstep)"/>
    <param name="position_node/lockstep" value="$(arg lockstep)"/>
    <param name="safe_module/lockstep" value="$(arg lockstep)"/>
    <param name="attitude_node/lockstep" value="$(arg lockstep)"/>
    <node pkg="swarm_teleop" type="vp_node" name="vp_node" output="screen" required="$(arg required)">
      <param name="scenario" value="$(arg scenario_file)"/>
      <param name="id" value="$(arg id)"/>
      <param name="realtime" value="$(arg realtime)"/>
      <remap if="$(arg link)" from="/master/q" to="/uav$(arg id)/link/q"/>
      <remap if="$(arg link)" from="feedback" to="feedback_tx"/>
      <param name="lcm_url" value="$(arg lcm_url)"/>
    </node>
    <node pkg="swarm_teleop" type="position_node" name="position_node" output="screen" required="$(arg required)">
      <param name="scenario" value="$(arg scenario_file)"/>
      <param name="id" value="$(arg id)"/>
      <param name="realtime" value="$(arg realtime)"/>
      <param name="lcm_url" value="$(arg lcm_url)"/>
    </node>
    <node pkg="swarm_teleop" type="safe_module_node" name="safe_module" output="screen" required="$(arg required)">
      <param name="scenario" value="$(arg scenario_file)"/>
      <param name="id" value="$(arg id)"/>
      <param name="realtime" value="$(arg realtime)"/>
      <param name="lcm_url" value="$(arg lcm_url)"/>
    </node>
    <node pkg="swarm_teleop" type="attitude_node" name="attitude_node" output="screen" required="$(arg required)">
      <param name="scenario" value="$(arg scenario_file)"/>
      <param name="id" value="$(arg id)"/>
      <param name="realtime" value="$(arg realtime)"/>
      <param name="lcm_url" value="$(arg lcm_url)"/>
    </node>
  </group>
</launch>
