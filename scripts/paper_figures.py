#!/usr/bin/python3
"""paper_figures.py: the paper's Figs. 4, 7, 8, 9 and the PSPM energy, from a run.

    paper_figures.py --runner DIR | --bag FILE  --out DIR [--scenario-file YAML] [--prefix P]

Input (one of):
  --runner DIR  a scenario_runner output directory: DIR/log.csv (100 Hz rows, NED) and
                DIR/summary.json (its figures and the resolved scenario in "params").
  --bag FILE    a ROS flight bag (scripts/flight.sh --record): /master/state, /master/q,
                /uav<i>/vp and /uav<i>/odom (ENU, docs/ros.md). The scenario (formation,
                obstacles, d_c, ...) comes from --scenario-file, or else from the scenario name in
                flight_truth.json / flight_report.json next to the bag (config/scenarios/NAME.yaml).
  --scenario-file YAML  the scenario to draw (obstacles, formation, d_c, d_s, E_max). For
                --runner it replaces summary.json's params; keys not given take the runner's
                defaults (docs/scenarios.md).
  --prefix P    prepended to every output file name (e.g. "flight_": flight_fig7_teleop.png).
Output, in --out DIR (created):
  fig4_filter.png        Fig. 4: complementary-filter roll/pitch estimate vs truth (runner only:
                         a bag has no attitude truth);
  fig7_teleop.png        Fig. 7: u^t, mean u^o_i, mean UAV velocity, tau, inter-UAV distances;
  fig8_tracking.png      Fig. 8: VP-UAV tracking error ||p_i - x_i|| per UAV;
  fig9_trajectories.png  Fig. 9: XY and XZ trajectories, formation at three instants, obstacles;
  energy.png             PSPM reservoir E(k) and int f^T qdot dt (Theorem 1, eq. (17));
  figures.json           the key numbers computed from the plotted series, and the run's own
                         reference numbers (summary.json / flight_report.json) beside them.
Every figure is in the paper's NED world frame (x North, y East, z Down); a bag's ENU is
converted by enu_to_ned() only. Altitude is plotted as -z_NED.
Exit status: 0 done, 2 bad command line or input (missing file, column or topic), 1 other error.
"""
import argparse
import io
import json
import math
import os
import re
import sys
import time

import numpy as np

plt = None  # matplotlib.pyplot, imported by load_matplotlib() once the inputs are read (fast errors)


def load_matplotlib():
    global plt
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot
    plt = matplotlib.pyplot

DPI = 150
AXIS_COLORS = ("tab:red", "tab:green", "tab:blue")  # the paper's red/green/blue components
AXIS_NAMES = ("N", "E", "D")
UAV_COLORS = ("tab:blue", "tab:orange", "tab:green", "tab:purple", "tab:brown", "tab:pink",
              "tab:gray", "tab:olive", "tab:cyan", "tab:red")
REPO = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))

# The runner's defaults for the keys this tool reads (docs/scenarios.md), for a scenario YAML.
DEFAULTS = {"edge_m": 2.0, "spacing_m": 2.0, "collision_distance_m": 0.7, "separation_distance_m": 4.0,
            "E_max": 1.0, "E0": 0.5, "lambda": 20.0}
WALL_DEFAULTS = {"thickness_m": 0.2, "center_east_m": 0.0, "half_length_m": 8.0, "height_m": 4.0,
                 "gap_center_east_m": 0.0}


class InputError(Exception):
    """Bad command line or input: exit status 2 with the message."""


def enu_to_ned(a):
    """The one frame conversion: ENU world (ROS topics, REP-103) -> the paper's NED world.
    a: array (..., 3) of positions or vectors; returns (N, E, D) = (y, x, -z)."""
    a = np.asarray(a, dtype=float)
    return np.stack([a[..., 1], a[..., 0], -a[..., 2]], axis=-1)


def progress(msg):
    print("paper_figures: " + msg, file=sys.stderr, flush=True)


# ------------------------------------------------------------------------------------------------
# Scenario information (formation, obstacles, bounds) from summary params or a scenario YAML.

def _get(d, path, default=None):
    for k in path.split("."):
        if not isinstance(d, dict) or k not in d or d[k] is None:
            return default
        d = d[k]
    return d


def _ids(v, n):
    if v is None or v == "all":
        return list(range(1, n + 1))
    return [int(i) for i in v]


def load_yaml(path):
    try:
        import yaml
    except ImportError:
        raise InputError("--scenario-file needs python3-yaml (PyYAML)")
    if not os.path.isfile(path):
        raise InputError("scenario file not found: %s" % path)
    with open(path) as f:
        try:
            d = yaml.safe_load(f)
        except yaml.YAMLError as e:
            raise InputError("%s: not valid YAML: %s" % (path, e))
    if not isinstance(d, dict):
        raise InputError("%s: not a scenario (a mapping expected)" % path)
    return d


