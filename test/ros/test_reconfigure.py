#!/usr/bin/python3
"""Runtime gain changes through dynamic_reconfigure, against the real nodes (reconfigure.test).

Properties checked (each could fail):
  - the servers start with the SCENARIO's gains (square_passage: eqs. (7)-(8) kp 8, kd 5.5;
    eq. (9) kp [100, 100, 16], kd [18, 18, 8]), not the .cfg defaults;
  - a valid change is applied and reported back;
  - a value that dynamic_reconfigure's range admits but the core refuses (0: the gains must be
    > 0) is refused as a whole: the server reports the set that is still running, and the
    other values of the same request are not applied either;
  - values outside the .cfg range are clamped by dynamic_reconfigure to the range.
"""
import sys
import time
import unittest

import rospy
import rostest
from dynamic_reconfigure.client import Client

PKG = "swarm_teleop"


class Reconfigure(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        rospy.init_node("test_reconfigure", anonymous=True)
        cls.pos = Client("/uav1/position_node", timeout=30)
        cls.att = Client("/uav1/attitude_node", timeout=30)

    def test_1_initial_values_are_the_scenarios(self):
        p = self.pos.get_configuration(timeout=10)
        a = self.att.get_configuration(timeout=10)
        print("initial position gains:", {k: p[k] for k in ("kp_xy", "kp_z", "kd_xy", "kd_z")})
        print("initial attitude gains:", {k: a[k] for k in ("kp_roll_pitch", "kp_yaw", "kd_roll_pitch", "kd_yaw")})
        self.assertAlmostEqual(p["kp_xy"], 8.0)
        self.assertAlmostEqual(p["kd_z"], 5.5)
        self.assertAlmostEqual(a["kp_roll_pitch"], 100.0)
        self.assertAlmostEqual(a["kp_yaw"], 16.0)
        self.assertAlmostEqual(a["kd_yaw"], 8.0)

    def test_2_valid_change_is_applied(self):
        r = self.pos.update_configuration({"kp_xy": 6.5, "kd_xy": 4.75})
        self.assertAlmostEqual(r["kp_xy"], 6.5)
        self.assertAlmostEqual(r["kd_xy"], 4.75)
        # The client's cached config follows the server's parameter_updates topic: wait for it.
        deadline = time.time() + 10.0
        while self.pos.get_configuration(timeout=10)["kp_xy"] != 6.5 and time.time() < deadline:
            time.sleep(0.05)
        self.assertAlmostEqual(self.pos.get_configuration(timeout=10)["kp_xy"], 6.5)
        r = self.att.update_configuration({"kd_roll_pitch": 12.0})
        self.assertAlmostEqual(r["kd_roll_pitch"], 12.0)

    def test_3_core_refusal_keeps_the_running_set(self):
        before = self.pos.update_configuration({})  # the running set, as the server reports it
        r = self.pos.update_configuration({"kp_z": 9.0, "kd_z": 0.0})  # kd_z = 0 is refused by the core
        print("after refused set:", {k: r[k] for k in ("kp_xy", "kp_z", "kd_xy", "kd_z")})
        self.assertAlmostEqual(r["kd_z"], before["kd_z"])
        self.assertAlmostEqual(r["kp_z"], before["kp_z"])  # the whole set was refused
        r = self.att.update_configuration({"kp_yaw": 0.0})
        self.assertAlmostEqual(r["kp_yaw"], 16.0)

    def test_4_out_of_cfg_range_is_clamped(self):
        r = self.pos.update_configuration({"kp_xy": 1e7})
        self.assertAlmostEqual(r["kp_xy"], 1000.0)
        r = self.pos.update_configuration({"kp_xy": -5.0})  # clamped to 0, then refused by the core
        self.assertAlmostEqual(r["kp_xy"], 1000.0)
        r = self.pos.update_configuration({"kp_xy": 8.0})
        self.assertAlmostEqual(r["kp_xy"], 8.0)


if __name__ == "__main__":
    rostest.rosrun(PKG, "reconfigure", Reconfigure, sys.argv)
