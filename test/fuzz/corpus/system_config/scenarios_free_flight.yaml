# Theorem 1, point 2a: a constant push in free space. At steady state (q_dot, q_ddot -> 0,
# x -> p) the device position and the human force satisfy (19) and (20). A control set smaller
# than the sensing set and K_f != 0 make both sides of (20) non-zero.
name: free_flight
description: "Theorem 1 (2a): constant push in free space, steady states (19) and (20)"
duration_s: 25
seed: 3
uavs:
  formation: {type: square, edge_m: 2.0}
  start_ned_m: [0.0, 0.0, -2.0]
sets: {control: [1, 2], sensing: all}
pspm: {K_f: 20}
operator:
  script:
    - {t_s: 0.0, target_m: [0.0, 0.0, 0.0]}
    - {t_s: 1.0, target_m: [0.04, 0.02, 0.0]}
    - {t_s: 3.0, target_m: [0.04, 0.02, 0.0]}
report:
  steady_from_s: 15.0