class Scenario:
    """What the figures need from a scenario: formation, bounds and obstacles (NED, SI)."""

    def __init__(self, params, n_uavs, source):
        self.source = source
        self.name = params.get("name", "?")
        self.n = n_uavs
        self.formation = _get(params, "uavs.formation.type", "square")
        # The formation's scale: square/tetrahedron edge, ring/grid spacing (Fig. 8's 5 % line, Fig. 9's instants).
        self.edge_m = float(_get(params, "uavs.formation.edge_m", DEFAULTS["edge_m"]) if self.formation in (
            "square", "tetrahedron") else _get(params, "uavs.formation.spacing_m", DEFAULTS["spacing_m"]))
        self.d_c = float(_get(params, "vp.collision_distance_m", DEFAULTS["collision_distance_m"]))
        self.d_s = float(_get(params, "vp.separation_distance_m", DEFAULTS["separation_distance_m"]))
        e_max = _get(params, "pspm.E_max", DEFAULTS["E_max"])
        self.E_max = float(e_max[0] if isinstance(e_max, list) else e_max)
        self.lam = float(_get(params, "teleop.lambda", DEFAULTS["lambda"]))
        self.control = _ids(_get(params, "sets.control"), n_uavs)
        self.sensing = _ids(_get(params, "sets.sensing"), n_uavs)
        self.obstacles = []
        for k, o in enumerate(params.get("obstacles") or []):
            if not isinstance(o, dict) or "type" not in o:
                raise InputError("%s: obstacles[%d] has no type" % (source, k))
            o = dict(o)
            if o["type"] == "wall_with_gap":
                for key in ("north_m", "gap_width_m"):
                    if key not in o:
                        raise InputError("%s: obstacles[%d].%s is required" % (source, k, key))
                for key, v in WALL_DEFAULTS.items():
                    o.setdefault(key, v)
            elif o["type"] == "box":
                o.setdefault("center_ned_m", [0, 0, 0])
                o.setdefault("half_extents_m", [0.5, 0.5, 0.5])
                o.setdefault("yaw_deg", 0.0)
                if not isinstance(o["half_extents_m"], list):
                    o["half_extents_m"] = [o["half_extents_m"]] * 3
            elif o["type"] in ("sphere", "cylinder"):
                o.setdefault("center_ned_m", [0, 0, 0])
                o.setdefault("z_min_ned_m", -4.0)
                o.setdefault("z_max_ned_m", 0.0)
            elif o["type"] == "plane":
                o.setdefault("point_ned_m", [0, 0, 0])
                o.setdefault("normal_ned", [0, 0, -1])
            self.obstacles.append(o)

    def pairs(self):
        return [(i, j) for i in range(self.n) for j in range(i + 1, self.n)]

    def nominal_distances(self, x0):
        """Nominal inter-UAV distances [(label, value)]: square edge and diagonal, tetrahedron edge;
        other formations: the distinct distances of the start positions x0 (N, 3)."""
        if self.formation == "square":
            return [("nominal edge %.2f m" % self.edge_m, self.edge_m),
                    ("nominal diagonal %.2f m" % (self.edge_m * math.sqrt(2)), self.edge_m * math.sqrt(2))]
        if self.formation == "tetrahedron":
            return [("nominal edge %.2f m" % self.edge_m, self.edge_m)]
        d = sorted({round(float(np.linalg.norm(x0[i] - x0[j])), 2) for i, j in self.pairs()})
        return [("start distance %.2f m" % v, v) for v in d[:2]]

    def graph_pairs(self, x0):
        """Pairs drawn as the formation's lines in Fig. 9: all pairs up to 4 UAVs (K4), else the
        pairs at the smallest start distance (the neighbours of ring/grid)."""
        if self.n <= 4:
            return self.pairs()
        d = {(i, j): float(np.linalg.norm(x0[i] - x0[j])) for i, j in self.pairs()}
        m = min(d.values())
        return [p for p, v in d.items() if v <= 1.05 * m]

    def obstacle_north_m(self):
        """North of the first obstacle that is not a plane (where "in the passage" is)."""
        for o in self.obstacles:
            if o["type"] == "wall_with_gap":
                return float(o["north_m"])
            if o["type"] in ("box", "sphere", "cylinder"):
                return float(o["center_ned_m"][0])
        return None


# ------------------------------------------------------------------------------------------------
# The series of one run, NED, SI. Built by read_runner() or read_bag().

class Run:
    def __init__(self):
        self.source = None            # "runner" | "bag"
        self.path = None
        self.scenario = None          # Scenario
        self.t = None                 # (T,) common time grid of the UAV series [s]
        self.x = None                 # (N, T, 3) UAV positions
        self.v = None                 # (N, T, 3) UAV velocities
        self.ut = None                # (T, 3) mean u^t over N_t
        self.uo = None                # (T, 3) mean u^o_i
        self.track = None             # list of (t_i, e_i) per UAV: ||p_i - x_i||
        self.tm = None                # (M,) master time [s]
        self.tau = None               # (M, 3)
        self.E = None                 # (M,)
        self.Ein = None               # (M,) int f^T qdot dt
        self.att = None               # (t, truth (N,T,2), estimate (N,T,2)) [rad] or None
        self.pos_label = "true position $x_i$"
        self.vel_label = "true velocity"
        self.reference = {}           # the run's own figures (summary / report)
        self.notes = []


