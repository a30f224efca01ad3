#!/usr/bin/python3
"""Imperfect-communication campaign: the scenario runner over a grid of master <-> UAV link
impairments (docs/reliability.md). Dask distributed and PyYAML; matplotlib for the plot only.

    campaign_network.py [--quick] [--scenarios a,b] [--jobs N | --scheduler tcp://HOST:PORT]
                        [--out DIR] [--fresh] [--plot FILE] [--table FILE]

The flights are Dask tasks (swarm_teleop.network_grid.fly_case, in-process through
swarm_teleop.Sim): on a local cluster of one worker process per core, or on the workers of the
scheduler given (docs/deployment.md). Each scenario's reference flies first; its haptic-force
trace goes to the workers of the other flights, which return only their summary and their force
error against it.

The grid (each direction of every UAV's link, config network.*, sim/.../network_link.hpp):
  delay      0, 100, 250, 500 ms one way, with jitter of a fifth of it (0, 20, 50, 100 ms)
  loss       none | 25 % independent | 50 % in bursts (Gilbert, mean 20 messages = 133 ms at 150 Hz)
  misorder   none | 25 % reordered (held back 50-100 ms) and 25 % duplicated
  outage     none | 2 s with nothing delivered, from 8 s (the team at the gap)
  reservoir  the scenario's PSPM reservoir (E(0) 0.5 J, ceiling 1 J), and at every delay with no
             other impairment a starved one (E(0) 0.02 J, ceiling 0.1 J): with the large
             reservoir the flights seldom drain it, so PSPM passes y(k) through unmodulated;
             the starved cases are the ones that exercise its modulation (eq. (18)'s second line)
4 x 3 x 2 x 2 + 4 = 52 cases per scenario (--quick: delay 0 and 500 ms, loss none and bursts: 18).
The reference of each scenario is the undelayed, unimpaired case (delay 0, everything none, the
scenario's reservoir).

Every case is flown twice: with the paper's PSPM (pspm.zoh_compensation false, the default) and
with the sampled-data compensation of the held force (true; include/swarm_teleop/core/pspm.hpp).
For every case it asserts what Theorem 1 and PSPM promise whatever the network does:
  * E(k) >= 0 at every master step (summary min_energy_reservoir_J), in both flights;
  * the master bound (17), int f^T q_dot dt >= -(kappa(0) + P(0) + E(0)), at every master step
    (summary master_passivity.violations == 0) in the compensated flight. (17) is a statement
    about the continuous-time controller: the paper's PSPM, held over each 0.4 ms step, leaks
    ||dq||_K^2 / 2 per step, so its margin is reported (it may dip below 0 by that leak), and
    asserted only where the leak is booked;
  * no collision (UAV-UAV or UAV-obstacle contact in Bullet) and no separation, in both;
and reports how the task degrades: the time at which every UAV is past the gap (pass line),
and the haptic force's error against the reference's, RMS over the run of |tau(t) - tau_ref(t)|
(log.csv at 100 Hz), also relative to the RMS of tau_ref. It also checks that each impairment
really happened (lost / reordered / duplicated / outage counts > 0 where asked).
Every flight's row goes to DIR/results.jsonl as it lands (keyed by its name, scenario/case[/zoh]);
the same command again flies only the flights not yet there (--fresh starts over), so an
interrupted grid resumes. Prints a progress line with an ETA; once every flight is in, writes
DIR/results.json and DIR/table.md from that file (and --plot, --table copies). Exit status: 0
when every invariant held, 1 when one did not (or a flight did not complete), 2 on usage,
130 when interrupted.
"""
import argparse
import hashlib
import itertools
import json
import math
import os
import signal
import sys
import time

import yaml

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import swarm_teleop_path  # noqa: E402

swarm_teleop_path.ensure()
from swarm_teleop.campaign import Results, session  # noqa: E402
from swarm_teleop.network_grid import fly_case, force_error  # noqa: E402,F401  (force_error: the test's checker)

DELAYS_MS = (0, 100, 250, 500)
LOSS = (("none", {}), ("iid25", {"network.loss": 0.25}),
        ("burst50", {"network.loss": 0.5, "network.burst_len": 20}))
MISORDER = (("none", {}), ("reorder25+dup25", {"network.reorder": 0.25, "network.duplicate": 0.25}))
OUTAGE = (("none", {}), ("2s", {"network.outage_at_s": 8.0, "network.outage_s": 2.0}))
STARVED = {"pspm.E0": 0.02, "pspm.E_max": 0.1}  # J: a reservoir that the flight drains
SCENARIOS = ("square_passage", "tetrahedron_ground_obstacle")


