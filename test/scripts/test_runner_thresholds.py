#!/usr/bin/env python3
"""Every Safe Module rule from both sides of its threshold, in the scenario runner's closed loop
(docs/reliability.md "Faults and thresholds").

    test_runner_thresholds.py PATH_TO_scenario_runner PACKAGE_SOURCE_DIR JUNIT_XML_OUT [--report FILE.json]

On experiment 1 (config/scenarios/square_passage.yaml, 20 s), for each rule a fault of the size
just below its threshold and one just above, each at three onsets (6.0, 8.0 and 10.3 s: other
phases of the loops and other moments of the passage), on UAV 2:
  below: no takeover of any UAV;
  above: exactly one takeover, of UAV 2, for the rule's reason, every time, with the reaction
         time (takeover - onset, simulated s) inside the rule's bound, and UAV 2 landed at the end.
"Just" is the resolution the rule can see: one period of the stream it watches (the 120 Hz
setpoints and mocap, the 500 Hz IMU), or a fraction of the level for the level rules.
Then a second fault during a takeover, the position layer killed and restarted, the master lost
by the whole team, and byte-identical repeats. One JUnit testcase per check; with --report the
measured reaction times go to a JSON file (the table of docs/reliability.md).
Python 3 standard library only.
"""
import hashlib
import json
import math
import os
import shutil
import subprocess
import sys
import tempfile
import time

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from campaign_junit import run_checks, write_suite  # noqa: E402

FAULTY = 2
ONSETS = (6.0, 8.0, 10.3)
DURATION_S = 20.0

# rule -> (fault kind, threshold text, below {key: value}, above {key: value}, extra --set,
#          reaction bound [s] above the threshold)
# Thresholds (defaults, docs/scenarios.md): setpoint timeout 50 ms; rate 0.8 of 120 Hz over
# 0.5 s; jitter p99 excess (set to 20 ms here, the core default: with the flight's 40 ms a
# stall of more than 48 ms is already stale); tilt 30 deg; mocap timeout 60 ms; frozen 80 ms;
# jump 0.1 m; IMU heartbeat 80 ms; attitude error 10 deg low-passed over 0.2 s (steady error of a
# gyro bias b: b / k with k = 1/s); rotor residual 0.25 N m for 20 ms (a degraded rotor leaves
# ~1.1 N m times the fraction lost); clock back 20 ms.
RULES = [
    ("setpoint_stale", "position_silent", "silence > 50 ms",
     {"duration_s": 0.030}, {"duration_s": 0.070}, [], 0.07),
    ("setpoint_rate_low", "setpoint_rate", "< 80 % of 120 Hz",
     {"magnitude": 0.9}, {"magnitude": 0.7}, [], 0.6),
    ("setpoint_jitter", "setpoint_stall", "p99 gap excess > 20 ms",
     {"magnitude": 0.010}, {"magnitude": 0.030}, ["safe_module.max_jitter_ms=20"], 1.1),
    ("setpoint_out_of_range", "setpoint_tilt", "tilt > 30 deg",
     {"magnitude": math.radians(30.0) - 0.01, "duration_s": 0.005},
     {"magnitude": math.radians(30.0) + 0.01, "duration_s": 0.005}, [], 0.02),
    ("mocap_stale", "mocap_dropout", "no mocap > 60 ms",
     {"duration_s": 0.040}, {"duration_s": 0.080}, [], 0.08),
    ("mocap_frozen", "mocap_freeze", "same pose >= 80 ms",
     {"duration_s": 0.060}, {"duration_s": 0.100}, [], 0.1),
    ("mocap_jump", "mocap_jump", "jump > 0.1 m",
     {"magnitude": 0.08}, {"magnitude": 0.12}, [], 0.02),
    ("imu_stale", "imu_loss", "no IMU > 80 ms",
     {"duration_s": 0.060}, {"duration_s": 0.100}, [], 0.1),
    ("imu_stale", "imu_saturation", "gyro at full scale > 80 ms",
     {"duration_s": 0.060}, {"duration_s": 0.100}, [], 0.1),
    ("attitude_mismatch", "imu_bias", "estimate error > 10 deg",
     {"magnitude": 0.12}, {"magnitude": 0.25}, [], 2.5),
    ("rotor_fault", "rotor_degrade", "residual > 0.25 N m",
     {"magnitude": 0.20}, {"magnitude": 0.30}, [], 0.5),
    ("rotor_fault", "rotor_loss", "residual > 0.25 N m for 20 ms",
     {"duration_s": 0.010}, {"duration_s": 0.040}, [], 0.1),
    ("clock_jump", "clock_jump", "clock back > 20 ms",
     {"magnitude": 0.010}, {"magnitude": 0.030}, [], 0.01),
]