def read_runner(d):
    log_path, sum_path = os.path.join(d, "log.csv"), os.path.join(d, "summary.json")
    for p in (log_path, sum_path):
        if not os.path.isfile(p):
            raise InputError("runner directory %s: %s is missing" % (d, os.path.basename(p)))
    with open(sum_path) as f:
        try:
            summary = json.load(f)
        except ValueError as e:
            raise InputError("%s: not valid JSON: %s" % (sum_path, e))
    with open(log_path) as f:
        header = f.readline().strip().split(",")
    if header == [""]:
        raise InputError("%s is empty" % log_path)
    col = {c: k for k, c in enumerate(header)}
    n = int(summary.get("num_uavs") or _get(summary, "params.uavs.count") or
            len([c for c in header if re.fullmatch(r"x\d+_0", c)]))
    need = ["t", "tau_0", "tau_1", "tau_2", "f_0", "f_1", "f_2", "dq_0", "dq_1", "dq_2", "E"]
    for i in range(1, n + 1):
        for name in ("x", "v", "p", "ut", "uo", "rpy"):
            need += ["%s%d_%d" % (name, i, k) for k in range(3)]
        need += ["rpyhat%d_%d" % (i, k) for k in range(2)]
    missing = [c for c in need if c not in col]
    if missing:
        raise InputError("%s lacks column%s %s" % (log_path, "s" if len(missing) > 1 else "", ", ".join(missing[:8])))
    try:
        a = np.loadtxt(log_path, delimiter=",", skiprows=1, ndmin=2)
    except ValueError as e:
        raise InputError("%s: unreadable row: %s" % (log_path, e))
    if a.shape[0] < 2:
        raise InputError("%s has fewer than 2 rows" % log_path)

    def c3(name):
        return a[:, [col["%s_%d" % (name, k)] for k in range(3)]]

    r = Run()
    r.source, r.path = "runner", os.path.abspath(d)
    r.t = a[:, col["t"]]
    r.x = np.stack([c3("x%d" % i) for i in range(1, n + 1)])
    r.v = np.stack([c3("v%d" % i) for i in range(1, n + 1)])
    p = np.stack([c3("p%d" % i) for i in range(1, n + 1)])
    params = summary.get("params") or {}
    r.scenario = Scenario(params, n, sum_path + " params")
    ctrl = [i - 1 for i in r.scenario.control]
    ut = np.stack([c3("ut%d" % i) for i in range(1, n + 1)])
    r.ut = ut[ctrl].mean(axis=0) if ctrl else np.zeros_like(r.t)[:, None].repeat(3, 1)
    r.uo = np.stack([c3("uo%d" % i) for i in range(1, n + 1)]).mean(axis=0)
    e = np.linalg.norm(p - r.x, axis=2)
    r.track = [(r.t, e[i]) for i in range(n)]
    r.tm, r.tau, r.E = r.t, c3("tau"), a[:, col["E"]]
    # int f^T qdot dt: trapezoid over the log rows (the runner sums it at the master rate, 2.5 kHz).
    pw = np.sum(c3("f") * c3("dq"), axis=1)
    r.Ein = np.concatenate([[0.0], np.cumsum(0.5 * (pw[1:] + pw[:-1]) * np.diff(r.t))])
    truth = np.stack([a[:, [col["rpy%d_%d" % (i, k)] for k in range(2)]] for i in range(1, n + 1)])
    est = np.stack([a[:, [col["rpyhat%d_%d" % (i, k)] for k in range(2)]] for i in range(1, n + 1)])
    r.att = (r.t, truth, est)
    keys = ("min_interdistance_m", "max_edge_distance_m", "max_tracking_error_m", "min_energy_reservoir_J",
            "master_energy_in_J", "cf_rms_error_deg", "cf_max_error_deg", "pspm_passthrough", "pspm_modulated",
            "final_max_edge_error_m", "sim_time_s")
    r.reference = {"file": os.path.abspath(sum_path), **{k: summary[k] for k in keys if k in summary}}
    r.notes.append("runner log: true positions/velocities/attitude (simulation truth), %d rows" % len(r.t))
    return r