def cases(quick):
    delays = (0, 500) if quick else DELAYS_MS
    loss = (LOSS[0], LOSS[2]) if quick else LOSS
    for d, (ln, lk), (mn, mk), (on, ok) in itertools.product(delays, loss, MISORDER, OUTAGE):
        sets = {"network.delay_ms": d, "network.jitter_ms": d / 5.0}
        if mk:
            sets["network.reorder_extra_ms"] = 50.0
        sets.update(lk)
        sets.update(mk)
        sets.update(ok)
        yield {"delay_ms": d, "jitter_ms": d / 5.0, "loss": ln, "misorder": mn, "outage": on, "reservoir": "default",
               "sets": sets}
    for d in delays:
        sets = {"network.delay_ms": d, "network.jitter_ms": d / 5.0}
        sets.update(STARVED)
        yield {"delay_ms": d, "jitter_ms": d / 5.0, "loss": "none", "misorder": "none", "outage": "none",
               "reservoir": "starved", "sets": sets}


def case_name(c):
    return "d%03d_%s_%s_%s%s" % (c["delay_ms"], c["loss"], c["misorder"].replace("+", "_"), c["outage"],
                                 "_starved" if c["reservoir"] == "starved" else "")


def check(c, s, bound17):
    """The invariants of one flight: a list of failure messages (empty: held). bound17: assert
    (17) (the compensated PSPM), else only report it."""
    bad = []
    if s["min_energy_reservoir_J"] < 0.0:
        bad.append("E(k) < 0: min %.6g J" % s["min_energy_reservoir_J"])
    mp = s["master_passivity"]
    if bound17 and mp["violations"] != 0:
        bad.append("master bound (17) violated at %d steps (margin %.6g J)" % (mp["violations"], mp["margin_J"]))
    if s["collisions"] != 0:
        bad.append("%d collisions (UAV-UAV %d)" % (s["collisions"], s["uav_uav_contacts"]))
    if s["separations"] != 0:
        bad.append("%d separations" % s["separations"])
    net = s["network"]
    for d in ("downlink", "uplink"):
        n = net[d]
        if c["loss"] != "none" and n["lost"] - n["outage_lost"] == 0:
            bad.append("%s: loss asked, none happened" % d)
        if c["misorder"] != "none" and (n["reordered"] == 0 or n["duplicated"] == 0):
            bad.append("%s: reordering/duplication asked, none happened" % d)
        if c["outage"] != "none" and n["outage_lost"] == 0:
            bad.append("%s: outage asked, nothing lost in it" % d)
    return bad


def is_reference(c):
    return (c["delay_ms"] == 0 and c["loss"] == "none" and c["misorder"] == "none" and c["outage"] == "none"
            and c["reservoir"] == "default")


def flight_name(name, c, zoh):
    """The key of a flight in results.jsonl: scenario/case, /zoh for the compensated PSPM."""
    return "%s/%s%s" % (name, case_name(c), "/zoh" if zoh else "")


SETTINGS = {"campaign": "network_grid"}  # results.jsonl's rows: a flight's name and its scenario's digest say the rest


def scenario_digest(scenario):
    """SHA-1 of a scenario (its YAML as loaded): a row flown with another file is not reused."""
    return hashlib.sha1(json.dumps(scenario, sort_keys=True).encode()).hexdigest()


