# The case eq. (11) alone does not cover (the Monte Carlo campaign's seed 76, made smaller): a
# ring of 8 pushed by the operator into the wall beside its gap, and held there. The ring folds
# against the wall and UAVs that are not neighbours on G (the ring's graph links each UAV to its
# first and second neighbours only) close in on each other. With the proximity term (10') between
# every pair within range they stay more than 1 m apart; with vp.proximity=false (the paper's VP
# layer) three of them touch and two Safe Modules cut their motors (docs/reliability.md).
name: ring_into_wall
description: "A ring of 8 pushed into the wall beside the gap: pairs not in G close in, (10') keeps them apart"
duration_s: 20
seed: 76
uavs:
  count: 8
  formation: {type: ring, spacing_m: 1.8}
  start_ned_m: [-7.0, 0.0, -2.0]
  yaw_deg: 20
vp:
  separation_distance_m: 5.76   # the ring's second neighbours are 3.5 m apart: 3.2 x spacing
obstacles:
  - {type: plane, point_ned_m: [0, 0, 0], normal_ned: [0, 0, -1]}
  - {type: wall_with_gap, north_m: 0.0, thickness_m: 0.2, half_length_m: 12.0, height_m: 5.0,
     gap_center_east_m: 6.0, gap_width_m: 4.0}
operator:
  script:
    - {t_s: 0.0, target_m: [0, 0, 0]}
    - {t_s: 1.0, target_m: [0.055, -0.03, 0], hold: true}   # North into the wall, West of the gap
report: {pass_line_north_m: 0.6}
