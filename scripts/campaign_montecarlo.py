#!/usr/bin/python3
"""Monte Carlo safety campaign: seeded random flights of the scenario runner (docs/reliability.md).

    campaign_montecarlo.py --runner PATH [--runs N] [--first-seed S] [--regression] [--jobs J]
                           [--out DIR] [--fresh] [--duration S] [--plot FILE] [--report FILE]
                           [--set KEY=VALUE ...]
    campaign_montecarlo.py --runner PATH --replay SEED [--out DIR]

Each run is drawn from its seed alone (Python's random.Random(seed)), so any run can be flown
again: --replay SEED writes that run's scenario (DIR/replay_SEED/scenario.yaml), flies it with a
100 Hz log and prints the command. Per run:
  * formation: 4 to 16 UAVs (square, tetrahedron, ring or grid; spacing 1.6-2.4 m), yawed,
    starting 1.5-2.5 m up, clear of every obstacle;
  * obstacle field: a wall with a gap (half the runs; gap 1.2-2 x the team's width, at least
    2.5 m) and 0-6 cylinders, spheres and boxes between the team and 16 m North;
  * operator script, one of: steady (push North, let go), hurried (the device at its limit),
    erratic (a new random target every 0.4-2 s), into_wall (push into the wall beside the gap,
    or into the field, to the end), let_go (push, then the hand leaves the device);
  * sensor noise (IMU and mocap noise 0.5-3 x, mocap dropout up to 10 %), wind (mean up to
    0.5 N per axis, turbulence up to 0.4 N, a gust of up to 1 N per axis in 30 % of the runs: an
    indoor flight; with the paper's PD position loop (7) a steady force F moves the UAV
    F / (m kp) off its VP, 0.05 m at 0.5 N, against the 0.1 m between the obstacle margin r_c =
    0.35 m and the body's 0.25 m);
  * the potentials' caps g_max = max(10, 1.1 N u_bar) m/s (u_bar = lambda x the device cube's
    half diagonal) for (11), (12) and the proximity term (10'), the condition of Proposition 1
    with saturated potentials (docs/equations.md);
  * network: nominal (the default 20 ms link) in half the runs, else a random impairment
    (delay 0-300 ms, jitter, loss up to 30 % with bursts, reordering, duplication, an outage).
Every run flies the compensated PSPM (pspm.zoh_compensation), for which (17) holds for the
sampled controller (the paper's PSPM and its sampled-data leak: scripts/campaign_network.py).

The bar, in EVERY run, nominal and impaired communication alike: no UAV-UAV contact, no contact
with an obstacle (the floor included), no separation, E(k) >= 0 and (17) at every master step.
--regression adds the seeds that failed an earlier version of the bar (REGRESSION_SEEDS).

Outputs: DIR/results.jsonl, one self-contained line per run (its seed, what was drawn, the
outcome and the campaign's settings), appended as each run finishes: a campaign stopped halfway
loses nothing, and the same command again skips the seeds already there (--fresh starts over);
DIR/report.md (the bar, distributions, the closest approach of the pairs that are not edges of
G, the worst seeds) and DIR/montecarlo.png (histograms), built from results.jsonl. A progress
line with an ETA on stdout.
Exit status: 0 when every run holds the bar, 1 otherwise (the offending seeds are listed), 2 on
usage errors.
"""
import argparse
import json
import math
import os
import signal
import sys
import time


sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import swarm_teleop_path  # noqa: E402

swarm_teleop_path.ensure()
from swarm_teleop.campaign import Results, run_seeds, session  # noqa: E402
from swarm_teleop.montecarlo import (OPERATORS, REGRESSION_SEEDS, draw, failures_of, fly_in_process,  # noqa: E402
                                     largest_first, outcome, run_seed)


def pct(v, q):
    v = sorted(v)
    if not v:
        return float("nan")
    k = (len(v) - 1) * q
    lo, hi = int(math.floor(k)), int(math.ceil(k))
    return v[lo] + (v[hi] - v[lo]) * (k - lo)


def finite(v):
    return v is not None and isinstance(v, (int, float)) and math.isfinite(v)


def distribution_row(label, v):
    v = [x for x in v if finite(x)]
    if not v:
        return "| %s | - | - | - | - | - | - |" % label
    return "| %s | %.3f | %.3f | %.3f | %.3f | %.3f | %.3f |" % (
        label, min(v), pct(v, 0.01), pct(v, 0.05), pct(v, 0.5), pct(v, 0.95), max(v))