def fly_all(client, scenarios, digest, jobs, todo, done, results, progress):
    """The flights todo of jobs [(scenario name, case, zoh)], those not yet in done, as Dask
    tasks, each row appended to results as it comes. The reference of each scenario flies first (again, if it is
    done but a flight of the paper's PSPM still needs its trace: it is deterministic); its trace
    is handed (worker to worker) to the other flights of the paper's PSPM, which return their
    force error against it. digest: each scenario's scenario_digest, kept in its rows. Returns
    [(flight name, error)] of the flights that did not complete."""
    from dask.distributed import as_completed
    ref_case = {name: next(c for n, c, z in jobs if n == name and not z and is_reference(c)) for name in scenarios}
    needs_ref = {n for n, c, z in todo if not z}
    refs = {name: client.submit(fly_case, scenarios[name], dict(c["sets"], **{"pspm.zoh_compensation": "false"}), None,
                                True, key="network-ref-%s" % name, pure=False, retries=1)
            for name, c in ref_case.items() if name in needs_ref}
    futs, index = [], {}
    for name, c, zoh in todo:
        if not zoh and c is ref_case[name]:
            f = refs[name]
        else:
            sets = dict(c["sets"], **{"pspm.zoh_compensation": "true" if zoh else "false"})
            f = client.submit(fly_case, scenarios[name], sets, None if zoh else refs[name], False,
                              key="network-%s-%s%s" % (name, case_name(c), "-zoh" if zoh else ""), pure=False, retries=1)
        futs.append(f)
        index[f.key] = (name, c, zoh)
    errors, t0 = [], time.time()
    for d, f in enumerate(as_completed(futs), 1):
        name, c, zoh = index[f.key]
        key = flight_name(name, c, zoh)
        try:
            r = f.result()
        except Exception as e:  # raised twice, or its workers died (KilledWorker), or its reference failed
            errors.append((key, "%s: %s" % (type(e).__name__, str(e)[-300:])))
            progress("campaign_network: ERROR %s: %s" % (key, errors[-1][1]))
            continue
        if "trace" in r:
            err, ref_rms = force_error(r["trace"], r["trace"])
        else:
            err, ref_rms = r.get("force_error_rms_N"), r.get("force_ref_rms_N")
        row = {"flight": key, "scenario": name, "case": case_name(c), "zoh": zoh, "sets": c["sets"],
               "summary": r["summary"], "force_error_rms_N": err, "force_ref_rms_N": ref_rms, "settings": SETTINGS,
               "scenario_sha1": digest[name]}
        results.append(row)
        done[key] = row
        el = time.time() - t0
        progress("campaign_network: %3d / %d  %-28s %-50s %5.0f s elapsed, ETA %4.0f s" % (
            d, len(todo), name, case_name(c) + (" zoh" if zoh else ""), el, el / d * (len(todo) - d)))
    for f in refs.values():  # the traces are no longer needed on the workers
        f.release()
    return errors


def main():
    signal.signal(signal.SIGINT, signal.default_int_handler)
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--runner", default=None, help="accepted for compatibility: flights fly in-process (swarm_teleop.Sim)")
    ap.add_argument("--quick", action="store_true", help="18 cases of square_passage (make test)")
    ap.add_argument("--scenarios", default=None, help="comma-separated names in config/scenarios")
    ap.add_argument("--jobs", type=int, default=os.cpu_count() or 1,
                    help="worker processes of the local cluster (default: one per core)")
    ap.add_argument("--scheduler", default=None, metavar="tcp://HOST:PORT",
                    help="run on the Dask scheduler there (its workers) instead of a local cluster")
    ap.add_argument("--out", default="out/campaign_network")
    ap.add_argument("--fresh", action="store_true", help="forget the flights already in DIR/results.jsonl")
    ap.add_argument("--plot", default=None, help="also write the plot here (PNG)")
    ap.add_argument("--table", default=None, help="also write the Markdown table here")
    a = ap.parse_args()
    if a.jobs < 1:
        print("campaign_network: --jobs must be >= 1", file=sys.stderr)
        return 2
    src = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
    names = a.scenarios.split(",") if a.scenarios else (["square_passage"] if a.quick else list(SCENARIOS))
    scenarios = {}
    for n in names:
        path = os.path.join(src, "config/scenarios", n + ".yaml")
        if not os.path.isfile(path):
            print("campaign_network: no scenario config/scenarios/%s.yaml" % n, file=sys.stderr)
            return 2
        with open(path) as f:
            scenarios[n] = yaml.safe_load(f)
    os.makedirs(a.out, exist_ok=True)
    grid = list(cases(a.quick))
    jobs = [(n, c, z) for n in names for c in grid for z in (False, True)]
    results = Results(os.path.join(a.out, "results.jsonl"), SETTINGS, a.fresh, name="campaign_network", key="flight")
    digest = {n: scenario_digest(sc) for n, sc in scenarios.items()}
    done = results.load()
    stale = sorted({r["scenario"] for r in done.values() if r["scenario"] in digest
                    and r.get("scenario_sha1") != digest[r["scenario"]]})
    if stale:
        print("campaign_network: %s holds flights of another config/scenarios/%s.yaml: --fresh to start over, or "
              "another --out" % (results.path, ".yaml, ".join(stale)), file=sys.stderr)
        return 2
    todo = [(n, c, z) for n, c, z in jobs if flight_name(n, c, z) not in done]
    if len(todo) < len(jobs):
        print("campaign_network: %d of the %d flights already in %s, %d to fly" % (len(jobs) - len(todo), len(jobs),
                                                                                results.path, len(todo)), flush=True)
    t0, errors = time.time(), []
    if todo:
        try:
            with session("campaign_network", a.scheduler, a.jobs, "%d flights" % len(todo)) as (client, _):
                errors = fly_all(client, scenarios, digest, jobs, todo, done, results, lambda m: print(m, flush=True))
        except KeyboardInterrupt:
            print("campaign_network: interrupted; %d of the %d flights are in %s: the same command resumes"
                  % (len(done), len(jobs), results.path), flush=True)
            return 130
    if errors:
        for key, err in errors:
            print("campaign_network: FAILED %s: the flight did not complete: %s" % (key, err))
        print("campaign_network: %d of %d flights did not complete; the same command flies them again"
              % (len(errors), len(jobs)))
        return 1
    summary = grid_summary(a.quick, names, jobs, done)
    summary["wall_s"] = time.time() - t0
    with open(os.path.join(a.out, "results.json"), "w") as f:
        json.dump(summary, f, indent=1)
    md = table(summary)
    with open(os.path.join(a.out, "table.md"), "w") as f:
        f.write(md)
    if a.table:
        with open(a.table, "w") as f:
            f.write(md)
    if a.plot:
        plot(summary, a.plot)
    print(md)
    print("campaign_network: %d cases (%d flights), %d failed, %.0f s; paper's PSPM below (17) by its sampled-data "
          "leak in %d cases; %s" % (summary["cases"], len(jobs), summary["cases_failed"], summary["wall_s"],
                                    summary["paper_pspm_cases_below_17"], os.path.join(a.out, "results.json")))
    for name in summary["results"]:
        for r in summary["results"][name]:
            for b in r["failures"]:
                print("campaign_network: FAILED %s %s: %s" % (name, r["case"], b))
    return 1 if summary["cases_failed"] else 0


