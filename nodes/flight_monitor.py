#!/usr/bin/python3
"""flight_monitor: watches the ROS flight and judges it; the observer of `make demo`
and, with --rostest, the rostest of test/ros/flight_*.test.

Watches the flight from outside as a user would (topics only), optionally injects faults into
chosen UAVs, waits for sim_node's ground truth (written when its --duration ends), and asserts:
  * every UAV not given a fault, in a clean flight and in a fault flight alike: no Safe Module
    takeover, VP-UAV tracking error (VP vs odom) bounded;
  * every loop's achieved rate (from /diagnostics) >= min_rate_fraction of nominal;
  * faulted UAVs: takeover for the right reason, the Safe Module's own reaction within 100 ms
    (its rules on windows: REACTION_BOUND_S), the reaction measured here from the fault's
    effective onset within the rule's bound plus one sample period (INDEPENDENT_BOUND_S), then
    landed (motors off);
  * ground truth: no UAV-UAV contact, no collision (floor touchdowns are counted apart), and
    for a clean flight all UAVs through the passage (when the scenario has a line) with no separation;
  * passivity (Theorem 1 via PSPM, eq. (16)): the master's energy reservoir E(k) >= 0 in every
    /master/state sample (min E, the PSPM pass/modulate counts and int f^T q_dot are reported).
Times: ROS time (simulated in lockstep and with sim_time:=true) for stamps, the start of the
flight and the injections; the timeouts are wall: ~timeout_s for the whole flight, and
~stall_timeout_s (60 s; ~start_timeout_s = 240 s before simulated time has started) for
simulated time standing still (sim_node missing or stopped), which fails
the flight with that message instead of waiting out the whole timeout.
The host's share is reported apart from the control's: sim_node's achieved rtf, in lockstep the
participants and the longest wait for one, in wall-clock mode sim_node's worst lateness and
schedule re-bases (a host stall) and the rotor watchdog trips.
The VP-UAV tracking error: with ~tracking_topic (e.g. /viz/tracking, viz_node's tracking probe,
docs/ros.md) the windows published there, their maximum (for a faulted UAV, over the windows
whose newest pair is before the injection); without it (""), this node reads /uav<i>/vp and
/uav<i>/odom itself and pairs them the same way (each odometry with the VP of the nearest
header stamp within 10 ms, from 1 s after the first odometry). The probe is the light way:
C++ in a node that reads those streams anyway, where Python here took about 10 % of a core.
Figures are printed and written to ~report (JSON).
~below_threshold_uavs (list of ids): UAVs given faults just below their thresholds; their
no-takeover is asserted, and their tracking is reported, not held to the bar (a mocap offset or
a gyro bias below its threshold moves the UAV off its VP). Faults (~faults, a list of "uav:kind"): kill_position (rosnode kill of its position_node),
restart_position (the same, restarted by roslaunch: launch respawn_position:=true; the takeover
must stay latched), nan_setpoint (a NaN attitude setpoint published on its setpoint topic),
~kill_master (the master node killed: the clean UAVs' u^t must decay to zero without a takeover),
and the hardware's
faults that sim_node injects at ~fault_after_s of simulated time (--freeze-mocap, or the
scenario key faults: docs/scenarios.md), listed here so that they are checked: freeze_mocap,
mocap_dropout, mocap_jump, imu_saturation, imu_loss, imu_bias, rotor_loss, rotor_degrade, and
clock_jump (in lockstep, the UAV's clock steps back), and the faults of the setpoint stream
that setpoint_fault_relay_node applies at their onset (launch setpoint_fault_uavs): setpoint_rate,
setpoint_stall, setpoint_tilt. Each must give its takeover within SIM_FAULT_BOUND_S of the onset.
The reasons and bounds per fault: fault_expectations.py, beside this script.
"""
import bisect
import json
import math
import os
import socket
import struct
import sys
import threading
import time
import unittest

