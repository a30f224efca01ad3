#!/usr/bin/env python3
"""Experiment 1 flown from Python: a scripted operator at the simulated haptic device pushes the
2 m square of four UAVs through the 2.5 m gap of a wall, steering towards the gap, and lets the
device come back to rest once the team is through (docs/python.md).

    . install/setup.sh
    python3 python/examples/fly_experiment1.py [--out DIR] [--seed N]

Every 20 ms (50 Hz) it reads the State and sets the hand's target; the whole stack (sensors,
filters, the three control layers, the Safe Module, PSPM) flies in between. It prints the
figures of the flight and writes DIR/python_experiment1.png (top view of the tracks and the
wall; the device and the energy reservoir over time) and DIR/summary.json.
"""
import argparse
import json
import os
import sys

import numpy as np

import swarm_teleop
import swarm_teleop.envs

PUSH_M = 0.035          # the hand's target North while pushing [m], device frame
STEER_GAIN = 0.004      # East target per metre of the centroid's offset from the gap [m/m]
STEER_MAX_M = 0.02      # at most [m]
THROUGH_MARGIN_M = 1.0  # let go this far past the pass line [m]


def operator(state, gap_east_m, line_north_m):
    """The hand's target [m], device frame, from what the operator sees of the team."""
    c = state.centroid_ned_m
    if state.min_north_m > line_north_m + THROUGH_MARGIN_M:
        return (0.0, 0.0, 0.0)  # through: back to rest
    east = float(np.clip(STEER_GAIN * (gap_east_m - c[1]), -STEER_MAX_M, STEER_MAX_M))
    return (PUSH_M if state.t_s >= 1.0 else 0.0, east, 0.0)


def plot(track, wall_north_m, gap_east_m, gap_width_m, path):
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    t = np.array([s["t_s"] for s in track])
    x = np.array([s["uav_pos_ned_m"] for s in track])      # (T, N, 3), NED
    q = np.array([s["device_q_m"] for s in track])         # (T, 3)
    E = np.array([s["E_J"] for s in track])
    fig, (ax, ax2) = plt.subplots(1, 2, figsize=(11, 4.4), gridspec_kw={"width_ratios": [1.25, 1]})
    for i in range(x.shape[1]):
        ax.plot(x[:, i, 1], x[:, i, 0], lw=1.2, label="UAV %d" % (i + 1))  # East right, North up
    half = gap_width_m / 2
    for e0, e1 in ((-8.0, gap_east_m - half), (gap_east_m + half, 8.0)):
        ax.fill_between([e0, e1], wall_north_m - 0.1, wall_north_m + 0.1, color="0.35")
    ax.set_xlim(-5, 5)
    ax.set_ylim(-8, 8)
    ax.set_aspect("equal")
    ax.set_xlabel("East [m]")
    ax.set_ylabel("North [m]")
    ax.set_title("Experiment 1 from Python: the tracks (top view)")
    ax.legend(loc="lower right", fontsize=8)
    ax2.plot(t, 1e3 * q[:, 0], label="device q North [mm]")
    ax2.plot(t, 1e3 * q[:, 1], label="device q East [mm]")
    ax2.plot(t, 100 * E, label="PSPM reservoir E [cJ]")
    ax2.set_xlabel("t [s]")
    ax2.set_title("The operator's side")
    ax2.legend(fontsize=8)
    ax2.grid(alpha=0.3)
    fig.tight_layout()
    fig.savefig(path, dpi=110)


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--out", default="out/python_experiment1")
    ap.add_argument("--seed", type=int, default=1)
    a = ap.parse_args()
    os.makedirs(a.out, exist_ok=True)
    path = os.path.join(swarm_teleop.envs.scenario_dir(), "square_passage.yaml")
    sim = swarm_teleop.Sim(path, overrides={"seed": a.seed}, log_rate_hz=0)
    line = sim.scenario.pass_line_north_m
    state, track, through_s, k = sim.state(), [], None, 0
    while not sim.done:
        state = sim.step(0.02, hand_target_m=operator(state, 0.0, line))
        k += 1
        if k % 5 == 0:  # 10 Hz for the picture
            track.append({k: state[k] for k in ("t_s", "uav_pos_ned_m", "device_q_m", "E_J")})
        if through_s is None and state.min_north_m > line:
            through_s = state.t_s
    summary = sim.summary()
    with open(os.path.join(a.out, "summary.json"), "w") as f:
        json.dump(summary, f, indent=1)
    print("fly_experiment1: %d UAVs, %.1f s simulated in %.2f s wall; through the gap at %s s"
          % (summary["num_uavs"], summary["sim_time_s"], summary["wall_time_s"],
             "%.2f" % through_s if through_s is not None else "never"))
    print("  contacts %d, separations %d, min clearance %.2f m, max tracking error %.3f m, min E %.3f J, takeovers %d"
          % (summary["collisions"], summary["separations"], summary["min_obstacle_clearance_m"],
             summary["max_tracking_error_m"], summary["min_energy_reservoir_J"], len(summary["takeovers"])))
    png = os.path.join(a.out, "python_experiment1.png")
    plot(track, 0.0, 0.0, 2.5, png)
    print("  wrote %s and %s" % (png, os.path.join(a.out, "summary.json")))
    ok = through_s is not None and summary["collisions"] == 0 and summary["separations"] == 0
    return 0 if ok else 1


if __name__ == "__main__":
    sys.exit(main())