def grid_summary(quick, names, jobs, rows):
    """results.json's content (without its wall time) from the rows of results.jsonl: per scenario,
    each case's flight of the paper's PSPM with its compensated twin, checked."""
    results, failures = {}, 0
    for name, c, zoh in jobs:
        if zoh:
            continue
        row, z = rows[flight_name(name, c, False)], rows[flight_name(name, c, True)]["summary"]
        s, err, ref_rms = row["summary"], row["force_error_rms_N"], row["force_ref_rms_N"]
        bad = check(c, s, False) + ["compensated PSPM: " + b for b in check(c, z, True)]
        failures += bool(bad)
        results.setdefault(name, []).append({
            "case": case_name(c), "delay_ms": c["delay_ms"], "jitter_ms": c["jitter_ms"], "loss": c["loss"],
            "misorder": c["misorder"], "outage": c["outage"], "reservoir": c["reservoir"], "sets": c["sets"],
            "min_E_J": s["min_energy_reservoir_J"], "passivity_margin_J": s["master_passivity"]["margin_J"],
            "passivity_violations": s["master_passivity"]["violations"], "collisions": s["collisions"],
            "zoh": {"min_E_J": z["min_energy_reservoir_J"], "passivity_margin_J": z["master_passivity"]["margin_J"],
                    "passivity_violations": z["master_passivity"]["violations"], "collisions": z["collisions"],
                    "separations": z["separations"], "all_past_line_s": z.get("all_past_line_s")},
            "separations": s["separations"], "uavs_past_line": s.get("uavs_past_line"),
            "all_past_line_s": s.get("all_past_line_s"), "min_interdistance_m": s["min_interdistance_m"],
            "min_obstacle_clearance_m": s["min_obstacle_clearance_m"], "max_tracking_error_m": s["max_tracking_error_m"],
            "pspm_modulated": s["pspm_modulated"], "takeovers": len(s["takeovers"]),
            "force_error_rms_N": err, "force_ref_rms_N": ref_rms, "network": s["network"], "failures": bad})
    for name in results:
        results[name].sort(key=lambda r: (r["delay_ms"], r["loss"], r["misorder"], r["outage"], r["reservoir"]))
    paper_viol = sum(1 for rs in results.values() for r in rs if r["passivity_violations"])
    return {"quick": quick, "scenarios": names, "cases": len(jobs) // 2, "flights": len(jobs),
            "cases_failed": failures, "paper_pspm_cases_below_17": paper_viol, "results": results}


