#!/usr/bin/python3
"""Test of flight_monitor.py's modules without a ROS master: the observer (nodes/flight_observer.py)
fed real messages (genpy classes, serialized and deserialized as TCPROS carries them), the judge
(nodes/flight_judge.py) fed synthetic reports that must pass and ones that must fail, the end of
the flight (the truth file read when it parses), and the parameters' names and defaults
(flight_monitor.read_params). The recorder's end is test_flight_recording.py.

    test_flight_monitor_parse.py PACKAGE_SOURCE_DIR JUNIT_XML_OUT [MSG_PYTHONPATH]

MSG_PYTHONPATH: where the package's generated Python messages are (the devel space's
dist-packages; make test passes it, as the test environment's PYTHONPATH may lack it).
"""
import copy
import io
import json
import os
import shutil
import sys
import tempfile
import threading
import time
import unittest

if len(sys.argv) > 3:
    sys.path.insert(0, sys.argv[3])
import rospy  # noqa: E402
from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus, KeyValue  # noqa: E402
from nav_msgs.msg import Odometry  # noqa: E402
from swarm_teleop.msg import MasterState, SafeStatus, TrackingWindow, VpState  # noqa: E402

sys.path.insert(0, os.path.join(os.path.abspath(sys.argv[1]), "nodes"))
import fault_expectations as fe  # noqa: E402
import flight_injector  # noqa: E402,F401  (imported as the monitor imports it)
import flight_judge  # noqa: E402
import flight_monitor  # noqa: E402  (nodes/flight_monitor.py)
import flight_observer  # noqa: E402
import unittest_junit  # noqa: E402  (test/scripts)


def received(m):
    """m as a subscriber receives it: serialized, then deserialized into a new instance."""
    b = io.BytesIO()
    m.serialize(b)
    return type(m)().deserialize(b.getvalue())


def params(**values):
    """read_params() over a parameter server holding ~NAME = values[NAME] (truth_file set)."""
    server = {"~truth_file": "/nonexistent/truth.json"}
    server.update(("~" + k, v) for k, v in values.items())
    return flight_monitor.read_params(lambda name, *default: server[name] if name in server else default[0])


class Clock(object):
    def __init__(self, t=0.0):
        self.t = t

    def __call__(self):
        return self.t


def vp(i, t, x, y=0.0, z=1.0, ut=(0.0, 0.0, 0.0)):
    m = VpState()
    m.header.stamp, m.header.frame_id, m.id = rospy.Time.from_sec(t), "world", i
    m.position.x, m.position.y, m.position.z = x, y, z
    m.velocity.x = 1e9  # a neighbour field must not leak into the position
    m.u_t.x, m.u_t.y, m.u_t.z = ut
    return received(m)


def odom(i, t, x, y=0.0, z=1.0):
    m = Odometry()
    m.header.stamp, m.header.frame_id, m.child_frame_id = rospy.Time.from_sec(t), "world", "uav%d/base_link" % i
    m.pose.pose.position.x, m.pose.pose.position.y, m.pose.pose.position.z = x, y, z
    m.pose.pose.orientation.w = 1e9
    m.pose.covariance = [float(k) for k in range(36)]
    return received(m)


