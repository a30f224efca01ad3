#!/usr/bin/env python3
"""The scenario runner flies the nodes' stack, Safe Module included, and takes faults as
scenario keys (docs/scenarios.md "Faults").

    test_runner_faults.py PATH_TO_scenario_runner PACKAGE_SOURCE_DIR JUNIT_XML_OUT

On experiment 1 (config/scenarios/square_passage.yaml, 30 s):
  (a) clean: no takeover, every UAV's final mode pass_through, 4 of 4 past the wall;
  (b) each of position_silent, nan_setpoint, mocap_freeze, imu_loss, rotor_loss on UAV 2 at 8 s: exactly one
      takeover, of UAV 2, for the fault's reason, within 100 ms of simulated time of the onset
      (reaction_s in [0, 0.1]), UAV 2 landed at the end, every other UAV still in pass_through;
  (c) each fault run twice: byte-identical log.csv and identical takeovers;
  (d) bad fault entries (unknown kind, UAV out of range, missing at_s, unknown key) exit 2 and
      name the key.
A lost rotor ends "landed" with the motors off at once (nothing can hover on three rotors).
One JUnit testcase per check. Python 3 standard library only.
"""
import hashlib
import json
import os
import shutil
import subprocess
import sys
import tempfile
import time
import xml.etree.ElementTree as ET
sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from checks import check  # noqa: E402  (test/scripts/checks.py: raises also under python -O)

EXPECTED_REASON = {
    "position_silent": "setpoint_stale",
    "nan_setpoint": "setpoint_non_finite",
    "mocap_freeze": "mocap_frozen",
    "imu_loss": "imu_stale",
    "rotor_loss": "rotor_fault",
}
ONSET_S = 8.0
FAULTY = 2


def run(runner, scenario, out, sets=(), log_rate=20):
    cmd = [runner, "--scenario", scenario, "--out", out, "--quiet", "--log-rate", str(log_rate)]
    for s in sets:
        cmd += ["--set", s]
    p = subprocess.run(cmd, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, timeout=300)
    return p


def summary(out):
    with open(os.path.join(out, "summary.json")) as f:
        return json.load(f)


def digest(path):
    with open(path, "rb") as f:
        return hashlib.sha256(f.read()).hexdigest()


def main():
    runner, src, xml_out = sys.argv[1], sys.argv[2], sys.argv[3]
    scenario = os.path.join(src, "config/scenarios/square_passage.yaml")
    tmp = tempfile.mkdtemp(prefix="runner_faults_")
    cases = []

    def case(name, fn):
        t0 = time.monotonic()
        try:
            fn()
            msg = None
        except AssertionError as e:
            msg = str(e) or "assertion failed"
        except Exception as e:
            msg = "%s: %s" % (type(e).__name__, e)
        cases.append((name, time.monotonic() - t0, msg))
        print("%-45s %s%s" % (name, "FAIL" if msg else "ok", ("\n    " + msg) if msg else ""))

    def clean():
        out = os.path.join(tmp, "clean")
        p = run(runner, scenario, out)
        check(p.returncode == 0, p.stderr[-2000:])
        s = summary(out)
        check(s["takeovers"] == [], "takeovers in a clean flight: %s" % s["takeovers"])
        check(set(s["final_modes"].values()) == {"pass_through"}, s["final_modes"])
        check(s["uavs_past_line"] == 4, "past the wall: %s" % s["uavs_past_line"])
        check(s["collisions"] == 0, "collisions: %s" % s["collisions"])

    case("clean_flight_has_no_takeover", clean)

    def fault(kind):
        def fn():
            spec = "faults=[{kind: %s, uav: %d, at_s: %g}]" % (kind, FAULTY, ONSET_S)
            runs = []
            for rep in (1, 2):
                out = os.path.join(tmp, "%s_%d" % (kind, rep))
                p = run(runner, scenario, out, [spec])
                check(p.returncode == 0, p.stderr[-2000:])
                runs.append((summary(out), digest(os.path.join(out, "log.csv"))))
            s = runs[0][0]
            tk = s["takeovers"]
            print("    %s: takeovers %s, final modes %s" % (kind, tk, s["final_modes"]))
            check(len(tk) == 1, "expected one takeover, got %s" % tk)
            t = tk[0]
            check(t["uav"] == FAULTY, "takeover of UAV %s, fault on UAV %d" % (t["uav"], FAULTY))
            check(t["reason"] == EXPECTED_REASON[kind], "reason %s, expected %s" % (t["reason"], EXPECTED_REASON[kind]))
            check(t["reaction_s"] is not None and 0.0 <= t["reaction_s"] <= 0.1 + 1e-9, "reaction %s s (the bar: 0.1 s)" % t["reaction_s"])
            check(abs(t["at_s"] - (ONSET_S + t["reaction_s"])) < 1e-6, t)
            modes = s["final_modes"]
            check(modes[str(FAULTY)] == "landed", "UAV %d ends in %s, not landed" % (FAULTY, modes[str(FAULTY)]))
            others = {k: v for k, v in modes.items() if k != str(FAULTY)}
            check(set(others.values()) == {"pass_through"}, "other UAVs: %s" % others)
            check(runs[0][1] == runs[1][1], "log.csv differs between two identical runs")
            check(runs[0][0]["takeovers"] == runs[1][0]["takeovers"], "takeovers differ between runs")
        return fn

    for kind in EXPECTED_REASON:
        case("fault_%s_caught_within_100ms_and_lands" % kind, fault(kind))

    def bad_entries():
        for spec, key in [
            ("faults=[{kind: bogus, uav: 2, at_s: 8}]", "faults[0].kind"),
            ("faults=[{kind: imu_loss, uav: 5, at_s: 8}]", "faults[0].uav"),
            ("faults=[{kind: imu_loss, uav: 0, at_s: 8}]", "faults[0].uav"),
            ("faults=[{kind: imu_loss, uav: 2}]", "faults[0].at_s"),
            ("faults=[{kind: imu_loss, uav: 2, at_s: 8, when: 3}]", "faults[0].when"),
            ("faults=[{kind: imu_loss, at_s: 8}]", "faults[0].uav"),
            ("faults={kind: imu_loss}", "faults"),
        ]:
            p = run(runner, scenario, os.path.join(tmp, "bad"), [spec], log_rate=0)
            check(p.returncode == 2, "%s: exit %d, expected 2" % (spec, p.returncode))
            check(key in p.stderr, "%s: stderr does not name %s: %s" % (spec, key, p.stderr.strip()[-300:]))

    case("bad_fault_entries_name_the_key", bad_entries)

    failures = sum(1 for c in cases if c[2])
    suite = ET.Element("testsuite", {"name": "runner_faults", "tests": str(len(cases)), "failures": str(failures),
                                     "errors": "0", "skipped": "0", "time": "%.3f" % sum(c[1] for c in cases)})
    for name, dt, msg in cases:
        tc = ET.SubElement(suite, "testcase", {"classname": "runner_faults", "name": name, "time": "%.3f" % dt})
        if msg:
            f = ET.SubElement(tc, "failure", {"message": msg.splitlines()[0][:200]})
            f.text = msg
    os.makedirs(os.path.dirname(os.path.abspath(xml_out)), exist_ok=True)
    ET.ElementTree(suite).write(xml_out, encoding="utf-8", xml_declaration=True)
    shutil.rmtree(tmp, ignore_errors=True)
    return 1 if failures else 0


if __name__ == "__main__":
    sys.exit(main())
