#!/usr/bin/env python3
"""The reduced Monte Carlo safety campaign in make test (scripts/campaign_montecarlo.py, seeds
1-200 of the 1000 of make campaign; docs/reliability.md).

    test_montecarlo_campaign.py PATH_TO_scenario_runner PACKAGE_SOURCE_DIR JUNIT_XML_OUT

JUnit testcases:
  * campaign_ran: 200 runs completed, none with a runner error;
  * bar_holds: with nominal communication no collision and no separation (except the runs whose
    first contact is a pair that is not an edge of G, the limit of eq. (11), counted apart), and
    E(k) >= 0 in every run;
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

RUNS = 200


def main():
    runner, src, xml_out = sys.argv[1], sys.argv[2], sys.argv[3]
    script = os.path.join(src, "scripts/campaign_montecarlo.py")
    spec = importlib.util.spec_from_file_location("campaign_montecarlo", script)
    mc = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mc)
    out = tempfile.mkdtemp(prefix="montecarlo_")
    t0 = time.time()
    p = subprocess.run([sys.executable, script, "--runner", runner, "--runs", str(RUNS), "--out", out],
                       stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True, timeout=3000)
    print(p.stdout[-5000:])
    rows = []
    path = os.path.join(out, "results.jsonl")
    if os.path.isfile(path):
        with open(path) as f:
            rows = [json.loads(line) for line in f]
    cases = [("campaign_ran", None if len(rows) == RUNS else
              "%d of %d runs completed (exit %d)" % (len(rows), RUNS, p.returncode), time.time() - t0)]

    def bar():
        bad = [r["seed"] for r in rows if r["min_E_J"] < 0 or
               (r["comm"] == "nominal" and not r["limit_11"] and (r["collisions"] or r["separations"]))]
        if bad:
            return "seeds failing the bar: %s" % bad
        if p.returncode != 0:
            return "campaign_montecarlo.py exited %d" % p.returncode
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

    checks = (("bar_holds", bar), ("draws_cover_the_space", coverage), ("replay_is_exact", replay))
    run_checks(cases, [(n, f if rows else (lambda: "no results")) for n, f in checks])
    failures = write_suite("montecarlo_campaign", cases, xml_out, t0)
    shutil.rmtree(out, ignore_errors=True)
    return 1 if failures else 0


if __name__ == "__main__":
    sys.exit(main())
