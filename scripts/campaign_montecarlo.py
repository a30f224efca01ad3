#!/usr/bin/python3
"""Monte Carlo safety campaign: seeded random flights of the scenario runner (docs/reliability.md).

    campaign_montecarlo.py --runner PATH [--runs N] [--first-seed S] [--jobs J] [--out DIR]
                           [--duration S] [--plot FILE] [--report FILE] [--set KEY=VALUE ...]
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
    half diagonal), the condition of Proposition 1 with saturated potentials (docs/equations.md);
  * network: nominal (the default 20 ms link) in half the runs, else a random impairment
    (delay 0-300 ms, jitter, loss up to 30 % with bursts, reordering, duplication, an outage).
Outputs: DIR/results.jsonl (one summary per run), DIR/report.md (distributions, counts and the
worst seeds), DIR/montecarlo.png (histograms). A progress line with an ETA on stdout.
The bar: in every run with nominal communication, no collision and no separation, except in the
runs whose first contact is between two UAVs that are NOT neighbours in the formation graph G:
eq. (11) keeps apart only the pairs that are edges of G, so on a sparse G (ring, grid) two
far-apart members of the team pushed together, e.g. into a wall, can meet. That is a limit of the
paper's potentials, counted and listed apart ("limit of (11)"), with what follows from it (a
UAV whose motors the rotor-fault detector cut after the bump falls: floor contacts,
separations). E(k) >= 0 in every run.
Exit status: 0 when the bar holds, 1 otherwise (the offending seeds are listed), 2 on usage
errors.
"""
import argparse
import json
import math
import os
import random
import shutil
import subprocess
import sys
import time
from concurrent.futures import ThreadPoolExecutor

OPERATORS = ("steady", "hurried", "erratic", "into_wall", "let_go")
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
    sc["vp"] = {"max_inter_vp_action_mps": g_max, "max_obstacle_action_mps": g_max}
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
    takeovers = {}
    for t in s["takeovers"]:
        takeovers[t["reason"]] = takeovers.get(t["reason"], 0) + 1
    ev = s["contact_events"]
    return dict(meta, limit_11=bool(ev) and ev[0]["kind"] == "uav_not_in_g", collisions=s["collisions"],
                uav_uav_contacts=s["uav_uav_contacts"], uav_obstacle_contacts=s["uav_obstacle_contacts"], separations=s["separations"],
                contacts_by_kind=s["contacts_by_kind"], first_contacts=s["contact_events"][:4],
                min_interdistance_m=s["min_interdistance_m"], min_obstacle_clearance_m=s["min_obstacle_clearance_m"],
                max_tracking_error_m=s["max_tracking_error_m"], min_E_J=s["min_energy_reservoir_J"],
                passivity_margin_J=s["master_passivity"]["margin_J"], passivity_violations=s["master_passivity"]["violations"],
                max_attitude_error_deg=s["max_attitude_error_deg"], max_mocap_innovation_m=s["max_mocap_innovation_m"],
                takeovers=takeovers, uavs_past_line=s.get("uavs_past_line"), wall_s=s["wall_time_s"],
                sim_s=s["sim_time_s"])


def pct(v, q):
    v = sorted(v)
    if not v:
        return float("nan")
    k = (len(v) - 1) * q
    lo, hi = int(math.floor(k)), int(math.ceil(k))
    return v[lo] + (v[hi] - v[lo]) * (k - lo)


