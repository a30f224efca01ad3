"""flight_observer: what flight_monitor.py sees of a flight, from its topics only, as a user
would: the subscriptions and their callbacks, the figures collected, sim_node's ground truth,
and the report built from them (the JSON of ~report). It judges nothing (flight_judge.py does)
and acts on nothing (flight_injector.py does).

Every stream is decoded with its generated message class (swarm_teleop.msg, nav_msgs.msg), as
rospy delivers it: no byte offsets, so a changed .msg changes the class with it. The callbacks
take the message and the UAV id and read the time from the clock given (rospy.get_time in a
flight), so that a test can feed them messages without a ROS master.
"""
import bisect
import json
import math
import os
import threading
import time

import rospy
from diagnostic_msgs.msg import DiagnosticArray
from nav_msgs.msg import Odometry
from swarm_teleop.msg import AttitudeSetpoint, MasterState, SafeStatus, TrackingWindow, VpState

from fault_expectations import ON_RECEIPT

KILL_KINDS = ("kill_position", "restart_position")  # faults whose onset is the last setpoint
PAIR_WINDOW_S = 0.01       # an odometry is paired with a VP whose stamp is nearer than this
TRACKING_SETTLE_S = 1.0    # pairs count from this long after the first odometry on
FLYING_AFTER_S = 3.0       # loop rates count from this long after the first odometry on
UT_SETTLE_S = 1.5          # the master lost: |u^t| counts from this long after the kill on
TRUTH_PARSE_TIMEOUT_S = 10.0


def stamp_s(t):
    """A header stamp in seconds, as secs + 1e-9 nsecs."""
    return t.secs + 1e-9 * t.nsecs


def read_truth(path, timeout_s=TRUTH_PARSE_TIMEOUT_S, sleep=time.sleep):
    """sim_node's ground truth (a JSON object) from path, which exists. sim_node writes it
    atomically (a temporary file renamed), so it parses at once; a file that does not parse yet
    is read again until timeout_s (wall) has passed, then AssertionError."""
    t_end = time.time() + timeout_s
    while True:
        try:
            with open(path) as f:
                return json.load(f)
        except (OSError, ValueError) as e:
            if time.time() >= t_end:
                raise AssertionError("sim_node's ground truth %s did not parse as JSON within %.0f s: %s"
                                     % (path, timeout_s, e))
        sleep(0.05)


