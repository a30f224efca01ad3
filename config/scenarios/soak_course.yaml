# The soak course (make soak, docs/reliability.md "Soak"): the operator pushes the square team
# around a 7 m square circuit, lap after lap, past a pillar in the middle of it. scripts/soak.py
# repeats the lap below (its operator.script) for as long as the soak lasts; this file alone
# flies one lap and a rest. Keys: docs/scenarios.md. Frame: NED (x North, y East, z Down), SI.
name: soak_course
description: "Soak course: the team pushed around a square circuit past a pillar, lap after lap"
duration_s: 46
seed: 7
uavs:
  formation: {type: square, edge_m: 2.0}
  start_ned_m: [0.0, 0.0, -1.5]
operator:
  stiffness_Npm: 150
  damping_Nspm: 4
  # One lap, 44 s: north, east, south, west at 0.6 m/s (device 0.03 m, lambda 20), each leg
  # 10 s of push and 1 s at rest (target 0) between legs.
  script:
    - {t_s: 0.0, target_m: [0.0, 0.0, 0.0]}
    - {t_s: 1.0, target_m: [0.03, 0.0, 0.0], hold: true}
    - {t_s: 11.0, target_m: [0.0, 0.0, 0.0], hold: true}
    - {t_s: 12.0, target_m: [0.0, 0.03, 0.0], hold: true}
    - {t_s: 22.0, target_m: [0.0, 0.0, 0.0], hold: true}
    - {t_s: 23.0, target_m: [-0.03, 0.0, 0.0], hold: true}
    - {t_s: 33.0, target_m: [0.0, 0.0, 0.0], hold: true}
    - {t_s: 34.0, target_m: [0.0, -0.03, 0.0], hold: true}
    - {t_s: 44.0, target_m: [0.0, 0.0, 0.0], hold: true}
obstacles:
  - {type: cylinder, center_ned_m: [3.5, 3.5, 0.0], radius_m: 0.5}   # the pillar in the middle
  - {type: plane, point_ned_m: [0, 0, 0], normal_ned: [0, 0, -1]}    # the floor
