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
    /master/state sample (min E, the PSPM pass/modulate counts and int f^T q_dot are reported);
  * with ~recorder and ~bag: the recording readable (below).
This file is the entry point and the sequence; beside it: flight_observer.py (the subscriptions,
the figures, the report), flight_injector.py (the faults injected here and when),
flight_recording.py (the recorder stopped and its bag awaited), flight_judge.py (every assertion, on the report), fault_expectations.py (the table of
faults). Every stream is decoded with its generated message class.
Times: ROS time (simulated in lockstep and with sim_time:=true) for stamps, the start of the
flight and the injections; the timeouts are wall: ~timeout_s for the whole flight, and
~stall_timeout_s (60 s; ~start_timeout_s = 240 s before simulated time has started) for
simulated time standing still (sim_node missing or stopped), which fails
the flight with that message instead of waiting out the whole timeout.
The end of the flight: sim_node's ground truth (~truth_file, written atomically) is read as soon
as it exists (a file that does not parse is read again for 10 s, then the flight fails). With
~recorder (the rosbag record node, "" = none) and ~bag (its bag as the recorder writes it), the
recorder is then stopped (rosnode kill: rosbag closes its bag, X.bag.active renamed to X.bag) and
the bag awaited for ~recorder_close_timeout_s (120 s wall), the recorder's threads moved to
SCHED_OTHER first (a FIFO recorder spinning in its shutdown starves one core); one still running then is ended
by SIGINT, SIGTERM, SIGKILL (10 s each) and the X.bag.active it left is recovered by reindexing
(flight_recording.py). The report's "recording" says {bag, pid, demoted_threads, closed, close_wait_s, signal,
recovered, readable, note}; a bag that is not readable fails the flight, a recovered one is
said (WARNING) but passes.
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
import json
import os
import sys
import time
import types
import unittest

import rosnode
import rospy
import rostest

# The modules of the monitor (flight_observer.py, flight_injector.py, flight_recording.py,
# flight_judge.py, fault_expectations.py) stand beside this script: in the install space, and in the devel
# space, whose relay runs this file from the source tree.
sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from flight_injector import FaultInjector, injection_time  # noqa: E402
from flight_recording import stop_recorder  # noqa: E402
from flight_judge import judge_flight  # noqa: E402
from flight_observer import FlightObserver, read_truth  # noqa: E402


def read_params(get_param):
    """The monitor's private parameters (get_param: rospy.get_param), with their defaults."""
    p = types.SimpleNamespace(
        num_uavs=get_param("~num_uavs", 4), truth_file=get_param("~truth_file"), report=get_param("~report", ""),
        fault_after_s=get_param("~fault_after_s", 10.0),
        # UAVs with faults below their thresholds (not in ~faults): in a fault flight their
        # no-takeover is asserted, not only reported as for the untouched ones.
        below_threshold=set(int(i) for i in get_param("~below_threshold_uavs", [])),
        timeout_s=get_param("~timeout_s", 120.0), stall_timeout_s=get_param("~stall_timeout_s", 60.0),
        # Before the flight's clock starts (simulated time 0: the nodes start up, sim_node waits
        # for every lockstep participant, at most 120 s), a longer wait is no stall.
        start_timeout_s=get_param("~start_timeout_s", 240.0),
        max_tracking_error_m=get_param("~max_tracking_error_m", 0.15),
        min_rate_fraction=get_param("~min_rate_fraction", 0.95), expect_through=get_param("~expect_through", True),
        tracking_topic=get_param("~tracking_topic", ""),
        # ~kill_master: the master lost (rosnode kill /master at the injection time): no takeover
        # of a clean UAV, and its teleoperation command u^t (14) decays to zero once stale.
        kill_master=get_param("~kill_master", False),
        # ~foreign_lcm_uav (0 = off): at the injection time, ~foreign_lcm_count LCM datagrams on a
        # channel of no link are sent to that UAV's mocap port. Every process reading that port
        # must count them all as foreign (and fly on as before), and no other process any.
        foreign_lcm_uav=get_param("~foreign_lcm_uav", 0), foreign_lcm_count=get_param("~foreign_lcm_count", 20),
        recorder=get_param("~recorder", ""), bag=get_param("~bag", ""),
        recorder_close_timeout_s=get_param("~recorder_close_timeout_s", 120.0))
    p.faults = {}
    for f in get_param("~faults", []):
        uav, kind = f.split(":")
        p.faults[int(uav)] = kind
    return p


class FlightCheck(unittest.TestCase):
    def setUp(self):
        self.p = read_params(rospy.get_param)
        self.report_file = self.p.report
        self.observer = FlightObserver(self.p, rospy.get_time)
        self.observer.subscribe()
        self.injector = FaultInjector(self.p, self.observer)
        self.injector.advertise()

    # ---- waiting in simulated time, with wall-clock limits
    def wait_until(self, done, t_end, what):
        """Polls done() until true. Fails when the wall deadline t_end passes, or when simulated
        time (ROS time) has not moved for stall_timeout_s of wall time."""
        last_sim, last_move = rospy.get_time(), time.time()
        while not done() and not rospy.is_shutdown():
            now = time.time()
            sim = rospy.get_time()
            limit = self.p.start_timeout_s if sim == 0.0 else self.p.stall_timeout_s
            if sim != last_sim:
                last_sim, last_move = sim, now
            elif now - last_move > limit:
                self.fail("simulated time stood still at %.3f s for %.0f s (wall) while waiting for %s: "
                          "sim_node is not running, is stopped, or waits for a participant" %
                          (sim, now - last_move, what))
            self.assertLess(now, t_end, "wall-clock timeout (%.0f s) while waiting for %s" % (self.p.timeout_s, what))
            time.sleep(0.01)

    # ---- the test
    def test_flight(self):
        t_end = time.time() + self.p.timeout_s
        self.wait_until(lambda: self.observer.first_odom is not None, t_end, "the first odometry")
        self.assertIsNotNone(self.observer.first_odom, "no odometry from any UAV: the flight did not start")
        t_inject = injection_time(self.p.fault_after_s, self.observer.first_odom, rospy.get_param("/use_sim_time", False))
        self.wait_until(lambda: rospy.get_time() >= t_inject, t_end, "the injection time")
        self.injector.inject(t_inject)
        truth_file = self.p.truth_file
        self.wait_until(lambda: os.path.exists(truth_file), t_end, "sim_node's ground truth")
        self.assertTrue(os.path.exists(truth_file), "sim_node wrote no ground truth within the timeout")
        report = self.observer.report(read_truth(truth_file))
        if self.p.recorder and self.p.bag:
            report["recording"] = stop_recorder(self.p.recorder, self.p.bag, self.p.recorder_close_timeout_s,
                                                rosnode.kill_nodes, rospy.is_shutdown)
        elif self.p.recorder or self.p.bag:
            print("flight_monitor: ~recorder and ~bag go together (recorder %r, bag %r): no recording awaited"
                  % (self.p.recorder, self.p.bag))
        if "--rostest" in sys.argv:
            print(json.dumps(report, indent=1, sort_keys=True))
        if self.report_file:
            with open(self.report_file, "w") as f:
                json.dump(report, f, indent=1, sort_keys=True)
        judge_flight(report, self.p, self, lambda node: rosnode.rosnode_ping(node, max_count=1))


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
    # Line-buffered: what the monitor printed survives a test time limit that kills it.
    sys.stdout.reconfigure(line_buffering=True)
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
