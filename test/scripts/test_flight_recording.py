#!/usr/bin/python3
"""Test of the end of a recorded flight (nodes/flight_recording.py), without a ROS master: the
recorder asked to close its bag and awaited, a real-time recorder moved to SCHED_OTHER before
the request, one that ignores every request ended by signals, the BAG.active it leaves
reindexed, and the judge's verdict on a bag that is or is not readable. The recorders are real
child processes where signals and scheduling classes are tested.

    test_flight_recording.py PACKAGE_SOURCE_DIR JUNIT_XML_OUT
"""
import os
import shutil
import signal
import subprocess
import sys
import tempfile
import threading
import time
import unittest

sys.path.insert(0, os.path.join(os.path.abspath(sys.argv[1]), "nodes"))
import flight_judge  # noqa: E402
import flight_recording  # noqa: E402
import unittest_junit  # noqa: E402  (test/scripts)


def NO_PID(node):
    """pid_of for a recorder on no host of ours: no signals are sent."""
    return None


class Recording(unittest.TestCase):
    def setUp(self):
        self.dir = tempfile.mkdtemp(prefix="fr_test_")

    def tearDown(self):
        shutil.rmtree(self.dir)

    def test_recorder_closes_its_bag(self):
        bag = os.path.join(self.dir, "flight.bag")
        open(bag + ".active", "w").close()
        killed = []

        def kill_nodes(names):
            killed.extend(names)
            threading.Timer(0.2, os.rename, (bag + ".active", bag)).start()
            return names, []
        rec = flight_recording.stop_recorder("/record", bag, 10.0, kill_nodes, pid_of=NO_PID)
        self.assertEqual(killed, ["/record"])
        self.assertEqual((rec["pid"], rec["policies"], rec["demoted_threads"]), (None, {}, 0))
        self.assertTrue(rec["closed"])
        self.assertEqual(rec["bag"], bag)
        self.assertGreaterEqual(rec["close_wait_s"], 0.15)
        self.assertLess(rec["close_wait_s"], 5.0)

    def test_recorder_that_does_not_close(self):
        bag = os.path.join(self.dir, "flight.bag")
        open(bag + ".active", "w").close()
        open(bag, "w").close()  # both: still being written (a bag of an earlier flight)
        rec = flight_recording.stop_recorder("/record", bag, 0.3, lambda names: ([], names), pid_of=NO_PID)
        self.assertFalse(rec["closed"])
        self.assertGreaterEqual(rec["close_wait_s"], 0.3)
        self.assertFalse(rec["readable"])
        self.assertIsNone(rec["recovered"])  # BAG is there too: nothing is recovered over it
        with self.assertRaises(AssertionError) as cm:
            flight_judge.judge_recording(flight_judge._PLAIN, rec, 0.3)
        self.assertIn("the recorder did not close %s within 0 s, and it could not be recovered" % bag, str(cm.exception))

    def start_stubborn_recorder(self, bag):
        """A real child process that writes BAG.active as rosbag record does (chunks, no index
        yet), then ignores SIGINT and SIGTERM and never closes it."""
        code = ("import signal, sys, time, genpy, rosbag\n"
                "from std_msgs.msg import String\n"
                "signal.signal(signal.SIGINT, signal.SIG_IGN); signal.signal(signal.SIGTERM, signal.SIG_IGN)\n"
                "b = rosbag.Bag(sys.argv[1] + '.active', 'w', chunk_threshold=2048)\n"
                "for k in range(300): b.write('/uav1/odom', String(data='x' * 50), genpy.Time(1, 10000000 * k))\n"
                "b._file.flush(); print('ready', flush=True); time.sleep(120)\n")
        child = subprocess.Popen([sys.executable, "-c", code, bag], stdout=subprocess.PIPE)
        self.addCleanup(lambda: child.poll() is None and child.kill())
        self.assertEqual(child.stdout.readline().strip(), b"ready")
        return child

    def test_recorder_that_ignores_every_request_is_killed_and_its_bag_recovered(self):
        bag = os.path.join(self.dir, "flight.bag")
        child = self.start_stubborn_recorder(bag)
        reaped = []
        grace = flight_recording.SIGNAL_GRACE_S
        flight_recording.SIGNAL_GRACE_S = 0.5
        self.addCleanup(setattr, flight_recording, "SIGNAL_GRACE_S", grace)

        def kill(pid, sig):
            os.kill(pid, sig)
            if sig == signal.SIGKILL:
                reaped.append(child.wait())  # the zombie reaped, as init does for rosbag
        rec = flight_recording.stop_recorder("/record", bag, 0.3, lambda names: (names, []),
                                             pid_of=lambda node: child.pid, kill=kill)
        self.assertEqual(reaped, [-signal.SIGKILL])
        self.assertEqual(rec["signal"], "SIGKILL")
        self.assertFalse(rec["closed"])
        self.assertTrue(rec["recovered"], rec["note"])
        self.assertTrue(rec["readable"])
        self.assertFalse(os.path.exists(bag + ".active"))
        import rosbag
        with rosbag.Bag(bag) as b:
            n = b.get_message_count()
        self.assertGreater(n, 0)
        self.assertLessEqual(n, 300)
        self.assertIn("recovered by reindexing: %d messages" % n, rec["note"])
        flight_judge.judge_recording(flight_judge._PLAIN, rec, 0.3)  # readable: passes

    def test_real_time_recorder_is_moved_to_sched_other_before_it_is_stopped(self):
        """A recorder at SCHED_FIFO (as in a lockstep flight) is moved to SCHED_OTHER, every thread,
        before the shutdown request; one that is not real-time is left as it is."""
        child = subprocess.Popen([sys.executable, "-c", "import threading, time\n"
                                  "threading.Thread(target=time.sleep, args=(60,), daemon=True).start(); time.sleep(60)"])
        self.addCleanup(lambda: child.poll() is None and child.kill())
        time.sleep(0.3)  # both threads started
        tids = [int(t) for t in os.listdir("/proc/%d/task" % child.pid)]
        self.assertEqual(len(tids), 2)
        self.assertEqual(flight_recording.demote_to_normal(child.pid), 0)  # not real-time: untouched
        try:
            for t in tids:
                os.sched_setscheduler(t, os.SCHED_FIFO, os.sched_param(1))
            real_time = True
        except PermissionError:  # not permitted here: only the untouched case can be checked
            real_time = False
        calls = []

        def demote(pid):
            calls.append(("demote", pid, [os.sched_getscheduler(t) for t in tids]))
            return flight_recording.demote_to_normal(pid)

        def kill_nodes(names):
            calls.append(("kill", [os.sched_getscheduler(t) for t in tids]))
            return names, []
        bag = os.path.join(self.dir, "flight.bag")
        open(bag, "w").close()
        rec = flight_recording.stop_recorder("/record", bag, 1.0, kill_nodes, pid_of=lambda node: child.pid,
                                             demote=demote)
        self.assertEqual(rec["demoted_threads"], 2 if real_time else 0)
        self.assertEqual(rec["policies"], {"SCHED_FIFO" if real_time else "SCHED_OTHER": 2})  # as it recorded
        self.assertEqual([c[0] for c in calls], ["demote", "kill"])  # moved before the request
        self.assertEqual(calls[1][1], [os.SCHED_OTHER, os.SCHED_OTHER])
        if real_time:
            self.assertEqual(calls[0][2], [os.SCHED_FIFO, os.SCHED_FIFO])

    def test_recorder_that_ends_on_sigint_is_not_killed(self):
        bag = os.path.join(self.dir, "flight.bag")
        open(bag + ".active", "w").close()
        sent = []

        def kill(pid, sig):
            sent.append(sig)
            os.rename(bag + ".active", bag)  # rosbag's SIGINT handler closes the bag
        grace = flight_recording.SIGNAL_GRACE_S
        flight_recording.SIGNAL_GRACE_S = 5.0
        self.addCleanup(setattr, flight_recording, "SIGNAL_GRACE_S", grace)
        rec = flight_recording.stop_recorder("/record", bag, 0.2, lambda names: (names, []),
                                             pid_of=lambda node: os.getpid(), kill=kill)
        self.assertEqual(sent, [signal.SIGINT])
        self.assertEqual((rec["signal"], rec["closed"], rec["readable"], rec["recovered"]), ("SIGINT", True, True, None))

    def test_bag_left_by_a_recorder_that_is_not_a_bag_fails(self):
        bag = os.path.join(self.dir, "flight.bag")
        with open(bag + ".active", "w") as f:
            f.write("not a bag")
        rec = flight_recording.stop_recorder("/record", bag, 0.2, lambda names: (names, []), pid_of=NO_PID)
        self.assertEqual((rec["closed"], rec["recovered"], rec["readable"]), (False, False, False))
        self.assertIn("reindex failed", rec["note"])
        with self.assertRaises(AssertionError) as cm:
            flight_judge.judge_recording(flight_judge._PLAIN, rec, 0.2)
        self.assertIn("could not be recovered: reindex failed", str(cm.exception))

    def test_recorder_already_gone(self):
        """The recorder cannot be reached (it has exited, or the master is gone): a closed bag is closed."""
        bag = os.path.join(self.dir, "flight.bag")
        open(bag, "w").close()

        def kill_nodes(names):
            raise IOError("master unreachable")
        rec = flight_recording.stop_recorder("/record", bag, 10.0, kill_nodes, pid_of=NO_PID)
        self.assertTrue(rec["closed"])
        self.assertLess(rec["close_wait_s"], 5.0)


if __name__ == "__main__":
    sys.exit(unittest_junit.run("flight_recording", [Recording], sys.argv[2]))
