<!-- One UAV's layers in namespace uav<id> (Section III-C, Fig. 5):
     vp_node (150 Hz) -> position_node (120 Hz) -> safe_module_node -> attitude_node (500 Hz),
     one process each, or with uav_stack:=true all four in one process (uav_stack_node "stack"), with
     each layer's parameters, topics and services where they are as a node of its own. -->
<launch>
  <arg name="id"/>
  <arg name="scenario_file"/>
  <arg name="realtime" default="true"/>
  <arg name="lcm_url" default=""/>
  <arg name="required" default="true"/>
  <!-- link: the traffic between computers goes through link_emulator_node (sim_flight.launch
       link:=true): q(k) comes from /uav<id>/link/q, y_i goes out on feedback_tx, and the other
       UAVs' VPs come from /uav<j>/link/vp. -->
  <arg name="link" default="false"/>
  <!-- lockstep: every loop on sim_node's lockstep clock (LCM), not on /clock (remapped away). -->
  <arg name="lockstep" default="false"/>
  <arg name="uav_stack" default="false"/>
  <!-- respawn_position: roslaunch restarts a dead position_node after 1 s (the restart fault of
       the fault flight; with required:=false only: roslaunch refuses both). -->
  <arg name="respawn_position" default="false"/>
  <!-- machine: the roslaunch <machine> that runs this UAV's nodes ("" = this host). On a real
       team each UAV's on-board computer is one (docs/deployment.md); sim_flight.launch passes
       uav_machine_prefix + id. -->
  <arg name="machine" default=""/>
  <!-- setpoint_faults: the position node's setpoints reach the Safe Module through
       setpoint_fault_relay_node (a test tool: the faults of the setpoint stream, its ~faults param,
       docs/ros.md "Tests"). One process per layer only. -->
  <arg name="setpoint_faults" default="false"/>
  <group ns="uav$(arg id)">
    <remap if="$(arg lockstep)" from="/clock" to="/lockstep/unused_clock"/>
    <!-- Each layer's private parameters (uav<id>/<layer>/...), the same for both forms. -->
    <param name="vp_node/scenario" value="$(arg scenario_file)"/>
    <param name="vp_node/id" value="$(arg id)"/>
    <param name="vp_node/realtime" value="$(arg realtime)"/>
    <param name="vp_node/lcm_url" value="$(arg lcm_url)"/>
    <param name="vp_node/lockstep" value="$(arg lockstep)"/>
    <!-- The team exchange: the other UAVs' VPs, on their vp topics, or through the link emulator. -->
    <param name="vp_node/team_topic" value="$(eval 'link/vp' if arg('link') else 'vp')"/>
    <param name="position_node/scenario" value="$(arg scenario_file)"/>
    <param name="position_node/id" value="$(arg id)"/>
    <param name="position_node/realtime" value="$(arg realtime)"/>
    <param name="position_node/lcm_url" value="$(arg lcm_url)"/>
    <param name="position_node/lockstep" value="$(arg lockstep)"/>
    <param name="safe_module_node/scenario" value="$(arg scenario_file)"/>
    <param name="safe_module_node/id" value="$(arg id)"/>
    <param name="safe_module_node/realtime" value="$(arg realtime)"/>
    <param name="safe_module_node/lcm_url" value="$(arg lcm_url)"/>
    <param name="safe_module_node/lockstep" value="$(arg lockstep)"/>
    <param name="attitude_node/scenario" value="$(arg scenario_file)"/>
    <param name="attitude_node/id" value="$(arg id)"/>
    <param name="attitude_node/realtime" value="$(arg realtime)"/>
    <param name="attitude_node/lcm_url" value="$(arg lcm_url)"/>
    <param name="attitude_node/lockstep" value="$(arg lockstep)"/>
    <!-- The link emulator's side: q(k) from /uav<id>/link/q, y_i out on feedback_tx. -->
    <remap if="$(arg link)" from="/master/q" to="/uav$(arg id)/link/q"/>
    <remap if="$(arg link)" from="feedback" to="feedback_tx"/>
    <group unless="$(arg uav_stack)">
      <node pkg="swarm_teleop" type="vp_node" name="vp_node" output="screen" required="$(arg required)" machine="$(arg machine)"/>
      <node pkg="swarm_teleop" type="position_node" name="position_node" output="screen" required="$(arg required)"
            respawn="$(arg respawn_position)" respawn_delay="1" machine="$(arg machine)">
        <remap if="$(arg setpoint_faults)" from="setpoint" to="setpoint_raw"/>
      </node>
      <node if="$(arg setpoint_faults)" pkg="swarm_teleop" type="setpoint_fault_relay_node" name="setpoint_fault_relay"
            output="screen" required="$(arg required)" machine="$(arg machine)">
        <!-- Not a lockstep participant: it acts on ROS time, the simulated /clock. -->
        <remap from="/clock" to="/clock"/>
        <param name="scenario" value="$(arg scenario_file)"/>
        <param name="id" value="$(arg id)"/>
      </node>
      <node pkg="swarm_teleop" type="safe_module_node" name="safe_module_node" output="screen" required="$(arg required)"
            machine="$(arg machine)"/>
      <node pkg="swarm_teleop" type="attitude_node" name="attitude_node" output="screen" required="$(arg required)"
            machine="$(arg machine)"/>
    </group>
    <node if="$(arg uav_stack)" pkg="swarm_teleop" type="uav_stack_node" name="stack" output="screen" required="$(arg required)"
          machine="$(arg machine)"/>
  </group>
</launch>
