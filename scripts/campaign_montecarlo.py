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
import random
import shutil
import subprocess
import sys
import threading
import time
from concurrent.futures import ThreadPoolExecutor, as_completed

OPERATORS = ("steady", "hurried", "erratic", "into_wall", "let_go")
# Seeds that failed an earlier bar: the 16 runs whose first contact was between two UAVs that are
# not neighbours in G (eq. (11) alone), 589 (an obstacle contact) and 916 (a separation), both
# with the operator's hand released under a 200-240 ms delay (docs/reliability.md).
REGRESSION_SEEDS = (11, 12, 44, 48, 50, 76, 181, 250, 419, 504, 527, 588, 589, 784, 795, 916, 931, 984)
HALF_EDGE = 0.06  # device.half_edge_m: targets stay inside the device's cube


def formation(rng):
    kind = rng.choice(("square", "tetrahedron", "ring", "ring", "grid", "grid"))
    if kind in ("square", "tetrahedron"):
        edge = rng.uniform(1.6, 2.4)
        n = 4
        f = {"type": kind, "edge_m": round(edge, 3)}
        width = edge * (1.4 if kind == "square" else 1.2)
    else:
        n = rng.choice((5, 6, 8, 9, 12, 16)) if kind == "grid" else rng.choice((5, 6, 8, 10, 12, 16))
        spacing = rng.uniform(1.6, 2.4)
        f = {"type": kind, "spacing_m": round(spacing, 3)}
        if kind == "ring":  # edges to the first and second neighbours: the second up to 2 x spacing
            width = spacing / math.sin(math.pi / n)
            f["separation_distance_m"] = round(max(4.0, 3.2 * spacing), 3)
        else:
            cols = math.ceil(math.sqrt(n))
            width = spacing * (cols - 1) * math.sqrt(2)
    return n, f, width


def obstacle_field(rng, start, width):
    """The wall (maybe) and 0-6 more obstacles, none within reach of the start formation."""
    obs = [{"type": "plane", "point_ned_m": [0, 0, 0], "normal_ned": [0, 0, -1]}]
    wall = rng.random() < 0.5
    gap_c = 0.0
    if wall:
        gap = min(18.0, max(2.5, width * rng.uniform(1.2, 2.0)))
        gap_c = rng.uniform(-1.0, 1.0) * min(2.0, 11.5 - gap / 2)  # the gap strictly inside the wall
        obs.append({"type": "wall_with_gap", "north_m": 0.0, "thickness_m": 0.2, "half_length_m": 12.0,
                    "height_m": 5.0, "gap_center_east_m": round(gap_c, 3), "gap_width_m": round(gap, 3)})
    clear_r = width / 2 + 2.5  # keep the start formation and its first metres free
    for _ in range(rng.randint(0, 6)):
        for _attempt in range(20):
            n, e = rng.uniform(-12.0 if not wall else 2.5, 16.0), rng.uniform(-9.0, 9.0)
            if math.hypot(n - start[0], e - start[1]) < clear_r + 1.5:
                continue
            if wall and abs(n) < 2.5:
                continue
            kind = rng.choice(("cylinder", "sphere", "box"))
            if kind == "cylinder":
                obs.append({"type": "cylinder", "center_ned_m": [round(n, 3), round(e, 3), 0.0],
                            "radius_m": round(rng.uniform(0.2, 0.8), 3), "z_min_ned_m": -5.0, "z_max_ned_m": 0.0})
            elif kind == "sphere":
                obs.append({"type": "sphere", "center_ned_m": [round(n, 3), round(e, 3), round(-rng.uniform(1.0, 3.0), 3)],
                            "radius_m": round(rng.uniform(0.3, 1.0), 3)})
            else:
                obs.append({"type": "box", "center_ned_m": [round(n, 3), round(e, 3), -2.5],
                            "half_extents_m": [round(rng.uniform(0.2, 1.0), 3), round(rng.uniform(0.2, 1.0), 3), 2.5],
                            "yaw_deg": round(rng.uniform(-90, 90), 1)})
            break
    return obs, wall, gap_c


