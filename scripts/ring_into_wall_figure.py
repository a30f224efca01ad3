#!/usr/bin/python3
"""The picture of docs/reliability.md's ring into the wall: config/scenarios/ring_into_wall.yaml flown
by the scenario runner with the proximity term (10') and without it (vp.proximity=false), the UAVs'
tracks seen from above and the closest pair that is not an edge of G over time.

    ring_into_wall_figure.py --runner PATH [--out docs/figures/ring_into_wall.png]
"""
import argparse
import csv
import math
import os
import subprocess
import shutil
import sys
import tempfile

import matplotlib
matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402


def fly(runner, scenario, out, proximity):
    subprocess.run([runner, "--scenario", scenario, "--out", out, "--quiet", "--set", "vp.proximity=%s" % proximity],
                   check=True, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    return out


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--runner", required=True)
    ap.add_argument("--out", default="docs/figures/ring_into_wall.png")
    args = ap.parse_args()
    pkg = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
    scenario = os.path.join(pkg, "config/scenarios/ring_into_wall.yaml")
    work = tempfile.mkdtemp(prefix="ring_into_wall_")
    runs = {"with the proximity term (10')": fly(args.runner, scenario, os.path.join(work, "on"), "true"),
            "eq. (11) alone (vp.proximity=false)": fly(args.runner, scenario, os.path.join(work, "off"), "false")}
    n = 8
    edges = {tuple(sorted((i, (i + k) % n))) for i in range(n) for k in (1, 2)}  # the ring's G
    fig, ax = plt.subplots(1, 3, figsize=(16, 5.2))
    for col, (label, d) in enumerate(runs.items()):
        rows = list(csv.DictReader(open(d + "/log.csv")))
        a = ax[col]
        for i in range(1, n + 1):
            e = [float(r["x%d_1" % i]) for r in rows]
            nn = [float(r["x%d_0" % i]) for r in rows]
            a.plot(e, nn, lw=1)
            c = a.lines[-1].get_color()
            a.add_patch(plt.Circle((e[-1], nn[-1]), 0.25, fill=False, color=c, lw=1.5))
            a.text(e[-1] + 0.3, nn[-1] - 0.3, "%d" % i, fontsize=8, color=c)
        for x0, x1 in ((-12.0, 4.0), (8.0, 12.0)):  # the wall at North 0, its gap 4-8 m East
            a.fill_between([x0, x1], [-0.1, -0.1], [0.1, 0.1], color="0.4")
        a.text(6.0, 0.3, "gap", ha="center", fontsize=8)
        a.set_xlim(-16, 9)
        a.set_ylim(-10.5, 1.5)
        a.set_aspect("equal")
        a.set_xlabel("East [m]")
        a.set_ylabel("North [m]")
        a.set_title(label, fontsize=10)
        a.grid(alpha=0.3)
        # closest non-G pair over time
        t = [float(r["t"]) for r in rows]
        dmin = []
        for r in rows:
            x = [[float(r["x%d_%d" % (i, c)]) for c in range(3)] for i in range(1, n + 1)]
            dmin.append(min(math.dist(x[i], x[j]) for i in range(n) for j in range(i + 1, n) if (i, j) not in edges))
        ax[2].plot(t, dmin, label=label)
    ax[2].axhline(0.5, color="k", ls=":", lw=1)
    ax[2].text(0.3, 0.53, "contact (2 x 0.25 m)", fontsize=8)
    ax[2].axhline(1.25, color="tab:green", ls="--", lw=1)
    ax[2].text(0.3, 1.28, "range R of (10')", fontsize=8)
    ax[2].set_xlabel("t [s]")
    ax[2].set_ylabel("closest pair not in G [m]")
    ax[2].set_ylim(0, 4)
    ax[2].legend(fontsize=8, loc="upper right")
    ax[2].grid(alpha=0.3)
    fig.suptitle("A ring of 8 pushed into the wall beside the gap (config/scenarios/ring_into_wall.yaml, scenario_runner)", fontsize=11)
    fig.tight_layout(rect=(0, 0, 1, 0.94))
    fig.savefig(args.out, dpi=80)
    shutil.rmtree(work, ignore_errors=True)
    print("ring_into_wall_figure: wrote %s" % args.out)
    return 0


if __name__ == "__main__":
    sys.exit(main())