class FlightObserver(object):
    """The figures of one flight. params: flight_monitor.read_params(); clock: () -> ROS time [s].
    injected (UAV id, or "master" -> the injection's ROS time) is written by the injector."""

    def __init__(self, params, clock):
        self.p = params
        self.n = params.num_uavs
        self.faults = params.faults
        self.truth_file = params.truth_file
        self.tracking_topic = params.tracking_topic
        self.clock = clock
        self.lock = threading.Lock()
        self.injected = {}
        self.vp, self.odom = {}, {}  # UAV -> [(stamp, x, y, z)] (without the tracking probe)
        self.tracking = {i: 0.0 for i in range(1, self.n + 1)}
        self.tracking_samples = 0
        self.probe = {"windows": 0, "odom_received": 0, "vp_received": 0, "rejected": 0}
        self.first_odom = self.first_odom_stamp = self.last_odom = None
        self.status, self.takeovers = {}, {}  # takeovers: UAV -> (reason, time, reaction, time of receipt)
        self.rates, self.nominal, self.overruns, self.foreign = {}, {}, {}, {}
        # Message hops across processes (and hosts), from the loops' diagnostics: "<loop key>:
        # <hop label>" -> {p50_us, p99_us, max_us, samples}, the last (cumulative) report.
        self.hops = {}
        self.master = {"samples": 0, "min_energy_J": float("inf"), "energy_in_J": 0.0, "passthrough": 0,
                       "modulated": 0}
        self.ut_after_kill = {}   # clean UAV -> largest |u^t| from UT_SETTLE_S after the master's kill
        self.last_setpoint = {}   # killed position node's UAV -> stamp of its last setpoint

    # ---- subscriptions
    def subscribe(self):
        raw = not self.tracking_topic
        if not raw:
            rospy.Subscriber(self.tracking_topic, TrackingWindow, self.on_window, queue_size=100)
        for i in range(1, self.n + 1):
            if raw or self.wants_ut(i):  # one subscription for the pairs and the master-lost check
                rospy.Subscriber("/uav%d/vp" % i, VpState, self.on_vp, i, tcp_nodelay=raw)
            if raw:
                rospy.Subscriber("/uav%d/odom" % i, Odometry, self.on_odom, i, tcp_nodelay=True)
            rospy.Subscriber("/uav%d/safe_status" % i, SafeStatus, self.on_status, i)
        rospy.Subscriber("/diagnostics", DiagnosticArray, self.on_diag)
        rospy.Subscriber("/master/state", MasterState, self.on_master)
        for i, k in self.faults.items():
            if k in KILL_KINDS:
                rospy.Subscriber("/uav%d/setpoint" % i, AttitudeSetpoint, self.on_setpoint, i, tcp_nodelay=True)

    def wants_ut(self, i):
        return self.p.kill_master and i not in self.faults

    # ---- callbacks
    def on_vp(self, m, i):
        if not self.tracking_topic:
            p = m.position
            with self.lock:  # by header stamp: what the VP was when it was published
                self.vp.setdefault(i, []).append((stamp_s(m.header.stamp), p.x, p.y, p.z))
        if self.wants_ut(i):
            self.on_vp_command(m, i)

    def on_vp_command(self, m, i):
        t_kill = self.injected.get("master")
        if t_kill is None or m.header.stamp.to_sec() < t_kill + UT_SETTLE_S:
            return
        u = math.sqrt(m.u_t.x ** 2 + m.u_t.y ** 2 + m.u_t.z ** 2)
        with self.lock:
            self.ut_after_kill[i] = max(self.ut_after_kill.get(i, 0.0), u)

    def on_odom(self, m, i):
        now = self.clock()
        stamp, p = stamp_s(m.header.stamp), m.pose.pose.position
        with self.lock:
            if self.first_odom is None:
                self.first_odom = now
                self.first_odom_stamp = stamp
            self.last_odom = now
            if i in self.faults and i in self.injected and stamp >= self.injected[i]:
                return  # a faulted UAV is no longer tracking its VP by design
            self.odom.setdefault(i, []).append((stamp, p.x, p.y, p.z))

    def on_window(self, m):
        """One window of the tracking probe (the pairs are made there, by the same rule as
        compute_tracking())."""
        now = self.clock()
        with self.lock:
            self.probe.update(windows=self.probe["windows"] + 1, odom_received=m.odom_received,
                              vp_received=m.vp_received, rejected=m.rejected)
            if self.first_odom is None and not m.first_odom.is_zero():
                self.first_odom = now
                self.first_odom_stamp = m.first_odom.to_sec()
            if self.first_odom is not None:
                self.last_odom = now
            for k in range(min(self.n, len(m.pairs))):
                i = k + 1
                if m.pairs[k] == 0:
                    continue
                if i in self.faults and i in self.injected and m.last_odom[k].to_sec() >= self.injected[i]:
                    continue  # a faulted UAV is no longer tracking its VP by design
                self.tracking[i] = max(self.tracking[i], m.max_error_m[k])
                self.tracking_samples += m.pairs[k]

    def on_master(self, m):
        with self.lock:
            self.master["samples"] += 1
            self.master["min_energy_J"] = min(self.master["min_energy_J"], m.energy_J)
            self.master["energy_in_J"] = m.energy_in_J
            self.master["passthrough"], self.master["modulated"] = m.passthrough, m.modulated

    def on_setpoint(self, m, i):
        with self.lock:
            if i not in self.takeovers:  # the stream up to the takeover (a restarted node's come after)
                self.last_setpoint[i] = m.header.stamp.to_sec()

    def on_status(self, m, i):
        if os.path.exists(self.truth_file):
            return  # the simulator has stopped: the takeovers that follow are expected
        with self.lock:
            self.status[i] = m
            if m.reason != "none" and i not in self.takeovers:
                self.takeovers[i] = (m.reason, m.takeover_time, m.reaction_time_s, self.clock())

    def on_diag(self, m):
        with self.lock:
            flying = self.first_odom is not None and self.clock() - self.first_odom > FLYING_AFTER_S and \
                not os.path.exists(self.truth_file)
            for s in m.status:
                if "loop " not in s.name:
                    continue
                vals = {kv.key: kv.value for kv in s.values}
                if "achieved rate [Hz]" in vals:
                    self.take_loop(s, vals, flying)

    def take_loop(self, s, vals, flying):
        """One loop's diagnostics (under the lock)."""
        key = "%s %s" % (s.hardware_id, s.name.split("loop ")[-1])
        self.nominal[key] = float(vals["nominal rate [Hz]"])
        # Cumulative counters of the loop: the last report is the whole flight's.
        self.overruns[key] = (int(float(vals.get("overruns", 0))), int(float(vals.get("missed deadlines", 0))),
                              float(vals.get("wake latency max [us]", 0.0)))
        self.foreign[key] = int(float(vals.get("foreign LCM messages", 0)))
        for k in vals:
            if k.startswith("hop ") and k.endswith(" p50 [us]"):
                label = k[:-len(" p50 [us]")]
                self.hops["%s: %s" % (key, label)] = {
                    q: float(vals.get("%s %s" % (label, suffix), "nan"))
                    for q, suffix in (("p50_us", "p50 [us]"), ("p99_us", "p99 [us]"), ("max_us", "max [us]"),
                                      ("samples", "samples"))}
        if flying:
            self.rates.setdefault(key, []).append(float(vals["achieved rate [Hz]"]))

    # ---- figures
    def compute_tracking(self):
        """VP-UAV tracking error per UAV: each odometry paired with the VP of the nearest header
        stamp (within 10 ms; both stamped at publication in ROS time, so this observer's own
        delivery delays do not count), from 1 s after the first odometry on: the same pairing as
        scripts/swarm_figures/flight_data.py on the bag, done once the flight is over."""
        for i in range(1, self.n + 1):
            vps = sorted(self.vp.get(i, []))
            stamps = [v[0] for v in vps]
            for o in self.odom.get(i, []):
                if o[0] - self.first_odom_stamp <= TRACKING_SETTLE_S or not stamps:
                    continue
                k = bisect.bisect_left(stamps, o[0])
                cands = [j for j in (k - 1, k) if 0 <= j < len(stamps)]
                j = min(cands, key=lambda j: abs(stamps[j] - o[0]))
                if abs(stamps[j] - o[0]) >= PAIR_WINDOW_S:
                    continue
                v = vps[j]
                e = math.sqrt((v[1] - o[1]) ** 2 + (v[2] - o[2]) ** 2 + (v[3] - o[3]) ** 2)
                self.tracking[i] = max(self.tracking[i], e)
                self.tracking_samples += 1

    def onset(self, i, kind):
        """The fault's effective onset (see INDEPENDENT_BOUND_S)."""
        if kind in KILL_KINDS:
            return self.last_setpoint.get(i, self.injected[i])
        return self.injected[i]

    def takeover_entry(self, i, takeover):
        reason, tt, rt, t_recv = takeover
        kind = self.faults.get(i)
        t_seen = t_recv if kind in ON_RECEIPT else tt
        return {"reason": reason, "reaction_s": rt, "takeover_time": tt,
                "after_injection_s": t_seen - self.injected[i] if i in self.injected else None,
                "after_onset_s": t_seen - self.onset(i, kind) if i in self.injected and i in self.faults else None}

    def report(self, truth):
        """The report (the JSON of ~report) of the flight so far, with sim_node's truth."""
        with self.lock:
            if not self.tracking_topic:
                self.compute_tracking()
            rates = {k: {"min": min(v), "mean": sum(v) / len(v), "nominal": self.nominal[k]}
                     for k, v in self.rates.items() if v}
            return {"truth": truth, "tracking_error_m": self.tracking, "tracking_samples": self.tracking_samples,
                    "tracking_source": self.tracking_topic or "raw /uav<i>/vp and /uav<i>/odom",
                    "tracking_probe": dict(self.probe) if self.tracking_topic else None,
                    "loop_rates_hz": rates,
                    "takeovers": {str(i): self.takeover_entry(i, tk) for i, tk in self.takeovers.items()},
                    "foreign_lcm_messages": dict(self.foreign),
                    "final_modes": {str(i): s.mode for i, s in self.status.items()},
                    "master": dict(self.master),
                    "loop_overruns": {k: {"overruns": o, "missed_deadlines": m, "wake_latency_max_us": w}
                                      for k, (o, m, w) in self.overruns.items()},
                    "faults": {str(i): k for i, k in self.faults.items()},
                    "hop_latency_us": dict(self.hops),
                    "master_lost_max_ut_mps": {str(i): u for i, u in self.ut_after_kill.items()},
                    "recording": None}
