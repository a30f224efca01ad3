#!/usr/bin/python3
"""The released device and the network delay (docs/reliability.md, "Seeds 589 and 916"): the team
of experiment 1 pushed North from 1 s and released at 6 s (the hand off the device), every link
delayed by d each way, with and without the device's presence input (device.presence_sensor).
Prints, per delay, the RMS of q_dot from 3 s after the release to the end, the largest |q| then,
the team's largest VP-UAV tracking error, min E(k) and PSPM's modulated updates.

    released_device_sweep.py --runner PATH [--delays 0,20,40,...] [--out DIR]
"""
import argparse
import csv
import json
import math
import os
import subprocess
import sys
import tempfile

DELAYS_MS = (0, 20, 40, 44, 48, 52, 56, 60, 80, 100, 120, 150, 200, 250, 300)
RELEASE_S = 6.0


def scenario(delay_ms, sensor):
    return {"name": "released_device_%d" % delay_ms, "duration_s": 20, "seed": 7,
            "uavs": {"formation": {"type": "square", "edge_m": 2.0}, "start_ned_m": [-6.0, 0.0, -1.5]},
            "operator": {"script": [{"t_s": 0.0, "target_m": [0, 0, 0]},
                                    {"t_s": 1.0, "target_m": [0.03, 0.0, 0.0], "hold": True},
                                    {"t_s": RELEASE_S, "target_m": [0.03, 0.0, 0.0], "released": True}]},
            "network": {"delay_ms": delay_ms}, "device": {"presence_sensor": sensor}}


def fly(runner, sc, out):
    os.makedirs(out, exist_ok=True)
    path = os.path.join(out, "scenario.yaml")
    with open(path, "w") as f:
        json.dump(sc, f)
    subprocess.run([runner, "--scenario", path, "--out", out, "--quiet"], check=True, stdout=subprocess.DEVNULL,
                   stderr=subprocess.DEVNULL)
    s = json.load(open(os.path.join(out, "summary.json")))
    rows = [r for r in csv.DictReader(open(os.path.join(out, "log.csv"))) if float(r["t"]) > RELEASE_S + 3.0]
    dq = [math.sqrt(sum(float(r["dq_%d" % c]) ** 2 for c in range(3))) for r in rows]
    q = [math.sqrt(sum(float(r["q_%d" % c]) ** 2 for c in range(3))) for r in rows]
    return {"rms_qdot_mps": math.sqrt(sum(x * x for x in dq) / len(dq)), "max_q_m": max(q),
            "max_tracking_m": s["max_tracking_error_m"], "min_E_J": s["min_energy_reservoir_J"],
            "modulated": s["pspm_modulated"]}


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--runner", required=True)
    ap.add_argument("--delays", default=",".join(str(d) for d in DELAYS_MS), help="one-way delays [ms]")
    ap.add_argument("--out", default=None)
    a = ap.parse_args()
    out = a.out or tempfile.mkdtemp(prefix="released_device_")
    results = []
    for sensor in (False, True):
        for d in [float(x) for x in a.delays.split(",")]:
            r = dict(fly(a.runner, scenario(d, sensor), os.path.join(out, "%s_%g" % (sensor, d))), presence_sensor=sensor,
                     delay_ms=d)
            results.append(r)
            print("presence sensor %-5s delay %5.0f ms each way: RMS of q_dot after the release %.4f m/s, largest |q| "
                  "%.4f m, max tracking %.3f m, min E %.3f J, modulated %d" % (
                      sensor, d, r["rms_qdot_mps"], r["max_q_m"], r["max_tracking_m"], r["min_E_J"], r["modulated"]),
                  flush=True)
    with open(os.path.join(out, "sweep.json"), "w") as f:
        json.dump(results, f, indent=1)
    print("released_device_sweep: %s" % os.path.join(out, "sweep.json"))
    return 0


if __name__ == "__main__":
    sys.exit(main())
