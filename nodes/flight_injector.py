"""flight_injector: what flight_monitor.py does to the flight it watches: the faults it injects
itself and when (the hardware's faults are sim_node's and setpoint_fault_relay_node's; for those
it only notes the onset). The recorder stopped at the end is flight_recording.py's.

  * kill_position / restart_position: rosnode kill of the UAV's position_node;
  * nan_setpoint: a NaN attitude setpoint published on the UAV's setpoint topic;
  * ~kill_master: rosnode kill of /master;
  * ~foreign_lcm_uav: LCM datagrams on a channel of no link sent to that UAV's mocap port.
Each injection's ROS time goes into the observer's `injected` (UAV id, or "master").
"""
import os
import socket
import struct
import time

import rosnode
import rospy
from swarm_teleop.msg import AttitudeSetpoint

from fault_expectations import SIM_FAULT_BOUND_S
from flight_observer import KILL_KINDS


def send_foreign_lcm(uav, count):
    """count LCM datagrams (LCM's short-message format: magic "LC02", sequence number, channel,
    NUL, payload) on channel FOREIGN_TEST to UAV uav's mocap port (links/lcm_urls.hpp: base + 3 uav),
    ttl 0, 5 ms apart. The payload is never decoded: no node subscribes to that channel."""
    url = os.environ.get("LCM_DEFAULT_URL") or "udpm://239.255.76.67:7667?ttl=0"
    host_port = url[len("udpm://"):].split("?")[0]
    group, _, port = host_port.partition(":")
    port = int(port or 7667) + 3 * uav
    sock = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
    sock.setsockopt(socket.IPPROTO_IP, socket.IP_MULTICAST_TTL, 0)
    sock.setsockopt(socket.IPPROTO_IP, socket.IP_MULTICAST_LOOP, 1)
    for k in range(count):
        sock.sendto(struct.pack(">II", 0x4c433032, k) + b"FOREIGN_TEST\0" + b"\x00" * 8, (group or "239.255.76.67", port))
        time.sleep(0.005)
    sock.close()
    print("flight_monitor: sent %d foreign LCM datagrams to %s:%d (uav%d's mocap port)" % (count, group, port, uav))


def injection_time(fault_after_s, first_odom, use_sim_time):
    """On simulated time (lockstep, sim_time) the injections are at fault_after_s of simulated
    time, where sim_node's own (--freeze-mocap) is; on wall time fault_after_s after the first
    odometry."""
    return fault_after_s if use_sim_time else first_odom + fault_after_s


class FaultInjector(object):
    """The monitor's own faults. observer: the FlightObserver whose `injected` this fills."""

    def __init__(self, params, observer):
        self.p = params
        self.obs = observer
        self.nan_pub = {}

    def advertise(self):
        """The publishers, created when the monitor starts (their subscribers connect meanwhile)."""
        self.nan_pub = {i: rospy.Publisher("/uav%d/setpoint" % i, AttitudeSetpoint, queue_size=1)
                        for i, k in self.p.faults.items() if k == "nan_setpoint"}

    def mark(self, key, t):
        with self.obs.lock:
            self.obs.injected[key] = t

    def inject(self, t_inject):
        """Every injection, at once (the flight has reached t_inject)."""
        if self.p.kill_master:
            self.mark("master", rospy.get_time())
            rosnode.kill_nodes(["/master"])
        if self.p.foreign_lcm_uav:
            send_foreign_lcm(self.p.foreign_lcm_uav, self.p.foreign_lcm_count)
        for i, kind in sorted(self.p.faults.items()):
            if kind in KILL_KINDS:
                self.mark(i, rospy.get_time())
                rosnode.kill_nodes(["/uav%d/position_node" % i])
            elif kind == "nan_setpoint":
                self.publish_nan(i)
            elif kind in SIM_FAULT_BOUND_S:
                self.mark(i, t_inject)  # sim_node (or the relay) injects it at this simulated time

    def publish_nan(self, i):
        m = AttitudeSetpoint()
        m.header.stamp = rospy.Time.now()
        m.thrust_N = float("nan")
        m.motors_enabled = True
        self.mark(i, rospy.get_time())
        self.nan_pub[i].publish(m)