import rosnode
import rospy
import rostest
from diagnostic_msgs.msg import DiagnosticArray
from swarm_teleop.msg import AttitudeSetpoint, SafeStatus, TrackingWindow, VpState
# The table of faults (fault_expectations.py) stands beside this script: in the install space,
# and in the devel space, whose relay runs this file from the source tree.
sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from fault_expectations import (EXPECTED_REASON, INDEPENDENT_BOUND_S, ON_RECEIPT,  # noqa: E402
                                REACTION_BOUND_S, SAFE_PERIOD_S, SIM_FAULT_BOUND_S, TIME_ROUNDING_S)

_U32 = struct.Struct("<I")
_STAMP = struct.Struct("<3I")     # std_msgs/Header: seq, stamp.secs, stamp.nsecs (then frame_id)
_POINT = struct.Struct("<3d")     # geometry_msgs/Point
_VP_SKIP = 4 + 8                  # VpState after its header: id (uint32), seq (uint64), then position
_MASTER_SKIP = 6 * 24             # MasterState after its header: q, q_dot, tau, f_human, y, ybar (Vector3)
_MASTER_TAIL = struct.Struct("<2d2Q")  # energy_J, energy_in_J, passthrough, modulated


def _after_header(buff):
    """(stamp [s], offset of the first byte after the std_msgs/Header) of a serialized message."""
    _, secs, nsecs = _STAMP.unpack_from(buff, 0)
    (n,) = _U32.unpack_from(buff, 12)
    return secs + 1e-9 * nsecs, 16 + n


def vp_stamp_position(buff):
    """(header stamp [s], (x, y, z) of position) of a serialized swarm_teleop/VpState."""
    stamp, k = _after_header(buff)
    return stamp, _POINT.unpack_from(buff, k + _VP_SKIP)


def odom_stamp_position(buff):
    """(header stamp [s], (x, y, z) of pose.pose.position) of a serialized nav_msgs/Odometry
    (after the header: child_frame_id, then the pose's position)."""
    stamp, k = _after_header(buff)
    (n,) = _U32.unpack_from(buff, k)
    return stamp, _POINT.unpack_from(buff, k + 4 + n)


def master_energy(buff):
    """(energy_J, energy_in_J, passthrough, modulated) of a serialized swarm_teleop/MasterState."""
    _, k = _after_header(buff)
    return _MASTER_TAIL.unpack_from(buff, k + _MASTER_SKIP)




def send_foreign_lcm(uav, count):
    """count LCM datagrams (LCM's short-message format: magic "LC02", sequence number, channel,
    NUL, payload) on channel FOREIGN_TEST to UAV uav's mocap port (lcm_link.hpp: base + 3 uav),
    ttl 0, 5 ms apart. The payload is never decoded: no node subscribes to that channel."""
    url = os.environ.get("LCM_DEFAULT_URL") or "udpm://239.255.76.67:7667?ttl=0"
    host_port = url[len("udpm://"):].split("?")[0]
    group, _, port = host_port.partition(":")
    port = int(port or 7667) + 3 * uav
    sock = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
    sock.setsockopt(socket.IPPROTO_IP, socket.IP_MULTICAST_TTL, 0)
    sock.setsockopt(socket.IPPROTO_IP, socket.IP_MULTICAST_LOOP, 1)
    for k in range(count):
        sock.sendto(struct.pack(">II", 0x4c433032, k) + b"FOREIGN_TEST\0" + b"\x00" * 8, (group or "239.255.76.67", port))
        time.sleep(0.005)
    sock.close()
    print("flight_monitor: sent %d foreign LCM datagrams to %s:%d (uav%d's mocap port)" % (count, group, port, uav))