class Observer(unittest.TestCase):
    def setUp(self):
        self.dir = tempfile.mkdtemp(prefix="fm_test_")
        self.clock = Clock(5.0)

    def tearDown(self):
        shutil.rmtree(self.dir)

    def observer(self, **values):
        values.setdefault("truth_file", os.path.join(self.dir, "truth.json"))
        return flight_observer.FlightObserver(params(num_uavs=2, **values), self.clock)

    def test_tracking_pairs_nearest_stamp_within_10_ms(self):
        o = self.observer()
        o.on_odom(odom(1, 10.0, 0.0), 1)  # the first odometry: pairs count from 1 s after its stamp
        for k in range(5):
            o.on_vp(vp(1, 11.0 + k * 0.1, 0.5 + k * 0.01), 1)
        o.on_vp(vp(2, 11.3, 0.0), 2)
        o.on_odom(odom(1, 10.9, 5.0), 1)     # within 1 s of the first: not paired
        o.on_odom(odom(1, 11.004, 0.5), 1)   # nearest 11.0 -> 0.5 m... error 0
        o.on_odom(odom(1, 11.105, 0.0), 1)   # nearest 11.1 (0.51): error 0.51
        o.on_odom(odom(1, 11.25, 9.0), 1)    # 50 ms from either: no pair
        o.on_odom(odom(1, 11.395, 0.3), 1)   # nearest 11.4 (0.54): error 0.24
        o.on_odom(odom(2, 11.301, 0.0, 0.2), 2)
        report = o.report({"scenario": "x"})
        self.assertEqual(report["tracking_samples"], 4)
        self.assertAlmostEqual(report["tracking_error_m"][1], 0.51, places=9)
        self.assertAlmostEqual(report["tracking_error_m"][2], 0.2, places=9)
        self.assertEqual(report["tracking_source"], "raw /uav<i>/vp and /uav<i>/odom")
        self.assertIsNone(report["tracking_probe"])
        self.assertEqual(o.first_odom, 5.0)

    def test_tracking_of_a_faulted_uav_stops_at_its_injection(self):
        o = self.observer(faults=["1:kill_position"])
        o.on_odom(odom(1, 10.0, 0.0), 1)
        o.injected[1] = 12.0
        o.on_vp(vp(1, 11.5, 0.0), 1)
        o.on_vp(vp(1, 12.5, 0.0), 1)
        o.on_odom(odom(1, 11.5, 0.1), 1)
        o.on_odom(odom(1, 12.5, 3.0), 1)  # after the injection: not taken
        report = o.report({})
        self.assertEqual(report["tracking_samples"], 1)
        self.assertAlmostEqual(report["tracking_error_m"][1], 0.1, places=9)

    def test_master_energy(self):
        o = self.observer()
        for k, (e, e_in) in enumerate(((0.5, 1.0), (0.25, 1.5), (0.75, 2.0))):
            m = MasterState()
            m.header.frame_id = "world"
            for v in (m.q, m.q_dot, m.tau, m.f_human, m.y, m.ybar):  # neighbours must not leak in
                v.x, v.y, v.z = -7.0, -8.0, -9.0
            m.energy_J, m.energy_in_J, m.passthrough, m.modulated = e, e_in, 2 ** 40 + k, 17 + k
            o.on_master(received(m))
        self.assertEqual(o.report({})["master"], {"samples": 3, "min_energy_J": 0.25, "energy_in_J": 2.0,
                                                  "passthrough": 2 ** 40 + 2, "modulated": 19})

    def test_tracking_probe_windows(self):
        o = self.observer(tracking_topic="/viz/tracking", faults=["2:nan_setpoint"])
        o.injected[2] = 12.0
        for t_last, err in ((11.0, 0.05), (12.5, 0.09)):
            m = TrackingWindow()
            m.first_odom = rospy.Time(10)
            m.max_error_m, m.pairs = [err, 5.0], [10, 10]
            m.last_odom = [rospy.Time.from_sec(t_last)] * 2
            m.odom_received, m.vp_received, m.rejected = 100, 120, 1
            o.on_window(received(m))
        report = o.report({})
        self.assertEqual(report["tracking_error_m"], {1: 0.09, 2: 5.0})  # uav2: only its window before 12.0
        self.assertEqual(report["tracking_samples"], 30)
        self.assertEqual(report["tracking_probe"], {"windows": 2, "odom_received": 100, "vp_received": 120, "rejected": 1})
        self.assertEqual(o.first_odom_stamp, 10.0)

    def test_takeovers_until_the_truth_exists(self):
        o = self.observer(faults=["1:clock_jump"])
        o.injected[1] = 10.0
        s = SafeStatus()
        s.mode, s.reason, s.takeover_time, s.reaction_time_s = "hover", "clock_jump", 9.0, 0.003
        self.clock.t = 10.05
        o.on_status(received(s), 1)
        s.reason, s.mode = "manual", "landed"
        o.on_status(received(s), 1)  # the first takeover stays
        with open(o.truth_file, "w") as f:
            f.write("{}")
        s.reason = "setpoint_stale"
        o.on_status(received(s), 2)  # after the simulator stopped: ignored
        tk = o.report({})["takeovers"]
        self.assertEqual(list(tk), ["1"])
        self.assertEqual(tk["1"]["reason"], "clock_jump")
        self.assertAlmostEqual(tk["1"]["after_injection_s"], 0.05, places=9)  # clock_jump: on receipt
        self.assertAlmostEqual(tk["1"]["after_onset_s"], 0.05, places=9)
        self.assertEqual(o.report({})["final_modes"], {"1": "landed"})

    def test_diagnostics_rates_once_flying(self):
        o = self.observer()
        o.on_odom(odom(1, 1.0, 0.0), 1)
        m = DiagnosticArray()
        s = DiagnosticStatus(name="swarm_teleop: loop attitude", hardware_id="uav1")
        s.values = [KeyValue(k, v) for k, v in (("achieved rate [Hz]", "99.5"), ("nominal rate [Hz]", "100"),
                                                 ("overruns", "2"), ("foreign LCM messages", "20"),
                                                 ("hop setpoint p50 [us]", "40"), ("hop setpoint p99 [us]", "90"),
                                                 ("hop setpoint max [us]", "200"), ("hop setpoint samples", "1000"))]
        m.status = [s, DiagnosticStatus(name="not a loop")]
        o.on_diag(received(m))  # 0 s after the first odometry: not flying yet
        self.clock.t = 9.0
        o.on_diag(received(m))
        r = o.report({})
        self.assertEqual(r["loop_rates_hz"], {"uav1 attitude": {"min": 99.5, "mean": 99.5, "nominal": 100.0}})
        self.assertEqual(r["loop_overruns"]["uav1 attitude"], {"overruns": 2, "missed_deadlines": 0, "wake_latency_max_us": 0.0})
        self.assertEqual(r["foreign_lcm_messages"], {"uav1 attitude": 20})
        self.assertEqual(r["hop_latency_us"]["uav1 attitude: hop setpoint"],
                         {"p50_us": 40.0, "p99_us": 90.0, "max_us": 200.0, "samples": 1000.0})

    def test_master_lost_command(self):
        o = self.observer(kill_master=True, faults=["2:kill_position"])
        o.on_vp(vp(1, 11.0, 0.0, ut=(3.0, 0.0, 0.0)), 1)  # before the kill
        o.injected["master"] = 11.0
        o.on_vp(vp(1, 12.0, 0.0, ut=(1.0, 0.0, 0.0)), 1)  # within 1.5 s of it
        o.on_vp(vp(1, 12.6, 0.0, ut=(0.003, 0.004, 0.0)), 1)
        o.on_vp(vp(2, 12.6, 0.0, ut=(1.0, 0.0, 0.0)), 2)  # faulted: not watched
        self.assertEqual(o.report({})["master_lost_max_ut_mps"], {"1": 0.005})

    def test_report_keys(self):
        """The keys other scripts read from report.json (bench_multihost.sh, soak.py, paper_figures.py ...)."""
        o = self.observer(faults=["1:kill_position"])
        r = json.loads(json.dumps(o.report({"scenario": "x"})))
        self.assertEqual(set(r), {"truth", "tracking_error_m", "tracking_samples", "tracking_source", "tracking_probe",
                                  "loop_rates_hz", "takeovers", "foreign_lcm_messages", "final_modes", "master",
                                  "loop_overruns", "faults", "hop_latency_us", "master_lost_max_ut_mps", "recording"})
        self.assertEqual(r["faults"], {"1": "kill_position"})

    def test_onset_of_a_kill_is_the_last_setpoint(self):
        o = self.observer(faults=["1:kill_position"])
        o.injected[1] = 10.0
        self.assertEqual(o.onset(1, "kill_position"), 10.0)
        o.last_setpoint[1] = 9.995
        self.assertEqual(o.onset(1, "kill_position"), 9.995)


