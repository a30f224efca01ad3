# Scale: a grid formation whose size follows uavs.count (sparse graph: grid neighbours only),
# pushed North in free space. For benchmarks: --set uavs.count=256 --log-rate 0.
name: swarm
description: "A grid swarm of uavs.count UAVs (sparse graph) pushed in free space"
duration_s: 10
seed: 5
uavs:
  count: 16
  formation: {type: grid, spacing_m: 2.0}
  start_ned_m: [0.0, 0.0, -3.0]
operator:
  script:
    - {t_s: 0.0, target_m: [0.0, 0.0, 0.0]}
    - {t_s: 1.0, target_m: [0.02, 0.0, 0.0]}