class FlightCheck(unittest.TestCase):
    def setUp(self):
        self.setUpObserver()

    def setUpObserver(self):
        self.n = rospy.get_param("~num_uavs", 4)
        self.truth_file = rospy.get_param("~truth_file")
        self.report_file = rospy.get_param("~report", "")
        self.fault_after = rospy.get_param("~fault_after_s", 10.0)
        # UAVs with faults below their thresholds (not in ~faults): in a fault flight their
        # no-takeover is asserted, not only reported as for the untouched ones.
        self.below_threshold = set(int(i) for i in rospy.get_param("~below_threshold_uavs", []))
        self.timeout = rospy.get_param("~timeout_s", 120.0)
        self.stall_timeout = rospy.get_param("~stall_timeout_s", 60.0)
        # Before the flight's clock starts (simulated time 0: the nodes start up, sim_node waits
        # for every lockstep participant, at most 120 s), a longer wait is no stall.
        self.start_timeout = rospy.get_param("~start_timeout_s", 240.0)
        self.max_tracking = rospy.get_param("~max_tracking_error_m", 0.15)
        self.min_rate_fraction = rospy.get_param("~min_rate_fraction", 0.95)
        self.expect_through = rospy.get_param("~expect_through", True)
        self.tracking_topic = rospy.get_param("~tracking_topic", "")
        # ~kill_master: the master lost (rosnode kill /master at the injection time): no takeover
        # of a clean UAV, and its teleoperation command u^t (14) decays to zero once stale.
        self.kill_master = rospy.get_param("~kill_master", False)
        self.ut_after_kill = {}  # clean UAV -> largest |u^t| from 1.5 s after the kill on
        # ~foreign_lcm_uav (0 = off): at the injection time, ~foreign_lcm_count LCM datagrams on a
        # channel of no link are sent to that UAV's mocap port. Every process reading that port
        # must count them all as foreign (and fly on as before), and no other process any.
        self.foreign_uav = rospy.get_param("~foreign_lcm_uav", 0)
        self.foreign_count = rospy.get_param("~foreign_lcm_count", 20)
        self.foreign = {}  # loop key -> "foreign LCM messages" of its process
        self.faults = {}
        for f in rospy.get_param("~faults", []):
            uav, kind = f.split(":")
            self.faults[int(uav)] = kind
        self.lock = threading.Lock()
        self.vp = {}
        self.tracking = {i: 0.0 for i in range(1, self.n + 1)}
        self.tracking_samples = 0
        self.odom = {}
        self.first_odom = None
        self.first_odom_stamp = None
        self.last_odom = None
        self.status = {}
        self.takeovers = {}
        self.rates = {}
        self.nominal = {}
        self.overruns = {}
        # Message hops across processes (and hosts), from the loops' diagnostics: "<loop key>:
        # <hop label>" -> {p50_us, p99_us, max_us, samples}, the last (cumulative) report.
        self.hops = {}
        self.injected = {}
        self.independent = {}  # faulted UAV -> its reaction measured here from the onset [s]
        self.probe = {"windows": 0, "odom_received": 0, "vp_received": 0, "rejected": 0}
        if self.tracking_topic:
            rospy.Subscriber(self.tracking_topic, TrackingWindow, self.on_window, queue_size=100)
        for i in range(1, self.n + 1):
            if not self.tracking_topic:
                # The two 120-150 Hz streams per UAV read raw (rospy.AnyMsg): only the stamp and
                # the position are unpacked, not the whole message (Odometry has two 36-double
                # covariances): the monitor's CPU is taken from the flight it watches.
                rospy.Subscriber("/uav%d/vp" % i, rospy.AnyMsg, self.on_vp, i, tcp_nodelay=True)
                rospy.Subscriber("/uav%d/odom" % i, rospy.AnyMsg, self.on_odom, i, tcp_nodelay=True)
            rospy.Subscriber("/uav%d/safe_status" % i, SafeStatus, self.on_status, i)
        if self.kill_master:
            for i in range(1, self.n + 1):
                if i not in self.faults:
                    rospy.Subscriber("/uav%d/vp" % i, VpState, self.on_vp_command, i)
        rospy.Subscriber("/diagnostics", DiagnosticArray, self.on_diag)
        self.master = {"samples": 0, "min_energy_J": float("inf"), "energy_in_J": 0.0, "passthrough": 0,
                       "modulated": 0}
        # 150 Hz, read raw as well: only the energy fields are unpacked.
        rospy.Subscriber("/master/state", rospy.AnyMsg, self.on_master)
        self.nan_pub = {i: rospy.Publisher("/uav%d/setpoint" % i, AttitudeSetpoint, queue_size=1)
                        for i, k in self.faults.items() if k == "nan_setpoint"}
        # A killed position node's setpoints: the last one's stamp is the kill's effective onset.
        self.last_setpoint = {}
        for i, k in self.faults.items():
            if k in ("kill_position", "restart_position"):
                rospy.Subscriber("/uav%d/setpoint" % i, AttitudeSetpoint, self.on_setpoint, i, tcp_nodelay=True)

    # ---- callbacks
    def on_vp(self, m, i):
        stamp, p = vp_stamp_position(m._buff)
        with self.lock:  # by header stamp: what the VP was when it was published
            self.vp.setdefault(i, []).append((stamp, p[0], p[1], p[2]))

    def on_odom(self, m, i):
        now = rospy.get_time()
        stamp, p = odom_stamp_position(m._buff)
        with self.lock:
            if self.first_odom is None:
                self.first_odom = now
                self.first_odom_stamp = stamp
            self.last_odom = now
            if i in self.faults and i in self.injected and stamp >= self.injected[i]:
                return  # a faulted UAV is no longer tracking its VP by design
            self.odom.setdefault(i, []).append((stamp, p[0], p[1], p[2]))

    def on_window(self, m):
        """One window of the tracking probe (the pairs are made there, by the same rule as
        compute_tracking())."""
        now = rospy.get_time()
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

    def compute_tracking(self):
        """VP-UAV tracking error per UAV: each odometry paired with the VP of the nearest header
        stamp (within 10 ms; both stamped at publication in ROS time, so this observer's own
        delivery delays do not count), from 1 s after the first odometry on: the same pairing as
        scripts/swarm_figures/flight_data.py on the bag, done once the flight is over."""
        for i in range(1, self.n + 1):
            vps = sorted(self.vp.get(i, []))
            stamps = [v[0] for v in vps]
            for o in self.odom.get(i, []):
                if o[0] - self.first_odom_stamp <= 1.0 or not stamps:
                    continue
                k = bisect.bisect_left(stamps, o[0])
                cands = [j for j in (k - 1, k) if 0 <= j < len(stamps)]
                j = min(cands, key=lambda j: abs(stamps[j] - o[0]))
                if abs(stamps[j] - o[0]) >= 0.01:
                    continue
                v = vps[j]
                e = math.sqrt((v[1] - o[1]) ** 2 + (v[2] - o[2]) ** 2 + (v[3] - o[3]) ** 2)
                self.tracking[i] = max(self.tracking[i], e)
                self.tracking_samples += 1

    def on_master(self, m):
        energy, energy_in, passthrough, modulated = master_energy(m._buff)
        with self.lock:
            self.master["samples"] += 1
            self.master["min_energy_J"] = min(self.master["min_energy_J"], energy)
            self.master["energy_in_J"] = energy_in
            self.master["passthrough"], self.master["modulated"] = passthrough, modulated

    def on_setpoint(self, m, i):
        with self.lock:
            if i not in self.takeovers:  # the stream up to the takeover (a restarted node's come after)
                self.last_setpoint[i] = m.header.stamp.to_sec()

    def onset(self, i, kind):
        """The fault's effective onset (see INDEPENDENT_BOUND_S)."""
        if kind in ("kill_position", "restart_position"):
            return self.last_setpoint.get(i, self.injected[i])
        return self.injected[i]

    def on_vp_command(self, m, i):
        t_kill = self.injected.get("master")
        if t_kill is None or m.header.stamp.to_sec() < t_kill + 1.5:
            return
        u = math.sqrt(m.u_t.x ** 2 + m.u_t.y ** 2 + m.u_t.z ** 2)
        with self.lock:
            self.ut_after_kill[i] = max(self.ut_after_kill.get(i, 0.0), u)

    def on_status(self, m, i):
        if os.path.exists(self.truth_file):
            return  # the simulator has stopped: the takeovers that follow are expected
        with self.lock:
            self.status[i] = m
            if m.reason != "none" and i not in self.takeovers:
                self.takeovers[i] = (m.reason, m.takeover_time, m.reaction_time_s, rospy.get_time())

    def on_diag(self, m):
        with self.lock:
            flying = self.first_odom is not None and rospy.get_time() - self.first_odom > 3.0 and \
                not os.path.exists(self.truth_file)
            for s in m.status:
                if "loop " not in s.name:
                    continue
                vals = {kv.key: kv.value for kv in s.values}
                if "achieved rate [Hz]" not in vals:
                    continue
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

    # ---- waiting in simulated time, with wall-clock limits
    def wait_until(self, done, t_end, what):
        """Polls done() until true. Fails when the wall deadline t_end passes, or when simulated
        time (ROS time) has not moved for stall_timeout_s of wall time."""
        last_sim, last_move = rospy.get_time(), time.time()
        while not done() and not rospy.is_shutdown():
            now = time.time()
            sim = rospy.get_time()
            limit = self.start_timeout if sim == 0.0 else self.stall_timeout
            if sim != last_sim:
                last_sim, last_move = sim, now
            elif now - last_move > limit:
                self.fail("simulated time stood still at %.3f s for %.0f s (wall) while waiting for %s: "
                          "sim_node is not running, is stopped, or waits for a participant" %
                          (sim, now - last_move, what))
            self.assertLess(now, t_end, "wall-clock timeout (%.0f s) while waiting for %s" % (self.timeout, what))
            time.sleep(0.01)

    # ---- the test
    def test_flight(self):
        t_end = time.time() + self.timeout
        self.wait_until(lambda: self.first_odom is not None, t_end, "the first odometry")
        self.assertIsNotNone(self.first_odom, "no odometry from any UAV: the flight did not start")
        # On simulated time (lockstep, sim_time) the injections are at fault_after_s of simulated
        # time, where sim_node's own (--freeze-mocap) is; on wall time fault_after_s after the
        # first odometry.
        t_inject = self.fault_after if rospy.get_param("/use_sim_time", False) else self.first_odom + self.fault_after
        self.wait_until(lambda: rospy.get_time() >= t_inject, t_end, "the injection time")
        if self.kill_master:
            self.injected["master"] = rospy.get_time()
            rosnode.kill_nodes(["/master"])
        if self.foreign_uav:
            send_foreign_lcm(self.foreign_uav, self.foreign_count)
        for i, kind in sorted(self.faults.items()):
            if kind in ("kill_position", "restart_position"):
                self.injected[i] = rospy.get_time()
                rosnode.kill_nodes(["/uav%d/position_node" % i])
            elif kind == "nan_setpoint":
                m = AttitudeSetpoint()
                m.header.stamp = rospy.Time.now()
                m.thrust_N = float("nan")
                m.motors_enabled = True
                self.injected[i] = rospy.get_time()
                self.nan_pub[i].publish(m)
            elif kind in SIM_FAULT_BOUND_S:
                self.injected[i] = t_inject  # sim_node injects it at this simulated time
        self.wait_until(lambda: os.path.exists(self.truth_file), t_end, "sim_node's ground truth")
        self.assertTrue(os.path.exists(self.truth_file), "sim_node wrote no ground truth within the timeout")
        time.sleep(0.5)
        with open(self.truth_file) as f:
            truth = json.load(f)

        with self.lock:
            if not self.tracking_topic:
                self.compute_tracking()
            rate_summary = {k: (min(v), sum(v) / len(v), self.nominal[k]) for k, v in self.rates.items() if v}
            report = {"truth": truth, "tracking_error_m": self.tracking, "tracking_samples": self.tracking_samples,
                      "tracking_source": self.tracking_topic or "raw /uav<i>/vp and /uav<i>/odom",
                      "tracking_probe": dict(self.probe) if self.tracking_topic else None,
                      "loop_rates_hz": {k: {"min": a, "mean": b, "nominal": c} for k, (a, b, c) in rate_summary.items()},
                      "takeovers": {str(i): {"reason": r, "reaction_s": rt, "takeover_time": tt,
                                             "after_injection_s": ((t_recv if self.faults.get(i) in ON_RECEIPT else tt) -
                                                                   self.injected[i]) if i in self.injected else None,
                                             "after_onset_s": ((t_recv if self.faults.get(i) in ON_RECEIPT else tt) -
                                                               self.onset(i, self.faults[i]))
                                             if i in self.injected and i in self.faults else None}
                                    for i, (r, tt, rt, t_recv) in self.takeovers.items()},
                      "foreign_lcm_messages": dict(self.foreign),
                      "final_modes": {str(i): s.mode for i, s in self.status.items()},
                      "master": dict(self.master),
                      "loop_overruns": {k: {"overruns": o, "missed_deadlines": m, "wake_latency_max_us": w}
                                        for k, (o, m, w) in self.overruns.items()},
                      "faults": {str(i): k for i, k in self.faults.items()},
                      "hop_latency_us": dict(self.hops),
                      "master_lost_max_ut_mps": {str(i): u for i, u in self.ut_after_kill.items()}}
        if "--rostest" in sys.argv:
            print(json.dumps(report, indent=1, sort_keys=True))
        if self.report_file:
            with open(self.report_file, "w") as f:
                json.dump(report, f, indent=1, sort_keys=True)

        # ---- ground truth
        self.assertEqual(truth["uav_uav_contacts"], 0, "UAV-UAV contact")
        self.assertEqual(truth["collisions"], 0, "UAV-obstacle collision (touchdowns excluded)")
        if not self.faults:
            if self.expect_through and truth["uavs_past_line"] >= 0:  # -1: no line to pass (free space)
                self.assertEqual(truth["uavs_past_line"], truth["num_uavs"], "not all UAVs through the passage")
            self.assertEqual(truth["separations"], 0, "separation (an edge of G beyond d_sep)")
        # ---- passivity: E(k) >= 0 throughout (PSPM's guarantee, whatever the links do)
        self.assertGreater(self.master["samples"], 100, "too few /master/state samples")
        self.assertGreaterEqual(self.master["min_energy_J"], 0.0, "energy reservoir went negative")
        # ---- loop rates
        self.assertGreater(len(rate_summary), 0, "no loop diagnostics received")
        for k, (lo, mean, nom) in sorted(rate_summary.items()):
            self.assertGreaterEqual(mean, self.min_rate_fraction * nom,
                                    "loop %s: mean achieved %.1f Hz < %.0f %% of %.0f Hz" %
                                    (k, mean, 100 * self.min_rate_fraction, nom))
        # ---- clean UAVs: no takeover while flying, tracking bounded
        for i in range(1, self.n + 1):
            if i in self.faults:
                continue
            if i in self.below_threshold:
                # Its faults are real, only too small for a takeover: a mocap offset or a gyro bias
                # below the thresholds moves the UAV off its VP, so the tracking bar is not its.
                self.assertNotIn(i, self.takeovers, "uav%d: taken over by faults below their thresholds" % i)
                print("flight_monitor: uav%d (faults below the thresholds): not taken over, tracking %.3f m" %
                      (i, self.tracking[i]))
                continue
            self.assertNotIn(i, self.takeovers, "uav%d (not given a fault): taken over (%s)" %
                             (i, self.takeovers[i][0] if i in self.takeovers else ""))
            self.assertLess(self.tracking[i], self.max_tracking, "uav%d: tracking error %.3f m" % (i, self.tracking[i]))
        self.assertGreater(self.tracking_samples, 100, "too few VP/odometry pairs")
        # ---- faulted UAVs: right reason, within 100 ms, landed
        for i, kind in self.faults.items():
            self.assertIn(i, self.takeovers, "uav%d: no takeover after %s" % (i, kind))
            r, tt, rt, _ = self.takeovers[i]
            self.assertEqual(r, EXPECTED_REASON[kind], "uav%d: takeover reason" % i)
            # The reaction is the Safe Module's own detection latency: from the last good input
            # (the last setpoint of a killed node, the frozen pose's first repeat) or the bad one
            # (NaN) to the takeover. The takeover must also follow the injection (the monitor's
            # rosnode kill / publication, which take their own time to act: within 1 s).
            self.assertLessEqual(rt, REACTION_BOUND_S.get(kind, 0.1) + TIME_ROUNDING_S,
                                 "uav%d: %s: the Safe Module took %.0f ms" % (i, kind, 1e3 * rt))
            # The reaction measured here from the effective onset: the rule's bound plus one period.
            t_taken = self.takeovers[i][3] if kind in ON_RECEIPT else tt
            bound, period = INDEPENDENT_BOUND_S[kind]
            independent = t_taken - self.onset(i, kind)
            self.independent[i] = independent
            self.assertLessEqual(independent, bound + SAFE_PERIOD_S + period + TIME_ROUNDING_S,
                                 "uav%d: %s: taken over %.1f ms after the onset, more than the rule's %.0f ms (+ %.0f ms "
                                 "to its next step) + one period (%.1f ms)" % (i, kind, 1e3 * independent, 1e3 * bound,
                                                                              1e3 * SAFE_PERIOD_S, 1e3 * period))
            if kind in SIM_FAULT_BOUND_S:
                t_seen = self.takeovers[i][3] if kind in ON_RECEIPT else tt
                self.assertGreaterEqual(t_seen - self.injected[i], -TIME_ROUNDING_S,
                                        "uav%d: takeover before the onset" % i)
                self.assertLessEqual(t_seen - self.injected[i], SIM_FAULT_BOUND_S[kind], "uav%d: %s: takeover %.3f s "
                                     "after the onset" % (i, kind, t_seen - self.injected[i]))
            else:
                self.assertGreaterEqual(tt - self.injected[i], -TIME_ROUNDING_S,
                                        "uav%d: takeover before the injection" % i)
                self.assertLessEqual(tt - self.injected[i], 1.0, "uav%d: takeover %.3f s after the injection" %
                                     (i, tt - self.injected[i]))
            self.assertEqual(self.status[i].mode, "landed", "uav%d did not land (mode %s)" % (i, self.status[i].mode))
            if kind == "restart_position":  # roslaunch restarted it; the takeover stays latched
                self.assertTrue(rosnode.rosnode_ping("/uav%d/position_node" % i, max_count=1),
                                "uav%d: the position node was not restarted" % i)
        # ---- foreign LCM traffic: counted by every reader of the port it was sent to, by no other
        if self.foreign_uav:
            readers = ["uav%d %s" % (self.foreign_uav, layer) for layer in ("position", "safe_module", "vp")]
            for key, n in sorted(self.foreign.items()):
                if key in readers:
                    self.assertGreaterEqual(n, 0.9 * self.foreign_count, "%s: %d of %d foreign LCM messages counted"
                                            % (key, n, self.foreign_count))
                    self.assertLessEqual(n, self.foreign_count, "%s: %d foreign LCM messages counted, %d sent"
                                         % (key, n, self.foreign_count))
                else:
                    self.assertEqual(n, 0, "%s: foreign LCM messages counted on a port they were not sent to" % key)
            for key in readers:
                self.assertIn(key, self.foreign, "no diagnostics of %s" % key)
        # ---- the master lost: the clean UAVs' command decays to zero (stale after 0.5 s)
        if self.kill_master:
            clean = [i for i in range(1, self.n + 1) if i not in self.faults]
            for i in clean:
                self.assertIn(i, self.ut_after_kill, "uav%d: no VP state after the master was lost" % i)
                self.assertLess(self.ut_after_kill[i], 0.01, "uav%d: |u^t| %.3f m/s 1.5 s after the master was "
                                "lost" % (i, self.ut_after_kill[i]))
                self.assertNotIn(i, self.takeovers, "uav%d: takeover after the master was lost" % i)


