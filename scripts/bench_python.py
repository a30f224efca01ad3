#!/usr/bin/env python3
"""The cost of the Python layer, and the Gymnasium environment's speed (docs/benchmarks.md).

    bench_python.py [--repeats 3] [--duration 20] [--cpu 0]

Pinned to one CPU (--cpu; -1 = not pinned). For each team (4 UAVs: experiment 1,
square_passage.yaml; 64 UAVs: swarm.yaml with uavs.count=64):
  runner   the scenario's whole duration in one C++ call (ScenarioRun::runToEnd, no log): the
           runner's own time;
  python   the same run stepped from Python at 50 Hz (Sim.step(0.02) with the scripted hand, the
           State returned at every step), as an agent drives it;
and the overhead (python - runner) / runner. Then the throughput of 2 runs in 2 Python threads
against 1 (every CPU; the GIL is released while a run steps). Then TeleopPassage-v0 (4 UAVs) stepped with a
pushing operator and with a uniformly random one (NumPy's generator: Box.sample() alone costs
about 30 us a step): simulated seconds per wall second. Every
figure is the best of --repeats runs (the machine's noise only adds time). Prints figures;
never fails on time (aims: overhead <= 5 %, the environment >= 100 x real time).
"""
import argparse
import os
import sys
import time

import numpy as np


def scenario(name):
    import swarm_teleop.envs as envs
    return os.path.join(envs.scenario_dir(), name)


def runner_time(sim_args):
    from swarm_teleop import Sim
    s = Sim(*sim_args[0], **sim_args[1])
    t = time.perf_counter()
    s._run.run_to_end()
    w = time.perf_counter() - t
    s.close()
    return w, s.t_s


def python_time(sim_args):
    from swarm_teleop import Sim
    s = Sim(*sim_args[0], **sim_args[1])
    t = time.perf_counter()
    while not s.done:
        s.step(0.02)
    w = time.perf_counter() - t
    s.close()
    return w, s.t_s


def threads_time(sim_args, n):
    """n runs of sim_args in n threads (the GIL released while they step): the wall time."""
    import threading
    from swarm_teleop import Sim
    sims = [Sim(*sim_args[0], **sim_args[1]) for _ in range(n)]
    threads = [threading.Thread(target=s._run.run_to_end) for s in sims]
    t = time.perf_counter()
    for th in threads:
        th.start()
    for th in threads:
        th.join()
    w = time.perf_counter() - t
    for s in sims:
        s.close()
    return w


def env_time(policy, seed):
    import gymnasium as gym
    env = gym.make("swarm_teleop/TeleopPassage-v0")
    env.reset(seed=seed)
    env.action_space.seed(seed)
    t, n, sim_s = time.perf_counter(), 0, 0.0
    while True:
        obs, r, term, trunc, info = env.step(policy(env))
        n += 1
        if term or trunc:
            sim_s = info["t_s"]
            break
    w = time.perf_counter() - t
    env.close()
    return w, sim_s, n


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--repeats", type=int, default=3)
    ap.add_argument("--duration", type=float, default=20.0, help="simulated seconds per run [s]")
    ap.add_argument("--cpu", type=int, default=0, help="the CPU to pin to (-1: none)")
    ap.add_argument("--no-threads", dest="threads_cpus", action="store_false",
                    help="skip the threads figure (2 runs in 2 threads, on every CPU)")
    a = ap.parse_args()
    if a.cpu >= 0:
        os.sched_setaffinity(0, {a.cpu})
    import gymnasium  # noqa: F401  (registers the environments on import of swarm_teleop)
    import swarm_teleop  # noqa: F401
    print("bench_python: CPU %s, best of %d, %.0f s simulated per run" % (a.cpu if a.cpu >= 0 else "any", a.repeats,
                                                                        a.duration), flush=True)
    for label, f, extra in (("4 UAVs (square_passage)", "square_passage.yaml", {}),
                            ("64 UAVs (swarm, count 64)", "swarm.yaml", {"uavs.count": 64})):
        args = ((scenario(f),), {"overrides": dict(extra, duration_s=a.duration), "log_rate_hz": 0})
        best_r = best_p = float("inf")
        for k in range(a.repeats):
            wr, t = runner_time(args)
            wp, _ = python_time(args)
            best_r, best_p = min(best_r, wr), min(best_p, wp)
            print("  %s: run %d/%d: runner %.3f s, python %.3f s" % (label, k + 1, a.repeats, wr, wp), flush=True)
        n = int(label.split()[0])
        print("bench_python: %-26s runner %.3f s (%.0f UAV-s per wall-s), python at 50 Hz %.3f s: overhead %+.1f %%"
              % (label, best_r, n * t / best_r, best_p, 100.0 * (best_p - best_r) / best_r), flush=True)
    cpus = sorted(os.sched_getaffinity(0)) if a.cpu < 0 else [a.cpu]
    if a.threads_cpus:
        os.sched_setaffinity(0, set(range(os.cpu_count())))
        args = ((scenario("square_passage.yaml"),), {"overrides": {"duration_s": a.duration}, "log_rate_hz": 0})
        one = min(threads_time(args, 1) for _ in range(a.repeats))
        two = min(threads_time(args, 2) for _ in range(a.repeats))
        print("bench_python: threads: 1 run in 1 thread %.3f s, 2 runs in 2 threads %.3f s: %.2f x the throughput"
              " (%d CPUs)" % (one, two, 2 * one / two, os.cpu_count()), flush=True)
        os.sched_setaffinity(0, set(cpus))
    rng = np.random.default_rng(1)
    push = np.array([0.035, 0.0, 0.0], dtype=np.float32)
    for label, policy in (("pushing operator", lambda env: push),
                          ("random operator", lambda env: rng.uniform(-0.06, 0.06, 3))):
        best = None
        for k in range(a.repeats):
            w, sim_s, n = env_time(policy, seed=k + 1)
            if best is None or sim_s / w > best[1] / best[0]:
                best = (w, sim_s, n)
        w, sim_s, n = best
        print("bench_python: TeleopPassage-v0, %-17s %5d steps, %.2f s simulated in %.3f s: %.0f x real time "
              "(%.0f steps/s)" % (label, n, sim_s, w, sim_s / w, n / w), flush=True)
    return 0


if __name__ == "__main__":
    sys.exit(main())