def report(rows, settings, wall, jobs):
    nom = [r for r in rows if r["comm"] == "nominal"]
    imp = [r for r in rows if r["comm"] != "nominal"]
    seeds = sorted(r["seed"] for r in rows)
    lines = ["# Monte Carlo safety campaign", "",
             "%d runs (seeds %d-%d), %.0f s simulated each, %d nominal communication, %d impaired; obstacle margin r_c %s."
             % (len(rows), seeds[0], seeds[-1], settings["duration_s"], len(nom), len(imp),
                ("%.2f m" % settings["obstacle_margin_m"]) if settings["obstacle_margin_m"] else "the default (0.35 m)"),
             "", "This invocation: %.0f s wall on %d worker%s." % (wall, jobs, "" if jobs == 1 else "s"), ""]
    if settings["overrides"]:
        lines += ["Overrides of every run: %s." % ", ".join("`%s`" % o for o in settings["overrides"]), ""]
    lines += ["The bar, in every run: no UAV-UAV contact, no obstacle contact (the floor included), no separation, "
              "E(k) >= 0 and (17) held by the compensated PSPM.", "",
              "| | nominal communication | impaired communication | all |", "|---|---:|---:|---:|"]

    def count(pred, rs):
        return sum(1 for r in rs if pred(r))

    for label, pred in (("runs with a UAV-UAV contact", lambda r: r["uav_uav_contacts"]),
                        ("... between two UAVs that are not neighbours in G", lambda r: r["contacts_by_kind"]["uav_uav_not_in_g"]),
                        ("runs with an obstacle contact (the floor included)", lambda r: r["uav_obstacle_contacts"]),
                        ("runs with a separation", lambda r: r["separations"]),
                        ("runs with E(k) < 0", lambda r: r["min_E_J"] < 0),
                        ("runs below (17)", lambda r: r["passivity_violations"]),
                        ("runs with a Safe Module takeover", lambda r: r["takeovers"]),
                        ("runs in which the proximity term acted", lambda r: r["proximity_active_vp_steps"]),
                        ("**runs failing the bar**", lambda r: failures_of(r))):
        lines.append("| %s | %d | %d | %d |" % (label, count(pred, nom), count(pred, imp), count(pred, rows)))
    lines += ["", "| distribution (all runs) | min | 1 % | 5 % | median | 95 % | max |", "|---|---:|---:|---:|---:|---:|---:|"]
    for label, key in (("min inter-UAV distance [m]", "min_interdistance_m"),
                       ("min distance of a pair not in G [m] (runs in which one came within %.0f m)" % NON_G_TRACK_M,
                        "min_non_g_interdistance_m"),
                       ("min UAV-obstacle clearance [m]", "min_obstacle_clearance_m"),
                       ("max VP-UAV tracking error [m]", "max_tracking_error_m"), ("min E(k) [J]", "min_E_J"),
                       ("(17) margin [J]", "passivity_margin_J"),
                       ("max attitude estimate error [deg] (Safe Module, low-passed)", "max_attitude_error_deg"),
                       ("max mocap prediction error [m] (Safe Module)", "max_mocap_innovation_m")):
        lines.append(distribution_row(label, [r[key] for r in rows]))
    approaches = [m for r in rows for m in r["non_g_approaches_m"]]
    with_pairs = [r for r in rows if r["non_g_pairs"]]
    far = sum(1 for r in with_pairs if not finite(r["min_non_g_interdistance_m"]))
    lines += ["", "**The pairs that are not edges of G** (eq. (11) does not act on them; the proximity term (10') does). "
              "%d runs have such pairs (%d pairs in all); in %d of them no such pair came within %.0f m. The closest "
              "approach of every such pair that came within %.0f m (%d pairs):" % (
                  len(with_pairs), sum(r["non_g_pairs"] for r in with_pairs), far, NON_G_TRACK_M, NON_G_TRACK_M,
                  len(approaches)), "",
              "| closest approach of a non-G pair [m] | min | 1 % | 5 % | median | 95 % | max |", "|---|---:|---:|---:|---:|---:|---:|",
              distribution_row("every pair within %.0f m" % NON_G_TRACK_M, approaches)]
    if with_pairs:
        edges = (0.5, 0.75, 1.0, 1.25, 1.5, NON_G_TRACK_M)  # contact, ..., the range R of (10'), ...
        hist = [0] * len(edges)
        for m in approaches:
            hist[next((k for k, e in enumerate(edges) if m < e), len(edges) - 1)] += 1
        lines += ["", "| below 0.5 m (contact) | 0.5-0.75 m | 0.75-1 m | 1-1.25 m (within R) | 1.25-1.5 m | 1.5-%.0f m |" %
                  NON_G_TRACK_M, "|---:|---:|---:|---:|---:|---:|", "| %s |" % " | ".join(str(h) for h in hist)]
    lines += ["", "| by operator | runs | failing the bar | contacts | separations | takeovers | min clearance [m] | min inter-UAV [m] | max tracking [m] |",
              "|---|---:|---:|---:|---:|---:|---:|---:|---:|"]
    for op in OPERATORS:
        rs = [r for r in rows if r["operator"] == op]
        if rs:
            lines.append("| %s | %d | %d | %d | %d | %d | %.3f | %.3f | %.3f |" % (
                op, len(rs), count(failures_of, rs), count(lambda r: r["collisions"], rs), count(lambda r: r["separations"], rs),
                count(lambda r: r["takeovers"], rs), min(r["min_obstacle_clearance_m"] for r in rs),
                min(r["min_interdistance_m"] for r in rs), max(r["max_tracking_error_m"] for r in rs)))
    lines += ["", "| by team size | runs | failing the bar | min clearance [m] | min inter-UAV [m] | min non-G [m] | max tracking [m] |",
              "|---|---:|---:|---:|---:|---:|---:|"]
    sizes = sorted({r["num_uavs"] for r in rows})
    for n in sizes:
        rs = [r for r in rows if r["num_uavs"] == n]
        ng = [r["min_non_g_interdistance_m"] for r in rs if finite(r["min_non_g_interdistance_m"])]
        lines.append("| %d | %d | %d | %.3f | %.3f | %s | %.3f |" % (
            n, len(rs), count(failures_of, rs), min(r["min_obstacle_clearance_m"] for r in rs),
            min(r["min_interdistance_m"] for r in rs), ("%.3f" % min(ng)) if ng else "-",
            max(r["max_tracking_error_m"] for r in rs)))
    lines += ["", "Mean wall time per run by team size: %s." % ", ".join(
        "%d UAVs %.2f s" % (n, sum(r["wall_s"] for r in rows if r["num_uavs"] == n) /
                            sum(1 for r in rows if r["num_uavs"] == n)) for n in sizes)]
    reasons = {}
    for r in rows:
        for k, v in r["takeovers"].items():
            reasons[k] = reasons.get(k, 0) + v
    lines += ["", "Takeovers by reason: %s." % (", ".join("%s %d" % kv for kv in sorted(reasons.items())) or "none")]
    lines += ["", "Worst seeds (replay: `scripts/campaign_montecarlo.py --replay SEED`):", "",
              "| by | seed | value | UAVs | formation | operator | communication |", "|---|---:|---:|---:|---|---|---|"]
    for label, key, rev in (("min clearance [m]", "min_obstacle_clearance_m", False), ("min inter-UAV [m]", "min_interdistance_m", False),
                            ("min non-G pair [m]", "min_non_g_interdistance_m", False), ("max tracking [m]", "max_tracking_error_m", True)):
        ranked = [r for r in rows if finite(r[key])]
        for r in sorted(ranked, key=lambda r: (-r[key] if rev else r[key], r["seed"]))[:5]:
            lines.append("| %s | %d | %.3f | %d | %s | %s | %s |" % (label, r["seed"], r[key], r["num_uavs"], r["formation"],
                                                                 r["operator"], r["comm"]))
    lines += failing_runs_table(rows)
    return "\n".join(lines) + "\n"


