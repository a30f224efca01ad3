"""What each fault injected into a ROS flight must produce: the Safe Module's takeover reason and
the bounds on its reaction, as flight_monitor.py judges them (docs/reliability.md, "Faults and
thresholds"). Times in seconds."""

EXPECTED_REASON = {"kill_position": "setpoint_stale", "restart_position": "setpoint_stale",
                   "nan_setpoint": "setpoint_non_finite",
                   "freeze_mocap": "mocap_frozen", "mocap_freeze": "mocap_frozen", "mocap_dropout": "mocap_stale",
                   "mocap_jump": "mocap_jump", "imu_saturation": "imu_stale", "imu_bias": "attitude_mismatch",
                   "rotor_loss": "rotor_fault", "rotor_degrade": "rotor_fault", "imu_loss": "imu_stale",
                   "clock_jump": "clock_jump", "setpoint_rate": "setpoint_rate_low",
                   "setpoint_stall": "setpoint_jitter", "setpoint_tilt": "setpoint_out_of_range"}
# Injected at a simulated time, by sim_node or (the setpoint stream's) setpoint_fault_relay_node:
# the takeover must follow the onset within this [s]. A gyro bias shows slowly: the filter's
# estimate drifts with its own 1 s time constant. The rate and jitter rules judge a window of
# setpoints (0.5 s; the p99 of the gaps), so they need several stalls or a window's worth.
SIM_FAULT_BOUND_S = {"freeze_mocap": 0.2, "mocap_freeze": 0.2, "mocap_dropout": 0.2, "mocap_jump": 0.2,
                     "imu_saturation": 0.2, "imu_bias": 3.0, "rotor_loss": 0.2, "rotor_degrade": 1.0,
                     "imu_loss": 0.2, "clock_jump": 0.2, "setpoint_rate": 1.0, "setpoint_stall": 1.5,
                     "setpoint_tilt": 0.2}
# The Safe Module's own reaction (its detection latency) is bounded by 100 ms, except for the
# rules that judge a window: from the window's (or the first stall's) start, the runner's bounds
# (test_runner_thresholds).
REACTION_BOUND_S = {"setpoint_rate": 0.6, "setpoint_stall": 1.1}
# The reaction measured here, independently of the Safe Module's own report: from the fault's
# effective onset to the takeover's time, held to the rule's bound (its threshold, judged at the
# Safe Module's next 250 Hz step) plus one sample period of the stream the rule watches. The
# onset: the last setpoint the killed position node published (a kill takes effect when its
# stream stops), the NaN setpoint's stamp, or the simulated time at
# which sim_node or the relay injects it. The bounds: the rule's threshold for the timing rules
# (docs/reliability.md, "Faults and thresholds"); for the rules whose detection time depends on
# the physics or on a window of samples (a rotor's residual building up, a gyro bias drifting the
# filter, the rate and jitter windows), the runner's slowest reaction at its three onsets plus 10 %
# for the other phases an onset can have, rounded up to 10 ms (test_runner_thresholds: rotor loss
# 56 ms, degradation 176 ms, gyro bias 1360 ms, rate 336 ms, stalls 284 ms). The period: the
# stream's (setpoints and mocap 120 Hz, the attitude loop's heartbeat 100 Hz, which carries the IMU's age and a lost rotor; a setpoint the
# Safe Module judges as it comes, 0).
SETPOINT_PERIOD_S, HEARTBEAT_PERIOD_S, SAFE_PERIOD_S = 1.0 / 120, 1.0 / 100, 1.0 / 250
INDEPENDENT_BOUND_S = {
    "kill_position": (0.050, SETPOINT_PERIOD_S), "restart_position": (0.050, SETPOINT_PERIOD_S),
    "nan_setpoint": (0.0, 0.0),
    "freeze_mocap": (0.080, SETPOINT_PERIOD_S), "mocap_freeze": (0.080, SETPOINT_PERIOD_S),
    "mocap_dropout": (0.060, SETPOINT_PERIOD_S), "mocap_jump": (0.0, SETPOINT_PERIOD_S),
    "imu_loss": (0.080, HEARTBEAT_PERIOD_S), "imu_saturation": (0.080, HEARTBEAT_PERIOD_S),
    "rotor_loss": (0.070, HEARTBEAT_PERIOD_S), "rotor_degrade": (0.200, HEARTBEAT_PERIOD_S),
    "imu_bias": (1.50, HEARTBEAT_PERIOD_S), "clock_jump": (0.0, 0.0),
    "setpoint_rate": (0.37, SETPOINT_PERIOD_S), "setpoint_stall": (0.32, SETPOINT_PERIOD_S),
    "setpoint_tilt": (0.0, SETPOINT_PERIOD_S)}
# A UAV whose clock stepped back reports its takeover on its own clock (behind simulated time):
# for it the onset is compared with the monitor's own time of receipt of the takeover.
ON_RECEIPT = ("clock_jump",)
# Every bound is compared with a difference of two times of ~10 s held as doubles, so a reaction
# of exactly the bound (a NaN that arrives just after a Safe Module step waits exactly one step,
# 4 ms) reads as 4.000000000001 ms. This allowance of a microsecond absorbs that rounding; it is
# far below the 4 ms of one Safe Module step.
TIME_ROUNDING_S = 1e-6