def print_summary(report):
    t = report["truth"]
    print("flight_monitor: %s, %d UAVs, %.1f s simulated" % (t["scenario"], t["num_uavs"], t["sim_time_s"]))
    print("  through the passage              %s" % ("%s / %d" % (t["uavs_past_line"], t["num_uavs"]) if t["uavs_past_line"] >= 0
                                                       else "- (no line in this scenario)"))
    print("  collisions / UAV-UAV / touchdowns %d / %d / %d" % (t["collisions"], t["uav_uav_contacts"], t["touchdowns"]))
    print("  separations                      %d" % t["separations"])
    print("  min inter-UAV distance           %.3f m" % t["min_interdistance_m"])
    if t.get("min_non_g_interdistance_m") is not None:
        print("  min distance of a pair not in G  %.3f m (the proximity term's)" % t["min_non_g_interdistance_m"])
    print("  min UAV-obstacle distance        %s m" % t["min_obstacle_clearance_m"])
    print("  worst VP-UAV tracking error      %.3f m (VP vs odometry)" % max(report["tracking_error_m"].values()))
    for k, v in sorted(report["loop_rates_hz"].items()):
        print("  loop %-22s %7.1f Hz mean, %7.1f min (nominal %.0f, %.1f %%)" %
              (k, v["mean"], v["min"], v["nominal"], 100.0 * v["mean"] / v["nominal"]))
    m = report.get("master")
    if m:
        print("  PSPM: min E %.3f J, int f^T q_dot %.3f J, passed %d, modulated %d" %
              (m["min_energy_J"], m["energy_in_J"], m["passthrough"], m["modulated"]))
    for i, tk in sorted(report["takeovers"].items()):
        print("  Safe Module uav%s: %s, reaction %.1f ms" % (i, tk["reason"], 1e3 * tk["reaction_s"]))
    print_host(t, report)


