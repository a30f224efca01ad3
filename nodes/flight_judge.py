"""flight_judge: every verdict of flight_monitor.py, as functions of the report (the JSON of
~report, flight_observer.FlightObserver.report()) and the monitor's parameters
(flight_monitor.read_params()). Each asserts through a unittest.TestCase's assert methods (the
rostest's own, or a plain one) and so raises AssertionError with the message of the first
verdict that fails; a report that passes them all returns.

The verdicts, in the order they are checked: the ground truth (no UAV-UAV contact, no collision;
a clean flight all through the passage and no separation), passivity (E(k) >= 0), the loops'
rates, the clean UAVs (no takeover, tracking bounded), the faulted UAVs (reason, reaction
bounds, landed), foreign LCM traffic, the master lost, the recording closed.
"""
import json
import unittest

from fault_expectations import (EXPECTED_REASON, INDEPENDENT_BOUND_S, REACTION_BOUND_S, SAFE_PERIOD_S,
                                SIM_FAULT_BOUND_S, TIME_ROUNDING_S)

_PLAIN = unittest.TestCase()  # the assert methods, outside a test


def normalised(report):
    """The report as its JSON reads (string keys), whether built in memory or read back."""
    return json.loads(json.dumps(report))


def faults_of(report):
    """UAV id -> fault kind, in the report's order."""
    return [(int(i), kind) for i, kind in report["faults"].items()]


def judge_truth(tc, truth, faulted, expect_through):
    for key in ("uav_uav_contacts", "collisions") + (() if faulted else ("uavs_past_line", "num_uavs", "separations")):
        tc.assertIn(key, truth, "sim_node's ground truth has no %s" % key)
    tc.assertEqual(truth["uav_uav_contacts"], 0, "UAV-UAV contact")
    tc.assertEqual(truth["collisions"], 0, "UAV-obstacle collision (touchdowns excluded)")
    if not faulted:
        if expect_through and truth["uavs_past_line"] >= 0:  # -1: no line to pass (free space)
            tc.assertEqual(truth["uavs_past_line"], truth["num_uavs"], "not all UAVs through the passage")
        tc.assertEqual(truth["separations"], 0, "separation (an edge of G beyond d_sep)")


def judge_passivity(tc, master):
    """E(k) >= 0 throughout (PSPM's guarantee, whatever the links do)."""
    tc.assertGreater(master["samples"], 100, "too few /master/state samples")
    tc.assertGreaterEqual(master["min_energy_J"], 0.0, "energy reservoir went negative")


def judge_rates(tc, loop_rates, min_rate_fraction):
    tc.assertGreater(len(loop_rates), 0, "no loop diagnostics received")
    for k, v in sorted(loop_rates.items()):
        tc.assertGreaterEqual(v["mean"], min_rate_fraction * v["nominal"],
                              "loop %s: mean achieved %.1f Hz < %.0f %% of %.0f Hz" %
                              (k, v["mean"], 100 * min_rate_fraction, v["nominal"]))


def judge_clean_uavs(tc, report, p):
    """No takeover while flying, tracking bounded."""
    faulted = dict(faults_of(report))
    takeovers, tracking = report["takeovers"], report["tracking_error_m"]
    for i in range(1, p.num_uavs + 1):
        if i in faulted:
            continue
        e = tracking[str(i)]
        if i in p.below_threshold:
            # Its faults are real, only too small for a takeover: a mocap offset or a gyro bias
            # below the thresholds moves the UAV off its VP, so the tracking bar is not its.
            tc.assertNotIn(str(i), takeovers, "uav%d: taken over by faults below their thresholds" % i)
            print("flight_monitor: uav%d (faults below the thresholds): not taken over, tracking %.3f m" % (i, e))
            continue
        tc.assertNotIn(str(i), takeovers, "uav%d (not given a fault): taken over (%s)" %
                       (i, takeovers[str(i)]["reason"] if str(i) in takeovers else ""))
        tc.assertLess(e, p.max_tracking_error_m, "uav%d: tracking error %.3f m" % (i, e))
    tc.assertGreater(report["tracking_samples"], 100, "too few VP/odometry pairs")