def clean_report(n=4):
    return {"truth": {"scenario": "square_passage", "num_uavs": n, "uav_uav_contacts": 0, "collisions": 0,
                      "uavs_past_line": n, "separations": 0},
            "tracking_error_m": {str(i): 0.05 for i in range(1, n + 1)}, "tracking_samples": 5000,
            "loop_rates_hz": {"uav1 attitude": {"min": 98.0, "mean": 99.9, "nominal": 100.0}},
            "takeovers": {}, "foreign_lcm_messages": {}, "final_modes": {str(i): "pass_through" for i in range(1, n + 1)},
            "master": {"samples": 4000, "min_energy_J": 0.0, "energy_in_J": 1.0, "passthrough": 10, "modulated": 2},
            "loop_overruns": {}, "faults": {}, "hop_latency_us": {}, "master_lost_max_ut_mps": {}, "recording": None}


def fault_report(kind, uav=2, after_onset=0.002, after_injection=0.01, reaction=0.01, reason=None):
    r = clean_report()
    r["faults"] = {str(uav): kind}
    r["takeovers"] = {str(uav): {"reason": reason or fe.EXPECTED_REASON[kind], "reaction_s": reaction, "takeover_time": 10.0,
                                 "after_injection_s": after_injection, "after_onset_s": after_onset}}
    r["final_modes"][str(uav)] = "landed"
    return r