def print_host(t, report=None):
    """What the host did to the flight, apart from what the control did."""
    if "achieved_rtf" not in t:
        return
    loops = (report or {}).get("loop_overruns", {})
    missed = sum(v["missed_deadlines"] for v in loops.values())
    over = sum(v["overruns"] for v in loops.values())
    worst = max(loops.items(), key=lambda kv: kv[1]["wake_latency_max_us"], default=None)
    print("  host: achieved rtf %.3f (%.1f s simulated in %.1f s wall)" % (t["achieved_rtf"], t["sim_time_s"], t["wall_time_s"]))
    if t.get("lockstep"):
        print("  host: lockstep with %d participants at the end (%d left, %d dropped), longest wait for one %.1f ms wall"
              % (t["lockstep_participants"], t["lockstep_left"], t["lockstep_dropped"], t["lockstep_longest_wait_ms"]))
    else:
        print("  host: sim_node worst lateness %.1f ms, %d schedule re-bases (stalls it suffered), rotor watchdog trips %d"
              % (t["pacer_max_late_ms"], t["pacer_rebases"], t["rotor_watchdog_trips"]))
        if worst is not None:
            print("  host: loops: %d overruns, %d missed deadlines; worst wake latency %.1f ms (%s)"
                  % (over, missed, 1e-3 * worst[1]["wake_latency_max_us"], worst[0]))
        if t["pacer_max_late_ms"] > 20.0 or t["pacer_rebases"] > 0 or missed > 0:
            print("  host: STALLS in this wall-clock flight: a failure above may be the host's, not the control's "
                  "(lockstep, the default, is immune to them)")


