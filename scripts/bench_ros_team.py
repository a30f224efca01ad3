#!/usr/bin/python3
"""Bigger ROS teams in lockstep (docs/benchmarks.md, "Bigger ROS teams"): the grid swarm of
config/scenarios/swarm.yaml with N UAVs, flown through ROS by scripts/flight.sh (lockstep, the
default; one process per UAV, uav_stack:=true, unless --per-layer), judged by flight_monitor.

    bench_ros_team.py [--uavs 8 16] [--duration S] [--per-layer] [--out DIR]

Per team size it prints and writes (DIR/bench_ros_team.json, .md): the monitor's verdict, the
achieved real-time factor (simulated / wall seconds of sim_node), the CPU time of the whole
flight (every process: the ROS master, sim_node, the master, the UAVs, viz, the monitor; from
getrusage of the reaped process tree) in % of one core over the wall time, and per UAV and
simulated second. A benchmark: it prints figures and never fails on time; exit 1 only when a
flight produced no ground truth.
"""
import argparse
import json
import os
import resource
import subprocess
import sys
import time

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))


def scenario_for(n, path):
    """swarm.yaml with uavs.count = n (the one key that differs), written to path."""
    with open(os.path.join(ROOT, "config", "scenarios", "swarm.yaml")) as f:
        text = f.read()
    if "  count: 16\n" not in text:
        raise RuntimeError("config/scenarios/swarm.yaml: no 'count: 16' line to set the team size in")
    with open(path, "w") as f:
        f.write(text.replace("  count: 16\n", "  count: %d\n" % n, 1).replace("name: swarm\n", "name: swarm%d\n" % n, 1))


def fly(n, duration, per_layer, out):
    os.makedirs(out, exist_ok=True)
    sc = os.path.join(out, "swarm%d.yaml" % n)
    scenario_for(n, sc)
    cmd = [os.path.join(ROOT, "scripts", "flight.sh"), "--duration", str(duration), "--out", out, "--",
           "scenario_file:=" + sc, "num_uavs:=%d" % n, "uav_stack:=%s" % ("false" if per_layer else "true")]
    before = resource.getrusage(resource.RUSAGE_CHILDREN)
    t0 = time.time()
    p = subprocess.run(cmd, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)
    wall = time.time() - t0
    after = resource.getrusage(resource.RUSAGE_CHILDREN)
    cpu = (after.ru_utime - before.ru_utime) + (after.ru_stime - before.ru_stime)
    with open(os.path.join(out, "bench.log"), "w") as f:
        f.write(p.stdout)
    truth_path = os.path.join(out, "flight_truth.json")
    if not os.path.exists(truth_path):
        return {"uavs": n, "error": "no ground truth (see %s/bench.log)" % out}
    with open(truth_path) as f:
        truth = json.load(f)
    report = {}
    rp = os.path.join(out, "flight_report.json")
    if os.path.exists(rp):
        with open(rp) as f:
            report = json.load(f)
    sim_s, sim_wall = truth.get("sim_time_s", 0.0), truth.get("wall_time_s", 0.0)
    track = report.get("tracking_error_m", {})
    return {"uavs": n, "passed": p.returncode == 0, "processes": "one per UAV" if not per_layer else "one per layer",
            "sim_s": sim_s, "sim_wall_s": sim_wall, "rtf": sim_s / sim_wall if sim_wall > 0 else 0.0,
            "wall_s": wall, "cpu_s": cpu, "cpu_pct_of_one_core": 100.0 * cpu / wall,
            "cpu_ms_per_uav_per_sim_s": 1e3 * cpu / n / sim_s if sim_s > 0 else 0.0,
            "uavs_past_line": truth.get("uavs_past_line"), "collisions": truth.get("collisions"),
            "separations": truth.get("separations"), "takeovers": len(report.get("takeovers", {})),
            "max_tracking_m": max(track.values()) if track else None}


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--uavs", type=int, nargs="+", default=[8, 16])
    ap.add_argument("--duration", type=int, default=10)
    ap.add_argument("--per-layer", action="store_true", help="one process per layer (default: one per UAV)")
    ap.add_argument("--out", default="out/bench_ros_team")
    a = ap.parse_args()
    if any(n < 1 or n > 64 for n in a.uavs) or not 1 <= a.duration <= 600:
        print("bench_ros_team: --uavs in [1, 64], --duration in [1, 600] s", file=sys.stderr)
        return 2
    cpu_model = ""
    with open("/proc/cpuinfo") as f:
        for line in f:
            if line.startswith("model name"):
                cpu_model = line.split(":", 1)[1].strip()
                break
    rows = []
    for n in a.uavs:
        print("bench_ros_team: %d UAVs, %d s simulated ..." % (n, a.duration), flush=True)
        r = fly(n, a.duration, a.per_layer, os.path.join(a.out, "uavs%d" % n))
        rows.append(r)
        print("bench_ros_team: %s" % json.dumps(r), flush=True)
    lines = ["# Bigger ROS teams in lockstep", "",
             "%s, %d CPUs; swarm.yaml, %d s simulated, %s." % (cpu_model, os.cpu_count() or 0, a.duration,
                                                              "one process per layer" if a.per_layer else "one process per UAV"),
             "", "| UAVs | verdict | rtf | wall [s] | CPU [% of one core] | CPU per UAV [ms per simulated s] | "
             "past the line | contacts | separations | takeovers | max tracking [m] |",
             "|---:|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|"]
    for r in rows:
        if "error" in r:
            lines.append("| %d | %s | | | | | | | | | |" % (r["uavs"], r["error"]))
            continue
        lines.append("| %d | %s | %.2f | %.0f | %.0f | %.0f | %s | %s | %s | %d | %s |" % (
            r["uavs"], "passed" if r["passed"] else "FAILED", r["rtf"], r["wall_s"], r["cpu_pct_of_one_core"],
            r["cpu_ms_per_uav_per_sim_s"], r["uavs_past_line"], r["collisions"], r["separations"], r["takeovers"],
            "%.3f" % r["max_tracking_m"] if r["max_tracking_m"] is not None else "-"))
    md = "\n".join(lines) + "\n"
    print(md)
    os.makedirs(a.out, exist_ok=True)
    with open(os.path.join(a.out, "bench_ros_team.md"), "w") as f:
        f.write(md)
    with open(os.path.join(a.out, "bench_ros_team.json"), "w") as f:
        json.dump({"cpu_model": cpu_model, "rows": rows}, f, indent=1)
    return 1 if any("error" in r for r in rows) else 0


if __name__ == "__main__":
    sys.exit(main())