def judge_faulted_uav(tc, i, kind, tk, final_mode):
    """Right reason, within its bounds. tk: the report's takeover of UAV i."""
    tc.assertIn(kind, EXPECTED_REASON, "uav%d: unknown fault %s" % (i, kind))
    tc.assertEqual(tk["reason"], EXPECTED_REASON[kind], "uav%d: takeover reason" % i)
    # The reaction is the Safe Module's own detection latency: from the last good input (the
    # last setpoint of a killed node, the frozen pose's first repeat) or the bad one (NaN) to
    # the takeover. The takeover must also follow the injection (the monitor's rosnode kill /
    # publication, which take their own time to act: within 1 s).
    rt = tk["reaction_s"]
    tc.assertLessEqual(rt, REACTION_BOUND_S.get(kind, 0.1) + TIME_ROUNDING_S,
                       "uav%d: %s: the Safe Module took %.0f ms" % (i, kind, 1e3 * rt))
    # The reaction measured here from the effective onset: the rule's bound plus one period.
    bound, period = INDEPENDENT_BOUND_S[kind]
    independent = tk["after_onset_s"]
    tc.assertLessEqual(independent, bound + SAFE_PERIOD_S + period + TIME_ROUNDING_S,
                       "uav%d: %s: taken over %.1f ms after the onset, more than the rule's %.0f ms (+ %.0f ms "
                       "to its next step) + one period (%.1f ms)" % (i, kind, 1e3 * independent, 1e3 * bound,
                                                                    1e3 * SAFE_PERIOD_S, 1e3 * period))
    after = tk["after_injection_s"]  # from the onset (sim_node's, the relay's) or the injection (the monitor's)
    if kind in SIM_FAULT_BOUND_S:
        tc.assertGreaterEqual(after, -TIME_ROUNDING_S, "uav%d: takeover before the onset" % i)
        tc.assertLessEqual(after, SIM_FAULT_BOUND_S[kind], "uav%d: %s: takeover %.3f s after the onset" % (i, kind, after))
    else:
        tc.assertGreaterEqual(after, -TIME_ROUNDING_S, "uav%d: takeover before the injection" % i)
        tc.assertLessEqual(after, 1.0, "uav%d: takeover %.3f s after the injection" % (i, after))
    tc.assertEqual(final_mode, "landed", "uav%d did not land (mode %s)" % (i, final_mode))


def judge_faulted_uavs(tc, report, ping):
    """ping(node) -> bool: is that node alive (rosnode.rosnode_ping)."""
    for i, kind in faults_of(report):
        tc.assertIn(str(i), report["takeovers"], "uav%d: no takeover after %s" % (i, kind))
        judge_faulted_uav(tc, i, kind, report["takeovers"][str(i)], report["final_modes"].get(str(i)))
        if kind == "restart_position":  # roslaunch restarted it; the takeover stays latched
            tc.assertTrue(ping("/uav%d/position_node" % i), "uav%d: the position node was not restarted" % i)


def judge_foreign_lcm(tc, foreign, uav, count):
    """Counted by every reader of the port it was sent to (uav's), by no other."""
    readers = ["uav%d %s" % (uav, layer) for layer in ("position", "safe_module", "vp")]
    for key, n in sorted(foreign.items()):
        if key in readers:
            tc.assertGreaterEqual(n, 0.9 * count, "%s: %d of %d foreign LCM messages counted" % (key, n, count))
            tc.assertLessEqual(n, count, "%s: %d foreign LCM messages counted, %d sent" % (key, n, count))
        else:
            tc.assertEqual(n, 0, "%s: foreign LCM messages counted on a port they were not sent to" % key)
    for key in readers:
        tc.assertIn(key, foreign, "no diagnostics of %s" % key)


def judge_master_lost(tc, report, num_uavs):
    """The clean UAVs' command u^t decays to zero (stale after 0.5 s), no takeover."""
    faulted = dict(faults_of(report))
    ut = report["master_lost_max_ut_mps"]
    for i in range(1, num_uavs + 1):
        if i in faulted:
            continue
        tc.assertIn(str(i), ut, "uav%d: no VP state after the master was lost" % i)
        tc.assertLess(ut[str(i)], 0.01, "uav%d: |u^t| %.3f m/s 1.5 s after the master was lost" % (i, ut[str(i)]))
        tc.assertNotIn(str(i), report["takeovers"], "uav%d: takeover after the master was lost" % i)


def judge_recording(tc, recording, timeout_s):
    """The bag of the recorder stopped at the end must be readable: closed by the recorder, or
    recovered from what it left (flight_recording.py). None: no recorder to stop."""
    if recording is None:
        return
    tc.assertTrue(recording.get("readable", recording["closed"]),
                  "the recorder did not close %s within %.0f s, and it could not be recovered: %s"
                  % (recording["bag"], timeout_s, recording.get("note", "")))
    if not recording["closed"]:
        print("flight_monitor: WARNING: the recorder did not close %s (%s); the recording was %s"
              % (recording["bag"], "ended by " + recording["signal"] if recording.get("signal") else "not ended",
                 recording.get("note", "")))


def judge_flight(report, p, tc=None, ping=None):
    """Every verdict on the report of a flight. p: flight_monitor.read_params(); tc: the
    TestCase whose assert methods to use (default a plain one); ping: for restart_position."""
    tc = tc or _PLAIN
    r = normalised(report)
    judge_truth(tc, r["truth"], bool(r["faults"]), p.expect_through)
    judge_passivity(tc, r["master"])
    judge_rates(tc, r["loop_rates_hz"], p.min_rate_fraction)
    judge_clean_uavs(tc, r, p)
    judge_faulted_uavs(tc, r, ping or (lambda node: False))
    if p.foreign_lcm_uav:
        judge_foreign_lcm(tc, r["foreign_lcm_messages"], p.foreign_lcm_uav, p.foreign_lcm_count)
    if p.kill_master:
        judge_master_lost(tc, r, p.num_uavs)
    judge_recording(tc, r.get("recording"), p.recorder_close_timeout_s)
