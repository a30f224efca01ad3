# Experiment 1 of the paper (Section III-D), the SYSTEM part only: what the on-board computers and
# the haptic computer know (config/system_config.hpp; docs/flying_real_vehicles.md). Every flight
# node starts from this file alone; it has no plant, operator or report section. The simulator
# adds config/plant/square_passage.yaml (sim_node --plant, sim_flight.launch plant_file:=...).
# Together the two give exactly config/scenarios/square_passage.yaml (test_system_config checks it).
# Keys: docs/scenarios.md. Frame: NED (x North, y East, z Down), SI units.
name: square_passage
description: "Experiment 1: a 2 m square pushed through a 2.5 m gap in a wall and let go"
duration_s: 30
seed: 1
uavs:
  formation: {type: square, edge_m: 2.0}
  start_ned_m: [-6.0, 0.0, -1.5]   # where the vehicles stand: centroid of the square, 1.5 m up
obstacles:                         # the obstacle map of the potentials (12)
  - {type: wall_with_gap, north_m: 0.0, thickness_m: 0.2, half_length_m: 8.0, height_m: 4.0,
     gap_center_east_m: 0.0, gap_width_m: 2.5}
  - {type: plane, point_ned_m: [0, 0, 0], normal_ned: [0, 0, -1]}    # the floor
vp:
  obstacle_gain: 0.015             # softer wall than the library's 0.02: smoother release at the gap exit
