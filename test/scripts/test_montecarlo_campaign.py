#!/usr/bin/env python3
"""The reduced Monte Carlo safety campaign in make test (scripts/campaign_montecarlo.py: seeds
1-300 of the 10,000 of make campaign, and every seed that failed an earlier bar, REGRESSION_SEEDS;
docs/reliability.md).

    test_montecarlo_campaign.py PATH_TO_scenario_runner PACKAGE_SOURCE_DIR JUNIT_XML_OUT

JUnit testcases:
  * campaign_ran: every run completed, none with a runner error;
  * bar_holds: in every run, nominal and impaired communication alike, no UAV-UAV contact, no
    obstacle contact, no separation, E(k) >= 0 and (17);
  * regression_seeds_hold: the seeds of REGRESSION_SEEDS are among them and hold the bar (the 16
    runs whose first contact was a pair not in G, 589 and 916);
  * resumes_without_loss: the same command again flies nothing, and with a cut-short last line
    (a campaign killed mid-write) flies exactly that run again, with the same outcome;
  * draws_cover_the_space: the runs span 4 and 16 UAVs, every formation and operator kind, both
    communication classes, walls and obstacle fields: the bar is not held by easy draws only;
  * replay_is_exact: three seeds drawn and flown again give the same scenario and the same outcome.
Python 3 standard library only.
"""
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

RUNS = 300


def main():
    runner, src, xml_out = sys.argv[1], sys.argv[2], sys.argv[3]
    script = os.path.join(src, "scripts/campaign_montecarlo.py")
    spec = importlib.util.spec_from_file_location("campaign_montecarlo", script)
    mc = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mc)
    out = tempfile.mkdtemp(prefix="montecarlo_")
    t0 = time.time()
    cmd = [sys.executable, script, "--runner", runner, "--runs", str(RUNS), "--regression", "--out", out]
    p = subprocess.run(cmd, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True, timeout=3000)
    print(p.stdout[-5000:])
    rows = []
    path = os.path.join(out, "results.jsonl")
    if os.path.isfile(path):
        with open(path) as f:
            rows = [json.loads(line) for line in f]
    expected = RUNS + len([s for s in mc.REGRESSION_SEEDS if s > RUNS])
    cases = [("campaign_ran", None if len(rows) == expected else
              "%d of %d runs completed (exit %d)" % (len(rows), expected, p.returncode), time.time() - t0)]

    def bar():
        bad = ["%d (%s)" % (r["seed"], "; ".join(mc.failures_of(r))) for r in rows if mc.failures_of(r)]
        if bad:
            return "seeds failing the bar: %s" % ", ".join(bad)
        if p.returncode != 0:
            return "campaign_montecarlo.py exited %d" % p.returncode
        return None

    def regression():
        seeds = {r["seed"]: r for r in rows}
        missing = [s for s in mc.REGRESSION_SEEDS if s not in seeds]
        if missing:
            return "regression seeds not flown: %s" % missing
        bad = [s for s in mc.REGRESSION_SEEDS if mc.failures_of(seeds[s])]
        return "regression seeds failing the bar: %s" % bad if bad else None

    def resume():
        again = subprocess.run(cmd, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True, timeout=600)
        if "0 to fly" not in again.stdout:
            return "the same command again flew runs: %s" % again.stdout.splitlines()[:1]
        with open(path) as f:
            lines = f.readlines()
        last = json.loads(lines[-1])
        with open(path, "w") as f:  # the last run's line cut short, as by a kill mid-write
            f.writelines(lines[:-1])
            f.write(lines[-1][:len(lines[-1]) // 2])
        cut = subprocess.run(cmd, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True, timeout=600)
        if "1 to fly" not in cut.stdout:
            return "after a cut-short line: %s" % cut.stdout.splitlines()[:2]
        with open(path) as f:
            redone = [json.loads(line) for line in f if line.strip()]
        again_row = [r for r in redone if r["seed"] == last["seed"]]
        if len(again_row) != 1:
            return "seed %d is %d times in results.jsonl after the resume" % (last["seed"], len(again_row))
        for k in ("collisions", "separations", "min_interdistance_m", "min_obstacle_clearance_m", "min_E_J"):
            if again_row[0][k] != last[k]:
                return "seed %d flown again: %s %r, before %r" % (last["seed"], k, again_row[0][k], last[k])
        return None

    def coverage():
        need = {"num_uavs": {4, 16}, "formation": {"square", "tetrahedron", "ring", "grid"},
                "operator": set(mc.OPERATORS), "comm": {"nominal", "impaired"}, "wall": {True, False}}
        missing = {k: sorted(map(str, v - {r[k] for r in rows})) for k, v in need.items()}
        missing = {k: v for k, v in missing.items() if v}
        if missing:
            return "no run with %s" % missing
        if not any(r["obstacles"] >= 4 for r in rows):
            return "no run with 4 or more obstacles besides the floor and the wall"
        return None

    def replay():
        for seed in (3, 77, 150):
            a, _ = mc.draw(seed, 25.0)
            b, _ = mc.draw(seed, 25.0)
            if a != b:
                return "seed %d: two draws differ" % seed
            row = next((r for r in rows if r["seed"] == seed), None)
            if row is None:
                return "seed %d not in the campaign" % seed
            rp = subprocess.run([sys.executable, script, "--runner", runner, "--replay", str(seed), "--out", out],
                                stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True, timeout=600)
            text = rp.stdout
            again = json.loads(text[text.index("{"):])
            for k in ("collisions", "separations", "min_interdistance_m", "min_obstacle_clearance_m",
                      "max_tracking_error_m", "min_E_J", "takeovers"):
                if again[k] != row[k]:
                    return "seed %d: %s %r in the campaign, %r in the replay" % (seed, k, row[k], again[k])
        return None

    checks = (("bar_holds", bar), ("regression_seeds_hold", regression), ("draws_cover_the_space", coverage),
              ("replay_is_exact", replay), ("resumes_without_loss", resume))
    run_checks(cases, [(n, f if rows else (lambda: "no results")) for n, f in checks])
    failures = write_suite("montecarlo_campaign", cases, xml_out, t0)
    shutil.rmtree(out, ignore_errors=True)
    return 1 if failures else 0


if __name__ == "__main__":
    sys.exit(main())