def onset_bound(kind):
    bound, period = fe.INDEPENDENT_BOUND_S[kind]
    return bound + fe.SAFE_PERIOD_S + period


class Judge(unittest.TestCase):
    def passes(self, report, p=None, ping=None):
        flight_judge.judge_flight(report, p or params(), ping=ping)

    def fails(self, report, message, p=None, ping=None):
        with self.assertRaises(AssertionError) as cm:
            flight_judge.judge_flight(report, p or params(), ping=ping)
        self.assertIn(message, str(cm.exception))

    def test_clean_flight_passes(self):
        self.passes(clean_report())
        self.passes(json.loads(json.dumps(clean_report())))  # as read back from report.json

    def test_takeover_of_an_unfaulted_uav_fails(self):
        r = fault_report("kill_position", uav=2)
        r["takeovers"]["3"] = dict(r["takeovers"]["2"], reason="mocap_stale")
        self.fails(r, "uav3 (not given a fault): taken over (mocap_stale)")
        r = clean_report()
        r["takeovers"]["1"] = {"reason": "setpoint_stale", "reaction_s": 0.01, "takeover_time": 3.0,
                               "after_injection_s": None, "after_onset_s": None}
        self.fails(r, "uav1 (not given a fault): taken over (setpoint_stale)")

    def test_below_threshold_uav(self):
        r = clean_report()
        r["tracking_error_m"]["3"] = 0.4  # off its VP by design: not held to the bar
        self.passes(r, params(below_threshold_uavs=[3]))
        self.fails(r, "uav3: tracking error 0.400 m")
        r["takeovers"]["3"] = {"reason": "mocap_jump", "reaction_s": 0.0, "takeover_time": 1.0,
                               "after_injection_s": None, "after_onset_s": None}
        self.fails(r, "uav3: taken over by faults below their thresholds", params(below_threshold_uavs=[3]))

    def test_negative_energy_fails(self):
        r = clean_report()
        r["master"]["min_energy_J"] = -1e-9
        self.fails(r, "energy reservoir went negative")
        r["master"]["samples"] = 100
        self.fails(r, "too few /master/state samples")

    def test_truth_verdicts(self):
        for key, value, message in (("uav_uav_contacts", 1, "UAV-UAV contact"),
                                    ("collisions", 2, "UAV-obstacle collision (touchdowns excluded)"),
                                    ("uavs_past_line", 3, "not all UAVs through the passage"),
                                    ("separations", 1, "separation (an edge of G beyond d_sep)")):
            r = clean_report()
            r["truth"][key] = value
            self.fails(r, message)
        r = clean_report()
        r["truth"]["uavs_past_line"] = -1  # no line in the scenario
        self.passes(r)
        r["truth"]["uavs_past_line"] = 2
        self.passes(r, params(expect_through=False))
        r = fault_report("nan_setpoint")
        r["truth"]["separations"] = 3  # a fault flight: separations and the passage are not judged
        self.passes(r)

    def test_missing_truth_key_fails(self):
        for key in ("uav_uav_contacts", "collisions", "uavs_past_line", "num_uavs", "separations"):
            r = clean_report()
            del r["truth"][key]
            self.fails(r, "sim_node's ground truth has no %s" % key)

    def test_loop_rates(self):
        r = clean_report()
        r["loop_rates_hz"]["uav2 position"] = {"min": 90.0, "mean": 0.95 * 120.0, "nominal": 120.0}
        self.passes(r)  # exactly the fraction
        r["loop_rates_hz"]["uav2 position"]["mean"] = 113.9
        self.fails(r, "loop uav2 position: mean achieved 113.9 Hz < 95 % of 120 Hz")
        r["loop_rates_hz"] = {}
        self.fails(r, "no loop diagnostics received")

    def test_tracking(self):
        r = clean_report()
        r["tracking_error_m"]["4"] = 0.15
        self.fails(r, "uav4: tracking error 0.150 m")
        r = clean_report()
        r["tracking_samples"] = 100
        self.fails(r, "too few VP/odometry pairs")

    def test_fault_flight_passes(self):
        for kind in sorted(fe.EXPECTED_REASON):
            self.passes(fault_report(kind), ping=lambda node: True)

    def test_reaction_exactly_at_its_bound_passes(self):
        # A NaN taken over exactly one 4 ms Safe Module step later, as two times of ~20 s give it.
        r = fault_report("nan_setpoint", after_onset=20.004 - 20.0, after_injection=20.004 - 20.0, reaction=0.1)
        self.assertGreater(20.004 - 20.0, onset_bound("nan_setpoint"))  # the rounding the allowance absorbs
        self.passes(r)
        self.passes(fault_report("kill_position", after_onset=onset_bound("kill_position")))
        self.passes(fault_report("setpoint_rate", reaction=fe.REACTION_BOUND_S["setpoint_rate"],
                                 after_injection=fe.SIM_FAULT_BOUND_S["setpoint_rate"]))

    def test_slow_reaction_just_above_its_bound_fails(self):
        self.fails(fault_report("kill_position", after_onset=onset_bound("kill_position") + 2e-6),
                   "uav2: kill_position: taken over 62.3 ms after the onset, more than the rule's 50 ms")
        self.fails(fault_report("nan_setpoint", reaction=0.1 + 2e-6), "uav2: nan_setpoint: the Safe Module took 100 ms")
        self.fails(fault_report("setpoint_stall", reaction=fe.REACTION_BOUND_S["setpoint_stall"] + 2e-6),
                   "uav2: setpoint_stall: the Safe Module took 1100 ms")
        self.fails(fault_report("mocap_dropout", after_injection=0.2 + 1e-9),
                   "uav2: mocap_dropout: takeover 0.200 s after the onset")
        self.fails(fault_report("nan_setpoint", after_injection=1.0 + 1e-9, after_onset=0.0),
                   "uav2: takeover 1.000 s after the injection")

    def test_takeover_before_the_onset_fails(self):
        self.fails(fault_report("rotor_loss", after_injection=-2e-6), "uav2: takeover before the onset")
        self.fails(fault_report("kill_position", after_injection=-2e-6), "uav2: takeover before the injection")

    def test_faulted_uav_verdicts(self):
        self.fails(fault_report("imu_loss", reason="mocap_stale"), "uav2: takeover reason")
        r = fault_report("mocap_jump")
        r["takeovers"] = {}
        self.fails(r, "uav2: no takeover after mocap_jump")
        r = fault_report("mocap_jump")
        r["final_modes"]["2"] = "hover"
        self.fails(r, "uav2 did not land (mode hover)")
        self.fails(fault_report("restart_position"), "uav2: the position node was not restarted",
                   ping=lambda node: node != "/uav2/position_node")

    def test_foreign_lcm(self):
        p = params(foreign_lcm_uav=1, foreign_lcm_count=20)
        r = clean_report()
        r["foreign_lcm_messages"] = {"uav1 position": 20, "uav1 safe_module": 18, "uav1 vp": 19, "uav2 vp": 0}
        self.passes(r, p)
        r["foreign_lcm_messages"]["uav1 vp"] = 17
        self.fails(r, "uav1 vp: 17 of 20 foreign LCM messages counted", p)
        r["foreign_lcm_messages"].update({"uav1 vp": 20, "uav2 vp": 1})
        self.fails(r, "uav2 vp: foreign LCM messages counted on a port they were not sent to", p)
        del r["foreign_lcm_messages"]["uav2 vp"], r["foreign_lcm_messages"]["uav1 safe_module"]
        self.fails(r, "no diagnostics of uav1 safe_module", p)

    def test_master_lost(self):
        p = params(kill_master=True)
        r = clean_report()
        r["master_lost_max_ut_mps"] = {str(i): 0.001 for i in range(1, 5)}
        self.passes(r, p)
        r["master_lost_max_ut_mps"]["3"] = 0.02
        self.fails(r, "uav3: |u^t| 0.020 m/s 1.5 s after the master was lost", p)
        del r["master_lost_max_ut_mps"]["3"]
        self.fails(r, "uav3: no VP state after the master was lost", p)

    def test_recording(self):
        r = clean_report()
        r["recording"] = {"bag": "/tmp/x/flight.bag", "closed": True, "close_wait_s": 1.5}
        self.passes(r)
        r["recording"]["closed"] = False
        self.fails(r, "the recorder did not close /tmp/x/flight.bag within 120 s")
        self.fails(r, "within 30 s", params(recorder_close_timeout_s=30.0))

    def test_first_failure_is_reported(self):
        r = fault_report("kill_position")
        r["truth"]["collisions"] = 1
        r["master"]["min_energy_J"] = -1.0
        self.fails(copy.deepcopy(r), "UAV-obstacle collision")


