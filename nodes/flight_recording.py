"""flight_recording: the end of a recorded flight, for flight_monitor.py. The recorder (rosbag
record) is stopped and its bag awaited before the flight is torn down, so that the bag is
complete and readable; a recorder that does not close its bag is ended by signals and the bag
it left behind (BAG.active, without its index) is recovered with rosbag's reindex, which the
report says. A flight whose bag is not readable is never reported as recorded.

The steps, all bounded in wall time:
  1. the recorder's pid is asked over its XML-RPC API (getPid), while it still answers, and when
     it runs on this host its threads are moved from a real-time class (a lockstep flight records
     at SCHED_RR 50) to SCHED_OTHER;
  2. the shutdown request (rosnode kill): rosbag closes its bag (writes the index and renames
     BAG.active to BAG); awaited for close_timeout_s;
  3. if the bag is still open and the recorder runs on this host: SIGINT, then SIGTERM, then
     SIGKILL, each given SIGNAL_GRACE_S to end the process (or close the bag);
  4. once the process is gone: BAG.active alone is reindexed in place and renamed to BAG.
Why step 1: on one core beside two CPU hogs, rosbag record at SCHED_FIFO 50 printed "Shutdown
request received" and then spun at 90 % of the core for as long as it was let (14 min, until
killed): a FIFO thread that spins never lets the threads it waits for run on that core, nor
this monitor (SCHED_RR 50, the same priority), so neither the bag nor step 3 ever came. The
recorder now runs round-robin, which bounds such a spin to a time slice; its shutdown is not
time-critical, and at SCHED_OTHER it cannot take the core from the monitor at all.
"""
import errno
import os
import signal
import socket
import time
from urllib.parse import urlparse
from xmlrpc.client import ServerProxy

XMLRPC_TIMEOUT_S = 10.0  # each XML-RPC call to the master or the recorder, wall seconds
SIGNAL_GRACE_S = 10.0  # after each signal, wall seconds
_SIGNALS = (("SIGINT", signal.SIGINT), ("SIGTERM", signal.SIGTERM), ("SIGKILL", signal.SIGKILL))


def bag_closed(bag):
    """rosbag record writes BAG.active and renames it to BAG once it has closed it (index written)."""
    return os.path.exists(bag) and not os.path.exists(bag + ".active")


def process_alive(pid):
    """True while process pid exists and is not a zombie (Linux /proc)."""
    try:
        with open("/proc/%d/stat" % pid) as f:
            return f.read().rsplit(")", 1)[1].split()[0] != "Z"
    except (IOError, OSError, IndexError):
        return False


class _BoundedSockets(object):
    """Every socket opened inside gets a timeout: rosnode's and xmlrpc's calls have none."""

    def __enter__(self):
        self.previous = socket.getdefaulttimeout()
        socket.setdefaulttimeout(XMLRPC_TIMEOUT_S)

    def __exit__(self, *exc):
        socket.setdefaulttimeout(self.previous)


def demote_to_normal(pid):
    """Every real-time (SCHED_FIFO, SCHED_RR) thread of process pid to SCHED_OTHER. Returns how
    many threads were moved; 0 when none was real-time or the process is not ours to change."""
    moved = 0
    try:
        tids = [int(t) for t in os.listdir("/proc/%d/task" % pid)]
    except (IOError, OSError, ValueError):
        return 0
    for tid in tids:
        try:
            if os.sched_getscheduler(tid) in (os.SCHED_FIFO, os.SCHED_RR):
                os.sched_setscheduler(tid, os.SCHED_OTHER, os.sched_param(0))
                moved += 1
        except OSError:  # the thread has ended, or no permission
            pass
    return moved


_POLICY_NAMES = {os.SCHED_OTHER: "SCHED_OTHER", os.SCHED_FIFO: "SCHED_FIFO", os.SCHED_RR: "SCHED_RR",
                 os.SCHED_BATCH: "SCHED_BATCH", os.SCHED_IDLE: "SCHED_IDLE"}


def thread_policies(pid):
    """{scheduling class name: number of threads} of process pid ({} when it cannot be read)."""
    counts = {}
    try:
        tids = [int(t) for t in os.listdir("/proc/%d/task" % pid)]
    except (IOError, OSError, ValueError):
        return counts
    for tid in tids:
        try:
            name = _POLICY_NAMES.get(os.sched_getscheduler(tid), "other")
        except OSError:  # the thread has ended
            continue
        counts[name] = counts.get(name, 0) + 1
    return counts


