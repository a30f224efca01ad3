"""The Monte Carlo campaign's runs (scripts/campaign_montecarlo.py, docs/reliability.md): each run
drawn from its seed alone, flown in-process (swarm_teleop.Sim) or by the runner executable, and
its outcome against the bar. In the package so that a campaign's workers, on this machine or on
others (Dask), import it by name.
"""
import json
import math
import os
import random
import subprocess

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



TASK_TIMEOUT_S = 1800.0  # wall time a run may take before it is given up (TimeoutError: retried)


def fly_in_process(scenario, overrides=(), log_path=None, timeout_s=TASK_TIMEOUT_S):
    """summary.json of one run, flown in this process through swarm_teleop.Sim, 1 s (simulated)
    at a time; TimeoutError when it takes longer than timeout_s of wall time."""
    import time
    from swarm_teleop.sim import Sim
    sim = Sim(scenario, overrides=list(overrides), log_path=log_path, log_rate_hz=100 if log_path else 0)
    deadline = time.monotonic() + timeout_s
    while not sim.done:
        sim.step(1.0)
        if time.monotonic() > deadline:
            sim.close()
            raise TimeoutError("%s: more than %.0f s of wall time at t = %.1f s" % (scenario["name"], timeout_s, sim.t_s))
    return sim.summary()


def fly_runner(runner, scenario, out, log_rate=0, overrides=(), timeout_s=1800):
    """summary.json of one run flown by the scenario_runner executable in out/ (and its command)."""
    os.makedirs(out, exist_ok=True)
    path = os.path.join(out, "scenario.yaml")
    with open(path, "w") as f:  # JSON is YAML: the runner reads it as is
        json.dump(scenario, f, indent=1)
    cmd = [runner, "--scenario", path, "--out", out, "--quiet", "--log-rate", str(log_rate)]
    for o in overrides:
        cmd += ["--set", o]
    p = subprocess.run(cmd, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, timeout=timeout_s)
    if p.returncode != 0:
        raise RuntimeError("%s: exit %d: %s" % (" ".join(cmd), p.returncode, p.stderr.strip()[-800:]))
    with open(os.path.join(out, "summary.json")) as f:
        return json.load(f), cmd


def largest_first(seeds, settings):
    """The seeds in the order a campaign hands them out: the largest teams first (a run's cost
    grows with its team, 4 to 16 UAVs), so that no worker is left with a large run at the end
    while the others idle (longest processing time first). ~0.1 ms per seed (its draw)."""
    margin = settings["obstacle_margin_m"] or None
    size = {s: draw(s, settings["duration_s"], margin)[1]["num_uavs"] for s in seeds}
    return sorted(seeds, key=lambda s: (-size[s], s))


def run_seed(seed, settings):
    """One campaign task: the seed's run, drawn, flown in-process, and its results.jsonl row
    (self-contained: the seed, what was drawn, the outcome and the campaign's settings)."""
    margin = settings["obstacle_margin_m"] or None
    sc, meta = draw(seed, settings["duration_s"], margin)
    s = fly_in_process(sc, settings["overrides"])
    return dict(outcome(meta, s), settings=settings)