def failing_runs_table(rows):
    """The report's table of the runs failing the bar, with each one's first contact."""
    lines = []
    bad = [r for r in rows if failures_of(r)]
    if bad:
        lines += ["", "Runs failing the bar (first contact: time, UAV, what it hit):", "",
                  "| seed | comm | why | contacts: G pair / non-G pair / floor / obstacle | UAVs | formation | operator | first contact |",
                  "|---:|---|---|---|---:|---|---|---|"]
        for r in sorted(bad, key=lambda r: r["seed"]):
            c = r["contacts_by_kind"]
            fc = r["first_contacts"][0] if r["first_contacts"] else None
            first = "-" if fc is None else "%.2f s, uav%d - %s" % (
                fc["t_s"], fc["uav"], ("uav%d" % fc["other_uav"]) if "other_uav" in fc else "obstacle %d" % fc["obstacle"])
            lines.append("| %d | %s | %s | %d / %d / %d / %d | %d | %s | %s | %s |" % (
                r["seed"], r["comm"], "; ".join(failures_of(r)), c["uav_uav_in_g"], c["uav_uav_not_in_g"], c["floor"],
                c["obstacle"], r["num_uavs"], r["formation"], r["operator"], first))
    return lines


def plot(rows, path):
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    fig, ax = plt.subplots(1, 4, figsize=(16, 3.6))
    panels = ((ax[0], "min_interdistance_m", "min inter-UAV distance [m]"),
              (ax[1], "min_non_g_interdistance_m", "min distance of a pair not in G [m]"),
              (ax[2], "min_obstacle_clearance_m", "min UAV-obstacle clearance [m]"),
              (ax[3], "max_tracking_error_m", "max VP-UAV tracking error [m] (last bin: >= 1 m)"))
    for a, key, label in panels:
        for comm, colour in (("nominal", "tab:blue"), ("impaired", "tab:orange")):
            v = [r[key] for r in rows if r["comm"] == comm and finite(r[key])]
            if key == "max_tracking_error_m":  # a UAV down (motors cut) is metres off: one overflow bin
                v = [min(x, 1.0) for x in v]
            a.hist(v, bins=40, alpha=0.6, color=colour, label="%s communication (%d)" % (comm, len(v)))
        a.set_xlabel(label)
        a.grid(alpha=0.3)
    for a in (ax[0], ax[1]):
        a.axvline(0.5, color="k", ls=":", lw=1)
        a.text(0.5, a.get_ylim()[1] * 0.9, " contact (2 x 0.25 m)", fontsize=8)
    ax[2].axvline(0.25, color="k", ls=":", lw=1)
    ax[2].text(0.25, ax[2].get_ylim()[1] * 0.9, " contact", fontsize=8)
    ax[0].set_ylabel("runs")
    ax[3].legend(fontsize=8)
    fig.suptitle("Monte Carlo safety campaign: %d seeded runs, 4-16 UAVs" % len(rows), fontsize=11)
    fig.tight_layout(rect=(0, 0, 1, 0.93))
    fig.savefig(path, dpi=90)
    plt.close(fig)