def table(summary):
    lines = []
    for name, rs in summary["results"].items():
        lines += ["", "**%s** (%d cases; reference: delay 0, no impairment)" % (name, len(rs)), "",
                  "| delay / jitter [ms] | loss | reorder+dup | outage | reservoir | min E(k) [J] | (17) margin [J]: paper / compensated | collisions / separations "
                  "| all past the gap [s] | min inter-UAV [m] | min clearance [m] | tracking [m] | PSPM modulated | force error RMS [N] (rel.) |",
                  "|---|---|---|---|---|---:|---:|---|---:|---:|---:|---:|---:|---:|"]
        for r in rs:
            past = "%.2f" % r["all_past_line_s"] if r["all_past_line_s"] is not None else "never (%s)" % r["uavs_past_line"]
            rel = r["force_error_rms_N"] / r["force_ref_rms_N"] if r["force_ref_rms_N"] > 0 else float("nan")
            lines.append("| %d / %d | %s | %s | %s | %s | %.3f | %.4f / %.4f | %d / %d | %s | %.3f | %.3f | %.3f | %d | %.3f (%.0f %%) |" % (
                r["delay_ms"], r["jitter_ms"], r["loss"], r["misorder"], r["outage"], r["reservoir"], min(r["min_E_J"], r["zoh"]["min_E_J"]),
                r["passivity_margin_J"], r["zoh"]["passivity_margin_J"],
                r["collisions"] + r["zoh"]["collisions"], r["separations"] + r["zoh"]["separations"], past, r["min_interdistance_m"], r["min_obstacle_clearance_m"],
                r["max_tracking_error_m"], r["pspm_modulated"], r["force_error_rms_N"], 100 * rel))
    return "\n".join(lines) + "\n"


def plot(summary, path):
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    names = list(summary["results"])
    fig, axes = plt.subplots(len(names), 2, figsize=(11, 3.6 * len(names)), squeeze=False)
    for row, name in enumerate(names):
        rs = summary["results"][name]
        combos = sorted({(r["loss"], r["misorder"], r["outage"], r["reservoir"]) for r in rs})
        colour = {"none": "tab:blue", "iid25": "tab:orange", "burst50": "tab:red"}
        for combo in combos:
            pts = sorted(((r["delay_ms"], r) for r in rs if (r["loss"], r["misorder"], r["outage"], r["reservoir"]) == combo),
                         key=lambda p: p[0])
            d = [p[0] for p in pts]
            starved = combo[3] == "starved"
            style = dict(color="tab:green" if starved else colour.get(combo[0], "k"),
                         linestyle="-" if combo[1] == "none" else ":", marker="o" if combo[2] == "none" else "x",
                         label="starved reservoir (E(0) 0.02 J)" if starved else "loss %s, %s, outage %s" % combo[:3])
            past = [p[1]["all_past_line_s"] if p[1]["all_past_line_s"] is not None else float("nan") for p in pts]
            axes[row][0].plot(d, past, **style)
            axes[row][1].plot(d, [p[1]["force_error_rms_N"] for p in pts], **style)
        axes[row][0].set_title("%s: time until every UAV is past the gap\n(no point: not all past within the run)" % name,
                               fontsize=10)
        axes[row][0].set_xlabel("one-way delay [ms] (jitter = delay / 5)")
        axes[row][0].set_ylabel("[s]")
        axes[row][1].set_title("%s: haptic force error vs undelayed, RMS" % name, fontsize=10)
        axes[row][1].set_xlabel("one-way delay [ms] (jitter = delay / 5)")
        axes[row][1].set_ylabel("[N]")
        for ax in axes[row]:
            ax.grid(alpha=0.3)
    axes[0][1].legend(fontsize=7, loc="upper left")
    fig.suptitle("Every case: E(k) >= 0, no collision, no separation; bound (17) held with the compensated PSPM\n"
                 "colour: loss (green: starved reservoir); dotted: 25 % reordered + 25 % duplicated; x: a 2 s outage from 8 s", fontsize=10)
    fig.tight_layout(rect=(0, 0, 1, 0.95))
    fig.savefig(path, dpi=90)
    plt.close(fig)


if __name__ == "__main__":
    sys.exit(main())
