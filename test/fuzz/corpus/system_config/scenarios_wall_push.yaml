# Theorem 1, point 2b: the team is pushed against a wall until it stops (x_dot -> 0); then the
# device position and the human force satisfy (21) and (22) with the obstacle actions u^o_i.
name: wall_push
description: "Theorem 1 (2b): the team pushed against a wall until it stops, steady states (21) and (22)"
duration_s: 25
seed: 4
uavs:
  formation: {type: square, edge_m: 2.0}
  start_ned_m: [-3.0, 0.0, -1.5]
sets: {control: all, sensing: all}
pspm: {K_f: 20}
operator:
  script:
    - {t_s: 0.0, target_m: [0.0, 0.0, 0.0]}
    - {t_s: 1.0, target_m: [0.03, 0.0, 0.0]}
obstacles:
  - {type: box, center_ned_m: [0.0, 0.0, -2.0], half_extents_m: [0.1, 8.0, 2.0]}   # solid wall
report:
  steady_from_s: 15.0
