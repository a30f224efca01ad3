#!/usr/bin/env python3
"""Campaign throughput (docs/benchmarks.md): the Monte Carlo runs of seeds 1..N flown
  * by the thread pool of earlier versions (one scenario_runner process per run, 1 job),
  * on a local Dask cluster of 1 worker process, and of 2 (one per core),
in --repeats interleaved rounds (this VM's speed moves between minutes by more than the figures
differ; each figure is the best of its rounds), and the figures:
  * runs per hour per core (1 worker);
  * the speed-up from 1 to 2 workers (the median of the rounds' ratios), and what it is made of:
    the share of the 2-worker campaign's wall time its workers were busy (Dask's part: the
    tail, the scheduling), and how much longer a task takes beside another (the machine's: two
    vCPUs that are not two whole cores, memory bandwidth);
  * Dask's overhead per task: a task's wall time on the cluster (1 worker: the campaign's wall
    time over its tasks) less the task function's own wall time, timed inside the worker around
    swarm_teleop.montecarlo.run_seed (the draw, the flight, the row), as a share of a mean run:
    scheduling, transfer of the row, the client writing results.jsonl (the median of the rounds);
  * the cost per task against the thread pool, as a share of the thread pool's mean run.
The clusters are started, and the module loaded on every worker, before any clock starts; the
seeds go to them largest team first, as in the campaign.

    bench_campaign.py [--runs 40] [--duration 25] [--repeats 5]

Prints figures; never fails on time (aims: 2 workers >= 1.8 x 1 worker on a 2-core machine,
Dask's overhead per task <= 3 % of a mean run).
"""
import argparse
import os
import shutil
import sys
import tempfile
import time
from concurrent.futures import ThreadPoolExecutor

HERE = os.path.dirname(os.path.abspath(__file__))
sys.path.insert(0, HERE)
import campaign_montecarlo as cm  # noqa: E402,F401  (puts swarm_teleop on the path)
from swarm_teleop.campaign import Results, open_client, run_seeds  # noqa: E402
from swarm_teleop.montecarlo import draw, fly_runner, largest_first, run_seed  # noqa: E402

SETTINGS = {"duration_s": 25.0, "obstacle_margin_m": 0.0, "overrides": []}


def timed_run_seed(seed, settings):
    """run_seed, with the task's own wall time inside the worker (task_s) [s]."""
    t = time.perf_counter()
    row = run_seed(seed, settings)
    row["task_s"] = time.perf_counter() - t
    return row


