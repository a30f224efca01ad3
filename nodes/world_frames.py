#!/usr/bin/python3
"""world_frames: publishes the paper's NED frame as a static tf, world (ENU) -> world_ned.

Debian's ROS has no static_transform_publisher binary; this is the one static frame the
flight needs (docs/ros.md, frames: ENU "world" on every topic, NED "world_ned" as a static
frame). x_ned = y_enu, y_ned = x_enu, z_ned = -z_enu: a rotation of pi about the axis
(1, 1, 0)/sqrt(2), quaternion (x, y, z, w) = (1/sqrt(2), 1/sqrt(2), 0, 0).
"""
import math

import rospy
import tf2_ros
from geometry_msgs.msg import TransformStamped


def main():
    rospy.init_node("world_frames")
    broadcaster = tf2_ros.StaticTransformBroadcaster()
    t = TransformStamped()
    t.header.stamp = rospy.Time.now()
    t.header.frame_id = "world"
    t.child_frame_id = "world_ned"
    t.transform.rotation.x = 1.0 / math.sqrt(2.0)
    t.transform.rotation.y = 1.0 / math.sqrt(2.0)
    t.transform.rotation.w = 0.0
    broadcaster.sendTransform(t)
    rospy.spin()


if __name__ == "__main__":
    main()
