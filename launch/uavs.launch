<!-- UAVs id, id-1, ..., 1: one uav.launch each, by recursion (N UAVs are data, not copies). -->
<launch>
  <arg name="id"/>
  <arg name="scenario_file"/>
  <arg name="realtime" default="true"/>
  <arg name="lcm_url" default=""/>
  <arg name="required" default="true"/>
  <arg name="link" default="false"/>
  <arg name="lockstep" default="false"/>
  <arg name="uav_stack" default="false"/>
  <arg name="respawn_position" default="false"/>
  <!-- machine_prefix: UAV i's nodes run on the roslaunch machine machine_prefix + i ("" = here). -->
  <arg name="machine_prefix" default=""/>
  <!-- setpoint_fault_uavs: ids (space-separated) whose setpoints go through setpoint_fault_relay_node. -->
  <arg name="setpoint_fault_uavs" default=""/>
  <include file="$(find swarm_teleop)/launch/uav.launch">
    <arg name="id" value="$(arg id)"/>
    <arg name="scenario_file" value="$(arg scenario_file)"/>
    <arg name="realtime" value="$(arg realtime)"/>
    <arg name="lcm_url" value="$(arg lcm_url)"/>
    <arg name="required" value="$(arg required)"/>
    <arg name="link" value="$(arg link)"/>
    <arg name="lockstep" value="$(arg lockstep)"/>
    <arg name="uav_stack" value="$(arg uav_stack)"/>
    <arg name="respawn_position" value="$(arg respawn_position)"/>
    <arg name="setpoint_faults" value="$(eval str(arg('id')) in arg('setpoint_fault_uavs').split())"/>
    <arg name="machine" value="$(eval (arg('machine_prefix') + str(arg('id'))) if arg('machine_prefix') else '')"/>
  </include>
  <include if="$(eval arg('id') > 1)" file="$(find swarm_teleop)/launch/uavs.launch">
    <arg name="id" value="$(eval arg('id') - 1)"/>
    <arg name="scenario_file" value="$(arg scenario_file)"/>
    <arg name="realtime" value="$(arg realtime)"/>
    <arg name="lcm_url" value="$(arg lcm_url)"/>
    <arg name="required" value="$(arg required)"/>
    <arg name="link" value="$(arg link)"/>
    <arg name="lockstep" value="$(arg lockstep)"/>
    <arg name="uav_stack" value="$(arg uav_stack)"/>
    <arg name="respawn_position" value="$(arg respawn_position)"/>
    <arg name="machine_prefix" value="$(arg machine_prefix)"/>
    <arg name="setpoint_fault_uavs" value="$(arg setpoint_fault_uavs)"/>
  </include>
</launch>
