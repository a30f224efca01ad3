# Experiment 1 of the paper (Section III-D, Figs. 6-9): four UAVs in a 2 m square (graph K4)
# are pushed by the operator through a 2.5 m gap in a wall, then let go; the square deforms to
# pass and restores itself afterwards. N_t = N_s = all, K_f = 0 (as in the paper).
# Keys: docs/scenarios.md. Frame: NED (x North, y East, z Down), SI units.
name: square_passage
description: "Experiment 1: a 2 m square pushed through a 2.5 m gap in a wall and let go"
duration_s: 30
seed: 1
uavs:
  formation: {type: square, edge_m: 2.0}
  start_ned_m: [-6.0, 0.0, -1.5]   # centroid of the square, 1.5 m above ground
operator:                          # push North (device +x) from t = 1 s to 18 s, then let go
  stiffness_Npm: 150
  damping_Nspm: 4
  script:
    - {t_s: 0.0, target_m: [0.0, 0.0, 0.0]}
    - {t_s: 1.0, target_m: [0.035, 0.0, 0.0], hold: true}
    - {t_s: 18.0, target_m: [0.0, 0.0, 0.0], hold: true}
obstacles:
  - {type: wall_with_gap, north_m: 0.0, thickness_m: 0.2, half_length_m: 8.0, height_m: 4.0,
     gap_center_east_m: 0.0, gap_width_m: 2.5}
  - {type: plane, point_ned_m: [0, 0, 0], normal_ned: [0, 0, -1]}    # the floor
report:
  pass_line_north_m: 0.6           # wall's far face (0.1 m) + half a metre
vp:
  obstacle_gain: 0.015             # softer wall than the library's 0.02: smoother release at the gap exit
