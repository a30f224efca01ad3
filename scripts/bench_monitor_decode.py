#!/usr/bin/python3
"""bench_monitor_decode.py [--msg-path DIR] [--repeat N]: what decoding the flight's streams
costs flight_monitor, with the generated message classes (genpy) against the raw readers it
used before (rospy.AnyMsg and struct offsets, kept below for the comparison only).

Each message is serialized from realistic fields (the frame ids the nodes set, every field
filled) and then decoded the way rospy does on receipt: a new instance of the subscription's
class, deserialize(buffer); the typed path then reads the stamp and the figures, the raw path
unpacks them from the buffer. Printed: microseconds per message of each stream (best of 5
runs of N messages), decode alone and with the observer's own callback, and the share of one
core at the flight's rates: 4 UAVs x (120 Hz odometry + 150 Hz VP) + 150 Hz master state, and
the same with 8 UAVs. With ~tracking_topic set (the flights' default, /viz/tracking) only the
master state is decoded here; the odometry and VP streams only when it is "".

--msg-path: where the package's generated Python messages are (default: found on sys.path,
else the devel space's or the install space's dist-packages of this checkout).
"""
import argparse
import io
import os
import struct
import sys
import time

HERE = os.path.dirname(os.path.abspath(__file__))
ROOT = os.path.dirname(HERE)
RATES_HZ = {"odom": 120.0, "vp": 150.0}  # per UAV
MASTER_HZ = 150.0

# ---- the raw readers flight_monitor.py used before (byte offsets of the serialized messages)
_U32 = struct.Struct("<I")
_STAMP = struct.Struct("<3I")
_POINT = struct.Struct("<3d")
_VP_SKIP = 4 + 8
_MASTER_SKIP = 6 * 24
_MASTER_TAIL = struct.Struct("<2d2Q")


def _after_header(buff):
    _, secs, nsecs = _STAMP.unpack_from(buff, 0)
    (n,) = _U32.unpack_from(buff, 12)
    return secs + 1e-9 * nsecs, 16 + n


def raw_vp(buff):
    stamp, k = _after_header(buff)
    return stamp, _POINT.unpack_from(buff, k + _VP_SKIP)


def raw_odom(buff):
    stamp, k = _after_header(buff)
    (n,) = _U32.unpack_from(buff, k)
    return stamp, _POINT.unpack_from(buff, k + 4 + n)


def raw_master(buff):
    _, k = _after_header(buff)
    return _MASTER_TAIL.unpack_from(buff, k + _MASTER_SKIP)


def import_messages(msg_path):
    for d in ([msg_path] if msg_path else []) + [None, os.path.join(ROOT, "build/swarm_teleop/devel/lib/python3/dist-packages"),
                                                    os.path.join(ROOT, "install/swarm_teleop/lib/python3/dist-packages")]:
        if d:
            sys.path.insert(0, d)
        try:
            from swarm_teleop.msg import MasterState, VpState  # noqa: F401
            return
        except ImportError:
            if d:
                sys.path.remove(d)
    sys.exit("bench_monitor_decode: no generated swarm_teleop messages (build first, or --msg-path)")


def serialized(m):
    b = io.BytesIO()
    m.serialize(b)
    return b.getvalue()


def samples():
    """(name, class, serialized buffer) of one realistic message of each stream."""
    import rospy
    from nav_msgs.msg import Odometry
    from swarm_teleop.msg import MasterState, VpState
    stamp = rospy.Time(12, 345678901)
    vp = VpState()
    vp.header.stamp, vp.header.frame_id, vp.header.seq, vp.id, vp.seq = stamp, "world", 1851, 3, 1851
    for k, v in enumerate((vp.position, vp.velocity, vp.acceleration, vp.u_t, vp.u_c, vp.u_o)):
        v.x, v.y, v.z = 0.1 * k + 1.25, -0.2 * k - 3.5, 1.5 + 0.01 * k
    od = Odometry()
    od.header.stamp, od.header.frame_id, od.child_frame_id = stamp, "world", "uav3/base_link"
    od.pose.pose.position.x, od.pose.pose.position.y, od.pose.pose.position.z = 1.2, -3.4, 1.49
    od.pose.pose.orientation.x, od.pose.pose.orientation.w = 0.01, 0.9999
    od.twist.twist.linear.x, od.twist.twist.angular.z = 0.3, 0.02
    od.pose.covariance = [1e-4 * (k % 7 == 0) for k in range(36)]
    od.twist.covariance = [1e-3 * (k % 7 == 0) for k in range(36)]
    ms = MasterState()
    ms.header.stamp, ms.header.frame_id = stamp, "world"
    for k, v in enumerate((ms.q, ms.q_dot, ms.tau, ms.f_human, ms.y, ms.ybar)):
        v.x, v.y, v.z = 0.01 * k, -0.02 * k, 0.03 * k
    ms.energy_J, ms.energy_in_J, ms.passthrough, ms.modulated = 0.42, 1.7, 1800, 12
    return [("odom", Odometry, serialized(od)), ("vp", VpState, serialized(vp)), ("master", MasterState, serialized(ms))]


