"""The flight every figure reads (Run) and the two readers that build it.

Frames and units: every series in a Run is in the paper's NED world (x North, y East, z Down),
SI units (m, m/s, N, J, s; attitude in rad). Time t = 0 is the runner's start, or for a bag the
first odometry message.
  read_runner(dir)  a scenario_runner output directory: log.csv (100 Hz rows, already NED: the
                    simulation truth) and summary.json (the runner's own figures, the resolved
                    scenario in "params").
  read_bag(path, scenario_file)  a ROS flight bag (scripts/flight.sh --record): /master/state,
                    /master/q, /uav<i>/vp and /uav<i>/odom, in ENU (REP-103, docs/ros.md),
                    interpolated to a 100 Hz grid and converted by enu_to_ned(), the one frame
                    conversion of the package. The scenario comes from --scenario-file or the
                    scenario name in flight_truth.json / flight_report.json beside the bag.
Both raise InputError (exit status 2) naming the missing file, column or topic.
"""
import json
import os
import re
import sys
import time

import numpy as np

from . import InputError
from .scenario import Scenario, dotted_get, load_yaml

# The repository (config/scenarios/NAME.yaml for a bag): this file is REPO/scripts/swarm_figures/.
REPO = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))


def enu_to_ned(a):
    """The one frame conversion: ENU world (ROS topics, REP-103) -> the paper's NED world.
    a: array (..., 3) of positions or vectors; returns (N, E, D) = (y, x, -z)."""
    a = np.asarray(a, dtype=float)
    return np.stack([a[..., 1], a[..., 0], -a[..., 2]], axis=-1)


def progress(msg):
    print("paper_figures: " + msg, file=sys.stderr, flush=True)


class Run:
    """The series of one flight, NED, SI. Built by read_runner() or read_bag()."""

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
    n = int(summary.get("num_uavs") or dotted_get(summary, "params.uavs.count") or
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


def bag_messages(path, truth):
    """(n, master, mq, vp, od) from the bag: the number of UAVs, the /master/state rows, the last
    /master/q, and per UAV the /uav<i>/vp and /uav<i>/odom rows (ENU, as recorded)."""
    try:
        import rosbag
    except ImportError:
        raise InputError("--bag needs the rosbag Python module (source the ROS setup)")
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
    return n, master, mq, vp, od



def read_bag(path, scenario_file):
    """A recorded ROS flight (sim_flight.launch record:=true) as a Run: the odometry, VPs and
    master state interpolated to the runner's 100 Hz, the monitor's figures beside it."""
    if not os.path.isfile(path):
        raise InputError("bag not found: %s" % path)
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
    n, master, mq, vp, od = bag_messages(path, truth)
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
    r.reference = bag_reference(report, report_file, truth, truth_file)
    r.notes.append("bag: positions/velocities are /uav<i>/odom (tracker estimates, not the simulator's truth), "
                   "interpolated to 100 Hz; t = 0 at the first odometry; ENU converted to NED")
    r.notes.append("fig4_filter.png not produced: the bag has no attitude truth (only the simulator knows it)")
    return r


def bag_reference(report, report_file, truth, truth_file):
    """The monitor's and the simulator's own figures, which the plotted ones must equal."""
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
    return ref

