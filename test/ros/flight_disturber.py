#!/usr/bin/python3
"""flight_disturber: the host stalls and the load of the stall-and-load flight test
(test/ros/flight_stalls.test, docs/realtime.md "Lockstep").

While the flight runs it
  * keeps ~hogs CPU hogs busy (one busy process each; 2 = both cores of the machine) from its
    start until it is shut down;
  * at ~stops seeded random instants of simulated time, drawn uniformly in ~window_s
    ([from, to] simulated seconds, seed ~seed), stops EVERY process of the flight with SIGSTOP
    for ~stop_s wall seconds and then resumes them with SIGCONT. "The flight" is the process
    tree of the launch that started this node (its parent: rostest / roslaunch, the ROS master,
    sim_node, every node, the recorder, the monitor), less this node and its hogs. It is what a
    host stall does to the flight, a freeze of the whole machine as the VM was seen to do, made
    repeatable.
It writes ~report (JSON): every stop with its simulated time, the wall time the processes
stood still and how many were stopped, and the hogs' CPU seconds, so that the test can check
that the disturbance really happened (test_ros_flight.sh, case stalls_injected). The report is
written when the node starts, after every stop and at shutdown, each time whole (a temporary
file renamed over it): on a busy machine the teardown may kill this node before its shutdown
ends, and the report of every stop made is there all the same.

It runs itself at SCHED_FIFO 70 when permitted (above the whole flight), so that its stops are
as long as planned however busy the machine is; the hogs run SCHED_OTHER.
Safety: the hogs die with this node (PR_SET_PDEATHSIG) and after ~hog_limit_s at the latest;
a stop is always followed by SIGCONT, also when this node is interrupted in between.
"""
import ctypes
import json
import os
import random
import signal
import subprocess
import sys
import time

try:  # first of all, so that even starting up does not wait behind the flight
    os.sched_setscheduler(0, os.SCHED_FIFO, os.sched_param(70))
    FIFO = True
except PermissionError:
    FIFO = False

import rospy  # noqa: E402

HOG = "import time\nt = time.time() + %f\nwhile time.time() < t:\n    pass\n"


def hog_setup():
    os.sched_setscheduler(0, os.SCHED_OTHER, os.sched_param(0))  # not our SCHED_FIFO
    ctypes.CDLL("libc.so.6", use_errno=True).prctl(1, signal.SIGKILL)  # PR_SET_PDEATHSIG


def children_of():
    """pid -> list of child pids, from /proc."""
    kids = {}
    for d in os.listdir("/proc"):
        if not d.isdigit():
            continue
        try:
            with open("/proc/%s/stat" % d) as f:
                stat = f.read()
        except OSError:
            continue
        ppid = int(stat[stat.rindex(")") + 2:].split()[1])
        kids.setdefault(ppid, []).append(int(d))
    return kids


def flight_processes(root, exclude):
    kids, out, todo = children_of(), [root], [root]
    while todo:
        for c in kids.get(todo.pop(), []):
            if c not in exclude:
                out.append(c)
                todo.append(c)
    return [p for p in out if p not in exclude]


def signal_all(pids, sig):
    done = 0
    for p in pids:
        try:
            os.kill(p, sig)
            done += 1
        except ProcessLookupError:
            pass
    return done


def hog_figures(procs):
    """(CPU seconds of the hogs so far, how many are alive)."""
    cpu = 0.0
    for p in procs:
        try:
            with open("/proc/%d/stat" % p.pid) as f:
                fields = f.read().rsplit(")", 1)[1].split()
            cpu += (int(fields[11]) + int(fields[12])) / os.sysconf("SC_CLK_TCK")
        except (OSError, IndexError, ValueError):
            pass
    return cpu, sum(1 for p in procs if p.poll() is None)


def write_report(report_file, report, procs):
    """The report with the hogs' figures of now, written whole (temporary file, then rename)."""
    report["hog_cpu_s"], report["hogs_alive_at_end"] = hog_figures(procs)
    if report_file:
        tmp = "%s.tmp.%d" % (report_file, os.getpid())
        with open(tmp, "w") as f:
            json.dump(report, f, indent=1)
        os.replace(tmp, report_file)


def main():
    rospy.init_node("flight_disturber")
    fifo = FIFO
    seed = rospy.get_param("~seed", 1)
    stops = rospy.get_param("~stops", 5)
    stop_s = rospy.get_param("~stop_s", 0.3)
    window = rospy.get_param("~window_s", [3.0, 27.0])
    hogs = rospy.get_param("~hogs", 2)
    hog_limit = rospy.get_param("~hog_limit_s", 900.0)
    report_file = rospy.get_param("~report", "")
    if not (len(window) == 2 and 0 <= window[0] < window[1]):
        rospy.logfatal("flight_disturber: ~window_s must be [from, to] simulated seconds, from < to")
        sys.exit(2)
    rng = random.Random(seed)
    instants = sorted(rng.uniform(window[0], window[1]) for _ in range(stops))
    rospy.loginfo("flight_disturber: %d CPU hogs; SIGSTOP of the whole flight for %.0f ms at simulated %s s (seed %d)",
                  hogs, 1e3 * stop_s, ", ".join("%.3f" % t for t in instants), seed)

    # A session of their own: roslaunch's SIGINT to this node's process group does not reach them
    # (this node stops them after reading their CPU time).
    procs = [subprocess.Popen([sys.executable, "-c", HOG % hog_limit], preexec_fn=hog_setup, start_new_session=True)
             for _ in range(hogs)]
    me = os.getpid()
    root = os.getppid()
    report = {"seed": seed, "planned_s": instants, "stop_s": stop_s, "hogs": hogs, "fifo": fifo, "stops": []}
    write_report(report_file, report, procs)
    try:
        for t in instants:
            while not rospy.is_shutdown() and rospy.get_time() < t:
                time.sleep(0.005)
            if rospy.is_shutdown():
                break
            pids = flight_processes(root, {me} | {p.pid for p in procs})
            sim0, w0 = rospy.get_time(), time.monotonic()
            n = 0
            try:
                n = signal_all(pids, signal.SIGSTOP)
                time.sleep(stop_s)
            finally:
                signal_all(pids, signal.SIGCONT)
            report["stops"].append({"planned_sim_s": t, "sim_s": sim0, "stopped_wall_s": time.monotonic() - w0,
                                    "processes": n})
            rospy.loginfo("flight_disturber: stopped %d processes at simulated %.3f s for %.0f ms", n, sim0,
                          1e3 * (time.monotonic() - w0))
            write_report(report_file, report, procs)
        while not rospy.is_shutdown():
            time.sleep(0.1)
    finally:
        write_report(report_file, report, procs)  # before the hogs are stopped: their figures
        for p in procs:
            p.kill()
            p.wait()
        print("flight_disturber: %d stops, hogs %.1f CPU s" % (len(report["stops"]), report["hog_cpu_s"]))


if __name__ == "__main__":
    main()
