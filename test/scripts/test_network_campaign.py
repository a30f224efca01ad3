#!/usr/bin/env python3
"""The quick imperfect-communication campaign (scripts/campaign_network.py --quick, docs/reliability.md)
in make test: 18 link cases of experiment 1 (16 impairments with the scenario's reservoir, and a
starved reservoir at 0 and 500 ms), each flown with the paper's PSPM and with the compensated one.

    test_network_campaign.py PATH_TO_scenario_runner PACKAGE_SOURCE_DIR JUNIT_XML_OUT

One JUnit testcase per case: E(k) >= 0 at every master step, (17) at every master step (the
compensated PSPM), no collision, no separation, and every asked impairment really happened.
Plus:
  * degradation_is_measured: the impaired cases differ from the reference (haptic force error
    > 0 in each), the reference has none, and PSPM had to modulate in each starved case (the
    campaign reaches PSPM's regime, at 0 and at 500 ms);
  * checker_flags_violations: the campaign's own checker, fed summaries with E < 0, a (17)
    violation, a collision, a separation and an impairment that did not happen, flags each
    (the assertions above can fail);
  * resumed_grid_identical: a copy of results.jsonl without three flights of the paper's PSPM,
    and with a last line cut short (as a kill leaves it), is completed by the same command: it
    flies those three (and the reference again, for the trace they need, not as a row of its
    own), every flight's row is there once, and table.md and results.json are those of the
    whole run (results.json apart from its wall time); a row of another scenario file (its
    digest changed) is refused, exit 2.
Python 3 standard library only.
"""
import copy
import importlib.util
import json
import os
import shutil
import subprocess
import sys
import tempfile
import time

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from campaign_junit import run_checks, write_suite  # noqa: E402