def read_bag(path, scenario_file):
    if not os.path.isfile(path):
        raise InputError("bag not found: %s" % path)
    try:
        import rosbag
    except ImportError:
        raise InputError("--bag needs the rosbag Python module (source the ROS setup)")
    d = os.path.dirname(os.path.abspath(path))
    truth_file, report_file = os.path.join(d, "flight_truth.json"), os.path.join(d, "flight_report.json")
    report = json.load(open(report_file)) if os.path.isfile(report_file) else None
    truth = json.load(open(truth_file)) if os.path.isfile(truth_file) else (report or {}).get("truth")
    if scenario_file:
        params, src = load_yaml(scenario_file), scenario_file
    else:
        name = (truth or {}).get("scenario")
        if not name:
            raise InputError("bag %s: no --scenario-file and no flight_truth.json / flight_report.json beside it "
                             "naming the scenario" % path)
        src = os.path.join(REPO, "config", "scenarios", name + ".yaml")
        params = load_yaml(src)
    try:
        bag = rosbag.Bag(path)
    except Exception as e:  # rosbag raises its own exception types
        raise InputError("bag %s: cannot open: %s" % (path, e))
    with bag:
        info = bag.get_type_and_topic_info().topics
        ids = sorted(int(m.group(1)) for m in (re.fullmatch(r"/uav(\d+)/odom", t) for t in info) if m)
        n = (truth or {}).get("num_uavs") or (len(ids) if ids else None)
        if not n:
            raise InputError("bag %s: no /uav<i>/odom topic" % path)
        need = ["/master/state"] + ["/uav%d/%s" % (i, k) for i in range(1, n + 1) for k in ("vp", "odom")]
        missing = [t for t in need if t not in info or info[t].message_count == 0]
        if missing:
            raise InputError("bag %s lacks topic%s %s" % (path, "s" if len(missing) > 1 else "", ", ".join(missing)))
        topics = need + (["/master/q"] if "/master/q" in info else [])
        total = sum(info[t].message_count for t in topics)
        big = os.path.getsize(path) > 5e6
        t_b0, t_b1 = bag.get_start_time(), bag.get_end_time()
        master, mq = [], None
        vp = {i: [] for i in range(1, n + 1)}
        od = {i: [] for i in range(1, n + 1)}
        count, last = 0, time.monotonic()
        if big:
            progress("reading %s (%.0f MB, %d messages on %d topics)" % (path, os.path.getsize(path) / 1e6,
                                                                          total, len(topics)))
        for topic, m, bt in bag.read_messages(topics=topics):
            count += 1
            if big and time.monotonic() - last > 2.0:
                last = time.monotonic()
                progress("reading bag: %3.0f %% (%d / %d messages)" % (
                    100.0 * (bt.to_sec() - t_b0) / max(t_b1 - t_b0, 1e-9), count, total))
            if topic == "/master/state":
                master.append((m.header.stamp.to_sec(), m.tau.x, m.tau.y, m.tau.z, m.energy_J, m.energy_in_J,
                               m.passthrough, m.modulated))
            elif topic == "/master/q":
                mq = m
            else:
                i = int(topic.split("/")[1][3:])
                if topic.endswith("/vp"):
                    vp[i].append((m.header.stamp.to_sec(), m.position.x, m.position.y, m.position.z,
                                  m.u_t.x, m.u_t.y, m.u_t.z, m.u_o.x, m.u_o.y, m.u_o.z))
                else:
                    pp, tw = m.pose.pose.position, m.twist.twist.linear
                    od[i].append((m.header.stamp.to_sec(), pp.x, pp.y, pp.z, tw.x, tw.y, tw.z))
        if big:
            progress("reading bag: 100 %% (%d messages)" % count)

    r = Run()
    r.source, r.path = "bag", os.path.abspath(path)
    r.scenario = Scenario(params, n, src)
    if mq is not None:  # the sets actually flown (MasterCommand carries N_t and N_s)
        r.scenario.control = list(mq.control)
        r.scenario.sensing = list(mq.sensing)
    vp = {i: np.array(sorted(v)) for i, v in vp.items()}
    od = {i: np.array(sorted(v)) for i, v in od.items()}
    t0 = min(o[0, 0] for o in od.values())  # the simulator's start: the first odometry
    t_lo, t_hi = max(o[0, 0] for o in od.values()), min(o[-1, 0] for o in od.values())
    # The simulator stops after sim_time_s; position_node keeps publishing its last odometry, so the
    # series end there (when the truth file says when).
    sim_time = (truth or {}).get("sim_time_s")
    t_end = t0 + float(sim_time) if sim_time else t_hi
    t_hi = min(t_hi, t_end)
    if t_hi - t_lo < 0.1:
        raise InputError("bag %s: the UAVs' odometry does not overlap in time" % path)
    grid = np.arange(t_lo, t_hi + 1e-9, 0.01)  # 100 Hz, like the runner's log

    def interp(tt, y):
        return np.stack([np.interp(grid, tt, y[:, k]) for k in range(y.shape[1])], axis=1)

    r.t = grid - t0
    r.x = np.stack([enu_to_ned(interp(od[i][:, 0], od[i][:, 1:4])) for i in range(1, n + 1)])
    r.v = np.stack([enu_to_ned(interp(od[i][:, 0], od[i][:, 4:7])) for i in range(1, n + 1)])
    ut = np.stack([enu_to_ned(interp(vp[i][:, 0], vp[i][:, 4:7])) for i in range(1, n + 1)])
    ctrl = [i - 1 for i in r.scenario.control if 1 <= i <= n]
    r.ut = ut[ctrl].mean(axis=0) if ctrl else np.zeros((len(grid), 3))
    r.uo = np.stack([enu_to_ned(interp(vp[i][:, 0], vp[i][:, 7:10])) for i in range(1, n + 1)]).mean(axis=0)
    # Tracking as flight_monitor measures it: each odometry with the VP of the nearest header stamp
    # (within 10 ms), from 1 s after the first odometry on.
    r.track = []
    for i in range(1, n + 1):
        to, tv = od[i][:, 0], vp[i][:, 0]
        k = np.clip(np.searchsorted(tv, to), 1, len(tv) - 1)
        k = np.where(np.abs(tv[k - 1] - to) <= np.abs(tv[k] - to), k - 1, k)
        ok = (np.abs(tv[k] - to) < 0.01) & (to - t0 > 1.0) & (to <= t_end)
        e = np.linalg.norm(vp[i][k, 1:4] - od[i][:, 1:4], axis=1)  # a norm: frame-free
        r.track.append((to[ok] - t0, e[ok]))
    ms = np.array(sorted(master))
    ms = ms[(ms[:, 0] >= t0 - 0.05) & (ms[:, 0] <= t_end)]
    r.tm = ms[:, 0] - t0
    r.tau = enu_to_ned(ms[:, 1:4])
    r.E, r.Ein = ms[:, 4], ms[:, 5]
    r.pspm_counts = (int(ms[-1, 6]), int(ms[-1, 7]))
    r.pos_label, r.vel_label = "odometry $x_i$ (mocap tracker estimate)", "odometry, tracker estimate"
    ref = {}
    if report:
        ref["file"] = report_file
        if "tracking_error_m" in report:
            ref["max_tracking_error_per_uav_m"] = report["tracking_error_m"]
            ref["max_tracking_error_m"] = max(report["tracking_error_m"].values())
        if "master" in report:
            ref["min_energy_reservoir_J"] = report["master"].get("min_energy_J")
            ref["master_energy_in_J"] = report["master"].get("energy_in_J")
    if truth:
        ref["truth_file"] = truth_file if os.path.isfile(truth_file) else report_file
        for k in ("min_interdistance_m", "max_edge_distance_m", "final_max_edge_error_m", "sim_time_s"):
            if k in truth:
                ref[k] = truth[k]
    r.reference = ref
    r.notes.append("bag: positions/velocities are /uav<i>/odom (tracker estimates, not the simulator's truth), "
                   "interpolated to 100 Hz; t = 0 at the first odometry; ENU converted to NED")
    r.notes.append("fig4_filter.png not produced: the bag has no attitude truth (only the simulator knows it)")
    return r


# ------------------------------------------------------------------------------------------------
# Derived series and key numbers

def distances(run):
    return {(i, j): np.linalg.norm(run.x[i] - run.x[j], axis=1) for i, j in run.scenario.pairs()}