def operator_script(rng, kind, duration, start_east, gap_c, wall):
    """Keyframes {t_s, target_m (device frame: x N, y E, z D), hold, released}."""
    def tgt(x, y, z=0.0):
        c = 0.95 * HALF_EDGE
        return [round(max(-c, min(c, v)), 4) for v in (x, y, z)]
    aim_y = max(-0.02, min(0.02, 0.004 * (gap_c - start_east)))  # toward the gap, gently
    t0 = rng.uniform(0.5, 2.0)
    if kind == "steady":
        x = rng.uniform(0.02, 0.04)
        tr = rng.uniform(0.55, 0.8) * duration
        return [{"t_s": 0.0, "target_m": tgt(0, 0)}, {"t_s": round(t0, 3), "target_m": tgt(x, aim_y), "hold": True},
                {"t_s": round(tr, 3), "target_m": tgt(0, 0), "hold": True}]
    if kind == "hurried":
        tr = rng.uniform(0.4, 0.7) * duration
        return [{"t_s": 0.0, "target_m": tgt(0, 0)}, {"t_s": round(t0, 3), "target_m": tgt(HALF_EDGE, aim_y), "hold": True},
                {"t_s": round(tr, 3), "target_m": tgt(0, 0), "hold": True}]
    if kind == "erratic":
        keys, t = [{"t_s": 0.0, "target_m": tgt(0, 0)}], t0
        while t < duration - 1.0:
            keys.append({"t_s": round(t, 3), "target_m": tgt(rng.uniform(-0.02, 0.055), rng.uniform(-0.045, 0.045),
                                                             rng.uniform(-0.015, 0.015)), "hold": rng.random() < 0.5})
            t += rng.uniform(0.4, 2.0)
        keys.append({"t_s": round(t, 3), "target_m": tgt(0, 0), "hold": True})
        return keys
    if kind == "into_wall":  # beside the gap (or anywhere into the field) and keep pushing
        side = rng.choice((-1.0, 1.0))
        y = side * rng.uniform(0.015, 0.04) if wall else rng.uniform(-0.04, 0.04)
        return [{"t_s": 0.0, "target_m": tgt(0, 0)}, {"t_s": round(t0, 3), "target_m": tgt(rng.uniform(0.035, 0.057), y), "hold": True}]
    # let_go: push, then the hand leaves the device (f = 0) until the end
    x = rng.uniform(0.025, 0.05)
    tl = rng.uniform(0.3, 0.7) * duration
    return [{"t_s": 0.0, "target_m": tgt(0, 0)}, {"t_s": round(t0, 3), "target_m": tgt(x, aim_y), "hold": True},
            {"t_s": round(tl, 3), "target_m": tgt(x, aim_y), "released": True}]


def network(rng):
    if rng.random() < 0.5:
        return "nominal", {}
    loss = rng.choice((0.0, rng.uniform(0.0, 0.3)))
    net = {"delay_ms": round(rng.uniform(0, 300), 1), "jitter_ms": round(rng.uniform(0, 60), 1), "loss": round(loss, 3),
           "reorder": round(rng.choice((0.0, rng.uniform(0, 0.25))), 3),
           "duplicate": round(rng.choice((0.0, rng.uniform(0, 0.25))), 3)}
    if loss > 0 and rng.random() < 0.5:
        net["burst_len"] = round(rng.uniform(2, 30), 1)
    if rng.random() < 0.25:
        net["outage_at_s"] = round(rng.uniform(2, 15), 2)
        net["outage_s"] = round(rng.uniform(0.1, 2.0), 2)
    return "impaired", net


