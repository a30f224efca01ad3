#!/usr/bin/python3
"""check_bag.py BAG [N_UAVS] [--max-gap-periods K] [--all]: a recorded flight bag holds the topics a
replay needs, without gaps.

The topics: /tf, /diagnostics, /master/state, /master/q and per UAV vp, odom and safe_status
(what sim_flight.launch records by default); with --all also per UAV setpoint, safe_setpoint and
feedback (its record_all:=true).

Prints every expected topic with its message count and rate, and for the stamped per-UAV streams
and the master's state the longest gap between consecutive header stamps (simulated time in
lockstep). Exits 1 when a topic is missing or far below its nominal rate (< 80 %), or when a
gap inside the flight is longer than K nominal periods (default 10, e.g. 67 ms for the 150 Hz
VP states); 0 otherwise. The flight is the span in which the stream was published: gaps before
a stream's first or after its last message are not gaps (a Safe Module that landed its UAV
keeps publishing, a VP stream ends with sim_node).
"""
import argparse
import sys

import rosbag

NOMINAL_HZ = {"vp": 150, "odom": 120}
NOMINAL_HZ_ALL = {"setpoint": 120, "safe_setpoint": 120, "feedback": 150}  # with --all
# Header-stamped streams whose gaps are checked (topic suffix -> nominal rate [Hz]).
GAP_HZ = {"vp": 150, "odom": 120}
GAP_HZ_ALL = {"setpoint": 120, "safe_setpoint": 120}


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("bag")
    ap.add_argument("n", nargs="?", type=int, default=4)
    ap.add_argument("--max-gap-periods", type=float, default=10.0)
    ap.add_argument("--all", action="store_true",
                    help="also expect the inner streams (a bag recorded with record_all:=true)")
    a = ap.parse_args()
    nominal = dict(NOMINAL_HZ, **(NOMINAL_HZ_ALL if a.all else {}))
    gap_hz = dict(GAP_HZ, **(GAP_HZ_ALL if a.all else {}))
    with rosbag.Bag(a.bag) as bag:
        info = bag.get_type_and_topic_info().topics
        duration = bag.get_end_time() - bag.get_start_time()
        expected = {"/tf": None, "/master/state": 150, "/master/q": 150, "/diagnostics": None}
        for i in range(1, a.n + 1):
            for t, hz in nominal.items():
                expected["/uav%d/%s" % (i, t)] = hz
            expected["/uav%d/safe_status" % i] = None
        gap_topics = {"/master/state": 150}
        for i in range(1, a.n + 1):
            for t, hz in gap_hz.items():
                gap_topics["/uav%d/%s" % (i, t)] = hz
        last, gaps = {}, {}
        present = [t for t in gap_topics if t in info]
        for topic, m, _ in bag.read_messages(topics=present):
            s = m.header.stamp.to_sec()
            if topic in last:
                g = s - last[topic]
                if g > gaps.get(topic, (0.0, 0.0))[0]:
                    gaps[topic] = (g, last[topic])
            last[topic] = s
    ok = True
    print("check_bag: %s, %.1f s" % (a.bag, duration))
    for topic, hz in sorted(expected.items()):
        count = info[topic].message_count if topic in info else 0
        rate = count / duration if duration > 0 else 0.0
        bad = count == 0 or (hz is not None and rate < 0.8 * hz)
        gap = ""
        if topic in gap_topics and topic in last:
            g, at = gaps.get(topic, (0.0, 0.0))
            limit = a.max_gap_periods / gap_topics[topic]
            gap = "  longest gap %6.1f ms" % (1e3 * g)
            if g > limit:
                bad = True
                gap += " at %.3f s  <-- GAP (> %.0f ms)" % (at, 1e3 * limit)
        ok = ok and not bad
        print("  %-24s %7d msgs %8.1f Hz%s%s%s" % (topic, count, rate, "" if hz is None else " (nominal %d)" % hz,
                                                  gap, "  <-- MISSING/LOW" if bad and not gap.endswith(")") else ""))
    print("check_bag: %s" % ("OK" if ok else "FAILED"))
    return 0 if ok else 1


if __name__ == "__main__":
    sys.exit(main())