NON_G_TRACK_M = 2.0  # FlightFigures::kNonGTrack_m: the closest approaches are tracked within it


def parse_args():
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--runner", default=None, help="accepted for compatibility: runs fly in-process (swarm_teleop.Sim)")
    ap.add_argument("--runs", type=int, default=1000)
    ap.add_argument("--first-seed", type=int, default=1)
    ap.add_argument("--regression", action="store_true", help="also fly REGRESSION_SEEDS")
    ap.add_argument("--jobs", type=int, default=os.cpu_count() or 1,
                    help="worker processes of the local cluster (default: one per core)")
    ap.add_argument("--scheduler", default=None, metavar="tcp://HOST:PORT",
                    help="run on the Dask scheduler there (its workers) instead of a local cluster")
    ap.add_argument("--retries", type=int, default=1, help="times a run that raised (e.g. timed out) is flown again")
    ap.add_argument("--duration", type=float, default=25.0)
    ap.add_argument("--out", default="out/campaign_montecarlo")
    ap.add_argument("--fresh", action="store_true", help="forget the runs already in DIR/results.jsonl")
    ap.add_argument("--plot", default=None)
    ap.add_argument("--report", default=None)
    ap.add_argument("--replay", type=int, default=None, help="fly this seed again, with a 100 Hz log")
    ap.add_argument("--obstacle-margin", type=float, default=0.0,
                    help="vp.obstacle_margin_m r_c of every run [m]; 0 (default) = the library default, 0.35 m: the "
                         "0.25 m body + 0.1 m for the VP-UAV tracking error")
    ap.add_argument("--set", action="append", default=[], metavar="KEY=VALUE",
                    help="an override for every run, as scenario_runner --set (repeatable), e.g. vp.proximity=false")
    return ap.parse_args()


