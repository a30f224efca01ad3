#!/usr/bin/python3
"""check_bag.py BAG [N_UAVS]: a recorded flight bag holds the topics a replay needs.

Prints every expected topic with its message count and rate; exits 1 when one is missing or
far below its nominal rate (< 80 %), 0 otherwise.
"""
import sys

import rosbag

NOMINAL_HZ = {"vp": 150, "odom": 120, "setpoint": 120, "safe_setpoint": 250, "feedback": 150}


def main():
    if len(sys.argv) < 2:
        print(__doc__)
        return 2
    path, n = sys.argv[1], int(sys.argv[2]) if len(sys.argv) > 2 else 4
    with rosbag.Bag(path) as bag:
        info = bag.get_type_and_topic_info().topics
        duration = bag.get_end_time() - bag.get_start_time()
    expected = {"/tf": None, "/master/state": 150, "/master/q": 150, "/diagnostics": None}
    for i in range(1, n + 1):
        for t, hz in NOMINAL_HZ.items():
            expected["/uav%d/%s" % (i, t)] = hz
        expected["/uav%d/safe_status" % i] = None
    ok = True
    print("check_bag: %s, %.1f s" % (path, duration))
    for topic, hz in sorted(expected.items()):
        count = info[topic].message_count if topic in info else 0
        rate = count / duration if duration > 0 else 0.0
        bad = count == 0 or (hz is not None and rate < 0.8 * hz)
        ok = ok and not bad
        print("  %-24s %7d msgs %8.1f Hz%s%s" % (topic, count, rate, "" if hz is None else " (nominal %d)" % hz,
                                                "  <-- MISSING/LOW" if bad else ""))
    print("check_bag: %s" % ("OK" if ok else "FAILED"))
    return 0 if ok else 1


if __name__ == "__main__":
    sys.exit(main())