def local_pid_of(node, caller="/flight_monitor"):
    """The pid of ROS node `node` when it runs on this host, else None (unreachable, remote)."""
    import rosgraph
    import rosnode
    with _BoundedSockets():
        try:
            uri = rosnode.get_api_uri(rosgraph.Master(caller), node)
            if not uri:
                return None
            host = urlparse(uri).hostname
            local = {"localhost", socket.gethostname(), socket.getfqdn()}
            if host not in local and not host.startswith("127."):
                return None
            code, _, pid = ServerProxy(uri).getPid(caller)
            return int(pid) if code == 1 else None
        except Exception:  # the master or the node unreachable, or no answer in time
            return None


def recover_active_bag(bag):
    """BAG.active left by a recorder that is gone: reindexed in place and renamed to BAG.
    Returns (readable, message)."""
    import rosbag
    active = bag + ".active"
    try:
        with rosbag.Bag(active, "a", allow_unindexed=True) as b:
            for _ in b.reindex():
                pass
        os.rename(active, bag)
        with rosbag.Bag(bag) as b:
            n = b.get_message_count()
        return True, "recovered by reindexing: %d messages" % n
    except Exception as e:  # not a bag at all, or unreadable
        return False, "reindex failed: %s: %s" % (type(e).__name__, e)


def _wait(condition, timeout_s, is_shutdown, sleep):
    t_end = time.time() + timeout_s
    while not condition() and time.time() < t_end and not is_shutdown():
        sleep(0.05)
    return condition()


def _end_by_signals(pid, bag, is_shutdown, sleep, kill):
    """Signals of increasing force until the process is gone or the bag closed; the last sent."""
    sent = None
    for name, sig in _SIGNALS:
        if not process_alive(pid) or bag_closed(bag):
            break
        try:
            kill(pid, sig)
        except OSError as e:
            if e.errno == errno.ESRCH:
                break
            raise
        sent = name
        print("flight_monitor: the recorder (pid %d) has not closed %s: %s sent" % (pid, bag, name))
        _wait(lambda: not process_alive(pid) or bag_closed(bag), SIGNAL_GRACE_S, is_shutdown, sleep)
    return sent


def stop_recorder(recorder, bag, close_timeout_s, kill_nodes, is_shutdown=lambda: False, sleep=time.sleep,
                  pid_of=local_pid_of, kill=os.kill, recover=recover_active_bag, demote=demote_to_normal):
    """Stops the recorder node and waits for its bag (steps above). kill_nodes: rosnode.kill_nodes.
    Returns the report's "recording": {bag, pid (None: not on this host, or not known),
    policies (its threads' scheduling classes as it recorded, {name: count}; {} without pid),
    demoted_threads (moved out of a real-time class before the request), closed
    (by the recorder), close_wait_s, signal (the last one sent, or None), recovered (None: not
    needed), readable, note}."""
    t0 = time.time()
    pid = pid_of(recorder)
    policies = thread_policies(pid) if pid is not None else {}
    demoted = demote(pid) if pid is not None else 0
    with _BoundedSockets():
        try:
            _, failed = kill_nodes([recorder])
        except Exception as e:  # the master or the recorder unreachable, or no answer in time
            failed = ["%s: %s" % (type(e).__name__, e)]
    if failed:
        print("flight_monitor: could not stop the recorder %s (%s); waiting for %s all the same"
              % (recorder, ", ".join(failed), bag))
    closed = _wait(lambda: bag_closed(bag), close_timeout_s, is_shutdown, sleep)
    sent = None
    if not closed and pid is not None:
        sent = _end_by_signals(pid, bag, is_shutdown, sleep, kill)
        closed = bag_closed(bag)
    wait = time.time() - t0
    rec = {"bag": bag, "pid": pid, "policies": policies, "demoted_threads": demoted, "closed": closed, "close_wait_s": wait,
           "signal": sent, "recovered": None, "readable": closed, "note": ""}
    if closed:
        rec["note"] = "closed by the recorder"
    elif os.path.exists(bag + ".active") and not os.path.exists(bag) and (pid is None or not process_alive(pid)):
        rec["recovered"], rec["note"] = recover(bag)
        rec["readable"] = rec["recovered"]
    else:
        rec["note"] = "no closed bag, and none to recover (the recorder %s)" % (
            "still runs" if pid is not None and process_alive(pid) else "left no %s.active" % bag)
    print("flight_monitor: recorder %s: %s %s (%.1f s wall after it was stopped)" % (recorder, bag, rec["note"], wait))
    return rec
