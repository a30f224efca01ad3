#!/usr/bin/python3
"""Test of flight_monitor.py's raw readers (vp_stamp_position, odom_stamp_position): the monitor
reads /uav<i>/vp and /uav<i>/odom as rospy.AnyMsg and unpacks only the header stamp and the
position. Each case serializes real messages (genpy, the same bytes TCPROS carries) with
frame ids of several lengths, random stamps and positions, and compares what the reader unpacks
with the fields set; a truncated buffer must raise, never return a value.

    test_flight_monitor_parse.py PACKAGE_SOURCE_DIR JUNIT_XML_OUT [MSG_PYTHONPATH]

MSG_PYTHONPATH: where the package's generated Python messages are (the devel space's
dist-packages; make test passes it, as the test environment's PYTHONPATH may lack it).
"""
import io
import os
import random
import struct
import sys
import unittest

if len(sys.argv) > 3:
    sys.path.insert(0, sys.argv[3])
import rospy  # noqa: E402
from nav_msgs.msg import Odometry  # noqa: E402
from swarm_teleop.msg import MasterState, VpState  # noqa: E402

sys.path.insert(0, os.path.join(os.path.abspath(sys.argv[1]), "nodes"))
import flight_monitor  # noqa: E402  (nodes/flight_monitor.py)


def serialized(m):
    b = io.BytesIO()
    m.serialize(b)
    return b.getvalue()


class RawReaders(unittest.TestCase):
    def setUp(self):
        self.rng = random.Random(20261217)

    def stamp(self):
        return rospy.Time(self.rng.randint(0, 2 ** 31 - 1), self.rng.randint(0, 999999999))

    def point(self):
        return tuple(self.rng.uniform(-1e3, 1e3) for _ in range(3))

    def test_vp_state(self):
        for frame in ("", "world", "w" * 300):
            m = VpState()
            m.header.stamp, m.header.frame_id, m.header.seq = self.stamp(), frame, 7
            m.id, m.seq = 3, 2 ** 40 + 5
            m.position.x, m.position.y, m.position.z = self.point()
            m.velocity.x = 1e9  # a neighbour field must not leak into the position
            stamp, p = flight_monitor.vp_stamp_position(serialized(m))
            self.assertEqual(stamp, m.header.stamp.secs + 1e-9 * m.header.stamp.nsecs)
            self.assertEqual(p, (m.position.x, m.position.y, m.position.z))

    def test_master_state(self):
        for frame in ("", "world", "m" * 70):
            m = MasterState()
            m.header.stamp, m.header.frame_id = self.stamp(), frame
            for v in (m.q, m.q_dot, m.tau, m.f_human, m.y, m.ybar):  # neighbours must not leak in
                v.x, v.y, v.z = self.point()
            m.energy_J, m.energy_in_J = self.rng.uniform(0, 10), self.rng.uniform(-10, 10)
            m.passthrough, m.modulated = 2 ** 40 + 3, 17
            self.assertEqual(flight_monitor.master_energy(serialized(m)),
                             (m.energy_J, m.energy_in_J, m.passthrough, m.modulated))
            with self.assertRaises(struct.error):
                flight_monitor.master_energy(serialized(m)[:-1])

    def test_odometry(self):
        for frame, child in (("", ""), ("world", "uav1/base_link"), ("w" * 100, "c" * 257)):
            m = Odometry()
            m.header.stamp, m.header.frame_id, m.child_frame_id = self.stamp(), frame, child
            m.pose.pose.position.x, m.pose.pose.position.y, m.pose.pose.position.z = self.point()
            m.pose.pose.orientation.w = 1e9
            m.pose.covariance = [float(k) for k in range(36)]
            stamp, p = flight_monitor.odom_stamp_position(serialized(m))
            self.assertEqual(stamp, m.header.stamp.secs + 1e-9 * m.header.stamp.nsecs)
            self.assertEqual(p, (m.pose.pose.position.x, m.pose.pose.position.y, m.pose.pose.position.z))

    def test_truncated_buffers_raise(self):
        m = Odometry()
        m.child_frame_id = "uav1/base_link"
        b = serialized(m)
        for cut in (0, 10, 16, 20, 30, 50):  # the position ends at byte 58
            with self.assertRaises(struct.error):
                flight_monitor.odom_stamp_position(b[:cut])
        v = serialized(VpState())
        for cut in (0, 15, 30, 40):
            with self.assertRaises(struct.error):
                flight_monitor.vp_stamp_position(v[:cut])


def main():
    junit = sys.argv[2]
    suite = unittest.defaultTestLoader.loadTestsFromTestCase(RawReaders)
    names = [t.id().split(".")[-1] for t in suite]  # before the run, which empties the suite
    result = unittest.TextTestRunner(verbosity=2).run(suite)
    bad = {t.id().split(".")[-1]: tb for t, tb in result.failures + result.errors}
    os.makedirs(os.path.dirname(os.path.abspath(junit)), exist_ok=True)
    with open(junit, "w") as f:
        f.write('<?xml version="1.0" encoding="UTF-8"?>\n<testsuite name="test_flight_monitor_parse" tests="%d" '
                'failures="%d" errors="0">\n' % (len(names), len(bad)))
        for n in names:
            if n in bad:
                msg = bad[n].strip().splitlines()[-1].replace("&", "&amp;").replace("<", "&lt;").replace('"', "&quot;")
                f.write('  <testcase classname="flight_monitor" name="%s"><failure message="%s"/></testcase>\n' % (n, msg))
            else:
                f.write('  <testcase classname="flight_monitor" name="%s"/>\n' % n)
        f.write("</testsuite>\n")
    return 0 if result.wasSuccessful() else 1


if __name__ == "__main__":
    sys.exit(main())