def main():
    runner, src, xml_out = sys.argv[1], sys.argv[2], sys.argv[3]
    spec = importlib.util.spec_from_file_location("campaign_network", os.path.join(src, "scripts/campaign_network.py"))
    cn = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(cn)
    out = tempfile.mkdtemp(prefix="network_campaign_")
    t0 = time.time()
    p = subprocess.run([sys.executable, os.path.join(src, "scripts/campaign_network.py"), "--runner", runner, "--quick",
                        "--out", out], stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True, timeout=1200)
    print(p.stdout[-6000:])
    wall = time.time() - t0
    cases = []  # (name, failure message or None, seconds)
    res_path = os.path.join(out, "results.json")
    if not os.path.isfile(res_path):
        cases.append(("campaign_ran", "campaign_network.py exited %d without results" % p.returncode, wall))
        rs = []
    else:
        with open(res_path) as f:
            res = json.load(f)
        rs = res["results"]["square_passage"]
        cases.append(("campaign_ran", None if len(rs) == 18 else "expected 18 cases, got %d" % len(rs), wall))
        for r in rs:
            cases.append((r["case"], "; ".join(r["failures"]) or None, 0.0))

    def degradation():
        if not rs:
            return "no results"
        ref = [r for r in rs if r["delay_ms"] == 0 and r["loss"] == r["misorder"] == r["outage"] == "none"
               and r["reservoir"] == "default"]
        if len(ref) != 1 or ref[0]["force_error_rms_N"] != 0.0:
            return "the reference case must have zero force error against itself"
        flat = [r["case"] for r in rs if r is not ref[0] and not r["force_error_rms_N"] > 1e-6]
        if flat:
            return "impaired cases with no effect on the haptic force: %s" % flat
        starved = [r for r in rs if r["reservoir"] == "starved"]
        if sorted(r["delay_ms"] for r in starved) != [0, 500]:
            return "expected a starved-reservoir case at 0 and at 500 ms, got %s" % [r["case"] for r in starved]
        idle = [r["case"] for r in starved if not r["pspm_modulated"] > 0]
        if idle:
            return "PSPM never modulated in %s: the campaign does not reach PSPM's regime" % idle
        return None

    def checker():
        c = {"loss": "burst50", "misorder": "reorder25+dup25", "outage": "2s"}
        link = {"sent": 10, "lost": 5, "reordered": 2, "duplicated": 2, "delivered": 9, "outage_lost": 2}
        good = {"min_energy_reservoir_J": 0.1, "collisions": 0, "uav_uav_contacts": 0, "separations": 0,
                "master_passivity": {"violations": 0, "margin_J": 0.1}, "network": {"downlink": link, "uplink": link}}
        if cn.check(c, good, True):
            return "a good summary was flagged: %s" % cn.check(c, good, True)
        bad_ones = []
        for path, value in ((("min_energy_reservoir_J",), -1e-9), (("master_passivity", "violations"), 1),
                            (("collisions",), 1), (("separations",), 2), (("network", "uplink", "reordered"), 0),
                            (("network", "downlink", "outage_lost"), 0)):
            s = copy.deepcopy(good)
            d = s
            for k in path[:-1]:
                d = d[k]
            d[path[-1]] = value
            if not cn.check(c, s, True):
                bad_ones.append("/".join(path))
        s = copy.deepcopy(good)
        s["master_passivity"]["violations"] = 3
        if cn.check(c, s, False):
            return "with bound17 false, (17) must be reported, not flagged"
        return ("not flagged: %s" % bad_ones) if bad_ones else None

    def resumed():
        src_rows = os.path.join(out, "results.jsonl")
        if not os.path.isfile(res_path) or not os.path.isfile(src_rows):
            return "no complete grid to resume from"
        with open(src_rows) as f:
            lines = f.read().splitlines()
        ref = "square_passage/" + cn.case_name(next(c for c in cn.cases(True) if cn.is_reference(c)))
        paper = [l for l in lines if json.loads(l)["flight"] != ref and not json.loads(l)["zoh"]]
        dropped = paper[-3:]
        keep = [l for l in lines if l not in dropped]
        if len(lines) != 36 or len(dropped) != 3 or ref not in {json.loads(l)["flight"] for l in keep}:
            return "results.jsonl of the whole grid: %d rows, the reference %s" % (len(lines), ref)
        part = os.path.join(out, "resumed")
        os.makedirs(part)
        with open(os.path.join(part, "results.jsonl"), "w") as f:
            f.write("\n".join(keep) + "\n" + dropped[0][:len(dropped[0]) // 2])  # a line cut short
        q = subprocess.run([sys.executable, os.path.join(src, "scripts/campaign_network.py"), "--quick", "--out", part],
                           stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True, timeout=600)
        print(q.stdout[-1500:])
        if q.returncode != p.returncode:
            return "the resumed grid exited %d, the whole one %d" % (q.returncode, p.returncode)
        if "%d of the 36 flights already in" % len(keep) not in q.stdout or "last line was cut short" not in q.stdout:
            return "the resumed grid did not report %d flights already there and the cut line" % len(keep)
        with open(os.path.join(part, "results.jsonl")) as f:
            flights = [json.loads(l)["flight"] for l in f]
        if len(flights) != 36 or len(set(flights)) != 36:
            return "results.jsonl of the resumed grid has %d rows, %d flights" % (len(flights), len(set(flights)))
        for name in ("table.md",):
            with open(os.path.join(out, name)) as a, open(os.path.join(part, name)) as b:
                if a.read() != b.read():
                    return "%s of the resumed grid differs from the whole run's" % name
        with open(res_path) as a, open(os.path.join(part, "results.json")) as b:
            ra, rb = json.load(a), json.load(b)
        ra.pop("wall_s")
        rb.pop("wall_s")
        if json.dumps(ra, sort_keys=True) != json.dumps(rb, sort_keys=True):
            return "results.json of the resumed grid differs from the whole run's"
        other = os.path.join(out, "other_scenario")  # a row flown with another scenario file is not reused
        os.makedirs(other)
        with open(os.path.join(other, "results.jsonl"), "w") as f:
            for k, l in enumerate(lines):
                r = json.loads(l)
                if k == 5:
                    r["scenario_sha1"] = "0" * 40
                f.write(json.dumps(r, sort_keys=True) + "\n")
        q = subprocess.run([sys.executable, os.path.join(src, "scripts/campaign_network.py"), "--quick", "--out", other],
                           stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True, timeout=600)
        if q.returncode != 2 or "holds flights of another config/scenarios/square_passage.yaml" not in q.stdout:
            return "a row of another scenario file was not refused (exit %d): %s" % (q.returncode, q.stdout[-300:])
        return None

    run_checks(cases, (("degradation_is_measured", degradation), ("checker_flags_violations", checker),
                       ("resumed_grid_identical", resumed)))
    failures = write_suite("network_campaign", cases, xml_out, t0)
    shutil.rmtree(out, ignore_errors=True)
    return 1 if failures else 0


if __name__ == "__main__":
    sys.exit(main())
