# Experiment 2 of the paper (Section III-D): four UAVs in a tetrahedron (1 above 3) are driven
# over an obstacle standing on the ground; the VPs deform the tetrahedron over it by themselves.
name: tetrahedron_ground_obstacle
description: "Experiment 2: a tetrahedron driven over a ground obstacle"
duration_s: 30
seed: 2
uavs:
  formation: {type: tetrahedron, edge_m: 2.0}
  start_ned_m: [-6.0, 0.0, -1.9]    # lower three UAVs 1.5 m above ground
operator:
  script:
    - {t_s: 0.0, target_m: [0.0, 0.0, 0.0]}
    - {t_s: 1.0, target_m: [0.035, 0.0, 0.0], hold: true}
    - {t_s: 20.0, target_m: [0.0, 0.0, 0.0], hold: true}
obstacles:
  - {type: box, center_ned_m: [0.0, 0.0, -0.65], half_extents_m: [0.5, 1.5, 0.65]}   # 1.3 m high
  - {type: plane, point_ned_m: [0, 0, 0], normal_ned: [0, 0, -1]}
report:
  pass_line_north_m: 1.5
