#!/usr/bin/env python3
"""The picture of `make bench` (docs/benchmarks.md): the runner's speed and cost per UAV step
against the team size, with the free-flight shortcut, with Bullet's own step, and raw Bullet.

  plot_bench_runner.py POINTS OUT.png

POINTS is bench_runner.sh's table, one line per team size:
  N  us_per_uav_s  peak_rss_kB  bullet_ns_per_body_step  physics_hz  us_per_uav_s_bullet_step
("nan" where a run failed).
"""
import math
import sys

import matplotlib

matplotlib.use("Agg")
import matplotlib.ticker  # noqa: E402
import matplotlib.pyplot as plt  # noqa: E402


def main():
    if len(sys.argv) != 3:
        print(__doc__, file=sys.stderr)
        return 2
    rows = [line.split() for line in open(sys.argv[1]) if line.strip()]
    if not rows or any(len(r) < 6 for r in rows):
        print("plot_bench_runner: %s: expected 6 columns per line" % sys.argv[1], file=sys.stderr)
        return 2
    n = [float(r[0]) for r in rows]
    us = [float(r[1]) for r in rows]
    bullet_ns = [float(r[3]) for r in rows]
    hz = [float(r[4]) for r in rows]
    us_step = [float(r[5]) for r in rows]

    # Speed in UAV-s per wall-s, and cost per UAV and physics step in ns.
    speed = [1e6 / u if u > 0 else math.nan for u in us]
    speed_step = [1e6 / u if u > 0 else math.nan for u in us_step]
    speed_bullet = [1e9 / (b * h) if b > 0 else math.nan for b, h in zip(bullet_ns, hz)]
    ns = [1e3 * u / h for u, h in zip(us, hz)]
    ns_step = [1e3 * u / h for u, h in zip(us_step, hz)]

    fig, (ax1, ax2) = plt.subplots(1, 2, figsize=(11, 4.2))
    ax1.plot(n, speed, "o-", color="tab:blue", label="runner, free-flight shortcut (default)")
    ax1.plot(n, speed_step, "s--", color="tab:orange", label="runner, Bullet's step every step")
    ax1.plot(n, speed_bullet, "^:", color="tab:gray", label="raw Bullet, same bodies, no stack")
    ax1.plot([n[-1]], [1024.0], "r*", markersize=12, label="aim at N = 1024: 1024")
    ax1.set_xscale("log", base=2)
    ax1.set_yscale("log")
    ax1.set_xlabel("UAVs N")
    ax1.set_ylabel("UAV-seconds per wall-second (one core)")
    ax1.set_title("speed")
    ax1.grid(True, which="both", alpha=0.3)
    ax1.legend(fontsize=8)

    ax2.plot(n, ns, "o-", color="tab:blue", label="runner, free-flight shortcut")
    ax2.plot(n, ns_step, "s--", color="tab:orange", label="runner, Bullet's step")
    ax2.plot(n, bullet_ns, "^:", color="tab:gray", label="raw Bullet")
    ax2.plot(n, [2.0 * b for b in bullet_ns], "-", color="tab:red", alpha=0.5, label="aim: 2 x raw Bullet")
    if 64.0 in n:
        ax2.axhline(1.5 * ns[n.index(64.0)], color="tab:green", alpha=0.5, label="aim: 1.5 x the runner at N = 64")
    ax2.set_xscale("log", base=2)
    ax2.set_xlabel("UAVs N")
    ax2.set_ylabel("wall ns per UAV and physics step (1 kHz)")
    ax2.set_title("cost per UAV step")
    ax2.set_ylim(bottom=0)
    ax2.grid(True, which="both", alpha=0.3)
    ax2.legend(fontsize=8)
    for ax in (ax1, ax2):  # the team sizes measured, as plain numbers
        ax.set_xticks(n)
        ax.set_xticklabels(["%d" % x for x in n])
        ax.xaxis.set_minor_locator(matplotlib.ticker.NullLocator())
    fig.suptitle("scenario_runner on swarm.yaml, one core (make bench)")
    fig.tight_layout()
    fig.savefig(sys.argv[2], dpi=110)
    return 0


if __name__ == "__main__":
    sys.exit(main())
