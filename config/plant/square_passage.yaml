# Experiment 1 of the paper (Section III-D), the SIMULATOR's part: the simulated operator and the
# runner's report (the plant itself takes its defaults: bodies, sensor noise, no wind). Added to
# config/system/square_passage.yaml by sim_node --plant / scenario_runner --plant.
operator:                          # push North (device +x) from t = 1 s to 18 s, then let go
  stiffness_Npm: 150
  damping_Nspm: 4
  script:
    - {t_s: 0.0, target_m: [0.0, 0.0, 0.0]}
    - {t_s: 1.0, target_m: [0.035, 0.0, 0.0], hold: true}
    - {t_s: 18.0, target_m: [0.0, 0.0, 0.0], hold: true}
report:
  pass_line_north_m: 0.6           # wall's far face (0.1 m) + half a metre