def draw(seed, duration, obstacle_margin=None):
    """The scenario of one run, from its seed alone."""
    rng = random.Random(seed)
    n, f, width = formation(rng)
    d_sep = f.pop("separation_distance_m", None)
    start = [round(-(width / 2 + rng.uniform(4.0, 6.0)), 3), round(rng.uniform(-2.0, 2.0), 3), round(-rng.uniform(1.5, 2.5), 3)]
    obs, wall, gap_c = obstacle_field(rng, start, width)
    op = rng.choice(OPERATORS)
    script = operator_script(rng, op, duration, start[1], gap_c, wall)
    comm, net = network(rng)
    gust = []
    if rng.random() < 0.3:
        gust = [{"start_s": round(rng.uniform(2, duration - 4), 2), "duration_s": round(rng.uniform(0.5, 3.0), 2),
                 "amplitude_ned_N": [round(rng.uniform(-1, 1), 3), round(rng.uniform(-1, 1), 3), 0.0]}]
    k_imu, k_mocap = rng.uniform(0.5, 3.0), rng.uniform(0.5, 3.0)
    sc = {
        "name": "montecarlo_%d" % seed,
        "description": "Monte Carlo run %d: %d UAVs (%s), %s operator, %s communication" % (seed, n, f["type"], op, comm),
        "duration_s": duration, "seed": seed,
        "uavs": {"count": n, "formation": f, "start_ned_m": start, "yaw_deg": round(rng.uniform(-45, 45), 1)},
        "obstacles": obs,
        "operator": {"script": script},
        "plant": {"imu": {"accel_noise_std_mps2": round(0.05 * k_imu, 4), "gyro_noise_std_rps": round(0.003 * k_imu, 5)},
                  "mocap": {"position_noise_std_m": round(0.0005 * k_mocap, 6),
                            "attitude_noise_std_deg": round(0.1 * k_mocap, 4),
                            "dropout": round(rng.choice((0.0, rng.uniform(0.0, 0.1))), 3)},
                  "wind": {"mean_force_ned_N": [round(rng.uniform(-0.5, 0.5), 3), round(rng.uniform(-0.5, 0.5), 3), 0.0],
                           "turbulence_std_N": round(rng.uniform(0.0, 0.4), 3), "gusts": gust}},
        "report": {"pass_line_north_m": 0.6},
    }
    # Proposition 1 with saturated potentials needs g_max >= N_t u_bar (core/inter_vp_potential.hpp,
    # core/obstacle_potential.hpp): u_bar = lambda |q|max, the device's cube diagonal at most.
    u_bar = 20.0 * HALF_EDGE * math.sqrt(3.0)
    g_max = round(max(10.0, 1.1 * n * u_bar), 1)
    sc["vp"] = {"max_inter_vp_action_mps": g_max, "max_obstacle_action_mps": g_max, "max_proximity_action_mps": g_max}
    sc["pspm"] = {"zoh_compensation": True}
    if obstacle_margin is not None:
        sc["vp"]["obstacle_margin_m"] = obstacle_margin
    if d_sep is not None:
        sc["vp"]["separation_distance_m"] = d_sep
    if net:
        sc["network"] = net
    meta = {"seed": seed, "num_uavs": n, "formation": f["type"], "operator": op, "comm": comm, "wall": wall,
            "obstacles": len(obs) - 1, "network": net}
    return sc, meta


def fly(runner, scenario, out, log_rate=0, overrides=()):
    os.makedirs(out, exist_ok=True)
    path = os.path.join(out, "scenario.yaml")
    with open(path, "w") as f:  # JSON is YAML: the runner reads it as is
        json.dump(scenario, f, indent=1)
    cmd = [runner, "--scenario", path, "--out", out, "--quiet", "--log-rate", str(log_rate)]
    for o in overrides:
        cmd += ["--set", o]
    p = subprocess.run(cmd, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, timeout=1800)
    if p.returncode != 0:
        raise RuntimeError("%s: exit %d: %s" % (" ".join(cmd), p.returncode, p.stderr.strip()[-800:]))
    with open(os.path.join(out, "summary.json")) as f:
        return json.load(f), cmd


def outcome(meta, s):
    """One run's line of results.jsonl: what was drawn and what happened."""
    takeovers = {}
    for t in s["takeovers"]:
        takeovers[t["reason"]] = takeovers.get(t["reason"], 0) + 1
    return dict(meta, collisions=s["collisions"], uav_uav_contacts=s["uav_uav_contacts"],
                uav_obstacle_contacts=s["uav_obstacle_contacts"], separations=s["separations"],
                contacts_by_kind=s["contacts_by_kind"], first_contacts=s["contact_events"][:4],
                min_interdistance_m=s["min_interdistance_m"], non_g_pairs=s["non_g_pairs"],
                min_non_g_interdistance_m=s["min_non_g_interdistance_m"],
                non_g_approaches_m=[a["m"] for a in s["non_g_approaches"]],
                closest_non_g_pair=(s["non_g_approaches"] or [None])[0],
                proximity_active_vp_steps=s["proximity"]["active_vp_steps"],
                min_obstacle_clearance_m=s["min_obstacle_clearance_m"], max_tracking_error_m=s["max_tracking_error_m"],
                min_E_J=s["min_energy_reservoir_J"], passivity_margin_J=s["master_passivity"]["margin_J"],
                passivity_violations=s["master_passivity"]["violations"],
                max_attitude_error_deg=s["max_attitude_error_deg"], max_mocap_innovation_m=s["max_mocap_innovation_m"],
                takeovers=takeovers, uavs_past_line=s.get("uavs_past_line"), wall_s=s["wall_time_s"],
                sim_s=s["sim_time_s"])