def flow(d):
    return "{" + ", ".join("%s: %s" % (k, repr(v) if isinstance(v, float) else v) for k, v in d.items()) + "}"


def run(runner, scenario, out, faults, sets=(), log_rate=0):
    cmd = [runner, "--scenario", scenario, "--out", out, "--quiet", "--log-rate", str(log_rate),
           "--set", "duration_s=%g" % DURATION_S, "--set", "faults=[%s]" % ", ".join(flow(f) for f in faults)]
    for s in sets:
        cmd += ["--set", s]
    p = subprocess.run(cmd, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, timeout=300)
    if p.returncode != 0:
        raise AssertionError("runner exit %d: %s" % (p.returncode, p.stderr[-1500:]))
    with open(os.path.join(out, "summary.json")) as f:
        return json.load(f)


def fault(kind, at_s, params, uav=FAULTY):
    d = {"kind": kind, "uav": uav, "at_s": at_s}
    d.update(params)
    return d


def others_untouched(s):
    """None when no UAV but the faulty one touched anything, else the message."""
    bad = [e for e in s["contact_events"] if e["uav"] != FAULTY and e.get("other_uav") != FAULTY]
    return "contacts of other UAVs: %s" % bad if bad else None


def main():
    runner, src, xml_out = sys.argv[1], sys.argv[2], sys.argv[3]
    report = sys.argv[sys.argv.index("--report") + 1] if "--report" in sys.argv else None
    scenario = os.path.join(src, "config/scenarios/square_passage.yaml")
    tmp = tempfile.mkdtemp(prefix="runner_thresholds_")
    t0 = time.time()
    cases, table = [], []

    def side_checks(rule, kind, text, below, above, sets, bound):
        def below_fn():
            for at in ONSETS:
                s = run(runner, scenario, os.path.join(tmp, "b"), [fault(kind, at, below)], sets)
                if s["takeovers"]:
                    return "%s %s at %.1f s: takeover %s" % (kind, below, at, s["takeovers"])
                if s["collisions"]:
                    return "%s %s at %.1f s: %d collisions" % (kind, below, at, s["collisions"])
            return None

        def above_fn():
            reactions = []
            for at in ONSETS:
                s = run(runner, scenario, os.path.join(tmp, "a"), [fault(kind, at, above)], sets)
                tk = s["takeovers"]
                if len(tk) != 1 or tk[0]["uav"] != FAULTY or tk[0]["reason"] != rule:
                    return "%s %s at %.1f s: takeovers %s, expected one of UAV %d for %s" % (kind, above, at, tk, FAULTY, rule)
                r = tk[0]["reaction_s"]
                if r is None or not (-1e-9 <= r <= bound):
                    return "%s at %.1f s: reaction %s s outside [0, %g]" % (kind, at, r, bound)
                if s["final_modes"][str(FAULTY)] != "landed":
                    return "%s at %.1f s: UAV %d ends %s" % (kind, at, FAULTY, s["final_modes"][str(FAULTY)])
                msg = others_untouched(s)
                if msg:
                    return "%s at %.1f s: %s" % (kind, at, msg)
                reactions.append(r)
            table.append({"rule": rule, "fault": kind, "threshold": text, "below": below, "above": above,
                          "reaction_s": reactions})
            print("    %-22s %-16s below %-40s above %-40s reaction %s ms" % (
                rule, kind, below, above, "/".join("%.0f" % (1e3 * r) for r in reactions)))
            return None

        return [("%s_%s_below_threshold_no_takeover" % (rule, kind), below_fn),
                ("%s_%s_above_threshold_takeover_every_time" % (rule, kind), above_fn)]

    checks = [("clean_flight_no_takeover", lambda: (lambda s: "takeovers %s" % s["takeovers"] if s["takeovers"] else None)(
        run(runner, scenario, os.path.join(tmp, "clean"), [])))]
    for spec in RULES:
        checks += side_checks(*spec)

    def second_fault(first, second, want_mode, want_blind):
        def fn():
            s = run(runner, scenario, os.path.join(tmp, "second"), [first, second])
            tk = s["takeovers"]
            if len(tk) != 1 or tk[0]["uav"] != FAULTY:
                return "takeovers %s" % tk
            if s["final_modes"][str(FAULTY)] != want_mode:
                return "UAV %d ends %s, expected %s" % (FAULTY, s["final_modes"][str(FAULTY)], want_mode)
            if want_blind and tk[0]["blind_reason"] != want_blind:
                return "blind descent for %s, expected %s" % (tk[0]["blind_reason"], want_blind)
            return others_untouched(s)
        return fn

    silent = fault("position_silent", 8.0, {})
    checks += [
        ("second_fault_mocap_freeze_during_hover_goes_blind",
         second_fault(silent, fault("mocap_freeze", 8.5, {}), "landed", "mocap_frozen")),
        ("second_fault_mocap_jump_during_hover_goes_blind",
         second_fault(silent, fault("mocap_jump", 8.5, {"magnitude": 0.5}), "landed", "mocap_jump")),
        ("second_fault_rotor_loss_during_hover_stops_motors",
         second_fault(silent, fault("rotor_loss", 9.0, {}), "landed", None)),
        ("second_fault_nan_setpoint_during_hover_ignored",
         second_fault(silent, fault("nan_setpoint", 8.5, {}), "landed", None)),
    ]

    def restart():
        s = run(runner, scenario, os.path.join(tmp, "restart"), [fault("position_restart", 8.0, {"duration_s": 2.0})])
        tk = s["takeovers"]
        if len(tk) != 1 or tk[0]["reason"] != "setpoint_stale" or tk[0]["reaction_s"] > 0.07:
            return "takeovers %s" % tk
        if s["final_modes"][str(FAULTY)] != "landed":  # the restarted layer does not get the UAV back
            return "UAV %d ends %s" % (FAULTY, s["final_modes"][str(FAULTY)])
        return others_untouched(s)

    def master_lost():
        out = os.path.join(tmp, "master")
        lost = [fault("master_lost", 8.0, {"duration_s": 3.0}, uav=i) for i in (1, 2, 3, 4)]
        s = run(runner, scenario, out, lost, log_rate=50)
        if s["takeovers"] or s["collisions"] or s["separations"]:
            return "takeovers %s, collisions %d, separations %d" % (s["takeovers"], s["collisions"], s["separations"])
        if s["min_energy_reservoir_J"] < 0:
            return "E(k) < 0"
        # The command goes stale after 0.5 s and decays through H: u^t of (14) goes to zero and the
        # VPs keep only their formation and obstacle behaviour.
        with open(os.path.join(out, "log.csv")) as f:
            head = f.readline().strip().split(",")
            rows = [list(map(float, l.split(","))) for l in f]

        def peak(base, t_from, t_to):
            cols = [[head.index("%s%d_%d" % (base, i, c)) for c in range(3)] for i in (1, 2, 3, 4)]
            return max(math.sqrt(sum(r[c] ** 2 for c in cs)) for r in rows if t_from <= r[0] < t_to for cs in cols)

        ut_before, ut_during = peak("ut", 6.0, 8.0), peak("ut", 9.5, 11.0)
        v_before, v_during = peak("dp", 6.0, 8.0), peak("dp", 9.5, 11.0)
        print("    master lost 8-11 s: |u^t| %.3f -> %.4f m/s, VP speed %.2f -> %.3f m/s (1.5-3 s into the loss)" % (
            ut_before, ut_during, v_before, v_during))
        if ut_during > 0.01:
            return "u^t still %.3f m/s 1.5 s after the master was lost" % ut_during
        if v_during > 0.5 * v_before:
            return "VPs at %.2f m/s 1.5 s after the master was lost (%.2f before)" % (v_during, v_before)
        return None

    def repeatable():
        digests = []
        for rep in (1, 2):
            out = os.path.join(tmp, "rep%d" % rep)
            run(runner, scenario, out, [fault("imu_bias", 8.0, {"magnitude": 0.25}),
                                        fault("mocap_jump", 8.0, {"magnitude": 0.08}, uav=3),
                                        fault("clock_jump", 9.0, {"magnitude": 1.0}, uav=4)], log_rate=20)
            with open(os.path.join(out, "log.csv"), "rb") as f:
                digests.append(hashlib.sha256(f.read()).hexdigest())
        return None if digests[0] == digests[1] else "log.csv differs between two identical runs"

    checks += [("node_killed_and_restarted_stays_taken_over", restart),
               ("master_lost_team_stops_no_takeover", master_lost),
               ("faulty_runs_byte_identical", repeatable)]
    run_checks(cases, checks)
    if report:
        with open(report, "w") as f:
            json.dump(table, f, indent=1)
    failures = write_suite("runner_thresholds", cases, xml_out, t0)
    shutil.rmtree(tmp, ignore_errors=True)
    return 1 if failures else 0


if __name__ == "__main__":
    sys.exit(main())
