#!/usr/bin/env python3
"""Contract test of scenario_runner's command line and outputs (docs/scenarios.md).

    test_scenario_runner_cli.py PATH_TO_scenario_runner PACKAGE_SOURCE_DIR JUNIT_XML_OUT

Runs the built executable on the package's scenarios (short durations) and checks:
  (a) log.csv header = the contract column list, every row complete and finite, row counts at
      the default 100 Hz and at --log-rate 10;
  (b) determinism: same scenario/seed/overrides => byte-identical log.csv; other seed => different;
  (c) summary.json: every contract field with its type, uav_seconds_per_wall_second =
      N * sim_time_s / wall_time_s, params reflects --set overrides;
  (d) every contract --set key is accepted;
  (e) errors (unknown key, bad value, wrong type, uavs.count on a fixed formation, missing
      scenario file, missing --out): exit code 2 and stderr names the offender;
  (f) --log-rate 0: summary.json only.
Each check is one JUnit testcase (catkin reads tests/failures/errors). Exit 1 on any failure.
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
import xml.etree.ElementTree as ET
sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from checks import check  # noqa: E402  (test/scripts/checks.py: raises also under python -O)

TIMEOUT_S = 60


class Checker:
    def __init__(self):
        self.cases = []  # (name, seconds, failure message or None)

    def run(self, name, fn):
        t0 = time.monotonic()
        try:
            fn()
            msg = None
        except AssertionError as e:
            msg = str(e) or "assertion failed"
        except Exception as e:  # a crash of the check itself is a failure too, with its cause
            msg = "%s: %s" % (type(e).__name__, e)
        dt = time.monotonic() - t0
        self.cases.append((name, dt, msg))
        print("%-55s %s (%.2f s)%s" % (name, "FAIL" if msg else "ok", dt, ("\n    " + msg) if msg else ""))

    def write_junit(self, path):
        failures = sum(1 for c in self.cases if c[2])
        suite = ET.Element("testsuite", {
            "name": "scenario_runner_cli", "tests": str(len(self.cases)),
            "failures": str(failures), "errors": "0", "skipped": "0",
            "time": "%.3f" % sum(c[1] for c in self.cases)})
        for name, dt, msg in self.cases:
            tc = ET.SubElement(suite, "testcase", {
                "classname": "scenario_runner_cli", "name": name, "time": "%.3f" % dt})
            if msg:
                f = ET.SubElement(tc, "failure", {"message": msg.splitlines()[0][:200]})
                f.text = msg
        d = os.path.dirname(os.path.abspath(path))
        os.makedirs(d, exist_ok=True)
        ET.ElementTree(suite).write(path, encoding="utf-8", xml_declaration=True)
        return failures


def contract_columns(n):
    """The log.csv columns of docs/scenarios.md, in order, for n UAVs: the contract's, then its
    compatible extension (u^p of the proximity term, up<i>_0..2, after every contract column)."""
    cols = ["t"]
    for name in ("q", "dq", "tau", "f", "y", "ybar"):
        cols += ["%s_%d" % (name, k) for k in range(3)]
    cols.append("E")
    for i in range(1, n + 1):
        for name in ("x", "v", "p", "dp", "ut", "uc", "uo", "rpy"):
            cols += ["%s%d_%d" % (name, i, k) for k in range(3)]
        cols += ["rpyhat%d_%d" % (i, k) for k in range(2)]
    for i in range(1, n + 1):
        cols += ["up%d_%d" % (i, k) for k in range(3)]
    return cols


CONTRACT_SUMMARY = {  # field -> accepted JSON types (bool excluded separately)
    "sim_time_s": (int, float),
    "wall_time_s": (int, float),
    "uav_seconds_per_wall_second": (int, float),
    "collisions": (int,),
    "min_interdistance_m": (int, float),
    "max_edge_distance_m": (int, float),
    "separations": (int,),
    "min_obstacle_clearance_m": (int, float),
    "max_tracking_error_m": (int, float),
    "min_energy_reservoir_J": (int, float),
    "master_energy_in_J": (int, float),
    "cf_rms_error_deg": (int, float),
    "params": (dict,),
}


def main():
    if len(sys.argv) != 4:
        print(__doc__, file=sys.stderr)
        return 2
    runner, pkg, junit = os.path.abspath(sys.argv[1]), os.path.abspath(sys.argv[2]), sys.argv[3]
    scen = os.path.join(pkg, "config", "scenarios")
    square = os.path.join(scen, "square_passage.yaml")
    swarm = os.path.join(scen, "swarm.yaml")
    tmp = tempfile.mkdtemp(prefix="scenario_runner_cli.")
    counter = [0]

    def run(scenario, *args, out=True):
        """Runs the runner; returns (returncode, stdout, stderr, out_dir)."""
        counter[0] += 1
        d = os.path.join(tmp, "run%03d" % counter[0])
        cmd = [runner, "--scenario", scenario] + (["--out", d] if out else []) + ["--quiet"] + list(args)
        p = subprocess.run(cmd, stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                           universal_newlines=True, timeout=TIMEOUT_S)
        return p.returncode, p.stdout, p.stderr, d

    def run_ok(scenario, *args):
        rc, _, err, d = run(scenario, *args)
        check(rc == 0, "exit %d for %s %s; stderr: %s" % (rc, os.path.basename(scenario), " ".join(args), err.strip()))
        return d

    def read_log(d):
        with open(os.path.join(d, "log.csv")) as f:
            lines = f.read().splitlines()
        check(lines, "log.csv is empty")
        return lines[0].split(","), [ln.split(",") for ln in lines[1:]]

    def summary(d):
        with open(os.path.join(d, "summary.json")) as f:
            return json.load(f)

    def sha(d):
        with open(os.path.join(d, "log.csv"), "rb") as f:
            return hashlib.sha256(f.read()).hexdigest()

    c = Checker()

    # ---- (a) log.csv
    def header_n4():
        d = run_ok(square, "--duration", "0.5")
        header, rows = read_log(d)
        expected = contract_columns(4)
        check(header == expected, "header differs from the contract: %s" % first_difference(header, expected))
        bad = [(i + 2, len(r)) for i, r in enumerate(rows) if len(r) != len(expected)]
        check(not bad, "rows with a wrong field count (line, fields): %s of %d" % (bad[:5], len(expected)))
        for i, r in enumerate(rows):
            for j, v in enumerate(r):
                try:
                    x = float(v)
                except ValueError:
                    raise AssertionError("line %d column %s: %r is not a number" % (i + 2, header[j], v))
                check(math.isfinite(x), "line %d column %s: %r is not finite" % (i + 2, header[j], v))
    c.run("a_log_header_is_contract_columns_n4_rows_finite", header_n4)

    def header_n9():  # the per-UAV blocks follow uavs.count on a scalable scenario
        d = run_ok(swarm, "--set", "uavs.count=9", "--duration", "0.2")
        header, rows = read_log(d)
        expected = contract_columns(9)
        check(header == expected, "header differs for N=9: %s" % first_difference(header, expected))
        check(all(len(r) == len(expected) for r in rows), "a row has a wrong field count")
    c.run("a_log_header_follows_uavs_count_n9", header_n9)

    def rows_default_rate():
        dur = 1.5
        d = run_ok(square, "--duration", str(dur))
        _, rows = read_log(d)
        want = int(round(dur * 100)) + 1
        check(len(rows) == want, "%d rows at the default rate, expected %d" % (len(rows), want))
        t = [float(r[0]) for r in rows]
        check(abs(t[0]) < 1e-9 and abs(t[-1] - dur) < 1e-6, "t from %g to %g, expected 0 to %g" % (t[0], t[-1], dur))
        steps = [b - a for a, b in zip(t, t[1:])]
        check(all(abs(s - 0.01) < 1e-6 for s in steps), "t steps not 0.01 s: %s" % sorted(set(steps))[:5])
    c.run("a_log_rows_at_100hz_default", rows_default_rate)

    def rows_rate_10():
        dur = 2.0
        d = run_ok(square, "--duration", str(dur), "--log-rate", "10")
        _, rows = read_log(d)
        want = int(round(dur * 10)) + 1
        check(len(rows) == want, "%d rows at --log-rate 10, expected %d" % (len(rows), want))
    c.run("a_log_rows_at_log_rate_10", rows_rate_10)

    # ---- (b) determinism
    args_b = ["--duration", "1", "--seed", "7", "--set", "network.jitter_ms=5", "--set", "network.loss=0.1"]

    def deterministic():
        h1, h2 = sha(run_ok(square, *args_b)), sha(run_ok(square, *args_b))
        check(h1 == h2, "two identical runs gave different log.csv (sha256 %s vs %s)" % (h1, h2))
    c.run("b_same_seed_gives_byte_identical_log", deterministic)

    def other_seed():
        h1 = sha(run_ok(square, *args_b))
        other = list(args_b)
        other[other.index("--seed") + 1] = "8"
        h2 = sha(run_ok(square, *other))
        check(h1 != h2, "--seed 7 and --seed 8 gave the same log.csv")
    c.run("b_other_seed_gives_different_log", other_seed)

    # ---- (c) summary.json
    def summary_fields():
        s = summary(run_ok(square, "--duration", "1"))
        missing = [k for k in CONTRACT_SUMMARY if k not in s]
        check(not missing, "summary.json lacks %s" % missing)
        wrong = ["%s=%r" % (k, s[k]) for k, types in CONTRACT_SUMMARY.items()
                 if isinstance(s[k], bool) or not isinstance(s[k], types)
                 or (isinstance(s[k], float) and not math.isfinite(s[k]))]
        check(not wrong, "wrong types / non-finite: %s" % wrong)
        check(s["sim_time_s"] == 1, "sim_time_s %r for --duration 1" % s["sim_time_s"])
        check(s["wall_time_s"] > 0, "wall_time_s %r" % s["wall_time_s"])
        check(s["collisions"] >= 0 and s["separations"] >= 0, "negative counts")
    c.run("c_summary_has_contract_fields_and_types", summary_fields)

    def throughput_relation():
        for scenario, extra in ((square, []), (swarm, ["--set", "uavs.count=16"])):
            s = summary(run_ok(scenario, "--duration", "1", "--log-rate", "0", *extra))
            n = s["params"]["uavs"]["count"]
            want = n * s["sim_time_s"] / s["wall_time_s"]
            got = s["uav_seconds_per_wall_second"]
            # wall_time_s is printed to ~1e-9 s, so the relation holds to ~1e-6 relative.
            check(abs(got - want) <= 1e-5 * want + 1e-6, "%s: uav_seconds_per_wall_second %r != N*sim/wall = %d*%r/%r = %r" % (
                    os.path.basename(scenario), got, n, s["sim_time_s"], s["wall_time_s"], want))
    c.run("c_uav_seconds_per_wall_second_is_n_sim_over_wall", throughput_relation)

    def params_reflect_overrides():
        s = summary(run_ok(square, "--duration", "0.2", "--log-rate", "0",
                           "--set", "network.delay_ms=42", "--set", "pspm.K_f=[1,2,3]",
                           "--set", "teleop.lambda=7.5", "--set", "sets.control=[2,3]"))
        p = s["params"]
        check(p["network"]["delay_ms"] == 42, "params.network.delay_ms = %r" % p["network"]["delay_ms"])
        check(p["pspm"]["K_f"] == [1, 2, 3], "params.pspm.K_f = %r" % p["pspm"]["K_f"])
        check(p["teleop"]["lambda"] == 7.5, "params.teleop.lambda = %r" % p["teleop"]["lambda"])
        check(p["sets"]["control"] == [2, 3], "params.sets.control = %r" % p["sets"]["control"])
        check(p["duration_s"] == 0.2, "params.duration_s = %r" % p["duration_s"])
        s2 = summary(run_ok(square, "--duration", "0.2", "--log-rate", "0", "--set", "pspm.K_f=2"))
        kf = s2["params"]["pspm"]["K_f"]
        check(kf == 2 or kf == [2, 2, 2], "scalar pspm.K_f=2 resolved to %r" % kf)
    c.run("c_params_reflect_set_overrides", params_reflect_overrides)

    # ---- (d) every contract key accepted
    fast = ["--duration", "0.2", "--log-rate", "0"]
    accepted = [
        (square, "teleop.lambda=10"), (square, "pspm.K=50"), (square, "pspm.B=2"),
        (square, "pspm.K_f=0.5"), (square, "pspm.K_f=[0.5,0,1]"), (square, "pspm.E_max=2"),
        (square, "sets.control=[1,2]"), (square, "sets.sensing=[1,3,4]"),
        (square, "feedback.mode=velocity_and_obstacle"), (square, "feedback.mode=velocity"),
        (square, "feedback.mode=obstacle"), (square, "feedback.mode=leader"),
        (square, "network.delay_ms=50"), (square, "network.jitter_ms=5"), (square, "network.loss=0.2"),
        (square, "network.reorder=0.1"), (square, "network.duplicate=0.1"),
        (swarm, "uavs.count=9"), (square, "operator.stiffness_Npm=200"),
    ]
    for scenario, kv in accepted:
        def accept(scenario=scenario, kv=kv):
            s = summary(run_ok(scenario, "--set", kv, *fast))
            key, val = kv.split("=", 1)
            node = s["params"]
            for part in key.split("."):
                check(isinstance(node, dict) and part in node, "params has no %s" % key)
                node = node[part]
            want = json.loads(val) if val[0] in "[0123456789-" else val
            # A scalar gain may resolve to the same value on the three axes.
            check(node == want or node == [want] * 3, "params.%s = %r after --set %s" % (key, node, kv))
        key, val = kv.split("=", 1)
        tag = "%s_%s" % (key, val.replace("[", "").replace("]", "").replace(",", "_"))
        c.run("d_set_accepted_%s" % tag, accept)

    # ---- (e) errors: exit 2, stderr names the offender
    def expect_error(scenario, args, needle, out=True):
        rc, _, err, _ = run(scenario, *args, out=out)
        check(rc == 2, "exit code %d (expected 2) for %s; stderr: %s" % (rc, " ".join(args), err.strip()))
        check(needle in err, "stderr does not name %r: %s" % (needle, err.strip()))

    errors = [
        ("unknown_key", square, ["--set", "pspm.Kx=1"], "pspm.Kx", True),
        ("bad_value", square, ["--set", "network.loss=2"], "network.loss", True),
        ("wrong_type", square, ["--set", "teleop.lambda=abc"], "teleop.lambda", True),
        # square_passage's formation has exactly 4 UAVs: any other count is an error.
        ("uavs_count_on_fixed_formation", square, ["--set", "uavs.count=5"], "uavs.count", True),
        ("missing_scenario_file", os.path.join(tmp, "no_such_scenario.yaml"), [], "no_such_scenario.yaml", True),
        ("missing_out", square, ["--duration", "0.2"], "--out", False),
    ]
    for name, scenario, args, needle, out in errors:
        c.run("e_error_exit2_%s" % name,
              lambda scenario=scenario, args=args, needle=needle, out=out:
              expect_error(scenario, args + fast, needle, out))

    # ---- (f) --log-rate 0
    def log_rate_zero():
        d = run_ok(square, "--duration", "0.5", "--log-rate", "0")
        check(not os.path.exists(os.path.join(d, "log.csv")), "log.csv written at --log-rate 0")
        s = summary(d)
        check(s["sim_time_s"] == 0.5, "summary sim_time_s %r" % s["sim_time_s"])
    c.run("f_log_rate_0_writes_summary_only", log_rate_zero)

    shutil.rmtree(tmp, ignore_errors=True)
    failures = c.write_junit(junit)
    print("%d checks, %d failures; JUnit: %s" % (len(c.cases), failures, junit))
    return 1 if failures else 0


def first_difference(got, want):
    for i, (a, b) in enumerate(zip(got, want)):
        if a != b:
            return "column %d is %r, expected %r (%d vs %d columns)" % (i, a, b, len(got), len(want))
    return "%d columns, expected %d" % (len(got), len(want))


if __name__ == "__main__":
    sys.exit(main())
