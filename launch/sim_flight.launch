<!-- The 4-UAV simulated flight: the Bullet simulator over LCM, the PSPM master and one
     uav.launch per UAV in its own namespace (uavs.launch includes itself N times: no copy-paste).
     roslaunch swarm_teleop sim_flight.launch scenario:=square_passage [num_uavs:=4] [rtf:=1.0]
       [headless:=true] [record:=false] [rviz:=false] [viz:=true] [duration:=0 (run until stopped)]
       [lockstep:=true] [sim_time:=false] [link:=false link_delay_ms:=20 link_jitter_ms:=0 link_loss:=0
        team_link_delay_ms:=20 team_link_loss:=0]
       [uav_stack:=false]
       [operator:=none|joy|script|keyboard (keyboard: in an xterm)]
     lockstep:=true  (the default) lockstep simulated time: sim_node is the only clock, and it steps
                     on only when every loop has done its work for the step (docs/realtime.md
                     "Lockstep"); rtf is then a cap (default 1), the host sets the achieved rtf.
                     lockstep:=false: the wall-clock flight (benchmarks, the real system).
     sim_time:=true  (with lockstep:=false) every node runs on the simulator's clock (/use_sim_time, /clock from
                     sim_clock_node); with rtf:=0.5 a loaded machine gets twice the wall time per
                     simulated second. See docs/ros.md "Simulated time".
     uav_stack:=true each UAV's four layers in one process (uav_stack_node), as on an on-board
                     computer: the same topics, parameters and services, a lighter flight
                     (docs/realtime.md); false: one process per layer (a fault test kills one).
     link:=true      master <-> UAV traffic through link_emulator_node (delay, jitter, loss of
                     Section II-D, the runner's model), to show PSPM under imperfect links, and
                     the team exchange between the vehicles through links of their own
                     (team_link_*, the scenario's team_network section).
     Frames: ENU "world" on every topic and in tf; the paper's NED as the static frame "world_ned". -->
<launch>
  <arg name="lockstep" default="true"/>
  <arg name="scenario" default="square_passage"/>
  <arg name="scenario_file" default="$(find swarm_teleop)/config/scenarios/$(arg scenario).yaml"/>
  <!-- A plant file for sim_node alone (its plant, operator and report sections): then
       scenario_file may be a system-only file, as the on-board computers get it
       (docs/flying_real_vehicles.md). The nodes read only the system part either way. -->
  <arg name="plant_file" default=""/>
  <arg name="plant_args" value="$(eval ('--plant ' + arg('plant_file')) if arg('plant_file') else '')"/>
  <arg name="num_uavs" default="4"/>
  <arg name="rtf" default="1.0"/>
  <arg name="duration" default="0"/>
  <arg name="headless" default="true"/>
  <arg name="record" default="false"/>
  <!-- What the bag holds. Default: what the figures and an rviz replay need (/tf, /tf_static,
       /viz/markers, /master/state, /master/q, /diagnostics, /uav<i>/vp, /uav<i>/odom,
       /uav<i>/safe_status). record_all:=true adds every inner stream of the stack
       (/uav<i>/setpoint, safe_setpoint, feedback, and link/q with the link emulator): twice
       the messages, for debugging a flight. The flight tests record all (docs/ros.md). -->
  <arg name="record_all" default="false"/>
  <!-- One process per UAV (uav_stack_node) instead of one per layer (launch/uav.launch). -->
  <arg name="uav_stack" default="false"/>
  <arg name="bag" default="$(env PWD)/out/flight.bag"/>
  <arg name="rviz" default="false"/>
  <!-- viz_node: the rviz markers (/viz/markers, 10 Hz), also recorded so that a replay needs no node. -->
  <arg name="viz" default="true"/>
  <!-- SCHED_FIFO + mlockall when permitted (root). Wall-clock flight: each loop at its own
       priority above roscpp's transport threads (50). Lockstep: the loops and sim_node at 45,
       below the transport threads, so that a message between layers is delivered before the
       loops run on, and the recorder at 50 with them (round-robin; it must never fall behind); CPU load of
       other programs then cannot delay the flight's messages (docs/realtime.md). -->
  <arg name="realtime" default="true"/>
  <!-- A launch prefix running the recorder at SCHED_RR 50 in a real-time lockstep flight, when
       permitted (else as it is). Round-robin, not FIFO, as flight_monitor: on one core a thread
       of rosbag record at SCHED_FIFO 50 busy-waited for its own other threads, which never ran
       (minutes, at the start of a flight and after the shutdown request; docs/realtime.md). -->
  <arg name="rr50_prefix" value="bash -c 'chrt -r 50 true 2&gt;/dev/null &amp;&amp; exec chrt -r 50 &quot;$0&quot; &quot;$@&quot;; exec &quot;$0&quot; &quot;$@&quot;'"/>
  <arg name="observer_prefix" value="$(eval arg('rr50_prefix') if arg('lockstep') and arg('realtime') else '')"/>
  <env if="$(eval not arg('realtime'))" name="SWARM_TELEOP_NO_RT" value="1"/>
  <arg name="lcm_url" default=""/>
  <!-- required: a dying node ends the flight (false in the fault-injection tests). -->
  <arg name="required" default="true"/>
  <!-- respawn_position: a dead position_node is restarted after 1 s (fault tests, required:=false). -->
  <arg name="respawn_position" default="false"/>
  <!-- Extra sim_node arguments, e.g. the fault injection "-\-freeze-mocap 4:8.0". -->
  <arg name="sim_args" default=""/>
  <!-- The simulator starts after the nodes are up (20 processes take seconds on 2 cores), so that
       simulated time 0 finds every loop running; the Safe Modules wait for their first setpoint. -->
  <arg name="sim_delay" default="$(eval 0 if arg('lockstep') else 5)"/>
  <arg name="truth_out" default="$(env PWD)/out/flight_truth.json"/>

  <!-- Simulated time: sim_node's SIM_CLOCK (1 kHz, every physics step) becomes /clock. Without
       sim_time sim_node sends no SIM_CLOCK (1000 datagrams/s fewer on the device port). -->
  <arg name="sim_time" default="false"/>
  <arg name="use_sim_time" value="$(eval arg('sim_time') or arg('lockstep'))"/>
  <arg name="clock_hz" value="$(eval 1000 if arg('use_sim_time') else 0)"/>
  <param name="/use_sim_time" value="$(arg use_sim_time)"/>
  <node if="$(arg use_sim_time)" pkg="swarm_teleop" type="sim_clock_node" name="sim_clock" output="screen"
        required="$(arg required)">
    <param name="lcm_url" value="$(arg lcm_url)"/>
  </node>

  <!-- The master <-> UAV network (optional): one seeded link per UAV and direction. The three
       args override the scenario's network section (defaults = the runner's defaults). -->
  <arg name="link" default="false"/>
  <arg name="link_delay_ms" default="20"/>
  <arg name="link_jitter_ms" default="0"/>
  <arg name="link_loss" default="0"/>
  <!-- The link between the vehicles (the team exchange: each UAV's VP to the others), its own. -->
  <arg name="team_link_delay_ms" default="20"/>
  <arg name="team_link_loss" default="0"/>
  <node if="$(arg link)" pkg="swarm_teleop" type="link_emulator_node" name="link" output="screen"
        required="$(arg required)">
    <param name="scenario" value="$(arg scenario_file)"/>
    <param name="realtime" value="$(arg realtime)"/>
    <param name="lockstep" value="$(arg lockstep)"/>
    <param name="lcm_url" value="$(arg lcm_url)"/>
    <remap if="$(arg lockstep)" from="/clock" to="/lockstep/unused_clock"/>
    <rosparam param="set" subst_value="true">["network.delay_ms=$(arg link_delay_ms)", "network.jitter_ms=$(arg link_jitter_ms)", "network.loss=$(arg link_loss)", "team_network.delay_ms=$(arg team_link_delay_ms)", "team_network.loss=$(arg team_link_loss)"]</rosparam>
  </node>

  <!-- The hardware stand-in: Bullet world, sensors, the Omega.3 and the operator's hand.
       Lockstep participants: one per loop = the master, 4 per UAV (VP, position, Safe Module,
       attitude), the link emulator, and record_gate (which holds t = 0 until the recorder
       records every topic). -->
  <!-- The monitor whose figures must cover the whole flight: flight_monitor (monitor:=true), or
       a rostest's test node (the test files pass its name). -->
  <arg name="monitor" default="false"/>
  <arg name="monitor_node" default="$(eval '/flight_monitor' if arg('monitor') else '')"/>
  <!-- Where the monitor reads the VP-UAV tracking error: viz_node's tracking probe (C++, in the
       node that reads /uav<i>/vp and /uav<i>/odom anyway), or "" for the monitor to read those
       streams itself (without viz). A test file passes the same to its test node. -->
  <arg name="monitor_tracking" default="$(eval '/viz/tracking' if arg('viz') else '')"/>
  <arg name="gate" value="$(eval arg('lockstep') and (arg('record') or arg('monitor_node') != ''))"/>
  <arg name="participants" value="$(eval 1 + 4 * int(arg('num_uavs')) + (1 if arg('link') else 0) + (1 if arg('gate') else 0))"/>
  <arg name="lockstep_args" value="$(eval ('--lockstep %d' % int(arg('participants'))) if arg('lockstep') else '')"/>
  <arg name="realtime_args" value="$(eval '' if arg('realtime') else '--no-realtime')"/>
  <node pkg="swarm_teleop" type="sim_node" name="sim" output="screen" required="$(arg required)"
        launch-prefix="bash -c 'sleep $(arg sim_delay); exec &quot;$0&quot; &quot;$@&quot;'"
        args="--scenario $(arg scenario_file) $(arg plant_args) --rtf $(arg rtf) --duration $(arg duration) --stats-period 5 --truth-out $(arg truth_out) --clock-hz $(arg clock_hz) $(arg lockstep_args) $(arg realtime_args) $(arg sim_args)"/>

  <!-- The master (2.5 kHz PSPM loop). -->
  <node pkg="swarm_teleop" type="pspm_master_node" name="master" output="screen" required="$(arg required)">
    <param name="scenario" value="$(arg scenario_file)"/>
    <param name="realtime" value="$(arg realtime)"/>
    <param name="lockstep" value="$(arg lockstep)"/>
    <remap if="$(arg lockstep)" from="/clock" to="/lockstep/unused_clock"/>
    <param name="lcm_url" value="$(arg lcm_url)"/>
  </node>

  <!-- Where the UAVs' nodes run (docs/deployment.md):
       launch_uavs:=true (default) from here: on this host, or with uav_machine_prefix:=uav on
         the roslaunch machines uav1 ... uavN (SSH), which machines_file defines (a launch file of
         <machine> tags: launch/machines_example.launch);
       launch_uavs:=false each UAV host starts its own (roslaunch swarm_teleop uav.launch id:=i
         ... there, as the multi-host test bed does); sim_node still counts their participants. -->
  <arg name="launch_uavs" default="true"/>
  <!-- setpoint_fault_uavs: ids (e.g. "2 3") whose position-node setpoints reach their Safe Module
       through setpoint_fault_relay_node, with the faults of its ~faults parameter
       (/uav<i>/setpoint_fault_relay/faults; test_ros_flight_faults_setpoint). -->
  <arg name="setpoint_fault_uavs" default=""/>
  <arg name="uav_machine_prefix" default=""/>
  <arg name="machines_file" default=""/>
  <include if="$(eval arg('machines_file') != '')" file="$(arg machines_file)"/>
  <include if="$(arg launch_uavs)" file="$(find swarm_teleop)/launch/uavs.launch">
    <arg name="id" value="$(arg num_uavs)"/>
    <arg name="scenario_file" value="$(arg scenario_file)"/>
    <arg name="realtime" value="$(arg realtime)"/>
    <arg name="lcm_url" value="$(arg lcm_url)"/>
    <arg name="required" value="$(arg required)"/>
    <arg name="link" value="$(arg link)"/>
    <arg name="lockstep" value="$(arg lockstep)"/>
    <arg name="uav_stack" value="$(arg uav_stack)"/>
    <arg name="respawn_position" value="$(arg respawn_position)"/>
    <arg name="machine_prefix" value="$(arg uav_machine_prefix)"/>
    <arg name="setpoint_fault_uavs" value="$(arg setpoint_fault_uavs)"/>
  </include>

  <!-- Fly it yourself (docs/operator.md): operator:=joy (a joystick driver publishing
       sensor_msgs/Joy on /joy) or operator:=script operator_script:='0:0,0,0;2:0.03,0,0;...'.
       The keyboard needs a terminal of its own: rosrun swarm_teleop operator_node. -->
  <arg name="operator" default="none"/>
  <arg name="operator_script" default=""/>
  <node if="$(eval arg('operator') in ('joy', 'script', 'keyboard'))" pkg="swarm_teleop" type="operator_node"
        name="operator" output="screen" launch-prefix="$(eval 'xterm -e' if arg('operator') == 'keyboard' else '')">
    <param name="input" value="$(arg operator)"/>
    <param name="scenario" value="$(arg scenario_file)"/>
    <param name="lcm_url" value="$(arg lcm_url)"/>
    <param if="$(eval arg('operator') == 'script')" name="script" value="$(arg operator_script)"/>
  </node>

  <!-- The paper's NED frame, for whoever wants to read the core's numbers in rviz. -->
  <node pkg="swarm_teleop" type="world_frames.py" name="world_frames"/>

  <!-- The rviz view: markers built from the topics and the scenario (not real-time, 20 Hz). -->
  <node if="$(arg viz)" pkg="swarm_teleop" type="viz_node" name="viz" output="screen">
    <param name="scenario" value="$(arg scenario_file)"/>
    <!-- 10 Hz and 60-point trails keep the recorded markers near 0.3 MB/s (20 Hz x 200 points
         was 2 MB/s, a load the 2-core machine felt during the flight). -->
    <param name="rate_hz" value="10"/>
    <param name="trail_length" value="60"/>
  </node>

  <!-- The recorded topics by name (not by regex: rosbag discovers regex topics on a ROS-time
       timer, which stands still while the flight waits for it). -->
  <arg name="record_uav_topics" value="$(eval 'vp odom safe_status' + (' setpoint safe_setpoint feedback' + (' link/q' if arg('link') else '') if arg('record_all') else ''))"/>
  <arg name="record_uav_list" value="$(eval (lambda n, ts: ' '.join('/uav%d/%s' % (i, t) for i in range(1, n + 1) for t in ts))(int(arg('num_uavs')), arg('record_uav_topics').split()))"/>
  <node if="$(arg record)" pkg="rosbag" type="record" name="record" output="screen" launch-prefix="$(arg observer_prefix)"
        args="-O $(arg bag) /tf /tf_static /master/state /master/q /diagnostics /viz/markers $(arg record_uav_list)"/>
  <!-- Lockstep: the flight goes on from its first step only once the recorder records every
       topic and the monitor watches (a bag and figures that start with the flight). -->
  <node if="$(arg gate)" pkg="swarm_teleop" type="record_gate_node" name="record_gate" output="screen">
    <param name="lockstep" value="true"/>
    <param name="lcm_url" value="$(arg lcm_url)"/>
    <param name="recorder" value="$(eval '/record' if arg('record') else '')"/>
    <param name="monitor" value="$(arg monitor_node)"/>
    <param name="monitor_tracking" value="$(arg monitor_tracking)"/>
    <param name="probe" value="$(eval '/viz' if arg('monitor_tracking') else '')"/>
    <param name="num_uavs" value="$(arg num_uavs)"/>
    <rosparam param="topics" subst_value="true">$(eval str(['/tf', '/master/state', '/master/q', '/diagnostics'] + (['/viz/markers'] if arg('viz') else [])))</rosparam>
    <rosparam param="uav_topics" subst_value="true">$(eval str(arg('record_uav_topics').split()))</rosparam>
    <remap from="/clock" to="/lockstep/unused_clock"/>
  </node>

  <!-- The observer of make demo: judges the flight from its topics and the simulator's ground
       truth, prints the summary; when it ends the flight ends. -->
  <arg name="report" default="$(env PWD)/out/flight_report.json"/>
  <node if="$(arg monitor)" pkg="swarm_teleop" type="flight_monitor.py" name="flight_monitor" output="screen"
        required="true">
    <param name="truth_file" value="$(arg truth_out)"/>
    <param name="report" value="$(arg report)"/>
    <param name="fault_after_s" value="0"/>
    <param name="tracking_topic" value="$(arg monitor_tracking)"/>
    <!-- The recorder the monitor stops, and whose bag it waits for, before the flight ends. -->
    <param name="recorder" value="$(eval '/record' if arg('record') else '')"/>
    <param name="bag" value="$(eval arg('bag') if arg('record') else '')"/>
    <!-- Wall seconds for the whole flight. In lockstep the host sets the pace: allow down to
         rtf 0.1 (a stall of simulated time fails sooner, after ~stall_timeout_s = 60 s). -->
    <param name="timeout_s" value="$(eval float(arg('duration')) / min(float(arg('rtf')), 0.1 if arg('lockstep') else float(arg('rtf'))) + 120)"/>
  </node>

  <node if="$(arg rviz)" pkg="rviz" type="rviz" name="rviz" args="-d $(find swarm_teleop)/config/swarm_teleop.rviz"/>
</launch>