def failures_of(r):
    """What breaks the bar in one run (empty: it holds)."""
    why = []
    if r["uav_uav_contacts"]:
        why.append("%d UAV-UAV contacts" % r["uav_uav_contacts"])
    if r["uav_obstacle_contacts"]:
        why.append("%d obstacle contacts" % r["uav_obstacle_contacts"])
    if r["separations"]:
        why.append("%d separations" % r["separations"])
    if r["min_E_J"] < 0:
        why.append("E(k) %.4f J < 0" % r["min_E_J"])
    if r["passivity_violations"]:
        why.append("(17) broken at %d master steps" % r["passivity_violations"])
    return why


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
             "%d runs (seeds %d-%d), %.0f s simulated each, %d nominal communication, %d impaired; obstacle margin r_c %s; "
             "this invocation %.0f s wall on %d jobs." % (
                 len(rows), seeds[0], seeds[-1], settings["duration_s"], len(nom), len(imp),
                 ("%.2f m" % settings["obstacle_margin_m"]) if settings["obstacle_margin_m"] else "the default (0.35 m)",
                 wall, jobs), ""]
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
    lines += ["", "| by team size | runs | failing the bar | min clearance [m] | min inter-UAV [m] | min non-G [m] | max tracking [m] | wall per run [s] |",
              "|---|---:|---:|---:|---:|---:|---:|---:|"]
    for n in sorted({r["num_uavs"] for r in rows}):
        rs = [r for r in rows if r["num_uavs"] == n]
        ng = [r["min_non_g_interdistance_m"] for r in rs if finite(r["min_non_g_interdistance_m"])]
        lines.append("| %d | %d | %d | %.3f | %.3f | %s | %.3f | %.2f |" % (
            n, len(rs), count(failures_of, rs), min(r["min_obstacle_clearance_m"] for r in rs),
            min(r["min_interdistance_m"] for r in rs), ("%.3f" % min(ng)) if ng else "-",
            max(r["max_tracking_error_m"] for r in rs), sum(r["wall_s"] for r in rs) / len(rs)))
    reasons = {}
    for r in rows:
        for k, v in r["takeovers"].items():
            reasons[k] = reasons.get(k, 0) + v
    lines += ["", "Takeovers by reason: %s." % (", ".join("%s %d" % kv for kv in sorted(reasons.items())) or "none")]
    lines += ["", "Worst seeds (replay: `scripts/campaign_montecarlo.py --runner RUNNER --replay SEED`):", "",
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


class Results:
    """results.jsonl: one line per run, appended as runs finish (flushed and synced), so that a
    campaign stopped at any point loses nothing; load() gives the runs already there."""

    def __init__(self, path, settings, fresh):
        self.path, self.settings = path, settings
        self.lock = threading.Lock()
        if fresh and os.path.exists(path):
            os.remove(path)

    def load(self):
        """The runs already in the file with these settings; a line of other settings is an error.
        A last line cut short by a kill (no newline) is cut off the file: its run is flown again."""
        done = {}
        if not os.path.exists(self.path):
            return done
        with open(self.path, "rb+") as f:
            data = f.read()
            end = data.rfind(b"\n") + 1
            if end < len(data):
                print("campaign_montecarlo: %s: its last line was cut short, dropped (its run is flown again)" % self.path)
                f.truncate(end)
        with open(self.path) as f:
            for n, line in enumerate(f, 1):
                line = line.strip()
                if not line:
                    continue
                try:
                    r = json.loads(line)
                except ValueError:
                    raise SystemExit("campaign_montecarlo: %s:%d: not a JSON line; fix or remove the file" % (self.path, n))
                if r.get("settings") != self.settings:
                    raise SystemExit("campaign_montecarlo: %s holds runs of other settings (%s; now %s): use another --out, "
                                     "or --fresh to start over" % (self.path, r.get("settings"), self.settings))
                done[r["seed"]] = r
        return done

    def append(self, row):
        with self.lock:
            with open(self.path, "a") as f:
                f.write(json.dumps(row, sort_keys=True) + "\n")
                f.flush()
                os.fsync(f.fileno())


def parse_args():
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--runner", required=True)
    ap.add_argument("--runs", type=int, default=1000)
    ap.add_argument("--first-seed", type=int, default=1)
    ap.add_argument("--regression", action="store_true", help="also fly REGRESSION_SEEDS")
    ap.add_argument("--jobs", type=int, default=os.cpu_count() or 1)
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
                    help="an override for every run, passed to scenario_runner --set (repeatable), e.g. "
                         "vp.proximity=false")
    return ap.parse_args()