def keep_up_with_lockstep():
    """In a simulated-time flight (lockstep) the flight runs as fast as the host allows, at
    SCHED_FIFO when permitted: an observer at SCHED_OTHER then falls behind, and the publishers'
    queues drop what it has not read. So the monitor runs real-time there, at priority 50 with
    the recorder and roscpp's transport threads (docs/realtime.md), but SCHED_RR, not FIFO: its
    Python threads are time-sliced among themselves (under SCHED_FIFO a busy rospy thread kept
    the main thread from ever finishing on one core). Not in the wall-clock flight."""
    if not rospy.get_param("/use_sim_time", False):
        return
    try:
        os.sched_setscheduler(0, os.SCHED_RR, os.sched_param(50))
        for tid in os.listdir("/proc/self/task"):  # rospy's threads as well
            try:
                os.sched_setscheduler(int(tid), os.SCHED_RR, os.sched_param(50))
            except OSError:
                pass
    except PermissionError:
        pass


if __name__ == "__main__":
    rospy.init_node("flight_monitor")
    keep_up_with_lockstep()
    if "--rostest" in sys.argv:
        rostest.rosrun("swarm_teleop", "flight_check", FlightCheck, [a for a in sys.argv if a != "--rostest"])
    else:  # the demo: same observation and verdicts, a printed summary, exit status 0/1
        case = FlightCheck("test_flight")
        result = unittest.TestResult()
        case.run(result)
        if os.path.exists(case.report_file):
            with open(case.report_file) as f:
                print_summary(json.load(f))
        for _, tb in result.failures + result.errors:
            print("flight_monitor: FAILED: " + tb.strip().splitlines()[-1])
        ok = result.wasSuccessful()
        print("flight_monitor: %s" % ("OK" if ok else "FAILED"))
        rospy.signal_shutdown("done")
        sys.exit(0 if ok else 1)