def replay(a, margin):
    sc, meta = draw(a.replay, a.duration, margin)
    out = os.path.join(a.out, "replay_%d" % a.replay)
    os.makedirs(out, exist_ok=True)
    with open(os.path.join(out, "scenario.yaml"), "w") as f:  # JSON is YAML
        json.dump(sc, f, indent=1)
    s = fly_in_process(sc, a.set, log_path=os.path.join(out, "log.csv"))
    with open(os.path.join(out, "summary.json"), "w") as f:
        json.dump(s, f, indent=1)
    print("campaign_montecarlo: seed %d: %s" % (a.replay, sc["description"]))
    print("  scenario_runner --scenario %s --out %s --log-rate 100%s" % (
        os.path.join(out, "scenario.yaml"), out, "".join(" --set " + o for o in a.set)))
    print(json.dumps(outcome(meta, s), indent=1))
    return 0


def main():
    a = parse_args()
    signal.signal(signal.SIGINT, signal.default_int_handler)  # Ctrl-C stops, even where SIGINT came ignored
    if a.runs < 0 or a.jobs < 1 or a.retries < 0 or not 1.0 <= a.duration <= 600.0 or (a.runs == 0 and not a.regression):
        print("campaign_montecarlo: --runs must be >= 1 (or 0 with --regression), --jobs >= 1, --retries >= 0, "
              "--duration in [1, 600] s", file=sys.stderr)
        return 2
    if a.obstacle_margin != 0 and not 0.05 <= a.obstacle_margin < 1.0:
        print("campaign_montecarlo: --obstacle-margin must be 0 or in [0.05, 1) m", file=sys.stderr)
        return 2
    margin = a.obstacle_margin or None
    os.makedirs(a.out, exist_ok=True)
    if a.replay is not None:
        return replay(a, margin)
    seeds = list(range(a.first_seed, a.first_seed + a.runs))
    if a.regression:
        seeds += [s for s in REGRESSION_SEEDS if s not in seeds]
    settings = {"duration_s": a.duration, "obstacle_margin_m": a.obstacle_margin, "overrides": a.set}
    results = Results(os.path.join(a.out, "results.jsonl"), settings, a.fresh, name="campaign_montecarlo")
    done = results.load()
    todo = [s for s in seeds if s not in done]
    if done:
        print("campaign_montecarlo: %d of the %d seeds already in %s, %d to fly" % (len(seeds) - len(todo), len(seeds),
                                                                                 results.path, len(todo)), flush=True)
    t0 = time.time()
    errors, workers = [], a.jobs
    if todo:
        try:
            with session("campaign_montecarlo", a.scheduler, a.jobs, "%d runs" % len(todo)) as (client, workers):
                if len(todo) > 20000:
                    print("campaign_montecarlo: ordering the %d seeds by team size (largest first)" % len(todo),
                          flush=True)
                order = largest_first(todo, settings)
                rows, errors = run_seeds(client, run_seed, order, settings, results, label="campaign_montecarlo",
                                         retries=a.retries, bad=failures_of)
            done.update(rows)
        except KeyboardInterrupt:
            print("campaign_montecarlo: interrupted; %d runs are in %s: the same command resumes"
                  % (len(results.load()), results.path), flush=True)
            return 130
    wall = time.time() - t0
    rows = [done[s] for s in sorted(seeds) if s in done]
    if not rows:
        print("campaign_montecarlo: no run completed", file=sys.stderr)
        return 1
    md = report(rows, settings, wall, workers)
    for path in [os.path.join(a.out, "report.md")] + ([a.report] if a.report else []):
        with open(path, "w") as f:
            f.write(md)
    for path in [os.path.join(a.out, "montecarlo.png")] + ([a.plot] if a.plot else []):
        plot(rows, path)
    print(md)
    fails = [r for r in rows if failures_of(r)]
    for r in fails:
        print("campaign_montecarlo: FAILED seed %d (%s): %s" % (r["seed"], r["comm"], "; ".join(failures_of(r))))
    for seed, err in errors:
        print("campaign_montecarlo: FAILED seed %d: the run did not complete: %s" % (seed, err))
    print("campaign_montecarlo: %d runs, %d fail the bar, %d errors, %.0f s; %s" % (
        len(rows), len(fails), len(errors), wall, os.path.join(a.out, "report.md")))
    return 1 if fails or errors else 0


if __name__ == "__main__":
    sys.exit(main())
