// A recorded ROS bag (scripts/flight.sh --record, docs/ros.md) as a FlightTrack for the snapshot
// renderer. The declaration is ROS-free; the implementation (src/render/ros/bag_track.cpp, the
// library swarm_teleop_render_bag) uses rosbag_storage and is the only part of the snapshot
// tool that needs ROS.
//
// Read: /uav<i>/odom (nav_msgs/Odometry, ENU/FLU), /uav<i>/vp (swarm_teleop/VpState, ENU),
// /master/state (swarm_teleop/MasterState, ENU), i = 1..num_uavs. Every message is converted to
// the core's NED/FRD by adapters/ros_conversions.hpp (fromOdometry, vpPositionFromMsg, fromEnu:
// the one conversion place); a message that conversion rejects (NaN, bad id) is skipped and
// counted. Time: header.stamp (the bag's receive time when the stamp is zero), t = 0 at the
// first odometry message. The streams are resampled on a grid of 1/sample_hz: each sample
// holds the latest message of each stream at or before its time.
#pragma once

#include <cstddef>
#include <string>

#include "swarm_teleop/render/flight_frame.hpp"

namespace swarm_teleop {
namespace render {

struct BagReadStats {
  std::size_t odom = 0, vp = 0, master = 0;  ///< messages used
  std::size_t rejected = 0;                  ///< messages the conversions rejected
};

/// num_uavs in [1, 4096], sample_hz in [1, 1000]. Throws std::runtime_error naming the file when
/// it cannot be opened, is not a bag, or holds no /uav<i>/odom message.
FlightTrack loadBagTrack(const std::string& bag_path, int num_uavs, double sample_hz = 50.0,
                         BagReadStats* stats = nullptr);

}  // namespace render
}  // namespace swarm_teleop