class EndOfFlight(unittest.TestCase):
    def setUp(self):
        self.dir = tempfile.mkdtemp(prefix="fm_test_")

    def tearDown(self):
        shutil.rmtree(self.dir)

    def test_truth_read_once_it_parses(self):
        path = os.path.join(self.dir, "truth.json")
        with open(path, "w") as f:
            f.write('{"num_uavs": 4, "coll')  # being written

        def finish():
            time.sleep(0.3)
            with open(path + ".tmp", "w") as f:
                f.write('{"num_uavs": 4, "collisions": 0}')
            os.rename(path + ".tmp", path)
        t = threading.Thread(target=finish)
        t.start()
        self.assertEqual(flight_observer.read_truth(path, timeout_s=10.0), {"num_uavs": 4, "collisions": 0})
        t.join()

    def test_truth_that_never_parses_fails(self):
        path = os.path.join(self.dir, "truth.json")
        with open(path, "w") as f:
            f.write("{")
        t0 = time.time()
        with self.assertRaises(AssertionError) as cm:
            flight_observer.read_truth(path, timeout_s=0.3)
        self.assertIn("did not parse as JSON within 0 s", str(cm.exception))
        self.assertIn(path, str(cm.exception))
        self.assertLess(time.time() - t0, 5.0)

    def test_params_defaults(self):
        p = params()
        self.assertEqual((p.num_uavs, p.report, p.fault_after_s, p.below_threshold, p.timeout_s, p.stall_timeout_s,
                          p.start_timeout_s, p.max_tracking_error_m, p.min_rate_fraction, p.expect_through,
                          p.tracking_topic, p.kill_master, p.foreign_lcm_uav, p.foreign_lcm_count, p.faults,
                          p.recorder, p.bag, p.recorder_close_timeout_s),
                         (4, "", 10.0, set(), 120.0, 60.0, 240.0, 0.15, 0.95, True, "", False, 0, 20, {}, "", "", 120.0))
        p = params(faults=["2:nan_setpoint", "3:mocap_jump"], below_threshold_uavs=["4"], recorder="/record")
        self.assertEqual((p.faults, p.below_threshold, p.recorder), ({2: "nan_setpoint", 3: "mocap_jump"}, {4}, "/record"))
        with self.assertRaises(KeyError):  # ~truth_file has no default
            flight_monitor.read_params(lambda name, *default: {}[name] if not default else default[0])


if __name__ == "__main__":
    sys.exit(unittest_junit.run("flight_monitor", [Observer, Judge, EndOfFlight], sys.argv[2]))