def report(rows, args, wall):
    nom = [r for r in rows if r["comm"] == "nominal"]
    imp = [r for r in rows if r["comm"] != "nominal"]
    lines = ["# Monte Carlo safety campaign", "",
             "%d runs (seeds %d-%d), %.0f s simulated each, %d nominal communication, %d impaired; obstacle margin r_c %s; "
             "%.0f s wall on %d jobs." % (
                 len(rows), args.first_seed, args.first_seed + args.runs - 1, args.duration, len(nom), len(imp),
                 ("%.2f m" % args.obstacle_margin) if args.obstacle_margin else "the default (0.35 m)", wall, args.jobs),
             ""]
    if args.set:
        lines += ["Overrides of every run: %s." % ", ".join("`%s`" % o for o in args.set), ""]
    lines += ["| | nominal communication | impaired communication | all |", "|---|---:|---:|---:|"]

    def count(key, rs):
        return sum(1 for r in rs if r[key])

    for label, key in (("runs with a collision (any contact, the floor included)", "collisions"),
                       ("  of which began with a non-G pair (limit of (11))", "limit_11"),
                       ("  of which UAV-UAV", "uav_uav_contacts"), ("runs with a separation", "separations"),
                       ("runs with E(k) < 0", None), ("runs below (17) (sampled-data leak)", "passivity_violations"),
                       ("runs with a Safe Module takeover", "takeovers")):
        if key is None:
            vals = [sum(1 for r in rs if r["min_E_J"] < 0) for rs in (nom, imp, rows)]
        else:
            vals = [count(key, rs) for rs in (nom, imp, rows)]
        lines.append("| %s | %d | %d | %d |" % (label, vals[0], vals[1], vals[2]))
    lines += ["", "| distribution (all runs) | min | 1 % | 5 % | median | 95 % | max |", "|---|---:|---:|---:|---:|---:|---:|"]
    for label, key in (("min inter-UAV distance [m]", "min_interdistance_m"),
                       ("min UAV-obstacle clearance [m]", "min_obstacle_clearance_m"),
                       ("max VP-UAV tracking error [m]", "max_tracking_error_m"), ("min E(k) [J]", "min_E_J"),
                       ("(17) margin [J]", "passivity_margin_J"),
                       ("max attitude estimate error [deg] (Safe Module, low-passed)", "max_attitude_error_deg"),
                       ("max mocap prediction error [m] (Safe Module)", "max_mocap_innovation_m")):
        v = [r[key] for r in rows if r[key] is not None and math.isfinite(r[key])]
        lines.append("| %s | %.3f | %.3f | %.3f | %.3f | %.3f | %.3f |" % (
            label, min(v), pct(v, 0.01), pct(v, 0.05), pct(v, 0.5), pct(v, 0.95), max(v)))
    lines += ["", "| by operator | runs | collisions | separations | takeovers | min clearance [m] | min inter-UAV [m] |",
              "|---|---:|---:|---:|---:|---:|---:|"]
    for op in OPERATORS:
        rs = [r for r in rows if r["operator"] == op]
        if rs:
            lines.append("| %s | %d | %d | %d | %d | %.3f | %.3f |" % (
                op, len(rs), count("collisions", rs), count("separations", rs), count("takeovers", rs),
                min(r["min_obstacle_clearance_m"] for r in rs), min(r["min_interdistance_m"] for r in rs)))
    lines += ["", "| by team size | runs | collisions | separations | min clearance [m] | max tracking [m] | wall per run [s] |",
              "|---|---:|---:|---:|---:|---:|---:|"]
    for n in sorted({r["num_uavs"] for r in rows}):
        rs = [r for r in rows if r["num_uavs"] == n]
        lines.append("| %d | %d | %d | %d | %.3f | %.3f | %.2f |" % (
            n, len(rs), count("collisions", rs), count("separations", rs), min(r["min_obstacle_clearance_m"] for r in rs),
            max(r["max_tracking_error_m"] for r in rs), sum(r["wall_s"] for r in rs) / len(rs)))
    reasons = {}
    for r in rows:
        for k, v in r["takeovers"].items():
            reasons[k] = reasons.get(k, 0) + v
    lines += ["", "Takeovers by reason: %s." % (", ".join("%s %d" % kv for kv in sorted(reasons.items())) or "none")]
    lines += ["", "Worst seeds (replay: `scripts/campaign_montecarlo.py --runner RUNNER --replay SEED`):", "",
              "| by | seed | value | UAVs | formation | operator | communication |", "|---|---:|---:|---:|---|---|---|"]
    for label, key, rev in (("min clearance [m]", "min_obstacle_clearance_m", False), ("min inter-UAV [m]", "min_interdistance_m", False),
                            ("max tracking [m]", "max_tracking_error_m", True)):
        for r in sorted(rows, key=lambda r: r[key], reverse=rev)[:5]:
            lines.append("| %s | %d | %.3f | %d | %s | %s | %s |" % (label, r["seed"], r[key], r["num_uavs"], r["formation"],
                                                                 r["operator"], r["comm"]))
    bad = [r for r in rows if r["collisions"] or r["separations"] or r["min_E_J"] < 0]
    lim = [r for r in rows if r["limit_11"]]
    lines += ["", "Runs whose first contact is between two UAVs that are not neighbours in G (the limit of (11)): "
              "%d (%d with nominal communication): seeds %s." % (len(lim), sum(1 for r in lim if r["comm"] == "nominal"),
                                                                 ", ".join(str(r["seed"]) for r in lim) or "none")]
    if bad:
        lines += ["", "Runs with a collision, a separation or E < 0 (first contact: time, UAV, what it hit):", "",
                  "| seed | comm | contacts: G pair / non-G pair / floor / obstacle | separations | min E [J] | UAVs | formation | operator | first contact | limit of (11) |",
                  "|---:|---|---|---:|---:|---:|---|---|---|---|"]
        for r in bad:
            c = r["contacts_by_kind"]
            fc = r["first_contacts"][0] if r["first_contacts"] else None
            first = "-" if fc is None else "%.2f s, uav%d - %s" % (
                fc["t_s"], fc["uav"], ("uav%d" % fc["other_uav"]) if "other_uav" in fc else "obstacle %d" % fc["obstacle"])
            lines.append("| %d | %s | %d / %d / %d / %d | %d | %.3f | %d | %s | %s | %s | %s |" % (
                r["seed"], r["comm"], c["uav_uav_in_g"], c["uav_uav_not_in_g"], c["floor"], c["obstacle"], r["separations"],
                r["min_E_J"], r["num_uavs"], r["formation"], r["operator"], first, "yes" if r["limit_11"] else "no"))
    return "\n".join(lines) + "\n"


