#!/usr/bin/env python3
"""An operator policy evaluated over many seeds in the Gymnasium environment
swarm_teleop/TeleopPassage-v0, with randomised starts and gaps (docs/python.md).

    . install/setup.sh
    python3 python/examples/evaluate_policy.py [--episodes 100] [--first-seed 1]

The policy sees only the observation (the device, the force it feels, the team's centroid
relative to the goal beyond the gap, the nearest obstacle, the formation error) and pushes
towards the goal, steering East-West onto it. Prints a progress line, then the success rate,
the time through the gap, contacts and separations.
"""
import argparse
import sys
import time

import gymnasium as gym
import numpy as np

import swarm_teleop  # noqa: F401  (registers the environments)


def policy(obs):
    """The hand's target [m], device frame, from the observation."""
    rel = obs[9:12]                 # centroid - goal [m], NED
    north = 0.035 if rel[0] < 0 else 0.0
    east = float(np.clip(-0.006 * rel[1], -0.02, 0.02))  # gently onto the gap
    return np.array([north, east, 0.0], dtype=np.float32)


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--episodes", type=int, default=100)
    ap.add_argument("--first-seed", type=int, default=1)
    a = ap.parse_args()
    env = gym.make("swarm_teleop/TeleopPassage-v0", randomize=True)
    through_s, contacts, separations, sim_s = [], 0, 0, 0.0
    t0 = time.time()
    for k in range(a.episodes):
        obs, info = env.reset(seed=a.first_seed + k)
        while True:
            obs, r, term, trunc, info = env.step(policy(obs))
            if term or trunc:
                break
        sim_s += info["t_s"]
        contacts += info["contacts"]
        separations += info["separations"]
        if info["through"]:
            through_s.append(info["t_s"])
        if (k + 1) % 10 == 0 or k + 1 == a.episodes:
            el = time.time() - t0
            print("evaluate_policy: %d/%d episodes, %d through, %.0f s wall, ETA %.0f s"
                  % (k + 1, a.episodes, len(through_s), el, el / (k + 1) * (a.episodes - k - 1)), flush=True)
    env.close()
    wall = time.time() - t0
    n = a.episodes
    print("evaluate_policy: success rate %.1f %% (%d of %d through the gap)" % (100.0 * len(through_s) / n, len(through_s), n))
    if through_s:
        print("  time through the gap: median %.2f s, min %.2f s, max %.2f s"
              % (np.median(through_s), min(through_s), max(through_s)))
    print("  contacts %d, separations %d; %.0f s simulated in %.1f s wall (%.0f x real time)"
          % (contacts, separations, sim_s, wall, sim_s / wall))
    return 0


if __name__ == "__main__":
    sys.exit(main())
