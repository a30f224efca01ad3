// The bag half of the snapshot tool (render/bag_track.hpp): a small bag written here with the
// rosbag API is read back into a FlightTrack in NED (ENU -> NED by adapters/ros_conversions).
#include <gtest/gtest.h>

#include <rosbag/bag.h>

#include <cmath>
#include <filesystem>
#include <limits>

#include "swarm_teleop/MasterState.h"
#include "swarm_teleop/VpState.h"
#include "swarm_teleop/render/bag_track.hpp"
#include <nav_msgs/Odometry.h>

namespace fs = std::filesystem;
namespace st = swarm_teleop;
using st::core::Vec3;

namespace {

nav_msgs::Odometry odom(double t, double e, double n, double u, double yaw_enu_rad) {
  nav_msgs::Odometry m;
  m.header.stamp = ros::Time(t);
  m.header.frame_id = "world";
  m.pose.pose.position.x = e, m.pose.pose.position.y = n, m.pose.pose.position.z = u;
  m.pose.pose.orientation.z = std::sin(0.5 * yaw_enu_rad);
  m.pose.pose.orientation.w = std::cos(0.5 * yaw_enu_rad);
  return m;
}

}  // namespace

TEST(SnapshotBag, ReadsOdomVpAndMasterStateInNed) {
  const fs::path path = fs::temp_directory_path() / ("test_snapshot_" + std::to_string(::getpid()) + ".bag");
  const double t0 = 1000.0;
  {
    rosbag::Bag bag(path.string(), rosbag::bagmode::Write);
    for (int k = 0; k <= 10; ++k) {
      const double t = t0 + 0.1 * k;
      // uav1 flies East at 1 m/s, 1.5 m up, heading North (ENU yaw pi/2 = NED yaw 0);
      // uav2 stands at E 2, N -1, 1 m up.
      bag.write("/uav1/odom", ros::Time(t), odom(t, 0.1 * k, 0.0, 1.5, 0.5 * M_PI));
      bag.write("/uav2/odom", ros::Time(t), odom(t, 2.0, -1.0, 1.0, 0.0));
      st::VpState vp;
      vp.header.stamp = ros::Time(t);
      vp.id = 1;
      vp.position.x = 0.1 * k + 0.05, vp.position.y = 0.0, vp.position.z = 1.5;
      bag.write("/uav1/vp", ros::Time(t), vp);
      st::MasterState ms;
      ms.header.stamp = ros::Time(t);
      ms.q.x = 0.0, ms.q.y = 0.03, ms.q.z = 0.0;  // device pushed North (ENU y)
      ms.tau.x = 0, ms.tau.y = -3.0, ms.tau.z = 0.0;
      ms.energy_J = 0.5 - 0.01 * k;
      bag.write("/master/state", ros::Time(t), ms);
    }
    // A NaN odometry (rejected) and a VP with the wrong id (rejected).
    nav_msgs::Odometry bad = odom(t0 + 0.55, 0, 0, 1, 0);
    bad.pose.pose.position.x = std::numeric_limits<double>::quiet_NaN();
    bag.write("/uav1/odom", ros::Time(t0 + 0.55), bad);
    st::VpState wrong;
    wrong.header.stamp = ros::Time(t0 + 0.55);
    wrong.id = 7;
    bag.write("/uav2/vp", ros::Time(t0 + 0.55), wrong);
    bag.close();
  }
  st::render::BagReadStats stats;
  const st::render::FlightTrack tr = st::render::loadBagTrack(path.string(), 2, 20.0, &stats);
  std::printf("bag: %zu odom, %zu vp, %zu master, %zu rejected; %zu samples, %.2f .. %.2f s\n", stats.odom, stats.vp,
              stats.master, stats.rejected, tr.samples.size(), tr.startTime(), tr.endTime());
  EXPECT_EQ(stats.odom, 22u);
  EXPECT_EQ(stats.vp, 11u);
  EXPECT_EQ(stats.master, 11u);
  EXPECT_EQ(stats.rejected, 2u);
  ASSERT_EQ(tr.num_uavs, 2);
  ASSERT_EQ(tr.samples.size(), 21u);  // 0 .. 1 s at 20 Hz
  EXPECT_NEAR(tr.startTime(), 0.0, 1e-12);
  EXPECT_NEAR(tr.endTime(), 1.0, 1e-9);
  const st::render::TrackSample& s = tr.samples[tr.indexAt(0.5)];
  const auto& u1 = s.uavs[0];
  const auto& u2 = s.uavs[1];
  std::printf("t %.2f: uav1 NED (%.3f, %.3f, %.3f) yaw %.3f, vp (%.3f, %.3f, %.3f); uav2 NED (%.3f, %.3f, %.3f)\n",
              s.t_s, u1.pos_ned_m.x(), u1.pos_ned_m.y(), u1.pos_ned_m.z(), u1.rpy_rad.z(), u1.vp_ned_m.x(),
              u1.vp_ned_m.y(), u1.vp_ned_m.z(), u2.pos_ned_m.x(), u2.pos_ned_m.y(), u2.pos_ned_m.z());
  ASSERT_TRUE(u1.has_pos && u1.has_vp && u2.has_pos);
  EXPECT_FALSE(u2.has_vp);  // its only VP message was rejected
  EXPECT_TRUE((u1.pos_ned_m - Vec3(0.0, 0.5, -1.5)).norm() < 1e-9);  // ENU (0.5, 0, 1.5)
  EXPECT_NEAR(u1.rpy_rad.z(), 0.0, 1e-9);                            // heading North
  EXPECT_TRUE((u1.vp_ned_m - Vec3(0.0, 0.55, -1.5)).norm() < 1e-9);
  EXPECT_TRUE((u2.pos_ned_m - Vec3(-1.0, 2.0, -1.0)).norm() < 1e-9);
  EXPECT_NEAR(u2.rpy_rad.z(), 0.5 * M_PI, 1e-9);                     // ENU yaw 0 = facing East
  ASSERT_TRUE(s.device.valid);
  EXPECT_TRUE((s.device.q_m - Vec3(0.03, 0.0, 0.0)).norm() < 1e-12);  // pushed North
  EXPECT_TRUE((s.device.tau_N - Vec3(-3.0, 0.0, 0.0)).norm() < 1e-12);
  EXPECT_NEAR(s.device.energy_J, 0.45, 1e-12);
  EXPECT_THROW(st::render::loadBagTrack((path.string() + ".missing"), 2), std::runtime_error);
  fs::remove(path);
}