def instants(run):
    """Fig. 9's three instants: before, in and after the passage (centroid North 1.5 edges before
    the obstacle, at it, 1.5 edges past it); without an obstacle the start, middle and end."""
    c = run.x.mean(axis=0)[:, 0]
    t = run.t
    on = run.scenario.obstacle_north_m()
    if on is None or not np.any(c >= on):
        return {"before": float(t[0]), "in": float(t[len(t) // 2]), "after": float(t[-1])}
    L = 1.5 * run.scenario.edge_m

    def first(cond, fallback):
        k = np.flatnonzero(cond)
        return float(t[k[0]]) if len(k) else fallback
    t_in = first(c >= on, float(t[len(t) // 2]))
    t_before = first(c >= on - L, float(t[0]))
    if t_before >= t_in:
        t_before = float(t[0])
    t_after = first((c >= on + L) & (t > t_in), float(t[-1]))
    return {"before": t_before, "in": t_in, "after": t_after}


def key_numbers(run):
    sc = run.scenario
    dist = distances(run)
    (pi, pj), dmin = min(((p, float(d.min())) for p, d in dist.items()), key=lambda z: z[1])
    kmin = int(np.argmin(dist[(pi, pj)]))
    out = {
        "source": run.source, "input": run.path, "frame": "NED (x North, y East, z Down); altitude = -z",
        "scenario": sc.name, "scenario_source": sc.source, "num_uavs": sc.n,
        "formation": sc.formation, "edge_m": sc.edge_m, "collision_distance_m": sc.d_c,
        "separation_distance_m": sc.d_s,
        "samples": {"uav_series": int(len(run.t)), "master_series": int(len(run.tm)),
                    "tracking_pairs_per_uav": [int(len(e)) for _, e in run.track]},
        "duration_s": float(run.t[-1] - run.t[0]),
        "min_interdistance_m": dmin,
        "min_interdistance_pair": [pi + 1, pj + 1],
        "min_interdistance_t_s": float(run.t[kmin]),
        "max_interdistance_m": max(float(d.max()) for d in dist.values()),
        "max_tracking_error_per_uav_m": {str(i + 1): float(e.max()) if len(e) else None
                                         for i, (_, e) in enumerate(run.track)},
        "min_energy_reservoir_J": float(run.E.min()),
        "master_energy_in_J": float(run.Ein[-1]),
        "min_energy_in_J": float(run.Ein.min()),
        "instants_s": instants(run),
        "start_centroid_ned_m": [float(v) for v in run.x[:, 0, :].mean(axis=0)],
        "final_centroid_ned_m": [float(v) for v in run.x[:, -1, :].mean(axis=0)],
    }
    out["max_tracking_error_m"] = max(v for v in out["max_tracking_error_per_uav_m"].values() if v is not None)
    if run.att is not None:
        _, truth, est = run.att
        err = np.degrees(est - truth)
        out["cf_rms_error_deg"] = float(np.sqrt(np.mean(err ** 2)))
        out["cf_max_error_deg"] = float(np.abs(err).max())
        out["cf_rms_error_per_uav_deg"] = {str(i + 1): float(np.sqrt(np.mean(err[i] ** 2))) for i in range(sc.n)}
    else:
        out["cf_rms_error_deg"] = None
    log_dt = float(np.median(np.diff(run.t)))
    exact100 = abs(log_dt - 0.01) < 1e-6
    out["resolution"] = (
        {"log_row_period_s": log_dt,
         "min_interdistance_m": ("exact: the runner samples its figures at 100 Hz, on the log ticks" if exact100 else
                                 "log rows every %.4g s; the runner's figures are at 100 Hz" % log_dt),
         "max_tracking_error_m": ("exact up to the log's 9 significant digits" if exact100 else
                                  "log rows every %.4g s; the runner's figures are at 100 Hz" % log_dt),
         "min_energy_reservoir_J": "log rows; the runner's minimum is over its master steps (2.5 kHz): >= it",
         "master_energy_in_J": "trapezoid of f.qdot over the log rows (runner: sum at the master rate), ~1-2 %",
         "cf_rms_error_deg": "over the log rows (runner: every attitude step, 500 Hz)"}
        if run.source == "runner" else
        {"min_interdistance_m": "odometry (tracker estimate) interpolated to 100 Hz; the truth file is the "
                                "simulator's truth at 100 Hz",
         "max_tracking_error_m": "odometry paired with the nearest VP stamp (< 10 ms) like flight_monitor, "
                                 "which pairs only with VPs already delivered",
         "min_energy_reservoir_J": "/master/state at 150 Hz, as flight_monitor",
         "master_energy_in_J": "/master/state energy_in_J, last message"})
    out["reference"] = run.reference
    out["notes"] = run.notes
    return out


# ------------------------------------------------------------------------------------------------
# Figures

def save(fig, path):
    """PNG at DPI, reduced to a 256-colour palette (no dithering: the plots have few colours), which
    keeps the noisy series' figures well under 200 kB without lowering the resolution."""
    buf = io.BytesIO()
    fig.savefig(buf, dpi=DPI, format="png")
    plt.close(fig)
    try:
        from PIL import Image
    except ImportError:  # matplotlib's own PNG then
        with open(path, "wb") as f:
            f.write(buf.getvalue())
        return
    buf.seek(0)
    im = Image.open(buf).convert("RGB").quantize(colors=256, method=Image.Quantize.FASTOCTREE,
                                                 dither=Image.Dither.NONE)
    im.save(path, optimize=True, dpi=(DPI, DPI))


def _title(fig, text, run):
    src = "scenario_runner" if run.source == "runner" else "ROS flight bag"
    fig.suptitle("%s\n%s: %s" % (text, src, run.scenario.name), fontsize=12)


def _legend(ax, **kw):
    if ax.get_legend_handles_labels()[0]:
        ax.legend(**kw)


def _mark_instants(ax, inst):
    for v in inst.values():
        ax.axvline(v, color="0.6", lw=0.8, ls=":", zorder=0)


def fig4(run, path, nums):
    t, truth, est = run.att
    fig, axes = plt.subplots(3, 1, figsize=(9, 8), sharex=True, gridspec_kw={"height_ratios": [1, 1, 0.8]})
    for k, (ax, name) in enumerate(zip(axes[:2], ("roll", "pitch"))):
        ax.plot(t, np.degrees(truth[0, :, k]), color="tab:blue", lw=1.2, label="ground truth (simulator)")
        ax.plot(t, np.degrees(est[0, :, k]), color="tab:red", lw=0.9, label="complementary filter estimate")
        ax.set_ylabel("UAV 1 %s [deg]" % name)
        _legend(ax, loc="upper right", fontsize=8)
        ax.grid(alpha=0.3)
    for k, c in ((0, "tab:orange"), (1, "tab:purple")):
        axes[2].plot(t, np.degrees(est[0, :, k] - truth[0, :, k]), color=c, lw=0.7,
                     label="UAV 1 %s error" % ("roll", "pitch")[k])
    axes[2].axhline(0.0, color="k", lw=0.6)
    axes[2].set_ylabel("estimate − truth [deg]")
    axes[2].set_xlabel("time t [s]")
    _legend(axes[2], loc="lower right", fontsize=8, ncol=2)
    axes[2].grid(alpha=0.3)
    per = ", ".join("%s: %.2f°" % (i, v) for i, v in sorted(nums["cf_rms_error_per_uav_deg"].items(), key=lambda z: int(z[0])))
    axes[2].set_title("error; all UAVs, roll and pitch: RMS %.2f°, max %.2f° (RMS per UAV %s)" % (
        nums["cf_rms_error_deg"], nums["cf_max_error_deg"], per), fontsize=9)
    _title(fig, "Fig. 4 — roll and pitch: complementary filter (Section III-B) vs truth", run)
    fig.tight_layout()
    save(fig, path)


def fig7(run, path, nums):
    sc = run.scenario
    inst = nums["instants_s"]
    fig, axes = plt.subplots(5, 1, figsize=(9, 13), sharex=True)
    vm = run.v.mean(axis=0)
    panels = [
        (run.ut, "u^t [m/s]", "human velocity command u^t = λH[q(k)] (14), mean over $N_t$ = %s" % sc.control),
        (run.uo, "mean u^o_i [m/s]", "mean obstacle action (1/N) Σ u^o_i (12)"),
        (vm, r"mean $\dot{x}_i$ [m/s]", r"mean UAV velocity (1/N) Σ $\dot{x}_i$ (%s)" % run.vel_label),
        (run.tau, "τ [N]", "master control force τ (16)"),
    ]
    for ax, (y, ylab, title) in zip(axes, panels):
        tt = run.tm if y is run.tau else run.t
        for k in range(3):
            ax.plot(tt, y[:, k], color=AXIS_COLORS[k], lw=1.0, label=AXIS_NAMES[k])
        ax.set_ylabel(ylab.replace("u^t", "$u^t$").replace("u^o_i", "$u^o_i$"))
        ax.set_title(title.replace("u^t", "$u^t$").replace("u^o_i", "$u^o_i$"), fontsize=9)
        _legend(ax, loc="upper right", fontsize=8, ncol=3, title="NED", title_fontsize=7)
        ax.grid(alpha=0.3)
        _mark_instants(ax, inst)
    ax = axes[4]
    dist = distances(run)
    if len(dist) <= 10:
        for n, ((i, j), d) in enumerate(dist.items()):
            ax.plot(run.t, d, lw=1.0, color=plt.cm.tab10(n % 10), label=r"$\|x_{%d} - x_{%d}\|$" % (i + 1, j + 1))
    else:  # a swarm: the envelope instead of N(N-1)/2 lines
        nb = sc.graph_pairs(run.x[:, 0, :])
        ax.plot(run.t, np.min(list(dist.values()), axis=0), color="tab:red", lw=1.0, label="min over all pairs")
        ax.plot(run.t, np.max([dist[p] for p in nb], axis=0), color="tab:blue", lw=1.0,
                label="max over the %d neighbour pairs" % len(nb))
    for lab, v in sc.nominal_distances(run.x[:, 0, :]):
        ax.axhline(v, color="k", ls="--", lw=0.9)
        ax.text(run.t[0], v, " " + lab, va="bottom", fontsize=7)
    ax.axhline(sc.d_c, color="tab:red", ls=":", lw=1.2)
    ax.text(run.t[0], sc.d_c, " collision distance $d_c$ = %.2f m" % sc.d_c, va="bottom", fontsize=7,
            color="tab:red")
    ax.axhline(sc.d_s, color="tab:purple", ls=":", lw=1.2)
    ax.text(run.t[0], sc.d_s, " separation distance $d_s$ = %.2f m" % sc.d_s, va="bottom", fontsize=7,
            color="tab:purple")
    ax.set_ylim(0, max(sc.d_s, nums["max_interdistance_m"]) * 1.1)
    ax.set_ylabel("inter-UAV distance [m]")
    ax.set_title(r"inter-UAV distances $\|x_i - x_j\|$ (%s); min %.3f m (UAVs %d–%d at %.2f s)" % (
        run.pos_label, nums["min_interdistance_m"], *nums["min_interdistance_pair"], nums["min_interdistance_t_s"]),
        fontsize=9)
    _legend(ax, loc="upper right", fontsize=7, ncol=3)
    ax.grid(alpha=0.3)
    _mark_instants(ax, inst)
    ax.set_xlabel("time t [s]   (dotted grey: the instants drawn in Fig. 9)")
    _title(fig, "Fig. 7 — teleoperation: command, obstacle action, velocity, force feedback, inter-distances", run)
    fig.tight_layout()
    save(fig, path)


def fig8(run, path, nums):
    sc = run.scenario
    fig, ax = plt.subplots(figsize=(9, 4.5))
    for i, (t, e) in enumerate(run.track):
        ax.plot(t, e, lw=0.9, color=UAV_COLORS[i % 10],
                label="UAV %d (max %.3f m)" % (i + 1, float(e.max()) if len(e) else float("nan")))
    bound = 0.05 * sc.edge_m
    ax.axhline(bound, color="k", ls="--", lw=0.9)
    ax.text(run.t[0], bound, " 5 %% of the %.1f m edge (paper: below this)" % sc.edge_m, va="bottom", fontsize=8)
    ax.set_ylim(0, max(bound, nums["max_tracking_error_m"]) * 1.15)
    ax.set_xlabel("time t [s]")
    ax.set_ylabel(r"$\|p_i - x_i\|$ [m]")
    _legend(ax, loc="upper right", fontsize=8, ncol=2)
    ax.grid(alpha=0.3)
    ax.set_title("VP position $p_i$ vs %s" % run.pos_label, fontsize=9)
    _title(fig, "Fig. 8 — VP–UAV position tracking error per UAV", run)
    fig.tight_layout()
    save(fig, path)


def _box_xy(c, he, yaw_deg):
    """Corners (5, 2) of a yawed box's footprint in (North, East)."""
    cy, sy = math.cos(math.radians(yaw_deg)), math.sin(math.radians(yaw_deg))
    pts = [(-1, -1), (1, -1), (1, 1), (-1, 1), (-1, -1)]
    return np.array([[c[0] + cy * a * he[0] - sy * b * he[1], c[1] + sy * a * he[0] + cy * b * he[1]]
                     for a, b in pts])


def draw_obstacles(ax_xy, ax_xz, sc, north_range):
    labels = set()

    def lab(s, ax=None):  # one legend entry per label and axis
        if (s, id(ax)) in labels:
            return None
        labels.add((s, id(ax)))
        return s
    for o in sc.obstacles:
        ty = o["type"]
        if ty == "wall_with_gap":
            n0, th = float(o["north_m"]), float(o["thickness_m"])
            ce, hl, gc, gw = (float(o[k]) for k in ("center_east_m", "half_length_m", "gap_center_east_m",
                                                     "gap_width_m"))
            for e0, e1 in ((ce - hl, gc - gw / 2), (gc + gw / 2, ce + hl)):
                ax_xy.fill([n0 - th / 2, n0 + th / 2, n0 + th / 2, n0 - th / 2], [e0, e0, e1, e1], color="k",
                           label=lab("wall (gap %.2f m)" % gw), zorder=3)
            ax_xz.fill([n0 - th / 2, n0 + th / 2, n0 + th / 2, n0 - th / 2], [0, 0, o["height_m"], o["height_m"]],
                       color="0.55", label=lab("wall (the gap is across East)", ax_xz), zorder=3)
        elif ty == "box":
            c, he = [float(v) for v in o["center_ned_m"]], [float(v) for v in o["half_extents_m"]]
            xy = _box_xy(c, he, float(o["yaw_deg"]))
            ax_xy.fill(xy[:, 0], xy[:, 1], color="0.45", label=lab("box obstacle"), zorder=3)
            n_lo, n_hi = xy[:, 0].min(), xy[:, 0].max()
            a_lo, a_hi = -(c[2] + he[2]), -(c[2] - he[2])
            ax_xz.fill([n_lo, n_hi, n_hi, n_lo], [a_lo, a_lo, a_hi, a_hi], color="0.45",
                       label=lab("box obstacle", ax_xz), zorder=3)
        elif ty in ("sphere", "cylinder"):
            c, r = [float(v) for v in o["center_ned_m"]], float(o["radius_m"])
            ax_xy.add_patch(plt.Circle((c[0], c[1]), r, color="0.45", zorder=3, label=lab(ty)))
            if ty == "sphere":
                ax_xz.add_patch(plt.Circle((c[0], -c[2]), r, color="0.45", zorder=3, label=lab(ty, ax_xz)))
            else:
                z0, z1 = -float(o["z_max_ned_m"]), -float(o["z_min_ned_m"])
                ax_xz.fill([c[0] - r, c[0] + r, c[0] + r, c[0] - r], [z0, z0, z1, z1], color="0.45", zorder=3,
                           label=lab(ty, ax_xz))
        elif ty == "plane":
            nrm = np.array(o["normal_ned"], dtype=float)
            if abs(abs(nrm[2]) - np.linalg.norm(nrm)) < 1e-9:  # horizontal: the floor (or a ceiling)
                alt = -float(o["point_ned_m"][2])
                ax_xz.axhline(alt, color="saddlebrown", lw=2.5, label=lab("floor"), zorder=2)
                sign = -1 if nrm[2] < 0 else 1  # normal up (NED -z): solid below
                ax_xz.axhspan(alt + sign * 0.3, alt, color="saddlebrown", alpha=0.15, zorder=1)


def fig9(run, path, nums):
    sc = run.scenario
    inst = nums["instants_s"]
    x = run.x
    pairs = sc.graph_pairs(x[:, 0, :])
    north = x[:, :, 0]
    alt = -x[:, :, 2]
    n_lo, n_hi = north.min() - 1.0, north.max() + 1.0
    e_lo, e_hi = x[:, :, 1].min() - 1.0, x[:, :, 1].max() + 1.0
    a_hi = max(alt.max() + 1.0, 0.5)
    span = (n_hi - n_lo)
    h_xy, h_xz = (e_hi - e_lo), (a_hi + 0.4)
    fig_w = 10.0
    fig, (ax1, ax2) = plt.subplots(2, 1, figsize=(fig_w, 2.2 + fig_w * 0.8 * (h_xy + h_xz) / span), sharex=True,
                                   gridspec_kw={"height_ratios": [h_xy, h_xz]})
    draw_obstacles(ax1, ax2, sc, (n_lo, n_hi))
    for i in range(sc.n):
        ax1.plot(north[i], x[i, :, 1], color=UAV_COLORS[i % 10], lw=1.2, label="UAV %d" % (i + 1))
        ax2.plot(north[i], alt[i], color=UAV_COLORS[i % 10], lw=1.2)
    markers = {"before": "o", "in": "s", "after": "D"}
    for name, tv in inst.items():
        k = int(np.argmin(np.abs(run.t - tv)))
        for ax, yy in ((ax1, x[:, k, 1]), (ax2, alt[:, k])):
            for i, j in pairs:
                ax.plot([north[i, k], north[j, k]], [yy[i], yy[j]], "k--", lw=0.8, zorder=4)
            ax.scatter(north[:, k], yy, s=60, c=[UAV_COLORS[i % 10] for i in range(sc.n)], marker=markers[name],
                       edgecolors="k", zorder=5)
        ax2.annotate("%s, t = %.1f s\n(%s)" % (name, tv, {"o": "circles", "s": "squares", "D": "diamonds"}[
                     markers[name]]), (north[:, k].mean(), alt[:, k].max()), xytext=(0, 12),
                     textcoords="offset points", ha="center", va="bottom", fontsize=8,
                     bbox=dict(boxstyle="round", fc="w", alpha=0.85), zorder=6)
    ax1.set_xlim(n_lo, n_hi)
    ax1.set_ylim(e_hi, e_lo)  # East down: the XY plane seen from above (NED is right-handed, z down)
    ax2.set_ylim(-0.4, a_hi)
    for ax in (ax1, ax2):
        ax.set_aspect("equal", adjustable="box")
        ax.grid(alpha=0.3)
    ax1.set_ylabel("East y [m] (NED; seen from above)")
    ax2.set_ylabel("altitude −z [m] (NED)")
    ax2.set_xlabel("North x [m] (NED)")
    ax1.set_title("XY (top view); dashed lines and big dots: the formation at the three instants", fontsize=9)
    ax2.set_title("XZ (side view)", fontsize=9)
    _legend(ax1, loc="upper left", fontsize=7, ncol=3, framealpha=0.9)
    _legend(ax2, loc="upper left", fontsize=7, framealpha=0.9)
    _title(fig, "Fig. 9 — UAV trajectories (%s) on the XY and XZ planes" % run.pos_label.split(" (")[0], run)
    fig.tight_layout()
    save(fig, path)


def fig_energy(run, path, nums):
    sc = run.scenario
    fig, (a1, a2) = plt.subplots(2, 1, figsize=(9, 6), sharex=True)
    a1.plot(run.tm, run.E, color="tab:blue", lw=1.1, label="E(k)")
    a1.axhline(sc.E_max, color="k", ls="--", lw=0.9, label="ceiling Ē = %.2f J" % sc.E_max)
    a1.axhline(0.0, color="tab:red", ls=":", lw=1.2, label="passivity bound E ≥ 0")
    a1.set_ylabel("energy reservoir E [J]")
    a1.set_ylim(min(-0.05, run.E.min() - 0.05), max(sc.E_max, run.E.max()) * 1.1)
    a1.set_title("PSPM reservoir E(k); min %.4f J" % nums["min_energy_reservoir_J"], fontsize=9)
    _legend(a1, loc="lower right", fontsize=8)
    a1.grid(alpha=0.3)
    a2.plot(run.tm, run.Ein, color="tab:green", lw=1.1, label="∫ fᵀq̇ dt")
    a2.axhline(0.0, color="k", lw=0.6)
    a2.set_ylabel("∫ fᵀq̇ dt [J]")
    a2.set_xlabel("time t [s]")
    a2.set_title("energy put in by the human (17): final %+.4f J, min %+.4f J" % (
        nums["master_energy_in_J"], nums["min_energy_in_J"]), fontsize=9)
    _legend(a2, loc="lower right", fontsize=8)
    a2.grid(alpha=0.3)
    _title(fig, "PSPM energy (Theorem 1, eqs. (16)–(17))", run)
    fig.tight_layout()
    save(fig, path)


FIGURES = [
    ("fig4_filter.png", fig4, "Fig. 4: complementary-filter roll/pitch estimate vs truth"),
    ("fig7_teleop.png", fig7, "Fig. 7: u^t, mean u^o, mean UAV velocity, tau, inter-UAV distances"),
    ("fig8_tracking.png", fig8, "Fig. 8: VP-UAV tracking error per UAV"),
    ("fig9_trajectories.png", fig9, "Fig. 9: XY/XZ trajectories, formation at three instants, obstacles"),
    ("energy.png", fig_energy, "PSPM energy reservoir E(k) and int f^T qdot dt"),
]


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0], usage=__doc__.split("\n\n")[1].strip())
    g = ap.add_mutually_exclusive_group(required=True)
    g.add_argument("--runner", metavar="DIR")
    g.add_argument("--bag", metavar="FILE")
    ap.add_argument("--out", metavar="DIR", required=True)
    ap.add_argument("--scenario-file", metavar="YAML")
    ap.add_argument("--prefix", metavar="P", default="")
    args = ap.parse_args(argv)  # exits 2 on a bad command line
    try:
        if args.runner:
            if not os.path.isdir(args.runner):
                raise InputError("runner directory not found: %s" % args.runner)
            run = read_runner(args.runner)
            if args.scenario_file:
                run.scenario = Scenario(load_yaml(args.scenario_file), run.scenario.n, args.scenario_file)
        else:
            run = read_bag(args.bag, args.scenario_file)
    except InputError as e:
        print("paper_figures: error: %s" % e, file=sys.stderr)
        return 2
    os.makedirs(args.out, exist_ok=True)
    load_matplotlib()
    nums = key_numbers(run)
    produced = {}
    print("paper_figures: %s %s (%s, %d UAVs, %.1f s) -> %s" % (run.source, run.path, run.scenario.name,
                                                              run.scenario.n, nums["duration_s"], args.out))
    for name, fn, what in FIGURES:
        path = os.path.join(args.out, args.prefix + name)
        if fn is fig4 and run.att is None:
            produced[name] = None
            print("  %-22s not produced: the bag has no attitude truth" % (args.prefix + name))
            continue
        fn(run, path, nums)
        produced[name] = what
        print("  %-22s %s (%.0f kB)" % (args.prefix + name, what, os.path.getsize(path) / 1e3))
    nums["figures"] = produced
    with open(os.path.join(args.out, args.prefix + "figures.json"), "w") as f:
        json.dump(nums, f, indent=1, sort_keys=True)
    print("  %-22s min inter-UAV %.4f m, max tracking %.4f m, min E %.4f J, int f^T qdot %+.4f J%s" % (
        args.prefix + "figures.json", nums["min_interdistance_m"], nums["max_tracking_error_m"], nums["min_energy_reservoir_J"],
        nums["master_energy_in_J"],
        "" if nums["cf_rms_error_deg"] is None else ", filter RMS %.3f deg" % nums["cf_rms_error_deg"]))
    return 0


if __name__ == "__main__":
    sys.exit(main())