def per_message_us(fn, bufs, repeat):
    best = float("inf")
    for _ in range(5):
        t0 = time.perf_counter()
        for b in bufs:
            fn(b)
        best = min(best, time.perf_counter() - t0)
    return 1e6 * best / repeat


def observer_for_callbacks():
    """A FlightObserver (nodes/flight_observer.py) on a fake clock, for the callbacks' cost."""
    sys.path.insert(0, os.path.join(ROOT, "nodes"))
    import flight_monitor
    import flight_observer
    params = flight_monitor.read_params(lambda name, default=None: {"~truth_file": "/nonexistent"}.get(name, default))
    return flight_observer.FlightObserver(params, clock=lambda: 20.0)


def measure(repeat):
    import rospy
    obs = observer_for_callbacks()
    obs.first_odom = 1.0
    raw = {"odom": raw_odom, "vp": raw_vp, "master": raw_master}
    typed_read = {"odom": lambda m: (m.header.stamp.secs + 1e-9 * m.header.stamp.nsecs, m.pose.pose.position.x),
                  "vp": lambda m: (m.header.stamp.secs + 1e-9 * m.header.stamp.nsecs, m.position.x),
                  "master": lambda m: (m.energy_J, m.energy_in_J, m.passthrough, m.modulated)}
    callback = {"odom": lambda m: obs.on_odom(m, 1), "vp": lambda m: obs.on_vp(m, 1), "master": obs.on_master}
    out = {}
    for name, cls, buf in samples():
        bufs = [buf] * repeat
        read = typed_read[name]
        cb = callback[name]
        out[name] = {
            "bytes": len(buf),
            "raw": per_message_us(lambda b: raw[name](rospy.AnyMsg().deserialize(b)._buff), bufs, repeat),
            "genpy": per_message_us(lambda b: read(cls().deserialize(b)), bufs, repeat),
            "genpy_callback": per_message_us(lambda b: cb(cls().deserialize(b)), bufs, repeat)}
        obs.vp.clear()
        obs.odom.clear()
    return out


def core_share(us, n_uavs, streams):
    """Share of one core [%] of decoding streams at the flight's rates with n_uavs."""
    per_s = sum(us[s] * RATES_HZ[s] * n_uavs for s in streams if s in RATES_HZ)
    per_s += us["master"] * MASTER_HZ if "master" in streams else 0.0
    return 1e-4 * per_s


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--msg-path", default="")
    ap.add_argument("--repeat", type=int, default=20000)
    a = ap.parse_args()
    import_messages(a.msg_path)
    figures = measure(a.repeat)
    print("bench_monitor_decode: us per message (best of 5 x %d), Python %s" % (a.repeat, sys.version.split()[0]))
    print("  %-7s %6s %10s %10s %18s" % ("stream", "bytes", "raw", "genpy", "genpy + callback"))
    for name in ("odom", "vp", "master"):
        f = figures[name]
        print("  %-7s %6d %10.2f %10.2f %18.2f" % (name, f["bytes"], f["raw"], f["genpy"], f["genpy_callback"]))
    print("  share of one core at the flight's rates (odom 120 Hz + vp 150 Hz per UAV, master 150 Hz):")
    for n in (4, 8):
        for label, streams in (("no probe (~tracking_topic \"\")", ("odom", "vp", "master")),
                               ("with the probe (master only)", ("master",))):
            shares = ["%s %.2f %%" % (path, core_share({s: figures[s][path] for s in figures}, n, streams))
                      for path in ("raw", "genpy", "genpy_callback")]
            print("  %d UAVs, %-31s %s" % (n, label + ":", ", ".join(shares)))


if __name__ == "__main__":
    main()