def plot(rows, path):
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    fig, ax = plt.subplots(1, 3, figsize=(13, 3.6))
    for a, key, label in ((ax[0], "min_interdistance_m", "min inter-UAV distance [m]"),
                          (ax[1], "min_obstacle_clearance_m", "min UAV-obstacle clearance [m]"),
                          (ax[2], "max_tracking_error_m", "max VP-UAV tracking error [m] (last bin: >= 1 m)")):
        for comm, colour in (("nominal", "tab:blue"), ("impaired", "tab:orange")):
            v = [r[key] for r in rows if r["comm"] == comm]
            if key == "max_tracking_error_m":  # a UAV down (motors cut) is metres off: one overflow bin
                v = [min(x, 1.0) for x in v]
            a.hist(v, bins=40, alpha=0.6, color=colour, label="%s communication (%d)" % (comm, len(v)))
        a.set_xlabel(label)
        a.grid(alpha=0.3)
    ax[0].axvline(0.5, color="k", ls=":", lw=1)
    ax[0].text(0.5, ax[0].get_ylim()[1] * 0.9, " contact (2 x 0.25 m)", fontsize=8)
    ax[1].axvline(0.25, color="k", ls=":", lw=1)
    ax[1].text(0.25, ax[1].get_ylim()[1] * 0.9, " contact", fontsize=8)
    ax[0].set_ylabel("runs")
    ax[2].legend(fontsize=8)
    fig.suptitle("Monte Carlo safety campaign: %d seeded runs, 4-16 UAVs" % len(rows), fontsize=11)
    fig.tight_layout(rect=(0, 0, 1, 0.93))
    fig.savefig(path, dpi=90)
    plt.close(fig)


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--runner", required=True)
    ap.add_argument("--runs", type=int, default=1000)
    ap.add_argument("--first-seed", type=int, default=1)
    ap.add_argument("--jobs", type=int, default=os.cpu_count() or 1)
    ap.add_argument("--duration", type=float, default=25.0)
    ap.add_argument("--out", default="out/campaign_montecarlo")
    ap.add_argument("--plot", default=None)
    ap.add_argument("--report", default=None)
    ap.add_argument("--replay", type=int, default=None, help="fly this seed again, with a 100 Hz log")
    ap.add_argument("--obstacle-margin", type=float, default=0.0,
                    help="vp.obstacle_margin_m r_c of every run [m]; 0 (default) = the library default, 0.35 m: the "
                         "0.25 m body + 0.1 m for the VP-UAV tracking error")
    ap.add_argument("--set", action="append", default=[], metavar="KEY=VALUE",
                    help="an override for every run, passed to scenario_runner --set (repeatable), e.g. "
                         "vp.obstacle_braking_mps2=0")
    a = ap.parse_args()
    if not os.access(a.runner, os.X_OK):
        print("campaign_montecarlo: %s is not an executable scenario_runner (make build)" % a.runner, file=sys.stderr)
        return 2
    if a.runs < 1 or a.jobs < 1 or not 1.0 <= a.duration <= 600.0:
        print("campaign_montecarlo: --runs and --jobs must be >= 1, --duration in [1, 600] s", file=sys.stderr)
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
    t0 = time.time()
    state = {"done": 0}
    tmp = os.path.join(a.out, "runs")

    def one(seed):
        sc, meta = draw(seed, a.duration, margin)
        out = os.path.join(tmp, str(seed))
        try:
            s, _ = fly(a.runner, sc, out, overrides=a.set)
        except (RuntimeError, subprocess.TimeoutExpired, OSError, ValueError) as e:
            print("campaign_montecarlo: ERROR seed %d: %s" % (seed, e), flush=True)
            return dict(meta, error=str(e)[-300:])
        shutil.rmtree(out, ignore_errors=True)
        state["done"] += 1
        d = state["done"]
        if d == len(seeds) or d % max(1, len(seeds) // 50) == 0:
            el = time.time() - t0
            print("campaign_montecarlo: %4d / %d runs, %5.0f s elapsed, ETA %5.0f s" % (
                d, len(seeds), el, el / d * (len(seeds) - d)), flush=True)
        return outcome(meta, s)

    with ThreadPoolExecutor(max_workers=a.jobs) as ex:
        rows = list(ex.map(one, seeds))
    errors = [r for r in rows if "error" in r]
    rows = [r for r in rows if "error" not in r]
    shutil.rmtree(tmp, ignore_errors=True)
    wall = time.time() - t0
    with open(os.path.join(a.out, "results.jsonl"), "w") as f:
        for r in rows:
            f.write(json.dumps(r) + "\n")
    if not rows:
        print("campaign_montecarlo: no run completed", file=sys.stderr)
        return 1
    md = report(rows, a, wall)
    for path in [os.path.join(a.out, "report.md")] + ([a.report] if a.report else []):
        with open(path, "w") as f:
            f.write(md)
    for path in [os.path.join(a.out, "montecarlo.png")] + ([a.plot] if a.plot else []):
        plot(rows, path)
    print(md)
    fails = [r for r in rows if r["min_E_J"] < 0 or
             (r["comm"] == "nominal" and not r["limit_11"] and (r["collisions"] or r["separations"]))]
    for r in fails:
        print("campaign_montecarlo: FAILED seed %d (%s): collisions %d, separations %d, min E %.4f J" % (
            r["seed"], r["comm"], r["collisions"], r["separations"], r["min_E_J"]))
    for r in errors:
        print("campaign_montecarlo: FAILED seed %d: the runner did not complete: %s" % (r["seed"], r["error"]))
    print("campaign_montecarlo: %d runs, %d fail the bar, %d errors, %.0f s; %s" % (
        len(rows), len(fails), len(errors), wall, os.path.join(a.out, "report.md")))
    return 1 if fails or errors else 0


if __name__ == "__main__":
    sys.exit(main())