def main():
    a = parse_args()
    if not os.access(a.runner, os.X_OK):
        print("campaign_montecarlo: %s is not an executable scenario_runner (make build)" % a.runner, file=sys.stderr)
        return 2
    if a.runs < 0 or a.jobs < 1 or not 1.0 <= a.duration <= 600.0 or (a.runs == 0 and not a.regression):
        print("campaign_montecarlo: --runs must be >= 1 (or 0 with --regression), --jobs >= 1, --duration in [1, 600] s",
              file=sys.stderr)
        return 2
    if a.obstacle_margin != 0 and not 0.05 <= a.obstacle_margin < 1.0:
        print("campaign_montecarlo: --obstacle-margin must be 0 or in [0.05, 1) m", file=sys.stderr)
        return 2
    margin = a.obstacle_margin or None
    os.makedirs(a.out, exist_ok=True)
    if a.replay is not None:
        sc, meta = draw(a.replay, a.duration, margin)
        out = os.path.join(a.out, "replay_%d" % a.replay)
        s, cmd = fly(a.runner, sc, out, log_rate=100, overrides=a.set)
        print("campaign_montecarlo: seed %d: %s" % (a.replay, sc["description"]))
        print("  " + " ".join(cmd))
        print(json.dumps(outcome(meta, s), indent=1))
        return 0
    seeds = list(range(a.first_seed, a.first_seed + a.runs))
    if a.regression:
        seeds += [s for s in REGRESSION_SEEDS if s not in seeds]
    settings = {"duration_s": a.duration, "obstacle_margin_m": a.obstacle_margin, "overrides": a.set}
    results = Results(os.path.join(a.out, "results.jsonl"), settings, a.fresh)
    done = results.load()
    todo = [s for s in seeds if s not in done]
    if done:
        print("campaign_montecarlo: %d of the %d seeds already in %s, %d to fly" % (len(seeds) - len(todo), len(seeds),
                                                                                 results.path, len(todo)), flush=True)
    t0 = time.time()
    state = {"done": 0}
    tmp = os.path.join(a.out, "runs")
    errors = []

    def one(seed):
        sc, meta = draw(seed, a.duration, margin)
        out = os.path.join(tmp, str(seed))
        try:
            s, _ = fly(a.runner, sc, out, overrides=a.set)
        except (RuntimeError, subprocess.TimeoutExpired, OSError, ValueError) as e:
            return seed, None, str(e)[-300:]
        shutil.rmtree(out, ignore_errors=True)
        row = dict(outcome(meta, s), settings=settings)
        results.append(row)
        return seed, row, None

    with ThreadPoolExecutor(max_workers=a.jobs) as ex:
        futures = [ex.submit(one, s) for s in todo]
        for fut in as_completed(futures):
            seed, row, err = fut.result()
            if err:
                print("campaign_montecarlo: ERROR seed %d: %s" % (seed, err), flush=True)
                errors.append((seed, err))
                continue
            done[seed] = row
            state["done"] += 1
            d = state["done"]
            if d == len(todo) or d % max(1, len(todo) // 50) == 0:
                el = time.time() - t0
                print("campaign_montecarlo: %5d / %d runs, %6.0f s elapsed, ETA %6.0f s, %d failing the bar so far" % (
                    d, len(todo), el, el / d * (len(todo) - d),
                    sum(1 for r in done.values() if failures_of(r))), flush=True)
    shutil.rmtree(tmp, ignore_errors=True)
    wall = time.time() - t0
    rows = [done[s] for s in seeds if s in done]
    if not rows:
        print("campaign_montecarlo: no run completed", file=sys.stderr)
        return 1
    md = report(rows, settings, wall, a.jobs)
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
        print("campaign_montecarlo: FAILED seed %d: the runner did not complete: %s" % (seed, err))
    print("campaign_montecarlo: %d runs, %d fail the bar, %d errors, %.0f s; %s" % (
        len(rows), len(fails), len(errors), wall, os.path.join(a.out, "report.md")))
    return 1 if fails or errors else 0


if __name__ == "__main__":
    sys.exit(main())
