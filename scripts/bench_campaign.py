#!/usr/bin/env python3
"""Campaign throughput (docs/benchmarks.md): the Monte Carlo runs of seeds 1..N flown
  * by the thread pool of earlier versions (one scenario_runner process per run, --jobs 1),
  * on a local Dask cluster of 1 worker process, and of 2 (one per core);
and the figures: runs per hour per core, the speed-up from 1 to 2 workers, and Dask's overhead
per task against the thread pool (the difference of the mean wall time per run, 1 job each,
relative to a mean run).

    bench_campaign.py [--runs 40] [--duration 25]

Prints figures; never fails on time (aims: 2 workers >= 1.8 x 1 worker on a 2-core machine,
Dask's overhead per task <= 3 % of a mean run).
"""
import argparse
import os
import shutil
import subprocess
import sys
import tempfile
import time
from concurrent.futures import ThreadPoolExecutor

HERE = os.path.dirname(os.path.abspath(__file__))
sys.path.insert(0, HERE)
import campaign_montecarlo as cm  # noqa: E402  (puts swarm_teleop on the path)
from swarm_teleop.campaign import Results, open_client, run_seeds  # noqa: E402
from swarm_teleop.montecarlo import draw, fly_runner, run_seed  # noqa: E402


def thread_pool(runner, seeds, duration):
    tmp = tempfile.mkdtemp(prefix="bench_campaign_")

    def one(seed):
        sc, _ = draw(seed, duration)
        fly_runner(runner, sc, os.path.join(tmp, str(seed)))
    t = time.perf_counter()
    with ThreadPoolExecutor(max_workers=1) as ex:
        list(ex.map(one, seeds))
    w = time.perf_counter() - t
    shutil.rmtree(tmp, ignore_errors=True)
    return w


def dask(workers, seeds, duration):
    tmp = tempfile.mkdtemp(prefix="bench_campaign_")
    settings = {"duration_s": duration, "obstacle_margin_m": 0.0, "overrides": []}
    results = Results(os.path.join(tmp, "results.jsonl"), settings, True, name="bench_campaign")
    client, cluster = open_client(None, workers)
    try:
        client.run(__import__, "swarm_teleop.sim")  # every worker up, the native module loaded
        client.run(__import__, "swarm_teleop.montecarlo")
        t = time.perf_counter()
        rows, errors = run_seeds(client, run_seed, seeds, settings, results, label="bench", progress=lambda m: None)
        w = time.perf_counter() - t
    finally:
        client.close()
        cluster.close()
    shutil.rmtree(tmp, ignore_errors=True)
    if errors:
        raise RuntimeError("errors: %s" % errors[:3])
    return w, sum(r["wall_s"] for r in rows.values()) / len(rows)


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--runs", type=int, default=40)
    ap.add_argument("--duration", type=float, default=25.0)
    ap.add_argument("--runner", default=os.path.join(HERE, "..", "install", "swarm_teleop", "lib", "swarm_teleop",
                                                     "scenario_runner"))
    a = ap.parse_args()
    seeds = list(range(1, a.runs + 1))
    print("bench_campaign: %d Monte Carlo runs of %.0f s, %d CPUs" % (a.runs, a.duration, os.cpu_count()), flush=True)
    tp = thread_pool(a.runner, seeds, a.duration)
    print("bench_campaign: thread pool, 1 job (runner processes): %.1f s, %.3f s per run" % (tp, tp / a.runs), flush=True)
    w1, mean_run = dask(1, seeds, a.duration)
    print("bench_campaign: Dask, 1 worker: %.1f s, %.3f s per run (a run's own wall time %.3f s)"
          % (w1, w1 / a.runs, mean_run), flush=True)
    w2, _ = dask(2, seeds, a.duration)
    print("bench_campaign: Dask, 2 workers: %.1f s" % w2, flush=True)
    print("bench_campaign: %.0f runs per hour per core (1 worker); 2 workers %.2f x 1 worker; Dask's overhead per task "
          "against the thread pool %+.1f %% of a mean run" % (3600 * a.runs / w1, w1 / w2,
                                                               100 * (w1 - tp) / a.runs / (tp / a.runs)), flush=True)
    return 0


if __name__ == "__main__":
    sys.exit(main())