def median(v):
    v = sorted(v)
    return v[len(v) // 2] if len(v) % 2 else (v[len(v) // 2 - 1] + v[len(v) // 2]) / 2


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


class Cluster:
    def __init__(self, workers):
        self.client, self.cluster = open_client(None, workers)
        self.client.run(__import__, "swarm_teleop.sim")  # every worker up, the native module loaded
        self.client.run(__import__, "swarm_teleop.montecarlo")
        self.workers = workers

    def fly(self, seeds, settings, label):
        """(wall [s], mean of the task function's own wall time [s], mean of the run's own [s])."""
        tmp = tempfile.mkdtemp(prefix="bench_campaign_")
        results = Results(os.path.join(tmp, "results.jsonl"), settings, True, name="bench_campaign")
        t = time.perf_counter()
        rows, errors = run_seeds(self.client, timed_run_seed, largest_first(seeds, settings), settings, results, label=label,
                                 progress=lambda m: None)
        w = time.perf_counter() - t
        shutil.rmtree(tmp, ignore_errors=True)
        if errors:
            raise RuntimeError("errors: %s" % errors[:3])
        n = len(rows)
        return w, sum(r["task_s"] for r in rows.values()) / n, sum(r["wall_s"] for r in rows.values()) / n

    def close(self):
        self.client.close()
        self.cluster.close()


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--runs", type=int, default=40)
    ap.add_argument("--duration", type=float, default=25.0)
    ap.add_argument("--repeats", type=int, default=5)
    ap.add_argument("--runner", default=os.path.join(HERE, "..", "install", "swarm_teleop", "lib", "swarm_teleop",
                                                     "scenario_runner"))
    a = ap.parse_args()
    if a.runs < 2 or a.repeats < 1:
        print("bench_campaign: --runs >= 2, --repeats >= 1", file=sys.stderr)
        return 2
    seeds = list(range(1, a.runs + 1))
    settings = dict(SETTINGS, duration_s=a.duration)
    print("bench_campaign: %d Monte Carlo runs of %.0f s, %d CPUs, %d rounds" % (a.runs, a.duration, os.cpu_count(),
                                                                                a.repeats), flush=True)
    one, two = Cluster(1), Cluster(2)
    tp, d1, d2 = [], [], []
    try:
        for k in range(a.repeats):
            tp.append(thread_pool(a.runner, seeds, a.duration))
            if k % 2 == 0:  # 1 then 2 workers, then 2 then 1: a drift of the machine's speed cancels
                d1.append(one.fly(seeds, settings, "bench1-%d" % k))
                d2.append(two.fly(seeds, settings, "bench2-%d" % k))
            else:
                d2.append(two.fly(seeds, settings, "bench2-%d" % k))
                d1.append(one.fly(seeds, settings, "bench1-%d" % k))
            w1, task1, run1 = d1[-1]
            w2, task2, _ = d2[-1]
            print("bench_campaign: round %d: thread pool %.1f s (%.3f s per run); Dask 1 worker %.1f s (%.3f s per "
                  "task: its function %.3f s, the run itself %.3f s); 2 workers %.1f s (%.2f x; busy %.0f %% of the "
                  "time, a task %.3f s)" % (k + 1, tp[-1], tp[-1] / a.runs, w1, w1 / a.runs, task1, run1, w2, w1 / w2,
                                            100 * task2 * a.runs / (2 * w2), task2), flush=True)
    finally:
        one.close()
        two.close()
    tp_best = min(tp)
    w1, task1, run1 = min(d1)
    overheads = [100 * (w / a.runs - task) / task for w, task, _ in d1]
    speedups = [d[0] / e[0] for d, e in zip(d1, d2)]
    busy = [e[1] * a.runs / (2 * e[0]) for e in d2]
    slowdown = [e[1] / d[1] for d, e in zip(d1, d2)]
    print("bench_campaign: best of %d: thread pool %.3f s per run; Dask 1 worker %.3f s per task; 2 workers %.1f s"
          % (a.repeats, tp_best / a.runs, w1 / a.runs, min(e[0] for e in d2)), flush=True)
    print("bench_campaign: %.0f runs per hour per core (1 worker, best round)" % (3600 * a.runs / w1))
    print("bench_campaign: 2 workers %.2f x 1 worker (median of the rounds' ratios: %s) [aim >= 1.8 x]"
          % (median(speedups), ", ".join("%.2f" % s for s in speedups)))
    print("bench_campaign: of which Dask's: the 2 workers busy %.1f %% of the time (median; the rest: the tail and the "
          "scheduling), and the machine's: a task %.2f x as long beside another (median of %s)"
          % (100 * median(busy), median(slowdown), ", ".join("%.2f" % x for x in slowdown)))
    print("bench_campaign: Dask's overhead per task %.1f %% of a mean run (median of the rounds: %s %%; %.1f ms in "
          "the best round) [aim <= 3 %%]" % (median(overheads), ", ".join("%.1f" % o for o in overheads),
                                              1000 * (w1 / a.runs - task1)))
    print("bench_campaign: a task on Dask against a run of the thread pool: %+.1f %% (best rounds)"
          % (100 * (w1 - tp_best) / tp_best), flush=True)
    return 0


if __name__ == "__main__":
    sys.exit(main())
